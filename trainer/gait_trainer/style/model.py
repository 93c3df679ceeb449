"""The Seq2Seq ConvLSTM of "Learning to Film from Professional Human Motion Videos"
(Huang et al., CVPR 2019) at GAIT's size (docs/architecture.md § Style imitation).

past [B, M, 18, 20, 40] + style [B, S] one-hot → 4-conv encoder (style as constant
planes on the first conv's input) → ConvLSTM over the M past steps → the same ConvLSTM
for N future steps, each fed the previous step's predicted flow and keypoints with the
last observed background → 4 transposed convs → flow [B, N, 2, 20, 40] (feature pixels)
and keypoints [B, N, 13, 20, 40]; a linear head on the pooled hidden state regresses the
camera step [B, N, 5] (meters, radians).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn

from .data import BACKGROUND, CHANNELS, FLOW, FLOW_LIMIT_PX, FUTURE_STEPS, HEIGHT, KEYPOINT_CHANNELS, KEYPOINTS, PAST_STEPS, WIDTH, check_style

#: Fixed scale of each camera-step component in the loss: [dx, dy, dz] meters, [dyaw,
#: dpitch] radians per step (a brisk 1.6 m/s walk and 0.4 rad/s at 8 steps/s). The step
#: head's outputs are these units times its normalized values.
STEP_SCALE = (0.2, 0.2, 0.2, 0.05, 0.05)
#: Loss weights: L2 on flow + 0.3 × L2 on keypoints (the paper's), + 0.1 × L2 on the
#: normalized camera step (ours: the head is an auxiliary read-out; 0.1 keeps its
#: gradient below the flow's).
KEYPOINT_WEIGHT = 0.3
STEP_WEIGHT = 0.1


@dataclass
class ModelConfig:
    """Hyper-parameters of a style network. `styles`: the `style` input's columns by
    name; `channels`: the encoder's two widths (the decoder mirrors them); `hidden`: the
    ConvLSTM's channels at 5 × 10."""

    styles: list[str]
    channels: tuple[int, int] = (16, 32)
    hidden: int = 32
    past_steps: int = PAST_STEPS
    future_steps: int = FUTURE_STEPS

    def __post_init__(self):
        self.styles = [check_style(s, "styles") for s in self.styles]
        self.channels = tuple(int(c) for c in self.channels)
        if not self.styles or len(set(self.styles)) != len(self.styles):
            raise ValueError(f"styles {self.styles!r}: expected distinct style names")
        if len(self.channels) != 2 or min(self.channels) < 1 or self.hidden < 1:
            raise ValueError(f"channels {self.channels} and hidden {self.hidden}: expected two positive widths and a positive hidden size")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["channels"] = list(self.channels)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ModelConfig":
        known = {"styles", "channels", "hidden", "past_steps", "future_steps"}
        return cls(**{k: v for k, v in d.items() if k in known})


