"""Deterministic evaluation on fixed starts, and the baselines on the same starts.

The evaluation set of a scene is `episodes` start poses (`Scene.sample_pose(100000 + i)`)
with GAIT's exclusion scheme made reproducible: episode i excludes the start poses of
the next i mod 5 episodes (0 to 4 exclusions) with radii drawn from [0.3, 1.3] by a
generator seeded with 0. Every policy — trained, random, CMA-ES, the exported ONNX run
by the runtime — is scored on exactly these episodes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

import gait

from .env import Collector, Episodes, PolicyFn, random_policy

START_SEED_BASE = 100_000


@dataclass
class EvalSet:
    starts: list[tuple]
    exclusions: list[list[tuple[list[float], float]]]
    exclusion_world: list[list[tuple[tuple, float]]]


def eval_set(scene: gait.Scene, episodes: int) -> EvalSet:
    starts = [tuple(scene.sample_pose(START_SEED_BASE + i)) for i in range(episodes)]
    rng = np.random.default_rng(0)
    exclusions, world = [], []
    for i in range(episodes):
        others = [starts[(i + j) % episodes] for j in range(1, i % 5 + 1)] if episodes > 1 else []
        radii = [float(r) for r in rng.uniform(0.3, 1.3, size=len(others))]
        exclusions.append([(list(scene.normalize(p)), r) for p, r in zip(others, radii)])
        world.append(list(zip(others, radii)))
    return EvalSet(starts, exclusions, world)


class Evaluator:
    """Runs a policy on the evaluation set, all episodes in one batch."""

    def __init__(self, scene: gait.Scene, episodes: int, *, observation_size: int, aesthetic_size: int):
        self.scene = scene
        self.set = eval_set(scene, episodes)
        self.collector = Collector(scene, episodes, observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=False, seed=0)

    def run(self, policy: PolicyFn) -> Episodes:
        return self.collector.run(policy, starts=self.set.starts, exclusions=self.set.exclusions)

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
        exclusion repair included), and the mean planning seconds per tour."""
        out, seconds = [], []
        for i, start in enumerate(self.set.starts):
            self.scene.clear_exclusions()
            for pose, radius in self.set.exclusion_world[i]:
                self.scene.add_exclusion(pose, radius)
            t0 = time.perf_counter()
            tour = gait.suggest_tour(self.scene, start=start, seed=seed + i, **options)
            seconds.append(time.perf_counter() - t0)
            out.append(tour["total_return"])
        self.scene.clear_exclusions()
        return np.array(out, np.float64), float(np.mean(seconds))

    def cmaes(self, *, popsize: int, generations: int, seed: int = 0, greedy: bool = False) -> np.ndarray:
        """Returns of the runtime's CMA-ES planner on the same episodes: GAIT's sequence
        mode, or greedy (one step at a time)."""
        return self.tours(seed=seed, popsize=popsize, generations=generations, greedy=greedy)[0]
