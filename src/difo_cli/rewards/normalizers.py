"""How observations are mapped into a reward model's networks: the frozen expert range, the
authors' widening MinMaxNorm, or pixels scaled to [-1, 1]."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import torch
from torch import nn

from difo_cli.data import ObsPairs, ObsSpace

StateNormalizerKind = Literal["expert-range", "authors-minmax"]
"""How vector states are mapped into the discriminator: see ``make_normalizer``."""


class StateNormalizer(nn.Module):
    """Maps each state feature's expert range to [−1, 1], clamped to [−``bound``, ``bound``];
    fixed once built.

    Computed once from the expert demos (s and s' together) and frozen, unlike the authors'
    MinMaxNorm, which widens with every agent batch (official notes §1.3): a frozen map keeps
    the discriminator's input — and so the reward — from drifting with the agent's history and
    outliers, and it puts expert states in the [−1, 1] range the noise schedule assumes.

    Two guards keep inputs the nets can have learnt something about (issues 12 and 29): a
    feature that barely moves in the demos (the kettle and the other untouched objects in the
    microwave demos) gets a half-range of at least ``floor_fraction`` of the median half-range
    *of the features that move* (those within ``moving_fraction`` of the largest half-range),
    so a 3 mm knock of a still object is a small step in normalised units, not several expert
    ranges; and every value is clamped to ±``bound`` (5: two expert ranges beyond either edge),
    so a transition far outside the demos is "far", not an extrapolation the nets never saw.
    Within the expert range of a moving feature the map is unchanged.

    The floor is taken from the moving features alone because on microwave the median of all
    59 features is itself a still one (1.1e-3 m): 0.1 × that median floored nothing
    (``docs/benchmarks.md``, issue 29, shows the map before and after on every state task).
    """

    center: torch.Tensor
    half_range: torch.Tensor

    def __init__(self, obs_shape: tuple[int, ...], bound: float = 5.0, floor_fraction: float = 0.1,
                 moving_fraction: float = 0.01, min_half_range: float = 1e-3) -> None:
        super().__init__()
        self.bound, self.floor_fraction, self.min_half_range = bound, floor_fraction, min_half_range
        self.moving_fraction = moving_fraction
        self.register_buffer("center", torch.zeros(obs_shape))
        self.register_buffer("half_range", torch.ones(obs_shape))

    @classmethod
    def from_pairs(cls, pairs: ObsPairs, **settings: float) -> StateNormalizer:
        both = np.concatenate([pairs.obs, pairs.next_obs])
        lo, hi = both.min(axis=0), both.max(axis=0)
        norm = cls(tuple(both.shape[1:]), **settings)
        half = (hi - lo) / 2
        norm.center.copy_(torch.as_tensor((hi + lo) / 2))
        norm.half_range.copy_(torch.as_tensor(np.maximum(half, norm.floor_of(half))))
        return norm

    def floor_of(self, half: np.ndarray) -> float:
        """The smallest half-range any feature gets: ``floor_fraction`` × the median half-range
        of the moving features, and at least ``min_half_range``."""
        moving = half[half >= self.moving_fraction * half.max()]
        return max(self.min_half_range, self.floor_fraction * float(np.median(moving)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.center) / self.half_range).clamp(-self.bound, self.bound)

    def inverse(self, z: torch.Tensor) -> torch.Tensor:
        return z * self.half_range + self.center


class WideningMinMaxNormalizer(StateNormalizer):
    """The authors' MinMaxNorm (official notes §1.3): each feature's range starts at [0, 1] and,
    in train mode, widens to every batch it normalises (the discriminator's expert and agent rows,
    s and s'); in eval mode (reward time) it is frozen, and nothing is clamped.

    Every range is at least 1 wide in raw units, so a feature that barely moves in the demos is
    not magnified; the price is a map, and so a reward, that drifts with the agent's history.
    The range is kept as ``center`` ± ``half_range``, so its state dict is a StateNormalizer's.
    """

    def __init__(self, obs_shape: tuple[int, ...]) -> None:
        super().__init__(obs_shape, bound=math.inf)
        self.center.fill_(0.5)
        self.half_range.fill_(0.5)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.training:
            with torch.no_grad():
                lo = torch.minimum(self.center - self.half_range, x.float().amin(dim=0))
                hi = torch.maximum(self.center + self.half_range, x.float().amax(dim=0))
                self.center.copy_((hi + lo) / 2)
                self.half_range.copy_((hi - lo) / 2)
        return super().forward(x)


class PixelNormalizer(nn.Module):
    """uint8 pixels [0, 255] → [−1, 1], the range the noise schedule assumes; the same for every
    task (an expert range per pixel would blow up pixels the expert never changes)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.float() / 127.5 - 1.0


Normalizer = StateNormalizer | PixelNormalizer


def make_normalizer(obs: ObsSpace, pairs: ObsPairs | None,
                    kind: StateNormalizerKind = "expert-range") -> Normalizer:
    """The fixed pixel map for images; for vector states the expert-range map (from ``pairs``;
    unset, to load weights into, when None) or the authors' widening min-max map."""
    if obs.is_pixels:
        if kind != "expert-range":
            raise ValueError(f"method.state_normalizer {kind!r} is for vector states; pixel tasks "
                             "always map [0, 255] to [-1, 1] (remove the key)")
        return PixelNormalizer()
    if kind == "authors-minmax":
        return WideningMinMaxNormalizer(obs.shape)
    return StateNormalizer(obs.shape) if pairs is None else StateNormalizer.from_pairs(pairs)
