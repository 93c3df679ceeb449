"""Model-based policy learning: the actor trained by backpropagating the return through
the camera's known kinematics and a learned model of the aesthetic score
(docs/architecture.md § Model-based actor).

The camera of GAIT's MDP moves deterministically (n' = clamp(n + a ⊙ step)), and of its
reward r = A · S · D only A (the rendered judge) is not a closed-form function of the
actions; S, the motion term and D are. So the return of an episode is differentiable in
its actions once A has a differentiable stand-in: a small network Â(pose) fitted to the
judge's scores, refitted on every pose the policy visits (the judge is the label, as a
learned reward model in model-based RL). Validity gets the same treatment: p(pose) is
fitted to the scene's own pose check, and an invalid move costs B = −10 in expectation.

Each iteration plays a batch of episodes in the runtime's environment (real renders, real
validity, the judge's scores of every visited view), replays them in PyTorch with the
same actions, and ascends the model return Σ_t p · Â · S · M · D + (1 − p) · B of every
step (pathwise gradients; later actions are held fixed). The policy stays DrQ-v2's
encoder + actor, so the export, the runtime and the checkpoints are unchanged.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Optional

import numpy as np
import torch
from torch import nn

import gait

from .agents import make_agent
from .config import TrainConfig
from .env import Collector, Episodes
from .evaluate import Evaluator, eval_set
from .logs import CsvLog

#: The runtime's reward constants (runtime/src/reward.rs).
INVALID_REWARD = -10.0
MIN_KERNEL_WIDTH = 0.1
DEFAULT_MIN_MOTION = 0.2


def wrap_unit(x: torch.Tensor) -> torch.Tensor:
    """A normalized angle into [−1, 1)."""
    return torch.remainder(x + 1.0, 2.0) - 1.0


def _smoothness_part(action: torch.Tensor, previous: torch.Tensor, width_scale: float) -> torch.Tensor:
    """(min_i g_i + mean_i g_i) / 2, g_i = exp(−‖a − a_i‖² / (2 c_i²)), c_i =
    max(‖a_i‖ · width_scale, 0.1); action (B, k), previous (B, H, k)."""
    c = (previous.norm(dim=-1) * width_scale).clamp_min(MIN_KERNEL_WIDTH)
    g = torch.exp(-((action.unsqueeze(1) - previous) ** 2).sum(-1) / (2.0 * c * c))
    return (g.min(dim=1).values + g.mean(dim=1)) / 2.0


def smoothness(action: torch.Tensor, previous: torch.Tensor) -> torch.Tensor:
    """S_t (B,) of actions (B, 5) given H ≥ 1 previous actions (B, H, 5), most recent
    first, as `reward::smoothness`."""
    t = _smoothness_part(action[:, :3], previous[..., :3], 0.5)
    r = _smoothness_part(action[:, 3:], previous[..., 3:], 1.0)
    return (t + r) / 2.0


def motion(action: torch.Tensor, min_motion: float = DEFAULT_MIN_MOTION) -> torch.Tensor:
    """M(a) = min(1, ‖a‖ / min_motion) (B,), as `reward::motion`; the environment gives it
    the move made (`realized_action`)."""
    return (action.norm(dim=-1) / min_motion).clamp(max=1.0)


def realized_action(before: torch.Tensor, after: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """(after − before) / scale with the yaw difference wrapped (B, 5), as
    `reward::realized_action`: the action as the clamp let it happen."""
    d = after - before
    d = torch.cat([d[:, :3], wrap_unit(d[:, 3:4]), d[:, 4:5]], dim=1)
    return d / scale


def pose_distance(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Distance of normalized poses (..., 5) with the yaw wrapped, as `reward::pose_distance`."""
    d = a - b
    d = torch.cat([d[..., :3], wrap_unit(d[..., 3:4]), d[..., 4:]], dim=-1)
    return d.norm(dim=-1)


