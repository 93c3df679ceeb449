"""The training loop: collect episodes on the Rust environment, keep GAIT's 2:1
data:update ratio, evaluate deterministically on fixed starts, log, checkpoint, resume.

Run folder (`--out DIR`): config.toml, train.csv, eval.csv, tensorboard/,
checkpoint.pt (agent, optimizers, counters, random states) and replay.npz beside it,
learning_curve.png, and the best evaluation's weights in best.pt.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import numpy as np
import torch

import gait

from .agents import Agent, make_agent
from .config import TrainConfig, from_dict
from .env import Collector, Episodes, random_policy
from .evaluate import Evaluator
from .logs import Logger, plot_curve
from .networks import VECTOR_DIM
from .replay import Batch, EpisodeReplay
from . import scenes

CHECKPOINT = "checkpoint.pt"
#: Weights of a trained agent (no optimizer state), as `export` writes them beside a
#: policy: what fine-tuning starts from.
AGENT = "agent.pt"
#: One line per scene a run loaded for training.
SCENE_LOG = "scenes.txt"
REPLAY = "replay.npz"
#: What pretraining on demonstrations did: its updates, losses and the evaluation after.
PRETRAIN = "pretrain.json"
BEST = "best.pt"


def _toml(config: TrainConfig) -> str:
    def value(v):
        return json.dumps(v) if not isinstance(v, bool) else str(v).lower()

    top = [f"{k} = {value(v)}" for k, v in config.to_dict().items() if not isinstance(v, dict)]
    tables = [f"\n[{k}]\n" + "\n".join(f"{kk} = {value(vv)}" for kk, vv in v.items()) for k, v in config.to_dict().items() if isinstance(v, dict)]
    return "\n".join(top) + "\n" + "\n".join(tables) + "\n"


class Learner:
    """Everything a training run holds: agent, replay, counters, logs, evaluator."""

    def __init__(self, config: TrainConfig, run_dir: Path, *, tensorboard: bool = True, initialize: bool = True):
        self.config = config
        self.run_dir = run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        if config.threads:
            torch.set_num_threads(config.threads)
        torch.manual_seed(config.seed)
        self.eval_scenes = [scenes.load(s, config.aesthetic_size) for s in (config.eval_scenes or [config.scene])]
        self.agent: Agent = make_agent(config)
        # A resumed run restores its own weights; `init_from` only starts a new one.
        if config.init_from and initialize:
            init_agent(self.agent, config.init_from)
        r = config.render_size
        self.evaluator = Evaluator(self.eval_scenes, config.eval_episodes, observation_size=r, aesthetic_size=config.aesthetic_size)
        self.replay = EpisodeReplay(config.replay_capacity, self.evaluator.collector.steps, (3, r, r), VECTOR_DIM)
        self.demos = load_demos(config, self.evaluator.collector.steps) if config.demos else None
        self.rng = np.random.default_rng(config.seed)
        self.step = 0
        self.episodes = 0
        self.updates = 0
        self.last_eval_episodes = 0
        self.last_checkpoint_episodes = 0
        self.best_return = -float("inf")
        self.eval_return: Optional[float] = None
        self.metrics: dict[str, list[float]] = {}
        self.logger = Logger(run_dir, tensorboard)
        self.started = time.perf_counter()
        self.elapsed_before = 0.0

    def rotation(self) -> scenes.Rotation:
        """The training scenes (the run's scene, or draws from its distribution, logged in
        scenes.txt)."""
        log = self.run_dir / SCENE_LOG

        def note(spec: str) -> None:
            with log.open("a") as f:
                f.write(spec + "\n")

        return scenes.Rotation(self.config, self.rng, note)

    # Acting.
    def behaviour_policy(self, step: int):
        """Uniform random for the first `random_steps`, then the exploring agent."""
        if step < self.config.random_steps:
            return random_policy(self.rng)
        return self.agent.behaviour(step, self.rng)

    # Learning.
    def updates_owed(self) -> int:
        c = self.config
        if self.step < c.seed_steps or len(self.replay) == 0:
            return 0
        return (self.step - c.seed_steps) // c.env_steps_per_update + 1 - self.updates

    def sample(self) -> Batch:
        """An update's batch: the agent's replay, with `demo_fraction` of it drawn from
        the demonstrations when the run has them."""
        c = self.config
        if self.demos is None:
            return self.replay.sample(c.batch_size, c.nstep, c.discount, self.rng)
        k = int(round(c.batch_size * c.demo_fraction))
        return Batch.mixed(self.replay.sample(c.batch_size - k, c.nstep, c.discount, self.rng), self.demos.sample(k, c.nstep, c.discount, self.rng))

    def update(self) -> None:
        options = {"q_filter": self.config.bc_q_filter} if self.demos is not None else {}
        for _ in range(max(0, self.updates_owed())):
            for k, v in self.agent.update(self.sample(), self.step, **options).items():
                self.metrics.setdefault(k, []).append(v)
            self.updates += 1

    def pretrain(self) -> None:
        """`demo_pretrain_updates` updates on demonstrations alone (no Q filter), then
        an evaluation of where training starts from. Not counted in `updates` (the
        data:update ratio is about the agent's own data)."""
        c = self.config
        for _ in range(c.demo_pretrain_updates):
            batch = self.demos.sample(c.batch_size, c.nstep, c.discount, self.rng)
            batch.demo = np.ones((c.batch_size, 1), np.float32)
            for k, v in self.agent.update(batch, self.step, q_filter=False).items():
                self.metrics.setdefault(k, []).append(v)
        summary = {"updates": c.demo_pretrain_updates, "demo_episodes": len(self.demos), **{k: float(np.mean(v)) for k, v in self.metrics.items()}}
        self.metrics.clear()
        summary["eval_return"] = self.evaluate()
        (self.run_dir / PRETRAIN).write_text(json.dumps(summary, indent=2) + "\n")

    def add(self, eps: Episodes) -> None:
        self.replay.add(eps.image, eps.vector, eps.action, eps.reward)
        self.episodes += eps.image.shape[0]
        row = {"step": self.step, "episodes": self.episodes, "updates": self.updates, **eps.summary(), "steps_per_s": self.steps_per_second()}
        row.update({k: float(np.mean(v)) for k, v in self.metrics.items()})
        self.metrics.clear()
        self.logger.log("train", row)

    def steps_per_second(self) -> float:
        return self.step / max(self.elapsed(), 1e-9)

    def elapsed(self) -> float:
        return self.elapsed_before + time.perf_counter() - self.started

    # Evaluation and checkpoints.
    def evaluate(self) -> float:
        eps = self.evaluator.run(lambda image, vector: self.agent.act(image, vector, self.step, evaluate=True))
        s = eps.summary()
        self.eval_return = s["return"]
        self.logger.log("eval", {"step": self.step, "episodes": self.episodes, "updates": self.updates, **s, "elapsed_s": self.elapsed()})
        self.last_eval_episodes = self.episodes
        # best.pt: the best evaluation of a trained policy (not of fresh initial weights;
        # loaded or pretrained ones, where training starts, count).
        if (self.updates > 0 or self.config.init_from or self.config.demo_pretrain_updates) and s["return"] > self.best_return:
            self.best_return = s["return"]
            torch.save({"agent": self.agent.state_dict(), "config": self.config.to_dict(), "step": self.step, "evaluation_return": s["return"]}, self.run_dir / BEST)
        return s["return"]

    def periodic(self) -> None:
        c = self.config
        if self.episodes - self.last_eval_episodes >= c.eval_every_episodes:
            self.evaluate()
        if self.episodes - self.last_checkpoint_episodes >= c.checkpoint_every_episodes:
            self.save()

    def save(self) -> None:
        state = {
            "config": self.config.to_dict(), "agent": self.agent.state_dict(),
            "counters": {"step": self.step, "episodes": self.episodes, "updates": self.updates, "last_eval_episodes": self.last_eval_episodes, "best_return": self.best_return, "elapsed": self.elapsed()},
            "rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
            "eval_return": self.eval_return,
        }
        tmp = self.run_dir / (CHECKPOINT + ".tmp")
        torch.save(state, tmp)
        np.savez(self.run_dir / "replay.tmp.npz", **self.replay.state_dict())
        tmp.replace(self.run_dir / CHECKPOINT)
        (self.run_dir / "replay.tmp.npz").replace(self.run_dir / REPLAY)
        self.last_checkpoint_episodes = self.episodes

    def restore(self) -> None:
        state = torch.load(self.run_dir / CHECKPOINT, weights_only=False)
        self.agent.load_state_dict(state["agent"])
        c = state["counters"]
        self.step, self.episodes, self.updates = c["step"], c["episodes"], c["updates"]
        self.last_eval_episodes, self.best_return, self.elapsed_before = c["last_eval_episodes"], c["best_return"], c["elapsed"]
        self.last_checkpoint_episodes = self.episodes
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.eval_return = state["eval_return"]
        with np.load(self.run_dir / REPLAY) as z:
            self.replay.load_state_dict({k: z[k] for k in z.files})

    def done(self) -> bool:
        """The step budget is spent, or the time limit reached."""
        c = self.config
        return self.step >= c.total_steps or (c.max_minutes > 0 and self.elapsed() >= 60.0 * c.max_minutes)

    def finish(self) -> dict:
        final = self.eval_return if self.last_eval_episodes == self.episodes and self.eval_return is not None else self.evaluate()
        self.save()
        plot_curve(self.run_dir, self.run_dir / "learning_curve.png")
        self.logger.close()
        return {"steps": self.step, "episodes": self.episodes, "updates": self.updates, "final_eval_return": final, "best_eval_return": self.best_return, "elapsed_s": self.elapsed(), "steps_per_s": self.steps_per_second()}


def load_demos(config: TrainConfig, steps: int) -> EpisodeReplay:
    """The run's demonstrations in a buffer of their own; they must be of the run's
    scene and sizes."""
    from . import demos

    d = demos.load(config.demos)
    want = {"scene": config.scene, "observation_size": config.render_size, "aesthetic_size": config.aesthetic_size}
    have = {k: getattr(d.spec, k) for k in want}
    if config.scenes or have != want:
        raise ValueError(f"demos {config.demos}: demonstrations of {have}, but this run trains on {want}" + (" across scenes" if config.scenes else ""))
    if d.action.shape[1] != steps:
        raise ValueError(f"demos {config.demos}: episodes of {d.action.shape[1]} steps, the environment has {steps}")
    buffer = EpisodeReplay(len(d) * steps, steps, d.image.shape[2:], d.vector.shape[2])
    buffer.add(d.image, d.vector, d.action, d.reward)
    return buffer


def init_agent(agent: Agent, path: str | Path) -> None:
    """Loads `init_from` into `agent`: a whole agent from a checkpoint (`.pt`), a run
    folder (its `best.pt`, else `checkpoint.pt`) or a policy folder's `agent.pt`; or the
    encoder and actor of an exported `policy.onnx` (a policy folder without `agent.pt`,
    or the file), whose initializers carry the PyTorch parameter names."""
    path = Path(path)
    if path.is_dir():
        found = next((path / n for n in (AGENT, BEST, CHECKPOINT, "policy.onnx") if (path / n).exists()), None)
        if found is None:
            raise FileNotFoundError(f"init_from {path}: the folder holds none of {AGENT}, {BEST}, {CHECKPOINT}, policy.onnx")
        path = found
    if not path.exists():
        raise FileNotFoundError(f"init_from {path}: no such file")
    if path.suffix == ".onnx":
        import onnx
        from onnx import numpy_helper

        weights = {t.name: torch.from_numpy(numpy_helper.to_array(t).copy()) for t in onnx.load(str(path)).graph.initializer}
        for name, module in agent.policy_modules().items():
            prefix = f"agent_modules.{name}."
            state = {k[len(prefix):]: v for k, v in weights.items() if k.startswith(prefix)}
            try:
                module.load_state_dict(state, strict=True)
            except RuntimeError as e:
                raise ValueError(f"init_from {path}: its {name} does not fit this config's network: {e}") from None
        return
    state = torch.load(path, weights_only=False)
    if "agent" in state:  # a training checkpoint: everything, optimizers included
        agent.load_state_dict(state["agent"])
        return
    # An exported agent.pt: networks only; a target copy starts as its network.
    saved = state["modules"]
    for name, module in agent.modules().items():
        source = name if name in saved else name.removesuffix("_target")
        if source not in saved:
            raise ValueError(f"init_from {path}: holds no weights for {name} (it has {', '.join(saved)})")
        module.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in saved[source].items()})


