"""Episodes on the runtime's environment (`gait.VecEnvCore`): N environments on one or
more scenes stepped together, one batched render per scene and step, episodes returned
whole for the replay."""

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


def split(total: int, parts: int) -> list[int]:
    """`total` environments over `parts` scenes, as evenly as possible (earlier scenes
    get the extra ones)."""
    if parts <= 0 or parts > total:
        raise ValueError(f"cannot split {total} environments over {parts} scenes (1..={total})")
    return [total // parts + (1 if i < total % parts else 0) for i in range(parts)]


class Collector:
    """`num_envs` environments over one or more scenes, stepped together: one
    `gait.VecEnvCore` (one batched render) per scene, the environments split as evenly
    as possible, and the policy called once per step on the whole batch, scene after
    scene in order. `run` plays one episode in each environment; `replace` swaps a
    scene for another between episodes (multi-scene training)."""

    def __init__(self, scenes: "gait.Scene | Sequence[gait.Scene]", num_envs: int, *, observation_size: int, aesthetic_size: int, training_exclusions: bool, seed: int):
        scenes = [scenes] if isinstance(scenes, gait.Scene) else list(scenes)
        self.counts = split(num_envs, len(scenes))
        self._options = dict(observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=training_exclusions)
        self.scenes = scenes
        self.cores = [gait.VecEnvCore(s, n, **self._options) for s, n in zip(scenes, self.counts)]
        self.num_envs = num_envs
        self.steps = self.cores[0].steps
        self.size = observation_size
        self.rng = np.random.default_rng(seed)

    @property
    def scene(self) -> gait.Scene:
        """The first scene (the only one of a single-scene collector)."""
        return self.scenes[0]

    def replace(self, index: int, scene: gait.Scene) -> None:
        """Puts `scene` in place of scene `index`, with as many environments."""
        self.cores[index] = gait.VecEnvCore(scene, self.counts[index], **self._options)
        self.scenes[index] = scene

    def run(self, policy: PolicyFn, *, starts: Optional[Sequence] = None, exclusions: Optional[Sequence] = None, on_step: Optional[Callable[[], None]] = None) -> Episodes:
        """One episode per environment. `starts` / `exclusions` (per environment, in the
        order of the scenes, world pose / [(normalized pose, radius)]) fix them;
        otherwise starts are random and exclusions follow GAIT's training scheme (when
        enabled). `on_step` runs after every batched step (the loop updates there)."""
        n, T, S = self.num_envs, self.steps, self.size
        seeds = [int(s) for s in self.rng.integers(2**63 - 1, size=n)]
        starts = list(starts) if starts is not None else [None] * n
        exclusions = list(exclusions) if exclusions is not None else [None] * n
        bounds = np.cumsum([0] + self.counts)
        parts = list(zip(self.cores, bounds[:-1], bounds[1:]))
        image = np.empty((n, T + 1, 3, S, S), np.uint8)
        vector = np.empty((n, T + 1, VECTOR_DIM), np.float32)
        action = np.empty((n, T, 5), np.float32)
        reward = np.empty((n, T), np.float32)
        aesthetic = np.empty((n, T), np.float32)
        valid = np.empty((n, T), bool)
        for core, a, b in parts:
            obs = core.reset(list(range(b - a)), seeds[a:b], starts[a:b], exclusions[a:b])
            image[a:b, 0], vector[a:b, 0] = obs["image"], flatten_vectors(obs)
        for t in range(T):
            act = np.clip(np.asarray(policy(image[:, t], vector[:, t]), np.float32).reshape(n, 5), -1.0, 1.0)
            action[:, t] = act
            for core, a, b in parts:
                obs, r, _done, info = core.step(act[a:b])
                reward[a:b, t], aesthetic[a:b, t], valid[a:b, t] = r, info["aesthetic"], info["valid"]
                image[a:b, t + 1], vector[a:b, t + 1] = obs["image"], flatten_vectors(obs)
            if on_step is not None:
                on_step()
        end_pose = np.concatenate([core.poses() for core in self.cores])
        return Episodes(image, vector, action, reward, aesthetic, valid, end_pose)


def random_policy(rng: np.random.Generator) -> PolicyFn:
    """Uniform random actions in [-1, 1]^5."""
    return lambda image, vector: rng.uniform(-1.0, 1.0, size=(image.shape[0], 5)).astype(np.float32)
