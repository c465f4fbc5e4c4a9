"""The conditional MLP "U-Net" denoiser for vector states (official notes §1.2).

ε̂(x_t, t | s, c): an embedding e = sinusoid(t) + label_table(c) + MLP(s) modulates every
hidden block with FiLM; down blocks keep skip features that the up blocks concatenate.
Two deliberate differences from the authors' network, both standard practice: FiLM scales
are ``1 + scale`` (so a zero embedding is the identity, not a zeroed layer), and the blocks are
named for what they are (they have no residual connection in either version).
"""

from __future__ import annotations

import math

import torch
from torch import nn


def sinusoidal_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    """(B,) integer timesteps → (B, dim) features: first half sin, second half cos."""
    if dim % 2:
        raise ValueError(f"the sinusoidal embedding's width must be even (half sin, half cos), got {dim}")
    half = dim // 2
    freqs = torch.exp(-math.log(10_000.0) * torch.arange(half, device=t.device) / max(half - 1, 1))
    angles = t.float()[:, None] * freqs[None]
    return torch.cat([angles.sin(), angles.cos()], dim=-1)


class FiLMBlock(nn.Module):
    """Two linear layers whose output is scaled and shifted by the embedding."""

    def __init__(self, in_dim: int, out_dim: int, emb_dim: int) -> None:
        super().__init__()
        self.body = nn.Sequential(nn.Linear(in_dim, out_dim), nn.ReLU(), nn.Linear(out_dim, out_dim))
        self.film = nn.Sequential(nn.Linear(emb_dim, emb_dim), nn.ReLU(), nn.Linear(emb_dim, 2 * out_dim))

    def forward(self, h: torch.Tensor, emb: torch.Tensor) -> torch.Tensor:
        shift, scale = self.film(emb).chunk(2, dim=-1)
        return torch.relu(self.body(h) * (1 + scale) + shift)


class ConditionalMLPUNet(nn.Module):
    """Predicts the noise in ``x_t`` (B, x_dim) given t (B,), label (B,) and condition (B, cond_dim)."""

    def __init__(
        self, x_dim: int, cond_dim: int, emb_dim: int = 128,
        units: tuple[int, ...] = (256, 256, 256), n_labels: int = 2,
    ) -> None:
        super().__init__()
        if len(units) < 2:
            raise ValueError("units needs at least two widths, e.g. [256, 256, 256]")
        if emb_dim % 2:
            raise ValueError(f"emb_dim {emb_dim} must be even: the sinusoidal time embedding is "
                             "half sines, half cosines")
        self.emb_dim = emb_dim
        self.label_embedding = nn.Embedding(n_labels, emb_dim)
        self.condition_mlp = (
            nn.Sequential(nn.Linear(cond_dim, emb_dim), nn.ReLU(), nn.Linear(emb_dim, emb_dim))
            if cond_dim > 0 else None
        )
        self.init_linear = nn.Linear(x_dim, units[0])
        self.down = nn.ModuleList(
            FiLMBlock(units[i - 1], units[i], emb_dim) for i in range(1, len(units))
        )
        mid = units[-1]
        self.bottleneck = nn.Sequential(nn.Linear(mid, mid // 2), nn.ReLU(), nn.Linear(mid // 2, mid))
        rev = units[::-1]
        self.up = nn.ModuleList(
            FiLMBlock(2 * rev[i], rev[i + 1], emb_dim) for i in range(len(rev) - 1)
        )
        self.final_linear = nn.Linear(units[0], x_dim)

    def forward(
        self, x_t: torch.Tensor, t: torch.Tensor, labels: torch.Tensor,
        cond: torch.Tensor | None = None,
    ) -> torch.Tensor:
        emb = sinusoidal_embedding(t, self.emb_dim) + self.label_embedding(labels)
        if self.condition_mlp is not None:
            if cond is None:
                raise ValueError("this denoiser is conditional: pass cond")
            emb = emb + self.condition_mlp(cond)
        h = self.init_linear(x_t)
        skips = []
        for block in self.down:
            h = block(h, emb)
            skips.append(h)
        h = self.bottleneck(h)
        for block, skip in zip(self.up, reversed(skips), strict=True):
            h = block(torch.cat([h, skip], dim=-1), emb)
        return self.final_linear(h)
