"""GAIT-DrQ-v2 (Yarats et al. 2021, extended with GAIT's inputs): DDPG with clipped
double Q learning, n-step returns, a target critic, random-shift augmentation and a
linearly decayed, clipped exploration noise."""

from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..augment import random_shift
from ..networks import DeterministicActor, DoubleCritic, Encoder, Trunk, soft_update
from .base import Agent, optimize


def linear_schedule(start: float, end: float, duration: int, step: int) -> float:
    """`start` at step 0, `end` from `duration` on, linear between."""
    mix = min(max(step / max(duration, 1), 0.0), 1.0)
    return (1.0 - mix) * start + mix * end


class DrQCritic(nn.Module):
    """DrQ-v2's critic: its own trunk (Linear, LayerNorm, Tanh) and two Q heads."""

    def __init__(self, repr_dim: int, feature_dim: int, hidden_dim: int):
        super().__init__()
        self.trunk = Trunk(repr_dim, feature_dim)
        self.heads = DoubleCritic(feature_dim, hidden_dim)

    def forward(self, h, vec, action):
        return self.heads(self.trunk(h), vec, action)


class DrQv2Agent(Agent):
    algorithm = "drqv2"

    def __init__(self, config, device):
        super().__init__(config, device)
        c = config
        self.encoder = Encoder(c.observation_size).to(self.device)
        self.actor = DeterministicActor(self.encoder.repr_dim, c.feature_dim, c.hidden_dim).to(self.device)
        self.critic = DrQCritic(self.encoder.repr_dim, c.feature_dim, c.hidden_dim).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)
        self.encoder_opt = torch.optim.Adam(self.encoder.parameters(), lr=c.lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=c.lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=c.lr)

    def stddev(self, step: int) -> float:
        d = self.config.drqv2
        return linear_schedule(d.std_start, d.std_end, d.std_duration, step)

    def policy_forward(self, image, vec):
        return self.actor(self.encoder(image), vec)

    def explore(self, image, vec, step):
        mu = self.policy_forward(image, vec)
        return (mu + torch.randn_like(mu) * self.stddev(step)).clamp(-1.0, 1.0)

    def behaviour(self, step, rng):
        """The deterministic action plus AR(1) noise of std `stddev(step)` and correlation
        `noise_correlation` between steps (white noise at 0, as DrQ-v2)."""
        rho = self.config.drqv2.noise_correlation
        std = self.stddev(step)
        state = {"noise": None}

        def act(image, vector):
            mu = self.act(image, vector, step, evaluate=True)
            fresh = rng.standard_normal(mu.shape).astype(np.float32) * std
            prev = state["noise"]
            noise = fresh if prev is None else rho * prev + np.float32(np.sqrt(1.0 - rho * rho)) * fresh
            state["noise"] = noise
            return np.clip(mu + noise, -1.0, 1.0)

        return act

    def noisy(self, mu: torch.Tensor, step: int) -> torch.Tensor:
        """mu plus the exploration noise clipped to ±std_clip (target and actor losses)."""
        clip = self.config.drqv2.std_clip
        noise = (torch.randn_like(mu) * self.stddev(step)).clamp(-clip, clip)
        return (mu + noise).clamp(-1.0, 1.0)

    def update(self, batch, step, *, q_filter: bool = True):
        """One update. Demonstrated samples (`batch.demo`) also pull the actor towards
        their actions (`actor_loss`); `q_filter` off clones them everywhere (pretraining,
        when the critic knows nothing yet)."""
        image, vec, action, reward, discount, next_image, next_vector = self.to_tensors(batch)
        pad = self.config.drqv2.shift_pad
        image, next_image = random_shift(image, pad), random_shift(next_image, pad)
        h = self.encoder(image)
        with torch.no_grad():
            next_h = self.encoder(next_image)
            next_action = self.noisy(self.actor(next_h, next_vector), step)
            tq1, tq2 = self.critic_target(next_h, next_vector, next_action)
            target = reward + discount * torch.min(tq1, tq2)
        q1, q2 = self.critic(h, vec, action)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        optimize(critic_loss, self.encoder_opt, self.critic_opt)
        demo = None if batch.demo is None else torch.as_tensor(batch.demo, device=self.device)
        # With `bc_encoder`, the cloning term also trains the encoder (fresh features
        # with gradients), so the features keep what the demonstrated actions depend on.
        shape_encoder = demo is not None and self.config.bc_encoder
        h_bc = self.encoder(image) if shape_encoder else None
        actor_loss, bc = self.actor_loss(h.detach(), vec, step, demo_action=action if demo is not None else None, demo=demo, q_filter=q_filter, h_bc=h_bc)
        if step >= self.config.drqv2.actor_warmup_steps:
            optimize(actor_loss, self.actor_opt, *([self.encoder_opt] if shape_encoder else []))
        soft_update(self.critic_target, self.critic, self.config.critic_tau)
        out = {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "q": q1.mean().item(), "target_q": target.mean().item(), "stddev": self.stddev(step)}
        return out | bc

    def actor_loss(self, h, vec, step, *, demo_action=None, demo=None, q_filter=True, h_bc=None):
        """−min(Q1, Q2) of the noisy policy action (critic gradients stay out), and its
        metrics. With demonstrated samples (`demo` (B, 1) marks them, `demo_action` their
        actions): −Q / mean|Q| + `bc_weight` × the mean squared error to the demonstrated
        action over the demonstrated samples the Q filter keeps (TD3+BC's scaling; the
        filter of Nair et al., "Overcoming Exploration in Reinforcement Learning with
        Demonstrations", 2018). `h_bc`: the features the cloning term reads (default
        `h`)."""
        mu = self.actor(h, vec)
        q = torch.min(*self.critic(h, vec, self.noisy(mu, step)))
        if demo is None:
            return -q.mean(), {}
        keep = demo
        if q_filter:
            with torch.no_grad():
                q_demo = torch.min(*self.critic(h, vec, demo_action))
                q_actor = torch.min(*self.critic(h, vec, mu))
                keep = demo * (q_demo > q_actor).float()
        cloned = mu if h_bc is None else self.actor(h_bc, vec)
        error = ((cloned - demo_action) ** 2).mean(dim=1, keepdim=True)
        bc = (keep * error).sum() / demo.sum().clamp_min(1.0)
        loss = -q.mean() / q.abs().mean().detach().clamp_min(1e-6) + self.config.bc_weight * bc
        return loss, {"bc_loss": bc.item(), "bc_kept": (keep.sum() / demo.sum().clamp_min(1.0)).item()}

    def policy_modules(self):
        return {"encoder": self.encoder, "actor": self.actor}

    def modules(self):
        return {"encoder": self.encoder, "actor": self.actor, "critic": self.critic, "critic_target": self.critic_target}

    def optimizers(self):
        return {"encoder": self.encoder_opt, "actor": self.actor_opt, "critic": self.critic_opt}
