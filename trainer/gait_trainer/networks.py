"""Networks shared by the three algorithms.

The image encoder is the SAC-AE / DrQ-v2 one: four 3x3 convolutions of 32 filters (the
first with stride 2), ReLU, flattened. Actors and critics add GAIT's vector inputs to the
encoded image: the normalized pose, t/T, the exclusions (pose, current distance, radius
per slot) and the last three actions; the critic also gets the distances between its
action and those recent actions (translation and rotation apart, as the smoothness
reward measures them).
"""

from __future__ import annotations

import math

import gait
import torch
import torch.nn.functional as F
from torch import nn

_LAYOUT = gait.OBSERVATION_LAYOUT
ACTION_DIM = _LAYOUT["action_dim"]
HISTORY = _LAYOUT["action_history"]
#: Width of the flattened vector observation: pose, t, exclusions, recent actions (today
#: 5 + 1 + 4x7 + 3x5), as the runtime lays it out.
VECTOR_DIM = _LAYOUT["pose_dim"] + _LAYOUT["t_dim"] + _LAYOUT["exclusion_slots"] * _LAYOUT["exclusion_features"] + HISTORY * ACTION_DIM
#: Per recent action: translation distance and rotation distance.
ACTION_DISTANCE_DIM = 2 * HISTORY
VECTOR_KEYS = ("pose", "t", "exclusions", "recent_actions")


def vector_obs(obs: dict[str, torch.Tensor]) -> torch.Tensor:
    """The vector inputs of a batch of observations, flattened to (B, VECTOR_DIM)."""
    b = obs["pose"].shape[0]
    return torch.cat([obs[k].reshape(b, -1) for k in VECTOR_KEYS], dim=1)


def recent_actions(vec: torch.Tensor) -> torch.Tensor:
    """The last actions (B, HISTORY, ACTION_DIM), most recent first, out of a flattened
    vector obs."""
    return vec[:, -HISTORY * ACTION_DIM :].reshape(-1, HISTORY, ACTION_DIM)


def action_distances(action: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
    """(B, 2 HISTORY): per recent action, ||translation difference|| and ||rotation
    difference||."""
    diff = action.unsqueeze(1) - recent_actions(vec)
    return torch.cat([diff[..., :3].norm(dim=-1), diff[..., 3:].norm(dim=-1)], dim=1)


def weight_init(m: nn.Module) -> None:
    """Orthogonal weights, zero biases (DrQ-v2 / SAC-AE)."""
    if isinstance(m, nn.Linear):
        nn.init.orthogonal_(m.weight.data)
        if m.bias is not None:
            m.bias.data.fill_(0.0)
    elif isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
        gain = nn.init.calculate_gain("relu")
        nn.init.orthogonal_(m.weight.data, gain)
        if m.bias is not None:
            m.bias.data.fill_(0.0)


def conv_output_side(size: int) -> int:
    """Side of the encoder's feature map for a square input of `size` pixels."""
    side = (size - 3) // 2 + 1
    return side - 3 * 2


class Encoder(nn.Module):
    """Image (B, 3, S, S) with values in [0, 255] → flat features (B, repr_dim)."""

    def __init__(self, size: int, filters: int = 32):
        super().__init__()
        if conv_output_side(size) < 1:
            raise ValueError(f"observation size {size} is too small for the encoder (at least 9 px)")
        self.size = size
        self.filters = filters
        self.repr_dim = filters * conv_output_side(size) ** 2
        self.convs = nn.Sequential(
            nn.Conv2d(3, filters, 3, stride=2), nn.ReLU(),
            nn.Conv2d(filters, filters, 3, stride=1), nn.ReLU(),
            nn.Conv2d(filters, filters, 3, stride=1), nn.ReLU(),
            nn.Conv2d(filters, filters, 3, stride=1), nn.ReLU(),
        )
        self.apply(weight_init)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        x = image.float() / 255.0 - 0.5
        return self.convs(x).flatten(1)


class Trunk(nn.Module):
    """Encoder features → a small code: Linear, LayerNorm, Tanh."""

    def __init__(self, repr_dim: int, feature_dim: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(repr_dim, feature_dim), nn.LayerNorm(feature_dim), nn.Tanh())
        self.apply(weight_init)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.net(h)


def mlp(inputs: int, hidden: int, outputs: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, outputs))


#: Half-width of the uniform initialization of the output layers (DDPG, Lillicrap et al. 2016).
OUTPUT_INIT = 3e-3


