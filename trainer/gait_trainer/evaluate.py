"""Deterministic evaluation on fixed starts of one or more scenes, and the baselines on
the same starts.

The evaluation set of a scene is `episodes` start poses (`Scene.sample_pose(100000 + i)`)
with GAIT's exclusion scheme made reproducible: episode i excludes the start poses of
the next i mod 5 episodes (0 to 4 exclusions) with radii drawn from [0.3, 1.3] by a
generator seeded with 0. Every policy — trained, random, CMA-ES, the exported ONNX run
by the runtime — is scored on exactly these episodes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

import gait

from .env import Collector, Episodes, PolicyFn, random_policy

START_SEED_BASE = 100_000


@dataclass
class EvalSet:
    starts: list[tuple]
    exclusions: list[list[tuple[list[float], float]]]
    exclusion_world: list[list[tuple[tuple, float]]]


def eval_set(scene: gait.Scene, episodes: int, *, start_seed_base: int = START_SEED_BASE, exclusion_seed: int = 0) -> EvalSet:
    """The evaluation set; other seeds give another set drawn the same way (the
    demonstrations' starts, `demos.py`)."""
    starts = [tuple(scene.sample_pose(start_seed_base + i)) for i in range(episodes)]
    rng = np.random.default_rng(exclusion_seed)
    exclusions, world = [], []
    for i in range(episodes):
        others = [starts[(i + j) % episodes] for j in range(1, i % 5 + 1)] if episodes > 1 else []
        radii = [float(r) for r in rng.uniform(0.3, 1.3, size=len(others))]
        exclusions.append([(list(scene.normalize(p)), r) for p, r in zip(others, radii)])
        world.append(list(zip(others, radii)))
    return EvalSet(starts, exclusions, world)


class Evaluator:
    """Runs a policy on the evaluation set of one or more scenes (`episodes` each), all
    episodes in one batch, scene after scene."""

    def __init__(self, scenes: "gait.Scene | Sequence[gait.Scene]", episodes: int, *, observation_size: int, aesthetic_size: int):
        self.scenes = [scenes] if isinstance(scenes, gait.Scene) else list(scenes)
        self.episodes = episodes
        self.sets = [eval_set(s, episodes) for s in self.scenes]
        self.collector = Collector(self.scenes, episodes * len(self.scenes), observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=False, seed=0)

    @property
    def scene(self) -> gait.Scene:
        """The first scene (the only one of a single-scene evaluation)."""
        return self.scenes[0]

    @property
    def set(self) -> EvalSet:
        """The first scene's evaluation set."""
        return self.sets[0]

    def run(self, policy: PolicyFn) -> Episodes:
        return self.collector.run(policy, starts=[p for s in self.sets for p in s.starts], exclusions=[x for s in self.sets for x in s.exclusions])

    def per_scene(self, eps: Episodes) -> list[Episodes]:
        """`eps` of [`run`] cut into one block of `episodes` per scene."""
        k = self.episodes
        return [Episodes(*(getattr(eps, f)[i * k:(i + 1) * k] for f in ("image", "vector", "action", "reward", "aesthetic", "valid", "end_pose"))) for i in range(len(self.scenes))]

    def random(self, seed: int = 0) -> Episodes:
        return self.run(random_policy(np.random.default_rng(seed)))

    def stand_still(self) -> Episodes:
        """Zero actions: the camera keeps its start view (S = 1 at every step)."""
        return self.run(lambda image, vector: np.zeros((image.shape[0], 5), np.float32))

    def onnx(self, policy: gait.Policy) -> Episodes:
        """The exported policy as the runtime runs it (tract)."""

        def act(image, vector):
            n = image.shape[0]
            return policy.act(image, vector[:, :5], vector[:, 5:6], vector[:, 6:34].reshape(n, 4, 7), vector[:, 34:].reshape(n, 3, 5))

        return self.run(act)

    def tours(self, *, seed: int = 0, **options) -> tuple[np.ndarray, float]:
        """Returns of `gait.suggest_tour` on the same episodes (its score floor and
        exclusion repair included), scene after scene, and the mean planning seconds per
        tour."""
        out, seconds = [], []
        for scene, es in zip(self.scenes, self.sets):
            for i, start in enumerate(es.starts):
                scene.clear_exclusions()
                for pose, radius in es.exclusion_world[i]:
                    scene.add_exclusion(pose, radius)
                t0 = time.perf_counter()
                tour = gait.suggest_tour(scene, start=start, seed=seed + i, **options)
                seconds.append(time.perf_counter() - t0)
                out.append(tour["total_return"])
            scene.clear_exclusions()
        return np.array(out, np.float64), float(np.mean(seconds))

    def cmaes(self, *, popsize: int, generations: int, seed: int = 0, greedy: bool = False) -> tuple[np.ndarray, float]:
        """Returns of the runtime's CMA-ES planner on the same episodes (GAIT's sequence
        mode, or greedy: one step at a time) and its mean planning seconds per tour.
        Never a policy: `suggest_tour` would otherwise roll out a scene's built-in one
        (builtin:room's) and call that the baseline."""
        return self.tours(seed=seed, popsize=popsize, generations=generations, greedy=greedy, no_policy=True)
