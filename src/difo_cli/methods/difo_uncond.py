"""DIFO-Uncond: the DIFO paper's ablation without the state condition (Section 5.2).

The label-conditioned diffusion model denoises the joint transition x = (s, s') — nothing
conditions it but the expert/agent label — and is trained with BCE only:

    logit = λ_σ · (L^A(x) − L^E(x)),  L_D = BCE,  r = softplus(logit).

It is GAIfO with DIFO's diffusion discriminator in place of the MLP, isolating the effect of
the architecture. The authors train with λ_σ = 1 but compute the reward with λ_σ = 10
(official notes §1.7, §3.7); here one ``logit_scale`` (default 1, the paper's table) serves
both, so the reward is −log(1 − D) of the very D that was trained.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.methods.base import ObsSpace
from difo_cli.methods.difo import DifoConfig, DifoDiscriminator


class DifoUncondConfig(DifoConfig):
    name: Literal["difo-uncond"] = "difo-uncond"  # type: ignore[assignment]
    bce_weight: Annotated[float, Field(ge=0)] = 1.0
    mse_weight: Annotated[float, Field(ge=0)] = 0.0
    logit_scale: Annotated[float, Field(gt=0)] = 1.0


class DifoUncondDiscriminator(DifoDiscriminator):
    def diffusion_shapes(self, obs: ObsSpace) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
        return obs.joint_shape(2), None

    def diffusion_inputs(
        self, obs: torch.Tensor, next_obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The joint (s, s') is denoised; nothing conditions it but the label."""
        return torch.cat([self.normalizer(obs), self.normalizer(next_obs)], dim=1), None