def small_output(net: nn.Sequential) -> nn.Sequential:
    """Output layer drawn from U[-3e-3, 3e-3], as DDPG does for its actor and critic, so
    that the first actions and values are near zero. With orthogonal output weights the
    first policy saturates its tanh: in GAIT's MDP a constant saturated action is
    perfectly "smooth", and training got stuck there (pushing against the domain's top)."""
    last = net[-1]
    nn.init.uniform_(last.weight, -OUTPUT_INIT, OUTPUT_INIT)
    nn.init.uniform_(last.bias, -OUTPUT_INIT, OUTPUT_INIT)
    return net


class DeterministicActor(nn.Module):
    """DrQ-v2's actor: features + vector obs → tanh mean action; exploration std is given."""

    def __init__(self, repr_dim: int, feature_dim: int, hidden_dim: int):
        super().__init__()
        self.trunk = Trunk(repr_dim, feature_dim)
        self.policy = mlp(feature_dim + VECTOR_DIM, hidden_dim, ACTION_DIM)
        self.apply(weight_init)
        small_output(self.policy)

    def forward(self, h: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.policy(torch.cat([self.trunk(h), vec], dim=1)))


class GaussianActor(nn.Module):
    """SAC's actor: a tanh-squashed Gaussian; the mean (tanh) is the deterministic action.

    `trunk=False` when the features are already a code (SAC+AE and CURL share the
    critic's encoder and its linear head)."""

    def __init__(self, feature_dim: int, hidden_dim: int, log_std_min: float, log_std_max: float):
        super().__init__()
        self.log_std_min, self.log_std_max = log_std_min, log_std_max
        self.policy = mlp(feature_dim + VECTOR_DIM, hidden_dim, 2 * ACTION_DIM)
        self.apply(weight_init)
        small_output(self.policy)

    def forward(self, z: torch.Tensor, vec: torch.Tensor, *, sample: bool = True):
        """(action, log_prob, mean action); log_prob is None when not sampling."""
        mu, log_std = self.policy(torch.cat([z, vec], dim=1)).chunk(2, dim=-1)
        log_std = torch.tanh(log_std)
        log_std = self.log_std_min + 0.5 * (self.log_std_max - self.log_std_min) * (log_std + 1)
        if not sample:
            return torch.tanh(mu), None, torch.tanh(mu)
        std = log_std.exp()
        noise = torch.randn_like(mu)
        pre = mu + noise * std
        log_prob = (-0.5 * noise.pow(2) - log_std).sum(-1, keepdim=True) - 0.5 * math.log(2 * math.pi) * ACTION_DIM
        action = torch.tanh(pre)
        # Change of variables through tanh (numerically stable form).
        log_prob = log_prob - (2 * (math.log(2) - pre - F.softplus(-2 * pre))).sum(-1, keepdim=True)
        return action, log_prob, torch.tanh(mu)


class DoubleCritic(nn.Module):
    """Two Q heads on (code, vector obs, action, action distances)."""

    def __init__(self, feature_dim: int, hidden_dim: int):
        super().__init__()
        inputs = feature_dim + VECTOR_DIM + ACTION_DIM + ACTION_DISTANCE_DIM
        self.q1 = mlp(inputs, hidden_dim, 1)
        self.q2 = mlp(inputs, hidden_dim, 1)
        self.apply(weight_init)
        small_output(self.q1)
        small_output(self.q2)

    def forward(self, z: torch.Tensor, vec: torch.Tensor, action: torch.Tensor):
        x = torch.cat([z, vec, action, action_distances(action, vec)], dim=1)
        return self.q1(x), self.q2(x)


class Decoder(nn.Module):
    """SAC+AE's decoder: code → image in [-0.5, 0.5] (B, 3, S, S), mirroring the encoder."""

    def __init__(self, size: int, feature_dim: int, filters: int = 32):
        super().__init__()
        self.side = conv_output_side(size)
        self.filters = filters
        self.size = size
        self.fc = nn.Linear(feature_dim, filters * self.side**2)
        self.deconvs = nn.Sequential(
            nn.ConvTranspose2d(filters, filters, 3, stride=1), nn.ReLU(),
            nn.ConvTranspose2d(filters, filters, 3, stride=1), nn.ReLU(),
            nn.ConvTranspose2d(filters, filters, 3, stride=1), nn.ReLU(),
            nn.ConvTranspose2d(filters, 3, 3, stride=2, output_padding=(size - 3) % 2),
        )
        self.apply(weight_init)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        x = torch.relu(self.fc(z)).view(-1, self.filters, self.side, self.side)
        return self.deconvs(x)


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """target ← (1 − tau) target + tau source, parameter by parameter."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.lerp_(s, tau)