def open_run(config: Optional[TrainConfig], run_dir: Path, resume: bool, tensorboard: bool = True) -> Learner:
    """A new run in `run_dir`, or (resume) the one saved there with its config."""
    run_dir = Path(run_dir)
    if resume:
        if not (run_dir / CHECKPOINT).exists():
            raise FileNotFoundError(f"--resume: {run_dir / CHECKPOINT} does not exist")
        saved = from_dict(torch.load(run_dir / CHECKPOINT, weights_only=False)["config"])
        if config is not None:
            saved.total_steps = config.total_steps  # resuming may extend the run
        learner = Learner(saved, run_dir, tensorboard=tensorboard, initialize=False)
        learner.restore()
        return learner
    if (run_dir / CHECKPOINT).exists():
        raise FileExistsError(f"{run_dir} already holds a run; pass --resume to continue it or choose another --out")
    assert config is not None
    learner = Learner(config, run_dir, tensorboard=tensorboard)
    (run_dir / "config.toml").write_text(_toml(config))
    return learner


def train(config: Optional[TrainConfig], run_dir: Path, *, resume: bool = False, progress: bool = True, tensorboard: bool = True) -> dict:
    """Trains in this process: one collector of `num_envs` environments, updates
    interleaved with its steps. Returns the run's summary."""
    learner = open_run(config, run_dir, resume, tensorboard)
    c = learner.config
    rotation = learner.rotation()
    collector = Collector(rotation.initial(), c.num_envs, observation_size=c.render_size, aesthetic_size=c.aesthetic_size, training_exclusions=True, seed=c.seed + 1)
    bar = _bar(learner, progress)
    if learner.demos is not None and c.demo_pretrain_updates and learner.step == 0 and learner.updates == 0:
        learner.pretrain()
    elif c.init_from and learner.step == 0:
        learner.evaluate()  # where fine-tuning starts from

    def on_step():
        learner.step += c.num_envs
        learner.update()
        bar.update(c.num_envs)

    while not learner.done():
        eps = collector.run(learner.behaviour_policy(learner.step), on_step=on_step)
        learner.add(eps)
        learner.periodic()
        rotation.advance(collector)
        bar.set_postfix(_postfix(learner, eps))
    bar.close()
    return learner.finish()


def _bar(learner: Learner, progress: bool):
    from tqdm import tqdm

    return tqdm(total=learner.config.total_steps, initial=learner.step, unit="step", disable=not progress, dynamic_ncols=True, mininterval=1.0, desc=learner.config.algorithm)


def _postfix(learner: Learner, eps: Episodes) -> dict:
    out = {"return": f"{eps.summary()['return']:.2f}", "updates": learner.updates}
    if learner.eval_return is not None:
        out["eval"] = f"{learner.eval_return:.2f}"
    return out
