"""Episodes on the runtime's environment (`gait.VecEnvCore`): N environments stepped
together, one batched render per step, episodes returned whole for the replay."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

import gait

from .networks import VECTOR_DIM, VECTOR_KEYS

#: Policy callback: (images (N,3,S,S) uint8, vectors (N,49) float32) → actions (N,5).
PolicyFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def flatten_vectors(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The vector observation (N, 49): pose, t, exclusions, recent actions, flattened."""
    n = obs["pose"].shape[0]
    return np.concatenate([obs[k].reshape(n, -1) for k in VECTOR_KEYS], axis=1).astype(np.float32)


@dataclass
class Episodes:
    """E whole episodes of T steps."""

    image: np.ndarray  # (E, T+1, 3, S, S) uint8
    vector: np.ndarray  # (E, T+1, 49) float32
    action: np.ndarray  # (E, T, 5) float32
    reward: np.ndarray  # (E, T) float32
    aesthetic: np.ndarray  # (E, T) float32
    valid: np.ndarray  # (E, T) bool
    end_pose: np.ndarray  # (E, 5) world poses

    @property
    def returns(self) -> np.ndarray:
        return self.reward.sum(axis=1)

    def summary(self) -> dict[str, float]:
        return {"return": float(self.returns.mean()), "aesthetic": float(self.aesthetic.mean()), "valid": float(self.valid.mean())}


class Collector:
    """`num_envs` environments on one scene; `run` plays one episode in each."""

    def __init__(self, scene: gait.Scene, num_envs: int, *, observation_size: int, aesthetic_size: int, training_exclusions: bool, seed: int):
        self.scene = scene
        self.core = gait.VecEnvCore(scene, num_envs, observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=training_exclusions)
        self.num_envs = num_envs
        self.steps = self.core.steps
        self.size = observation_size
        self.rng = np.random.default_rng(seed)

    def run(self, policy: PolicyFn, *, starts: Optional[Sequence] = None, exclusions: Optional[Sequence] = None, on_step: Optional[Callable[[], None]] = None) -> Episodes:
        """One episode per environment. `starts` / `exclusions` (per environment, world
        pose / [(normalized pose, radius)]) fix them; otherwise starts are random and
        exclusions follow GAIT's training scheme (when enabled). `on_step` runs after
        every batched step (the loop updates there)."""
        n, T, S = self.num_envs, self.steps, self.size
        seeds = [int(s) for s in self.rng.integers(2**63 - 1, size=n)]
        obs = self.core.reset(list(range(n)), seeds, list(starts) if starts is not None else [None] * n, list(exclusions) if exclusions is not None else [None] * n)
        image = np.empty((n, T + 1, 3, S, S), np.uint8)
        vector = np.empty((n, T + 1, VECTOR_DIM), np.float32)
        action = np.empty((n, T, 5), np.float32)
        reward = np.empty((n, T), np.float32)
        aesthetic = np.empty((n, T), np.float32)
        valid = np.empty((n, T), bool)
        image[:, 0], vector[:, 0] = obs["image"], flatten_vectors(obs)
        for t in range(T):
            a = np.clip(np.asarray(policy(image[:, t], vector[:, t]), np.float32).reshape(n, 5), -1.0, 1.0)
            obs, r, _done, info = self.core.step(a)
            action[:, t], reward[:, t] = a, r
            aesthetic[:, t], valid[:, t] = info["aesthetic"], info["valid"]
            image[:, t + 1], vector[:, t + 1] = obs["image"], flatten_vectors(obs)
            if on_step is not None:
                on_step()
        return Episodes(image, vector, action, reward, aesthetic, valid, self.core.poses())


def random_policy(rng: np.random.Generator) -> PolicyFn:
    """Uniform random actions in [-1, 1]^5."""
    return lambda image, vector: rng.uniform(-1.0, 1.0, size=(image.shape[0], 5)).astype(np.float32)