def diversity(pose: torch.Tensor, exclusions: torch.Tensor) -> torch.Tensor:
    """D_t (B,) of normalized poses (B, 5) against the observation's exclusion slots
    (B, slots, 7: pose, distance, radius; radius 0 marks an empty slot)."""
    radius = exclusions[..., 6]
    ratio = pose_distance(pose.unsqueeze(1), exclusions[..., :5]) / radius.clamp_min(1e-12)
    ratio = torch.where(radius > 0, ratio, torch.ones_like(ratio))
    return ratio.clamp(max=1.0).min(dim=1).values


def pose_features(n: torch.Tensor) -> torch.Tensor:
    """Normalized poses (B, 5) → (B, 6): position, heading as cos/sin (continuous across
    the wrap), pitch."""
    yaw = math.pi * n[:, 3:4]
    return torch.cat([n[:, :3], torch.cos(yaw), torch.sin(yaw), n[:, 4:5]], dim=1)


class PoseField(nn.Module):
    """A scalar field over normalized poses: Gaussian Fourier features (Tancik et al.
    2020) of `pose_features`, then an MLP; returns logits (B,)."""

    def __init__(self, frequencies: int = 128, scale: float = 3.0, hidden: int = 256, layers: int = 3, seed: int = 0):
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        self.register_buffer("B", torch.randn(6, frequencies, generator=g) * scale)
        dims = [2 * frequencies + 6] + [hidden] * layers
        mods: list[nn.Module] = []
        for a, b in zip(dims[:-1], dims[1:]):
            mods += [nn.Linear(a, b), nn.SiLU()]
        mods.append(nn.Linear(dims[-1], 1))
        self.net = nn.Sequential(*mods)

    def forward(self, n: torch.Tensor) -> torch.Tensor:
        f = pose_features(n)
        proj = 2 * math.pi * f @ self.B
        return self.net(torch.cat([f, torch.sin(proj), torch.cos(proj)], dim=1)).squeeze(1)


#: Largest |pitch| of a box camera domain, normalized (`MAX_PITCH` = 89°, runtime/src/camera.rs).
BOX_TILT_LIMIT = 89.0 / 90.0
#: First start seed of the training episodes (`Scene.sample_pose`), far from the
#: evaluation set's (100000 + i) and the demonstrations' (200000 + i).
TRAIN_START_BASE = 1_000_000
#: First seed of the aesthetic model's random poses.
RANDOM_POSE_BASE = 300_000
CHECKPOINT, BEST, FIELDS, POSES = "checkpoint.pt", "best.pt", "fields.pt", "poses.npz"


def clamp_pose(n: torch.Tensor) -> torch.Tensor:
    """`CameraDomain::clamp` of a box domain on normalized poses (B, 5)."""
    return torch.cat([n[:, :3].clamp(-1.0, 1.0), wrap_unit(n[:, 3:4]), n[:, 4:5].clamp(-BOX_TILT_LIMIT, BOX_TILT_LIMIT)], dim=1)


def box_pose(scene: gait.Scene, n: np.ndarray) -> np.ndarray:
    """World poses (x, y, z, yaw, pitch) of normalized poses (N, 5) in the box domain."""
    lo, hi = (np.asarray(c, np.float64) for c in scene.camera_domain)
    out = np.empty((len(n), 5), np.float64)
    out[:, :3] = lo + (n[:, :3] + 1.0) / 2.0 * (hi - lo)
    out[:, 3] = n[:, 3] * math.pi
    out[:, 4] = n[:, 4] * (math.pi / 2.0)
    return out


class PoseData:
    """The labelled poses a field learns from, in the order they came (normalized
    poses (N, 5), labels (N,))."""

    def __init__(self, x: np.ndarray, y: np.ndarray):
        self.x, self.y = x.astype(np.float32), y.astype(np.float32)

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        self.x = np.concatenate([self.x, x.astype(np.float32)])
        self.y = np.concatenate([self.y, y.astype(np.float32)])


