"""Replay of whole GAIT episodes with n-step sampling.

Every episode has exactly T steps (the horizon is part of the state through t/T, so
the last step is terminal), so the buffer stores episodes as rows: T + 1 observations,
T actions and T rewards. Sampling a step t of an episode gives the n-step return
R = sum_{k<n'} gamma^k r_{t+k} with n' = min(n, T - t), the observation n' steps later,
and the bootstrap discount gamma^n' (0 when the episode ended within the n steps).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass
class Batch:
    """A sampled batch (numpy): observations, actions, n-step returns, discounts, next observations."""

    image: np.ndarray
    vector: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    next_image: np.ndarray
    next_vector: np.ndarray
    #: (B, 1) 1.0 where the sample is a demonstration, or None for a batch without any.
    demo: Optional[np.ndarray] = None

    @staticmethod
    def mixed(agent: "Batch", demos: "Batch") -> "Batch":
        """The agent's samples followed by demonstrated ones, marked in `demo`."""
        fields = ("image", "vector", "action", "reward", "discount", "next_image", "next_vector")
        out = {f: np.concatenate([getattr(agent, f), getattr(demos, f)]) for f in fields}
        mask = np.concatenate([np.zeros((len(agent.action), 1), np.float32), np.ones((len(demos.action), 1), np.float32)])
        return Batch(**out, demo=mask)


class EpisodeReplay:
    """A ring buffer of `capacity_steps // steps` episodes of `steps` steps."""

    def __init__(self, capacity_steps: int, steps: int, image_shape: tuple[int, ...], vector_dim: int, action_dim: int = 5):
        self.steps = steps
        self.capacity = max(1, capacity_steps // steps)
        self.image = np.zeros((self.capacity, steps + 1, *image_shape), np.uint8)
        self.vector = np.zeros((self.capacity, steps + 1, vector_dim), np.float32)
        self.action = np.zeros((self.capacity, steps, action_dim), np.float32)
        self.reward = np.zeros((self.capacity, steps), np.float32)
        self.next_slot = 0
        self.episodes = 0

    def __len__(self) -> int:
        """Episodes held."""
        return min(self.episodes, self.capacity)

    @property
    def transitions(self) -> int:
        return len(self) * self.steps

    def add(self, image: np.ndarray, vector: np.ndarray, action: np.ndarray, reward: np.ndarray) -> None:
        """Adds E episodes: image (E, T+1, ...), vector (E, T+1, V), action (E, T, 5), reward (E, T)."""
        for e in range(image.shape[0]):
            s = self.next_slot
            self.image[s], self.vector[s], self.action[s], self.reward[s] = image[e], vector[e], action[e], reward[e]
            self.next_slot = (s + 1) % self.capacity
            self.episodes += 1

    def sample(self, batch_size: int, nstep: int, discount: float, rng: np.random.Generator) -> Batch:
        if len(self) == 0:
            raise ValueError("sample from an empty replay buffer")
        e = rng.integers(0, len(self), size=batch_size)
        t = rng.integers(0, self.steps, size=batch_size)
        return self.gather(e, t, nstep, discount)

    def gather(self, e: np.ndarray, t: np.ndarray, nstep: int, discount: float) -> Batch:
        """The n-step transitions at episode rows `e`, steps `t`."""
        horizon = np.minimum(nstep, self.steps - t)
        reward = np.zeros(len(e), np.float32)
        for k in range(nstep):
            live = k < horizon
            idx = np.minimum(t + k, self.steps - 1)
            reward += np.where(live, np.float32(discount**k) * self.reward[e, idx], 0.0).astype(np.float32)
        ended = t + horizon >= self.steps
        bootstrap = np.where(ended, 0.0, discount**horizon).astype(np.float32)
        nxt = t + horizon
        return Batch(
            image=self.image[e, t], vector=self.vector[e, t], action=self.action[e, t],
            reward=reward[:, None], discount=bootstrap[:, None],
            next_image=self.image[e, nxt], next_vector=self.vector[e, nxt],
        )

    def state_dict(self) -> dict:
        n = len(self)
        return {"image": self.image[:n], "vector": self.vector[:n], "action": self.action[:n], "reward": self.reward[:n], "next_slot": self.next_slot, "episodes": self.episodes}

    def load_state_dict(self, state: dict) -> None:
        n = state["image"].shape[0]
        if n > self.capacity or state["image"].shape[1:] != self.image.shape[1:]:
            raise ValueError(f"replay state of {n} episodes {state['image'].shape[1:]} does not fit a buffer of {self.capacity} {self.image.shape[1:]}")
        self.image[:n], self.vector[:n], self.action[:n], self.reward[:n] = state["image"], state["vector"], state["action"], state["reward"]
        self.next_slot, self.episodes = int(state["next_slot"]), int(state["episodes"])
