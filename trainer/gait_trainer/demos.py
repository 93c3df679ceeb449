"""Demonstrations: episodes of the runtime's greedy CMA-ES planner, recorded as the
environment sees them, for training from demonstrations (docs/architecture.md
§ Training from demonstrations).

Episode i starts at `Scene.sample_pose(DEMO_SEED_BASE + i)` and excludes the starts of
the next i mod 5 episodes, the evaluation set's scheme on other seeds, so demonstrations
never start on an evaluation start. The planner plans each tour (`gait.suggest_tour`,
greedy, no policy); its keyframes' actions are then replayed in the trainer's own
environment at the run's observation size, which records the observations and the
rewards the agent learns from (the replay must give the planner's returns: the
environment is deterministic).

The file (`demos.npz`) holds the episodes' arrays (those of `env.Episodes`) and `meta`, a JSON string of what made them. It is
rewritten atomically after every chunk, so a cut-off run loses at most one chunk and
`collect` continues a file it finds.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Callable, Optional

import numpy as np

import gait

from .env import Collector, Episodes
from .evaluate import eval_set

#: First start seed of the demonstrations (the evaluation set starts at 100,000).
DEMO_SEED_BASE = 200_000
#: Seed of the demonstrations' exclusion radii (the evaluation set's is 0).
DEMO_EXCLUSION_SEED = 1
#: Largest |replayed − planned| return tolerated per episode: the two run the same
#: deterministic environment, so only float noise of the recorded actions separates them.
REPLAY_TOLERANCE = 1e-3
#: The arrays of a demonstration file: every field of `env.Episodes`.
ARRAYS = tuple(f.name for f in fields(Episodes))


@dataclass
class DemoSpec:
    """What a demonstration file was made with (its `meta`)."""

    scene: str
    episodes: int
    popsize: int = 32
    generations: int = 10
    observation_size: int = 64
    aesthetic_size: int = 240
    seed: int = 0

    def same_source(self, other: "DemoSpec") -> bool:
        """True when `other` makes the same episodes (it may want more of them)."""
        mine, theirs = asdict(self), asdict(other)
        mine.pop("episodes"), theirs.pop("episodes")
        return mine == theirs


@dataclass
class Demos(Episodes):
    """E demonstrated episodes of T steps and what made them."""

    spec: Optional[DemoSpec] = None

    def __len__(self) -> int:
        return self.image.shape[0]


def load(path: str | Path) -> Demos:
    """A demonstration file written by `collect`."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"demos {path}: no such file (gait-train demos writes one)")
    try:
        with np.load(path, allow_pickle=False) as z:
            spec = DemoSpec(**json.loads(str(z["meta"])))
            arrays = {k: z[k] for k in ARRAYS}
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"demos {path}: not a demonstration file ({e})") from None
    return Demos(**arrays, spec=spec)


def _save(path: Path, demos: Demos) -> None:
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, meta=json.dumps(asdict(demos.spec)), **{k: getattr(demos, k) for k in ARRAYS})
    tmp.replace(path)


def plan_actions(scene: gait.Scene, start: tuple, exclusions: list, spec: DemoSpec, index: int) -> tuple[np.ndarray, float]:
    """The greedy planner's T actions from `start` against `exclusions` (world pose,
    radius) and its tour's return."""
    scene.clear_exclusions()
    for pose, radius in exclusions:
        scene.add_exclusion(pose, radius)
    try:
        tour = gait.suggest_tour(scene, start=start, seed=spec.seed + index, no_policy=True, greedy=True, popsize=spec.popsize, generations=spec.generations)
    finally:
        scene.clear_exclusions()
    actions = np.array([k["action"] for k in tour["keyframes"][1:]], np.float32)
    return actions, float(tour["total_return"])


def collect(spec: DemoSpec, out: str | Path, *, chunk: int = 8, workers: int = 2, progress: Optional[Callable[[str], None]] = None) -> dict:
    """Plans and records `spec.episodes` demonstrations into `out`, continuing the file
    if it holds some of the same source. Returns a summary."""
    out = Path(out)
    have: Optional[Demos] = None
    if out.exists():
        have = load(out)
        if not have.spec.same_source(spec):
            raise ValueError(f"demos {out}: holds demonstrations of {asdict(have.spec)}, not of {asdict(spec)}; choose another --out")
    done = len(have) if have is not None else 0
    # One scene per worker: exclusions are a scene's state.
    scenes = [gait.Scene.load(spec.scene, aesthetic_size=spec.aesthetic_size) for _ in range(max(1, workers))]
    es = eval_set(scenes[0], spec.episodes, start_seed_base=DEMO_SEED_BASE, exclusion_seed=DEMO_EXCLUSION_SEED)
    started = time.perf_counter()
    planned_this_run = 0
    worst = 0.0
    with ThreadPoolExecutor(max_workers=len(scenes)) as pool:
        while done < spec.episodes:
            ids = list(range(done, min(done + chunk, spec.episodes)))
            jobs = [pool.submit(plan_actions, scenes[j % len(scenes)], es.starts[i], es.exclusion_world[i], spec, i) for j, i in enumerate(ids)]
            planned = [job.result() for job in jobs]
            actions = np.stack([a for a, _ in planned])
            collector = Collector(scenes[0], len(ids), observation_size=spec.observation_size, aesthetic_size=spec.aesthetic_size, training_exclusions=False, seed=0)
            steps = iter(actions.transpose(1, 0, 2))  # one (episodes, 5) block per step
            eps = collector.run(lambda image, vector: next(steps), starts=[es.starts[i] for i in ids], exclusions=[es.exclusions[i] for i in ids])
            gap = np.abs(eps.returns - np.array([r for _, r in planned]))
            worst = max(worst, float(gap.max()))
            if gap.max() > REPLAY_TOLERANCE:
                raise RuntimeError(f"demos: episode {ids[int(gap.argmax())]} replayed to a return {gap.max():.4g} away from the planner's; the environment and the planner disagree")
            planned_this_run += len(ids)
            fresh = {k: getattr(eps, k) for k in ARRAYS}
            arrays = fresh if have is None else {k: np.concatenate([getattr(have, k), fresh[k]]) for k in ARRAYS}
            have = Demos(**arrays, spec=spec)
            _save(out, have)
            done = len(have)
            if progress is not None:
                progress(f"demos: {done}/{spec.episodes} episodes, mean return {have.returns.mean():.3f}, {time.perf_counter() - started:.0f} s")
    return {"demos": str(out), "episodes": len(have), "mean_return": float(have.returns.mean()), "planned_this_run": planned_this_run, "seconds": time.perf_counter() - started, "max_replay_gap": worst}
