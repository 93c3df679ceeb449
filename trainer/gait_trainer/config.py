"""Training configuration: one TOML file per run, GAIT's published settings by default.

A config file holds any subset of the fields below (top-level keys, and the tables
`[drqv2]`, `[curl]`, `[sac_ae]` for algorithm-specific settings, `[model_based]` for
`gait-train model-based`); what it leaves out
keeps the default. `gait-train train --config cpu_small` names a file shipped in
`gait_trainer/configs/`, or a path. Unknown keys are refused, so a typo is an error.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CONFIG_DIR = Path(__file__).parent / "configs"
ALGORITHMS = ("drqv2", "curl", "sac_ae")


@dataclass
class DrQv2Config:
    """GAIT-DrQ-v2 (DDPG, clipped double Q, random shifts)."""

    #: Exploration std, linearly decayed from `std_start` to `std_end` over `std_duration` env steps.
    std_start: float = 1.0
    std_end: float = 0.1
    std_duration: int = 1_000_000
    #: Clip of the exploration noise in the actor loss's target smoothing.
    std_clip: float = 0.3
    #: Correlation rho of the exploration noise between an episode's steps: an AR(1)
    #: process e_t = rho e_(t-1) + sqrt(1 - rho^2) std n_t (stationary std `std`).
    #: 0 is DrQ-v2's white noise. GAIT's smoothness term S scores each action against the
    #: recent ones with a tolerance of 0.1 for small actions, so white noise makes nearly
    #: every exploring step "jerky" (S near 0) and hides the reward; correlated noise
    #: (as DDPG's Ornstein-Uhlenbeck process) explores without destroying S.
    noise_correlation: float = 0.0
    #: Random-shift padding in pixels (bilinear, replicate border).
    shift_pad: int = 4
    #: No actor updates before this environment step (the critic still learns): a run
    #: that starts from a trained actor (`init_from`) lets its fresh critic learn that
    #: actor's values first, instead of following a random critic's gradient away from
    #: it. 0: the actor learns from the first update, as DrQ-v2.
    actor_warmup_steps: int = 0


@dataclass
class SacConfig:
    """SAC with a learned temperature (GAIT-CURL and SAC+AE)."""

    init_temperature: float = 0.1
    alpha_lr: float = 1e-4
    alpha_beta: float = 0.5
    actor_log_std_min: float = -10.0
    actor_log_std_max: float = 2.0
    #: Actor and temperature updated every this many critic updates.
    actor_update_every: int = 2
    #: Momentum (tau) of the target encoder; the critic heads use `critic_tau`.
    encoder_tau: float = 0.05


@dataclass
class CurlConfig(SacConfig):
    """GAIT-CURL: SAC + contrastive (bilinear InfoNCE) loss on random crops."""

    #: Rendered size; random crops of `observation_size` are taken from it.
    render_size: int = 100
    curl_lr: float = 1e-4


@dataclass
class SacAeConfig(SacConfig):
    """SAC+AE: SAC + a regularized deterministic autoencoder (Yarats et al. 2019)."""

    decoder_lr: float = 1e-4
    #: L2 penalty on the latent code (lambda_z) and weight decay of the decoder (lambda_theta).
    latent_lambda: float = 1e-6
    decoder_weight_lambda: float = 1e-7
    #: Reconstruction target: observations quantized to this many bits (as in SAC+AE).
    bits: int = 5
    decoder_update_every: int = 1


@dataclass
class ModelBasedConfig:
    """The model-based actor (`gait-train model-based`, docs/architecture.md
    § Model-based actor): DrQ-v2's encoder and actor trained by the gradient of the
    return through the camera's kinematics and fitted models of the judge and of
    validity."""

    #: Iterations: each plays `episodes` episodes and takes one gradient step.
    iterations: int = 400
    episodes: int = 32
    #: Length (L2 norm over all parameters) of each step along the normalized gradient.
    #: Adam's per-parameter steps of even 3e-5 moved this actor so far in one update
    #: that the next episodes no longer resembled those the gradient was taken on.
    step: float = 0.01
    #: Std of the Gaussian noise added to the played actions (white; small, because S
    #: scores every step against the last ones, and the gradient is pathwise anyway).
    noise: float = 0.03
    #: Side of the views the judge scores for the aesthetic model's labels, pixels (the
    #: run's `aesthetic_size` evaluates; 120 scores within 0.002 of 240 here, 3x faster).
    label_size: int = 120
    #: Judge-scored random valid poses the aesthetic model first learns from.
    random_poses: int = 80_000
    #: Aesthetic model: Fourier features (count, scale) and an MLP (width, depth).
    frequencies: int = 128
    frequency_scale: float = 0.5
    hidden: int = 512
    layers: int = 4
    #: Adam steps (batch 1024, lr 1e-3) of the first fit, and per iteration the refit
    #: steps (batch 512, lr 3e-4; half of each batch from the last four iterations' poses).
    fit_steps: int = 6000
    refit_steps: int = 20
    #: Uniform poses of the camera domain checked for validity, and the fit's steps.
    validity_poses: int = 200_000
    validity_fit_steps: int = 3000
    #: Deterministic evaluation (and checkpoint) every this many iterations.
    eval_every: int = 5
    #: A model-based run folder on the same scene whose fitted models and their data
    #: (`fields.pt`, `poses.npz`) start this run in place of the first fits. They model
    #: the judge and validity, not the reward, so they stay right across a reward change
    #: that leaves the judge alone. Empty: fit from scratch.
    fields_from: str = ""


@dataclass
class TrainConfig:
    """One training run. Steps count environment steps (frames after the first)."""

    algorithm: str = "drqv2"
    #: The scene of a single-scene run (and what its policy is bound to).
    scene: str = "builtin:room"
    #: A multi-scene run's training distribution (`scenes.py`: specs and
    #: `builtin:NAME?seed=A..B` ranges); empty: train on `scene` alone. Such a run
    #: exports a policy for interior scenes, not for one fingerprint.
    scenes: list[str] = field(default_factory=list)
    #: Scenes a multi-scene collector holds at once (`num_envs` split over them); after
    #: every collected round the oldest is replaced by a fresh draw.
    scenes_at_once: int = 4
    #: Scenes of the periodic evaluation (`eval_episodes` fixed starts each, which pick
    #: `best.pt`); empty: `scene`. Never the unseen test scenes.
    eval_scenes: list[str] = field(default_factory=list)
    #: Initial weights: a checkpoint (`.pt`, a run folder, or a policy folder holding
    #: `agent.pt`) whose agent this run starts from (fine-tuning), or an exported policy
    #: (a folder holding only `policy.onnx`, or the file) whose encoder and actor it
    #: starts from, the critic fresh; empty: fresh weights.
    init_from: str = ""
    seed: int = 0
    #: Environment steps of the whole run (GAIT: 3M frames).
    total_steps: int = 3_000_000
    #: Environments stepped together per collector (one batched render per step).
    num_envs: int = 8
    #: No updates before this many steps; actions are uniform random for `random_steps`.
    seed_steps: int = 4000
    random_steps: int = 2000
    #: One update per this many environment steps (GAIT's 2:1 data:update ratio).
    env_steps_per_update: int = 2
    batch_size: int = 256
    lr: float = 1e-4
    nstep: int = 3
    discount: float = 0.99
    critic_tau: float = 0.01
    feature_dim: int = 50
    hidden_dim: int = 1024
    replay_capacity: int = 1_000_000
    observation_size: int = 84
    aesthetic_size: int = 240
    #: Deterministic evaluation every this many training episodes, on `eval_episodes` fixed starts.
    eval_every_episodes: int = 200
    eval_episodes: int = 20
    #: Checkpoint every this many training episodes (and at the end).
    checkpoint_every_episodes: int = 400
    #: Stop after this much training time, minutes, whatever `total_steps` says (0: no limit).
    max_minutes: float = 0.0
    #: Torch intra-op threads (0: torch's default).
    threads: int = 0
    #: Demonstrations (`gait-train demos`, docs/architecture.md § Training from
    #: demonstrations): a file of planner episodes on `scene` at this run's sizes, kept
    #: in a buffer of their own. Empty: none, plain DrQ-v2. DrQ-v2 only.
    demos: str = ""
    #: Share of every update's batch drawn from the demonstrations.
    demo_fraction: float = 0.25
    #: Weight of the behaviour-cloning term on demonstrated samples, against the actor's
    #: Q term scaled to mean |Q| = 1 (as TD3+BC): the mean squared action error counts
    #: only where the critic rates the demonstrated action above the actor's (the Q
    #: filter of Nair et al. 2018), so the actor may outgrow its teacher.
    bc_weight: float = 1.0
    #: The Q filter on the cloning term during training (pretraining never filters).
    #: Off: every demonstrated sample is cloned (TD3+BC's form), which holds the actor
    #: near its teacher while a critic that knows only the demonstrations rates
    #: unexplored actions too high.
    bc_q_filter: bool = True
    #: The cloning term also trains the encoder (DrQ-v2 trains it by the critic alone).
    #: Without it the critic's updates on the agent's first data reshape the features
    #: under an actor that cloned on top of them.
    bc_encoder: bool = False
    #: Updates on demonstrations alone (critic and actor, no Q filter) before the first
    #: environment step, so the first exploring episodes already follow the teacher.
    demo_pretrain_updates: int = 0
    drqv2: DrQv2Config = field(default_factory=DrQv2Config)
    curl: CurlConfig = field(default_factory=CurlConfig)
    sac_ae: SacAeConfig = field(default_factory=SacAeConfig)
    model_based: ModelBasedConfig = field(default_factory=ModelBasedConfig)

    def validate(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm {self.algorithm!r}: expected one of {', '.join(ALGORITHMS)}")
        for name in ("total_steps", "num_envs", "env_steps_per_update", "batch_size", "nstep", "feature_dim", "hidden_dim", "replay_capacity", "observation_size", "aesthetic_size", "eval_every_episodes", "eval_episodes", "checkpoint_every_episodes"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.max_minutes < 0:
            raise ValueError(f"max_minutes must be at least 0, got {self.max_minutes}")
        if not 0 < self.discount <= 1:
            raise ValueError(f"discount must be in (0, 1], got {self.discount}")
        if not 0 <= self.drqv2.noise_correlation < 1:
            raise ValueError(f"drqv2.noise_correlation must be in [0, 1), got {self.drqv2.noise_correlation}")
        if self.scenes and not 1 <= self.scenes_at_once <= self.num_envs:
            raise ValueError(f"scenes_at_once must be within 1..=num_envs ({self.num_envs}), got {self.scenes_at_once}")
        if self.scenes:
            from .scenes import check_disjoint, unseen_scenes

            check_disjoint(self.scenes, [*self.eval_scenes, *unseen_scenes(seeds_per_kind=100)])
        if self.demos and self.algorithm != "drqv2":
            raise ValueError(f"demos: only drqv2 learns from demonstrations, not {self.algorithm}")
        if not 0 <= self.demo_fraction < 1:
            raise ValueError(f"demo_fraction must be in [0, 1), got {self.demo_fraction}")
        if self.bc_weight < 0 or self.demo_pretrain_updates < 0:
            raise ValueError(f"bc_weight and demo_pretrain_updates must be at least 0, got {self.bc_weight} and {self.demo_pretrain_updates}")
        m = self.model_based
        for name in ("iterations", "episodes", "label_size", "random_poses", "frequencies", "hidden", "layers", "validity_poses", "eval_every"):
            if getattr(m, name) <= 0:
                raise ValueError(f"model_based.{name} must be positive, got {getattr(m, name)}")
        if m.step <= 0 or m.noise < 0 or m.fit_steps < 0 or m.refit_steps < 0 or m.validity_fit_steps < 0:
            raise ValueError(f"model_based: step must be positive and noise, fit_steps, refit_steps, validity_fit_steps at least 0 (got {m.step}, {m.noise}, {m.fit_steps}, {m.refit_steps}, {m.validity_fit_steps})")
        if self.algorithm == "curl" and self.curl.render_size < self.observation_size:
            raise ValueError(f"curl.render_size {self.curl.render_size} must be at least observation_size {self.observation_size}")

    @property
    def render_size(self) -> int:
        """Side of the rendered observation (CURL renders larger and crops)."""
        return self.curl.render_size if self.algorithm == "curl" else self.observation_size

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _apply(obj, values: dict[str, Any], where: str) -> None:
    known = {f.name: f for f in dataclasses.fields(obj)}
    for key, value in values.items():
        if key not in known:
            raise ValueError(f"{where}: unknown key {key!r} (known: {', '.join(sorted(known))})")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ValueError(f"{where}: {key} must be a table")
            _apply(current, value, f"{where} [{key}]")
        else:
            if isinstance(current, list):
                if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                    raise ValueError(f"{where}: {key} = {value!r} must be a list of strings")
                setattr(obj, key, list(value))
                continue
            if isinstance(current, bool) != isinstance(value, bool) or (isinstance(current, (int, float)) and not isinstance(value, (int, float))) or (isinstance(current, str) and not isinstance(value, str)):
                raise ValueError(f"{where}: {key} = {value!r} has the wrong type (expected {type(current).__name__})")
            if isinstance(current, int) and not isinstance(current, bool) and isinstance(value, float):
                raise ValueError(f"{where}: {key} = {value!r} must be an integer")
            setattr(obj, key, type(current)(value))


def resolve_path(name: str | Path) -> Path:
    """A config path, or the name of a shipped config (`gait_default`, `cpu_small`, ...)."""
    p = Path(name)
    if p.exists():
        return p
    shipped = CONFIG_DIR / f"{name}.toml"
    if shipped.exists():
        return shipped
    names = ", ".join(sorted(x.stem for x in CONFIG_DIR.glob("*.toml")))
    raise FileNotFoundError(f"config {name}: no such file, and no shipped config of that name (shipped: {names})")


def load_config(name: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TrainConfig:
    """GAIT's defaults, updated by the TOML file `name` (if any) and then by `overrides`."""
    config = TrainConfig()
    if name is not None:
        path = resolve_path(name)
        try:
            values = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"config {path}: {e}") from None
        _apply(config, values, f"config {path}")
    if overrides:
        _apply(config, overrides, "overrides")
    config.validate()
    return config


def from_dict(values: dict[str, Any]) -> TrainConfig:
    """The config saved in a checkpoint."""
    config = TrainConfig()
    _apply(config, values, "checkpoint config")
    config.validate()
    return config
