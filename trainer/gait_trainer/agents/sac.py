"""SAC with a learned temperature, and the two image-representation methods built on it:

- GAIT-CURL (Laskin et al. 2020): the critic's encoder also minimizes a contrastive
  loss — bilinear similarity z_q^T W z_k between random crops of the same image (the
  key through the momentum target encoder), cross-entropy against the matching pair
  (InfoNCE) — on random crops render_size → observation_size.
- SAC+AE (Yarats et al. 2019): the critic's encoder also feeds a deterministic decoder
  trained to reconstruct the observation (quantized to `bits`), with an L2 penalty on
  the code and weight decay on the decoder.

The actor reads the critic's code with the gradient stopped.
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from torch import nn

from ..augment import center_crop, random_crop
from ..networks import ACTION_DIM, Decoder, DoubleCritic, Encoder, GaussianActor, Trunk, soft_update
from .base import Agent, optimize


class SacCritic(nn.Module):
    """Encoder (convolutions + trunk) and two Q heads."""

    def __init__(self, size: int, feature_dim: int, hidden_dim: int):
        super().__init__()
        self.conv = Encoder(size)
        self.trunk = Trunk(self.conv.repr_dim, feature_dim)
        self.heads = DoubleCritic(feature_dim, hidden_dim)

    def encode(self, image):
        return self.trunk(self.conv(image))

    def forward(self, z, vec, action):
        return self.heads(z, vec, action)


class SacAgent(Agent):
    """SAC on GAIT observations; subclasses add a representation loss in `aux_update`."""

    def __init__(self, config, device):
        super().__init__(config, device)
        c, s = config, self.sac_config
        self.critic = SacCritic(c.observation_size, c.feature_dim, c.hidden_dim).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)
        self.actor = GaussianActor(c.feature_dim, c.hidden_dim, s.actor_log_std_min, s.actor_log_std_max).to(self.device)
        self.log_alpha = torch.tensor(math.log(s.init_temperature), device=self.device, requires_grad=True)
        self.target_entropy = -float(ACTION_DIM)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=c.lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=c.lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=s.alpha_lr, betas=(s.alpha_beta, 0.999))
        self.updates = 0

    @property
    def sac_config(self):
        """The algorithm's table of the config (`config.curl`, `config.sac_ae`)."""
        return getattr(self.config, self.algorithm)

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp()

    def view(self, image: torch.Tensor) -> torch.Tensor:
        """The network's input view of a rendered image (CURL: the center crop)."""
        return image

    def policy_forward(self, image, vec):
        z = self.critic.encode(self.view(image))
        return self.actor(z, vec, sample=False)[0]

    def explore(self, image, vec, step):
        z = self.critic.encode(self.view(image))
        return self.actor(z, vec)[0]

    def augment(self, image, next_image):
        """(observation, next observation) as the critic sees them in an update."""
        return image, next_image

    def update(self, batch, step):
        image, vec, action, reward, discount, next_image, next_vec = self.to_tensors(batch)
        obs, next_obs = self.augment(image, next_image)
        s = self.sac_config
        with torch.no_grad():
            next_z = self.critic.encode(next_obs)
            next_action, next_log_prob, _ = self.actor(next_z, next_vec)
            tq1, tq2 = self.critic_target(self.critic_target.encode(next_obs), next_vec, next_action)
            target = reward + discount * (torch.min(tq1, tq2) - self.alpha.detach() * next_log_prob)
        z = self.critic.encode(obs)
        q1, q2 = self.critic(z, vec, action)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        optimize(critic_loss, self.critic_opt)
        metrics = {"critic_loss": critic_loss.item(), "q": q1.mean().item(), "target_q": target.mean().item()}

        self.updates += 1
        if self.updates % s.actor_update_every == 0:
            zd = z.detach()
            new_action, log_prob, _ = self.actor(zd, vec)
            aq1, aq2 = self.critic(zd, vec, new_action)
            actor_loss = (self.alpha.detach() * log_prob - torch.min(aq1, aq2)).mean()
            optimize(actor_loss, self.actor_opt)
            alpha_loss = (self.alpha * (-log_prob - self.target_entropy).detach()).mean()
            optimize(alpha_loss, self.alpha_opt)
            metrics.update(actor_loss=actor_loss.item(), alpha=self.alpha.item(), entropy=-log_prob.mean().item())
            soft_update(self.critic_target.heads, self.critic.heads, self.config.critic_tau)
            soft_update(self.critic_target.conv, self.critic.conv, s.encoder_tau)
            soft_update(self.critic_target.trunk, self.critic.trunk, s.encoder_tau)
        metrics.update(self.aux_update(image, obs, step))
        return metrics

    def aux_update(self, image, obs, step) -> dict[str, float]:
        return {}

    def policy_modules(self):
        return {"critic": self.critic, "actor": self.actor}

    def modules(self):
        return {"critic": self.critic, "critic_target": self.critic_target, "actor": self.actor}

    def optimizers(self):
        return {"critic": self.critic_opt, "actor": self.actor_opt, "alpha": self.alpha_opt}

    def extra_state(self):
        return {"log_alpha": self.log_alpha.detach().cpu(), "updates": self.updates}

    def load_extra_state(self, state):
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.updates = int(state["updates"])