def fit(field: PoseField, opt: torch.optim.Optimizer, data: PoseData, steps: int, batch: int, rng: np.random.Generator, *, recent: int = 0, classify: bool = False) -> float:
    """`steps` Adam steps of `field` on `data`: squared error of sigmoid(field) to the
    labels, or (`classify`) binary cross-entropy. With `recent`, half of every batch
    comes from the last `recent` poses. Returns the last batch's loss."""
    loss = torch.zeros(())
    n = len(data.y)
    for _ in range(steps):
        idx = rng.integers(0, n, batch)
        if recent:
            idx[: batch // 2] = rng.integers(max(0, n - recent), n, batch // 2)
        x, y = torch.from_numpy(data.x[idx]), torch.from_numpy(data.y[idx])
        out = field(x)
        loss = nn.functional.binary_cross_entropy_with_logits(out, y) if classify else ((torch.sigmoid(out) - y) ** 2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return float(loss.detach())


def scored_random_poses(scene: gait.Scene, count: int, size: int) -> PoseData:
    """`count` random valid poses (seeds from `RANDOM_POSE_BASE`) and the judge's scores
    of their views at `size` pixels."""
    xs, ys = [], []
    for c in range(0, count, 512):
        poses = [scene.sample_pose(RANDOM_POSE_BASE + i) for i in range(c, min(count, c + 512))]
        ys.append(np.asarray(scene.score(poses, size)))
        xs.append(np.array([scene.normalize(p) for p in poses], np.float32))
    return PoseData(np.concatenate(xs), np.concatenate(ys))


def checked_uniform_poses(scene: gait.Scene, count: int, rng: np.random.Generator) -> PoseData:
    """`count` uniform poses of the box domain, labelled 1 where `Scene.check_pose` finds
    them valid."""
    n = rng.uniform(-1.0, 1.0, (count, 5)).astype(np.float32)
    n[:, 4] *= BOX_TILT_LIMIT
    valid = [scene.check_pose(tuple(float(v) for v in p)) is None for p in box_pose(scene, n)]
    return PoseData(n, np.array(valid, np.float32))


class ModelReturn:
    """The differentiable return of played episodes: the actor re-run on their
    observations (kept fixed), the played noise kept, the poses rebuilt from the start
    by the kinematics (an invalid move stays put, as the environment), and every step
    scored p · Â · S · M · D + (1 − p) · B with the fields' p and Â. `judge = True`
    puts the environment's own scores and validity in place of the fields (the test
    that this replay is the environment's reward)."""

    def __init__(self, aesthetic: PoseField, validity: PoseField, action_scale: np.ndarray):
        self.aesthetic, self.validity = aesthetic, validity
        self.scale = torch.as_tensor(np.asarray(action_scale, np.float32))

    def __call__(self, actions: torch.Tensor, eps: Episodes, *, judge: bool = False) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(returns (E,), final poses (E, 5), the poses each step moved to or tried to
        (E, T, 5)) for actions (E, T, 5) in the graph."""
        E, T = eps.action.shape[:2]
        vec = torch.from_numpy(eps.vector)
        n = vec[:, 0, :5]
        exclusions = vec[:, 0, 6:34].reshape(E, 4, 7)
        valid = torch.from_numpy(eps.valid)
        history: list[torch.Tensor] = []
        tried = []
        ret = torch.zeros(E)
        for t in range(T):
            a = actions[:, t]
            moved = clamp_pose(n + a * self.scale)
            tried.append(moved)
            if judge:
                p, A = valid[:, t].float(), torch.from_numpy(eps.aesthetic[:, t])
            else:
                p, A = torch.sigmoid(self.validity(moved)), torch.sigmoid(self.aesthetic(moved))
            S = smoothness(a, torch.stack(history[::-1][:3], dim=1)) if history else torch.ones(E)
            M = motion(realized_action(n, moved, self.scale))
            ret = ret + p * A * S * M * diversity(moved, exclusions) + (1.0 - p) * INVALID_REWARD
            n = torch.where(valid[:, t : t + 1], moved, n)
            history.append(a)
        return ret, n, torch.stack(tried, dim=1)


class ModelBasedLearner:
    """One model-based run in `run_dir` (module docstring): `checkpoint.pt` / `best.pt`
    as the other algorithms' (so `export` and `evaluate` take them), `fields.pt` and
    `poses.npz` (the models and their data, for `resume`), `train.csv`, `eval.csv`."""

    def __init__(self, config: TrainConfig, run_dir: Path, *, resume: bool = False):
        if config.algorithm != "drqv2" or config.scenes:
            raise ValueError(f"model-based training trains DrQ-v2's actor on one scene (algorithm drqv2, no scenes), got {config.algorithm!r}" + (f" across {len(config.scenes)} scenes" if config.scenes else ""))
        self.config, self.run_dir = config, Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        m = config.model_based
        if config.threads:
            torch.set_num_threads(config.threads)
        torch.manual_seed(config.seed)
        self.scene = gait.Scene.load(config.scene, aesthetic_size=config.aesthetic_size)
        if self.scene.kind == "object":
            raise ValueError(f"scene {config.scene}: model-based training needs a box camera domain (interior or open scenes), this is an object scene (orbit shell)")
        self.agent = make_agent(config)
        self.params = list(self.agent.encoder.parameters()) + list(self.agent.actor.parameters())
        self.aesthetic = PoseField(m.frequencies, m.frequency_scale, m.hidden, m.layers, seed=config.seed)
        self.validity = PoseField(64, 1.0, 128, 3, seed=config.seed + 1)
        self.aesthetic_opt = torch.optim.Adam(self.aesthetic.parameters(), lr=3e-4)
        self.validity_opt = torch.optim.Adam(self.validity.parameters(), lr=3e-4)
        self.rng = np.random.default_rng(config.seed)
        self.collector = Collector(self.scene, m.episodes, observation_size=config.observation_size, aesthetic_size=m.label_size, training_exclusions=False, seed=config.seed)
        self.evaluator = Evaluator(self.scene, config.eval_episodes, observation_size=config.observation_size, aesthetic_size=config.aesthetic_size)
        self.model_return = ModelReturn(self.aesthetic, self.validity, self.collector.cores[0].action_scale)
        self.train_log, self.eval_log = CsvLog(self.run_dir / "train.csv"), CsvLog(self.run_dir / "eval.csv")
        self.iteration, self.best = 0, -math.inf
        self.started, self.elapsed_before = time.time(), 0.0
        if resume:
            self.restore()
        else:
            if config.init_from:
                from .train import init_agent

                init_agent(self.agent, config.init_from)
            if m.fields_from:
                self.load_fields(Path(m.fields_from))
            else:
                self.fit_fields()
            (self.run_dir / "config.json").write_text(json.dumps(config.to_dict(), indent=2))

    def fit_fields(self) -> None:
        """The first fits: Â on judge-scored random poses, p on checked uniform poses."""
        m = self.config.model_based
        self.poses = scored_random_poses(self.scene, m.random_poses, m.label_size)
        first = torch.optim.Adam(self.aesthetic.parameters(), lr=1e-3)
        fit(self.aesthetic, first, self.poses, m.fit_steps, 1024, self.rng)
        self.checked = checked_uniform_poses(self.scene, m.validity_poses, self.rng)
        fit(self.validity, torch.optim.Adam(self.validity.parameters(), lr=1e-3), self.checked, m.validity_fit_steps, 1024, self.rng, classify=True)
        self.validity.requires_grad_(False)

    def policy(self, noise: float):
        """The deterministic actor plus white Gaussian noise of std `noise`."""

        def act(image, vector):
            mu = self.agent.act(image, vector, 0, evaluate=True)
            return np.clip(mu + self.rng.standard_normal(mu.shape).astype(np.float32) * noise, -1.0, 1.0)

        return act

    def step(self) -> dict:
        """One iteration: play, refit Â on the judge's scores of the new views, one
        normalized gradient step, refit p on the environment's validity of the moves."""
        m = self.config.model_based
        self.iteration += 1
        t0 = time.time()
        eps = self.play()
        error = self.refit_aesthetic(eps)
        ret, norm, tried = self.improve(eps)
        self.refit_validity(eps, tried)
        row = {"iteration": self.iteration, "step": self.env_steps(), "return": float(eps.returns.mean()), "model_return": ret, "aesthetic": float(eps.aesthetic.mean()), "valid": float(eps.valid.mean()), "model_error": error, "gradient_norm": norm, "seconds": time.time() - t0}
        self.train_log.write(row)
        if self.iteration % m.eval_every == 0:
            row["eval"] = self.evaluate()
            self.save()
        return row

    def play(self) -> Episodes:
        """This iteration's episodes: starts and exclusions drawn as the evaluation set's,
        from seeds of their own, the actor's actions with `noise`."""
        m = self.config.model_based
        starts = eval_set(self.scene, m.episodes, start_seed_base=TRAIN_START_BASE + self.iteration * m.episodes, exclusion_seed=TRAIN_START_BASE + self.iteration)
        return self.collector.run(self.policy(m.noise), starts=starts.starts, exclusions=starts.exclusions)

    def refit_aesthetic(self, eps: Episodes) -> float:
        """Adds the judge's scores of the views `eps` reached to Â's data and refits it;
        returns Â's RMS error on them before the refit."""
        m = self.config.model_based
        visited, scores = eps.vector[:, 1:, :5][eps.valid], eps.aesthetic[eps.valid]
        with torch.no_grad():
            error = torch.sigmoid(self.aesthetic(torch.from_numpy(visited))).numpy() - scores
        self.poses.add(visited, scores)
        fit(self.aesthetic, self.aesthetic_opt, self.poses, m.refit_steps, 512, self.rng, recent=4 * len(visited))
        return float(np.sqrt((error**2).mean())) if len(error) else 0.0

    def refit_validity(self, eps: Episodes, tried: np.ndarray) -> None:
        """The environment's verdict on every move tried (steps through geometry too,
        which the uniform samples cannot show) teaches p where the policy goes."""
        self.checked.add(tried.reshape(-1, 5), eps.valid.reshape(-1))
        self.validity.requires_grad_(True)
        fit(self.validity, self.validity_opt, self.checked, self.config.model_based.refit_steps, 512, self.rng, recent=4 * eps.valid.size, classify=True)
        self.validity.requires_grad_(False)

    def actions(self, eps: Episodes, noise: Optional[torch.Tensor] = None) -> torch.Tensor:
        """The actor's actions (E, T, 5) on `eps`'s observations, in the graph: plus the
        noise that was played (the played actions' values), or plus `noise`."""
        E, T = eps.action.shape[:2]
        S = self.config.observation_size
        mu = self.agent.policy_forward(torch.from_numpy(eps.image[:, :T]).reshape(E * T, 3, S, S).float(), torch.from_numpy(eps.vector[:, :T]).reshape(E * T, -1)).reshape(E, T, 5)
        if noise is not None:
            return (mu + noise).clamp(-1.0, 1.0)
        played = torch.from_numpy(eps.action)
        return mu + (played - mu).detach()

    def improve(self, eps: Episodes) -> tuple[float, float, np.ndarray]:
        """One step of length `step` along the normalized gradient of the mean model
        return of `eps`; returns that return, the gradient's norm and the poses tried."""
        self.aesthetic.requires_grad_(False)
        ret, _, tried = self.model_return(self.actions(eps), eps)
        for p in self.params:
            p.grad = None
        (-ret.mean()).backward()
        self.aesthetic.requires_grad_(True)
        norm = torch.sqrt(sum((p.grad**2).sum() for p in self.params if p.grad is not None))
        with torch.no_grad():
            for p in self.params:
                if p.grad is not None:
                    p.sub_(p.grad * (self.config.model_based.step / norm.clamp_min(1e-12)))
        return float(ret.detach().mean()), float(norm), tried.detach().numpy()

    def evaluate(self) -> float:
        s = self.evaluator.run(self.policy(0.0)).summary()
        self.eval_log.write({"iteration": self.iteration, "step": self.env_steps(), **s})
        if s["return"] > self.best:
            self.best = s["return"]
            self._save_agent(self.run_dir / BEST, evaluation_return=self.best)
        return s["return"]

    def _save_agent(self, path: Path, **extra) -> None:
        tmp = path.with_suffix(".tmp")
        torch.save({"agent": self.agent.state_dict(), "config": self.config.to_dict(), "step": self.env_steps(), "iteration": self.iteration, **extra}, tmp)
        tmp.replace(path)

    def env_steps(self) -> int:
        """Environment steps this run has played (`step` in its logs and checkpoints, as
        the other algorithms'; evaluations not counted)."""
        return self.iteration * self.config.model_based.episodes * self.collector.steps

    def elapsed(self) -> float:
        return self.elapsed_before + time.time() - self.started

    def save(self) -> None:
        """Everything `resume` needs, each file replaced atomically."""
        self._save_agent(self.run_dir / CHECKPOINT, best=self.best, elapsed=self.elapsed(), rng=self.rng.bit_generator.state)
        tmp = self.run_dir / "fields.tmp"
        torch.save({"aesthetic": self.aesthetic.state_dict(), "validity": self.validity.state_dict(), "aesthetic_opt": self.aesthetic_opt.state_dict(), "validity_opt": self.validity_opt.state_dict()}, tmp)
        tmp.replace(self.run_dir / FIELDS)
        tmp = self.run_dir / "poses.tmp.npz"
        np.savez(tmp, x=self.poses.x, y=self.poses.y, checked_x=self.checked.x, checked_y=self.checked.y)
        tmp.replace(self.run_dir / POSES)

    def restore(self) -> None:
        missing = [n for n in (CHECKPOINT, FIELDS, POSES) if not (self.run_dir / n).exists()]
        if missing:
            raise FileNotFoundError(f"{self.run_dir}: nothing to resume (missing {', '.join(missing)})")
        state = torch.load(self.run_dir / CHECKPOINT, weights_only=False)
        self.agent.load_state_dict(state["agent"])
        self.iteration, self.best, self.elapsed_before = state["iteration"], state["best"], state["elapsed"]
        self.rng.bit_generator.state = state["rng"]
        self.load_fields(self.run_dir)

    def load_fields(self, run_dir: Path) -> None:
        """Â, p, their optimizers and data from the model-based run in `run_dir`."""
        missing = [n for n in (FIELDS, POSES) if not (run_dir / n).exists()]
        if missing:
            raise FileNotFoundError(f"model_based.fields_from {run_dir}: not a model-based run (missing {', '.join(missing)})")
        saved = json.loads((run_dir / "config.json").read_text()) if (run_dir / "config.json").exists() else {}
        if run_dir != self.run_dir and saved.get("scene") != self.config.scene:
            raise ValueError(f"model_based.fields_from {run_dir}: its models are of scene {saved.get('scene')!r}, this run's is {self.config.scene!r}")
        fields = torch.load(run_dir / FIELDS, weights_only=False)
        self.aesthetic.load_state_dict(fields["aesthetic"])
        self.validity.load_state_dict(fields["validity"])
        self.aesthetic_opt.load_state_dict(fields["aesthetic_opt"])
        self.validity_opt.load_state_dict(fields["validity_opt"])
        self.validity.requires_grad_(False)
        with np.load(run_dir / POSES) as z:
            self.poses = PoseData(z["x"], z["y"])
            self.checked = PoseData(z["checked_x"], z["checked_y"])

    def done(self) -> bool:
        c = self.config
        return self.iteration >= c.model_based.iterations or (c.max_minutes > 0 and self.elapsed() >= c.max_minutes * 60)


def run_config(run_dir: Path, overrides: Optional[dict] = None) -> TrainConfig:
    """The config a run in `run_dir` was started with, updated by `overrides` (a resumed
    run may go on for more iterations or minutes)."""
    from .config import _apply, from_dict

    path = Path(run_dir) / "config.json"
    if not path.exists():
        raise FileNotFoundError(f"{run_dir}: nothing to resume (missing config.json)")
    config = from_dict(json.loads(path.read_text()))
    if overrides:
        _apply(config, overrides, "overrides")
        config.validate()
    return config


def train_model_based(config: TrainConfig, run_dir: Path, *, resume: bool = False, progress: bool = True) -> dict:
    """Runs (or, with `resume`, continues) a model-based run; returns its summary."""
    learner = ModelBasedLearner(config, run_dir, resume=resume)
    if learner.iteration == 0:
        learner.evaluate()
    while not learner.done():
        row = learner.step()
        if progress:
            print(json.dumps(row), flush=True)
    learner.save()
    return {"iterations": learner.iteration, "best_return": learner.best, "minutes": learner.elapsed() / 60}