class ConvLSTMCell(nn.Module):
    """A ConvLSTM cell: one 3 × 3 convolution of [x, h] gives the input, forget, output
    gates and the candidate."""

    def __init__(self, inputs: int, hidden: int):
        super().__init__()
        self.inputs, self.hidden = inputs, hidden
        self.gates = nn.Conv2d(inputs + hidden, 4 * hidden, 3, padding=1)

    def _update(self, gates: torch.Tensor, c: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        n = self.hidden
        i, f, o, g = gates[:, :n], gates[:, n:2 * n], gates[:, 2 * n:3 * n], gates[:, 3 * n:]
        c = torch.sigmoid(i) * torch.tanh(g) if c is None else torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        return torch.sigmoid(o) * torch.tanh(c), c

    def forward(self, x: torch.Tensor, h: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self._update(self.gates(torch.cat([x, h], 1)), c)

    def first(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The step from h = c = 0 (the same as `forward` with zero states, without
        building them: the batch stays symbolic in the exported graph)."""
        return self._update(F.conv2d(x, self.gates.weight[:, :self.inputs], self.gates.bias, padding=1), None)


class StyleNet(nn.Module):
    """The network; `forward(past, style)` → (flow, keypoints, step)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        c1, c2 = config.channels
        s = len(config.styles)
        # Encoder: 20 × 40 → 10 × 20 → 5 × 10 (striding first: the full-resolution
        # layer is the costliest on a CPU, and camera flow is smooth).
        self.encoder = nn.ModuleList([
            nn.Conv2d(CHANNELS + s, c1, 3, stride=2, padding=1),
            nn.Conv2d(c1, c2, 3, padding=1),
            nn.Conv2d(c2, c2, 3, stride=2, padding=1),
            nn.Conv2d(c2, c2, 3, padding=1),
        ])
        # One ConvLSTM, shared by the encoding (past) and decoding (future) steps.
        self.cell = ConvLSTMCell(c2, config.hidden)
        # Decoder: 5 × 10 → 10 × 20 → 20 × 40; 2 flow + 13 keypoint channels.
        self.decoder = nn.ModuleList([
            nn.ConvTranspose2d(config.hidden, c2, 3, padding=1),
            nn.ConvTranspose2d(c2, c2, 4, stride=2, padding=1),
            nn.ConvTranspose2d(c2, c1, 3, padding=1),
            nn.ConvTranspose2d(c1, 2 + KEYPOINT_CHANNELS, 4, stride=2, padding=1),
        ])
        self.step_head = nn.Linear(config.hidden, 5)
        self.register_buffer("step_scale", torch.tensor(STEP_SCALE), persistent=False)
        self._initialize()

    def _initialize(self) -> None:
        """He initialization of the convolutions (variance kept through each ReLU layer;
        the last one linear), zero biases: with PyTorch's default, smaller one, the
        signal shrinks through the 9 layers between input and output and training
        starts with a long plateau at the mean flow."""
        with torch.no_grad():
            for conv in self.encoder:
                nn.init.kaiming_normal_(conv.weight, nonlinearity="relu")
                conv.bias.zero_()
            for k, deconv in enumerate(self.decoder):
                # Each output pixel of a transposed convolution sums in × (kernel / stride)² terms.
                fan_in = deconv.in_channels * (deconv.kernel_size[0] // deconv.stride[0]) * (deconv.kernel_size[1] // deconv.stride[1])
                gain = 1.0 if k == len(self.decoder) - 1 else 2.0
                deconv.weight.normal_(0.0, (gain / fan_in) ** 0.5)
                deconv.bias.zero_()

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        for conv in self.encoder:
            x = F.relu(conv(x))
        return x

    def decode(self, h: torch.Tensor) -> torch.Tensor:
        for k, deconv in enumerate(self.decoder):
            h = deconv(h)
            if k < len(self.decoder) - 1:
                h = F.relu(h)
        return h

    def forward(self, past: torch.Tensor, style: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """past [B, M, 18, 20, 40], style [B, S] → flow [B, N, 2, 20, 40] (feature
        pixels), keypoints [B, N, 13, 20, 40], step [B, N, 5] (meters, radians). The
        past flow is clipped to ±FLOW_LIMIT_PX first."""
        cfg = self.config
        m = cfg.past_steps
        past = torch.cat([past[:, :, :FLOW.start], past[:, :, FLOW].clamp(-FLOW_LIMIT_PX, FLOW_LIMIT_PX)], 2)
        planes = style[:, :, None, None] * torch.ones(1, 1, HEIGHT, WIDTH, dtype=past.dtype)
        # The M past steps through the encoder in one batch, then the ConvLSTM in order.
        frames = torch.cat([past, planes[:, None] * torch.ones(1, m, 1, 1, 1, dtype=past.dtype)], 2)
        encoded = self.encode(frames.reshape(-1, CHANNELS + len(cfg.styles), HEIGHT, WIDTH))
        encoded = encoded.reshape(-1, m, cfg.channels[1], HEIGHT // 4, WIDTH // 4)
        h, c = self.cell.first(encoded[:, 0])
        for t in range(1, m):
            h, c = self.cell(encoded[:, t], h, c)
        last = past[:, -1]
        background = last[:, BACKGROUND]
        flow, keypoints = last[:, FLOW], last[:, KEYPOINTS]
        flows, heatmaps, steps = [], [], []
        for _ in range(cfg.future_steps):
            x = torch.cat([keypoints, background, flow, planes], 1)
            h, c = self.cell(self.encode(x), h, c)
            out = self.decode(h)
            flow, keypoints = out[:, :2], out[:, 2:]
            flows.append(flow)
            heatmaps.append(keypoints)
            steps.append(self.step_head(h.mean(dim=(2, 3))) * self.step_scale)
        return torch.stack(flows, 1), torch.stack(heatmaps, 1), torch.stack(steps, 1)


def parameters(model: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def losses(model: StyleNet, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The training loss (flow L2 + 0.3 keypoint L2 + 0.1 normalized-step L2, each a mean
    over its elements) and its parts, with the AEE (mean endpoint error of the flow,
    feature pixels)."""
    flow, keypoints, step = model(batch["past"], batch["style"])
    flow_l2 = F.mse_loss(flow, batch["flow"])
    keypoint_l2 = F.mse_loss(keypoints, batch["keypoints"])
    scale = model.step_scale
    step_l2 = F.mse_loss(step / scale, batch["step"] / scale)
    loss = flow_l2 + KEYPOINT_WEIGHT * keypoint_l2 + STEP_WEIGHT * step_l2
    return {"loss": loss, "flow_l2": flow_l2, "keypoint_l2": keypoint_l2, "step_l2": step_l2, "aee": aee(flow, batch["flow"])}


def aee(predicted: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Average endpoint error of flows [..., 2, H, W]: the mean over pixels and steps of
    the Euclidean norm of the difference, feature pixels."""
    return torch.sqrt(((predicted - target) ** 2).sum(dim=-3)).mean()


def constant_velocity(past: torch.Tensor, future_steps: int = FUTURE_STEPS) -> torch.Tensor:
    """The baseline: the last observed flow map (clipped to ±FLOW_LIMIT_PX) repeated
    for N steps, [B, N, 2, H, W]."""
    return past[:, -1:, FLOW].clamp(-FLOW_LIMIT_PX, FLOW_LIMIT_PX).expand(-1, future_steps, -1, -1, -1)