class CurlAgent(SacAgent):
    algorithm = "curl"

    def __init__(self, config, device):
        super().__init__(config, device)
        f = config.feature_dim
        self.W = nn.Parameter(torch.rand(f, f, device=self.device))
        self.encoder_opt = torch.optim.Adam(list(self.critic.conv.parameters()) + list(self.critic.trunk.parameters()), lr=config.curl.curl_lr)
        self.curl_opt = torch.optim.Adam([self.W], lr=config.curl.curl_lr)

    def view(self, image):
        return center_crop(image, self.config.observation_size)

    def augment(self, image, next_image):
        size = self.config.observation_size
        return random_crop(image, size), random_crop(next_image, size)

    def contrastive_loss(self, anchor: torch.Tensor, positive: torch.Tensor) -> torch.Tensor:
        """InfoNCE with bilinear similarity: row i's positive is column i."""
        z_a = self.critic.encode(anchor)
        with torch.no_grad():
            z_pos = self.critic_target.encode(positive)
        logits = z_a @ self.W @ z_pos.t()
        logits = logits - logits.max(dim=1, keepdim=True).values
        labels = torch.arange(logits.shape[0], device=logits.device)
        return F.cross_entropy(logits, labels)

    def aux_update(self, image, obs, step):
        positive = random_crop(image, self.config.observation_size)
        loss = self.contrastive_loss(obs, positive)
        optimize(loss, self.encoder_opt, self.curl_opt)
        return {"curl_loss": loss.item()}

    def modules(self):
        return {**super().modules(), "curl": nn.ParameterDict({"W": self.W})}

    def optimizers(self):
        return {**super().optimizers(), "encoder": self.encoder_opt, "curl": self.curl_opt}


def quantize(image: torch.Tensor, bits: int) -> torch.Tensor:
    """SAC+AE's reconstruction target: 0..255 images reduced to `bits` bits, in [-0.5, 0.5)."""
    bins = 2**bits
    return torch.floor(image / 2 ** (8 - bits)) / bins - 0.5


class SacAeAgent(SacAgent):
    algorithm = "sac_ae"

    def __init__(self, config, device):
        super().__init__(config, device)
        a = config.sac_ae
        self.decoder = Decoder(config.observation_size, config.feature_dim).to(self.device)
        self.encoder_opt = torch.optim.Adam(list(self.critic.conv.parameters()) + list(self.critic.trunk.parameters()), lr=config.lr)
        self.decoder_opt = torch.optim.Adam(self.decoder.parameters(), lr=a.decoder_lr, weight_decay=a.decoder_weight_lambda)

    def reconstruction_loss(self, obs: torch.Tensor) -> torch.Tensor:
        a = self.config.sac_ae
        z = self.critic.encode(obs)
        rec = self.decoder(z)
        latent = (0.5 * z.pow(2).sum(dim=1)).mean()
        return F.mse_loss(rec, quantize(obs, a.bits)) + a.latent_lambda * latent

    def aux_update(self, image, obs, step):
        if self.updates % self.config.sac_ae.decoder_update_every:
            return {}
        loss = self.reconstruction_loss(obs)
        optimize(loss, self.encoder_opt, self.decoder_opt)
        return {"reconstruction_loss": loss.item()}

    def modules(self):
        return {**super().modules(), "decoder": self.decoder}

    def optimizers(self):
        return {**super().optimizers(), "encoder": self.encoder_opt, "decoder": self.decoder_opt}
