"""Image augmentations of the two papers.

- DrQ-v2's random shift: pad by `pad` pixels (replicating the border), then sample the
  original size at an offset of 0..2·pad pixels per axis with bilinear interpolation
  (one offset per image).
- CURL's random crop: a `size` window at a random position inside a larger render;
  the centered window at evaluation and export.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def random_shift(images: torch.Tensor, pad: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """Random shifts of a float batch (B, C, H, W), H == W, by up to ±pad pixels."""
    b, _, h, w = images.shape
    if h != w:
        raise ValueError(f"random_shift needs square images, got {h}x{w}")
    if pad == 0:
        return images
    padded = F.pad(images, (pad, pad, pad, pad), mode="replicate")
    side = h + 2 * pad
    # Sampling grid in the padded image's normalized coordinates (align_corners=False):
    # pixel centers of the top-left h×h window, then each image's integer offset.
    eps = 1.0 / side
    arange = torch.linspace(-1.0 + eps, 1.0 - eps, side, device=images.device, dtype=images.dtype)[:h]
    base_x = arange.unsqueeze(0).expand(h, h)
    base = torch.stack([base_x, base_x.t()], dim=2).unsqueeze(0).expand(b, h, h, 2)
    shift = torch.randint(0, 2 * pad + 1, (b, 1, 1, 2), device=images.device, generator=generator).to(images.dtype)
    grid = base + shift * (2.0 / side)
    return F.grid_sample(padded, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def random_crop(images: torch.Tensor, size: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """A random size×size window of each image of (B, C, H, W)."""
    b, c, h, w = images.shape
    if size > h or size > w:
        raise ValueError(f"crop {size} is larger than the {h}x{w} images")
    top = torch.randint(0, h - size + 1, (b,), generator=generator, device=images.device)
    left = torch.randint(0, w - size + 1, (b,), generator=generator, device=images.device)
    rows = (top[:, None] + torch.arange(size, device=images.device)[None]).view(b, 1, size, 1).expand(b, c, size, w)
    out = images.gather(2, rows)
    cols = (left[:, None] + torch.arange(size, device=images.device)[None]).view(b, 1, 1, size).expand(b, c, size, size)
    return out.gather(3, cols)


def center_crop(images: torch.Tensor, size: int) -> torch.Tensor:
    """The centered size×size window of (B, C, H, W) (CURL's evaluation view)."""
    h, w = images.shape[-2:]
    top, left = (h - size) // 2, (w - size) // 2
    return images[..., top : top + size, left : left + size]
