"""DDPM forward process with the cosine schedule (diffusers' ``squaredcos_cap_v2``).

ᾱ(τ) = cos²((τ + 0.008) / 1.008 · π/2), β_i = min(1 − ᾱ((i+1)/T) / ᾱ(i/T), 0.999),
ᾱ_t = Π_{i≤t} (1 − β_i), and x_t = sqrt(ᾱ_t)·x_0 + sqrt(1 − ᾱ_t)·ε  (Nichol & Dhariwal 2021).
"""

from __future__ import annotations

import math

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
