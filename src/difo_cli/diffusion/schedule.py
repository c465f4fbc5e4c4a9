"""DDPM forward process with the cosine schedule (diffusers' ``squaredcos_cap_v2``).

ᾱ(τ) = cos²((τ + 0.008) / 1.008 · π/2), β_i = min(1 − ᾱ((i+1)/T) / ᾱ(i/T), 0.999),
ᾱ_t = Π_{i≤t} (1 − β_i), and x_t = sqrt(ᾱ_t)·x_0 + sqrt(1 − ᾱ_t)·ε  (Nichol & Dhariwal 2021).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import nn


def cosine_betas(n_timesteps: int, max_beta: float = 0.999) -> torch.Tensor:
    """β_0..β_{T−1} of the capped cosine schedule, in float64 for exactness."""

    def alpha_bar(tau: float) -> float:
        return math.cos((tau + 0.008) / 1.008 * math.pi / 2) ** 2

    betas = [
        min(1 - alpha_bar((i + 1) / n_timesteps) / alpha_bar(i / n_timesteps), max_beta)
        for i in range(n_timesteps)
    ]
    return torch.tensor(betas, dtype=torch.float64)


class NoiseSchedule(nn.Module):
    """Holds ᾱ_t as buffers so it moves with the network that uses it."""

    betas: torch.Tensor
    alphas_cumprod: torch.Tensor
    sqrt_alphas_cumprod: torch.Tensor
    sqrt_one_minus_alphas_cumprod: torch.Tensor

    def __init__(self, n_timesteps: int = 1000) -> None:
        super().__init__()
        self.n_timesteps = n_timesteps
        betas = cosine_betas(n_timesteps)
        alphas_cumprod = torch.cumprod(1.0 - betas, dim=0)
        self.register_buffer("betas", betas.float(), persistent=False)
        self.register_buffer("alphas_cumprod", alphas_cumprod.float(), persistent=False)
        self.register_buffer("sqrt_alphas_cumprod", alphas_cumprod.sqrt().float(), persistent=False)
        self.register_buffer(
            "sqrt_one_minus_alphas_cumprod", (1 - alphas_cumprod).sqrt().float(), persistent=False
        )

    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x_t for x0 (B, *D), noise (B, *D) and integer timesteps t (B,)."""
        shape = (-1,) + (1,) * (x0.dim() - 1)
        a = self.sqrt_alphas_cumprod[t].view(shape)
        b = self.sqrt_one_minus_alphas_cumprod[t].view(shape)
        return a * x0 + b * noise

    def sample_timesteps(self, n: int, low: int, high: int, device: torch.device) -> torch.Tensor:
        """t ~ UniformInt[low, high), shape (n,)."""
        return torch.randint(low, high, (n,), device=device)

    def timesteps(self, n_steps: int | None = None) -> list[int]:
        """Descending timesteps for sampling: all T, or ``n_steps`` evenly strided ones."""
        if n_steps is None or n_steps >= self.n_timesteps:
            return list(range(self.n_timesteps - 1, -1, -1))
        stride = self.n_timesteps // n_steps
        return list(range((n_steps - 1) * stride, -1, -stride))

    def step(
        self, eps_hat: torch.Tensor, t: int, prev_t: int, x_t: torch.Tensor, noise: torch.Tensor,
        clip: float | None = 1.0,
    ) -> torch.Tensor:
        """One DDPM ancestral step x_t → x_{prev_t} (Ho et al. 2020, Eq. 6–7; fixed-small variance).

        With a stride (prev_t < t − 1) the step uses the effective β = 1 − ᾱ_t / ᾱ_prev, as
        diffusers' DDPMScheduler does. ``clip`` bounds the predicted x_0 (diffusers' default 1).
        """
        abar_t = self.alphas_cumprod[t]
        abar_prev = self.alphas_cumprod[prev_t] if prev_t >= 0 else torch.ones_like(abar_t)
        alpha_t = abar_t / abar_prev
        beta_t = 1 - alpha_t
        x0_hat = (x_t - (1 - abar_t).sqrt() * eps_hat) / abar_t.sqrt()
        if clip is not None:
            x0_hat = x0_hat.clamp(-clip, clip)
        mean = (abar_prev.sqrt() * beta_t / (1 - abar_t)) * x0_hat + (
            alpha_t.sqrt() * (1 - abar_prev) / (1 - abar_t)
        ) * x_t
        if prev_t < 0:
            return mean
        variance = ((1 - abar_prev) / (1 - abar_t) * beta_t).clamp(min=1e-20)
        return mean + variance.sqrt() * noise

    def sample(
        self, denoise: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], shape: tuple[int, ...],
        device: torch.device, n_steps: int | None = None, clip: float | None = 1.0,
    ) -> torch.Tensor:
        """Ancestral sampling from pure noise; ``denoise(x_t, t)`` predicts ε for (B,) t."""
        x = torch.randn(shape, device=device)
        steps = self.timesteps(n_steps)
        for t, prev_t in zip(steps, [*steps[1:], -1], strict=True):
            tt = torch.full((shape[0],), t, device=device, dtype=torch.long)
            x = self.step(denoise(x, tt), t, prev_t, x, torch.randn_like(x), clip)
        return x
