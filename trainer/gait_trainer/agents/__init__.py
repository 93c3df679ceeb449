"""The three algorithms behind one interface (`Agent`)."""

from __future__ import annotations

from ..config import TrainConfig
from .base import Agent
from .drqv2 import DrQv2Agent
from .sac import CurlAgent, SacAeAgent

__all__ = ["Agent", "DrQv2Agent", "CurlAgent", "SacAeAgent", "make_agent"]


def make_agent(config: TrainConfig, device: str = "cpu") -> Agent:
    """The agent of `config.algorithm`, freshly initialized (torch's global seed decides)."""
    cls = {"drqv2": DrQv2Agent, "curl": CurlAgent, "sac_ae": SacAeAgent}[config.algorithm]
    return cls(config, device)
