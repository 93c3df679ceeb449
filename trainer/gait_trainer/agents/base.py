"""What every agent offers the training loop, the workers and the exporter."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import torch
from torch import nn

from ..config import TrainConfig
from ..replay import Batch


class PolicyModule(nn.Module):
    """The deterministic policy with the runtime's ONNX interface (docs/architecture.md
    § Policies): image [B,3,S,S] float in [0,255], pose [B,5], t [B,1], exclusions
    [B,4,7], recent_actions [B,3,5] → action [B,5] in [-1, 1]."""

    def __init__(self, agent: "Agent"):
        super().__init__()
        self.agent_modules = nn.ModuleDict(agent.policy_modules())
        self._forward = agent.policy_forward

    def forward(self, image, pose, t, exclusions, recent_actions):
        b = pose.shape[0]
        vec = torch.cat([pose.reshape(b, -1), t.reshape(b, -1), exclusions.reshape(b, -1), recent_actions.reshape(b, -1)], dim=1)
        return self._forward(image, vec)


def optimize(loss: torch.Tensor, *optimizers: torch.optim.Optimizer) -> None:
    """One gradient step of `loss` for the parameters of `optimizers`."""
    for o in optimizers:
        o.zero_grad(set_to_none=True)
    loss.backward()
    for o in optimizers:
        o.step()


class Agent(ABC):
    """An off-policy agent on GAIT observations: images (B,3,S,S) uint8 and the
    flattened vector inputs (B, 49); actions (B, 5) in [-1, 1]."""

    algorithm = ""

    def __init__(self, config: TrainConfig, device: str):
        self.config = config
        self.device = torch.device(device)

    # What the loop calls.
    def act(self, image: np.ndarray, vector: np.ndarray, step: int, *, evaluate: bool) -> np.ndarray:
        with torch.no_grad():
            img = torch.as_tensor(image, device=self.device)
            vec = torch.as_tensor(vector, device=self.device)
            if evaluate:
                a = self.policy_forward(img.float(), vec)
            else:
                a = self.explore(img.float(), vec, step)
        return a.cpu().numpy().astype(np.float32)

    def behaviour(self, step: int, rng: np.random.Generator):
        """The exploring policy for one batch of episodes (a fresh call per episode, so
        it may keep per-episode state): (images, vectors) → actions."""
        return lambda image, vector: self.act(image, vector, step, evaluate=False)

    # What subclasses define.
    @abstractmethod
    def update(self, batch: Batch, step: int) -> dict[str, float]:
        """One gradient update on a sampled batch; returns its metrics."""

    @abstractmethod
    def policy_forward(self, image: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
        """Deterministic action of float images (B,3,S,S) in [0,255] at the rendered size."""

    @abstractmethod
    def explore(self, image: torch.Tensor, vec: torch.Tensor, step: int) -> torch.Tensor:
        """An exploring action (what `act(evaluate=False)` returns)."""

    @abstractmethod
    def policy_modules(self) -> dict[str, nn.Module]:
        """The modules `policy_forward` uses (exported to ONNX)."""

    @abstractmethod
    def modules(self) -> dict[str, nn.Module]:
        """Every trained module (checkpointed)."""

    @abstractmethod
    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        """Every optimizer (checkpointed)."""

    # Shared helpers.
    def to_tensors(self, batch: Batch):
        d = self.device
        return (
            torch.as_tensor(batch.image, device=d).float(),
            torch.as_tensor(batch.vector, device=d),
            torch.as_tensor(batch.action, device=d),
            torch.as_tensor(batch.reward, device=d),
            torch.as_tensor(batch.discount, device=d),
            torch.as_tensor(batch.next_image, device=d).float(),
            torch.as_tensor(batch.next_vector, device=d),
        )

    def policy_module(self) -> PolicyModule:
        return PolicyModule(self).eval()

    def policy_state(self) -> dict[str, dict]:
        """Weights of the policy modules only (what workers pull)."""
        return {k: {n: t.detach().cpu().clone() for n, t in m.state_dict().items()} for k, m in self.policy_modules().items()}

    def load_policy_state(self, state: dict[str, dict]) -> None:
        for k, m in self.policy_modules().items():
            m.load_state_dict(state[k])

    def state_dict(self) -> dict:
        out = {"modules": {k: m.state_dict() for k, m in self.modules().items()}, "optimizers": {k: o.state_dict() for k, o in self.optimizers().items()}}
        out.update(self.extra_state())
        return out

    def load_state_dict(self, state: dict) -> None:
        for k, m in self.modules().items():
            m.load_state_dict(state["modules"][k])
        for k, o in self.optimizers().items():
            o.load_state_dict(state["optimizers"][k])
        self.load_extra_state(state)

    def extra_state(self) -> dict:
        return {}

    def load_extra_state(self, state: dict) -> None:
        pass
