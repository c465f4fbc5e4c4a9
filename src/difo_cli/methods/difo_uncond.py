"""DIFO-Uncond: the DIFO paper's ablation without the state condition (Section 5.2).

The label-conditioned diffusion model denoises the joint transition x = (s, s') — nothing
conditions it but the expert/agent label — and is trained with BCE only:

    logit = λ_σ · (L^A(x) − L^E(x)),  L_D = BCE,  r = softplus(λ_r · (L^A(x) − L^E(x))).

It is GAIfO with DIFO's diffusion discriminator in place of the MLP, isolating the effect of
the architecture. The paper's table lists both a logit scale of 1 and λ_σ = 10 for it: the
authors train D with scale 1 and compute the reward with 10 (official notes §1.7, §3.7), so
the reward is softplus(10·(L^A − L^E)), not −log(1 − D) of the D that was trained. Here
``logit_scale`` (1) is the training scale and ``reward_logit_scale`` (10) the reward's, as theirs.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.methods.difo import DifoConfig, DifoDiscriminator


class DifoUncondConfig(DifoConfig):
    name: Literal["difo-uncond"] = "difo-uncond"  # type: ignore[assignment]
    bce_weight: Annotated[float, Field(ge=0)] = 1.0
    mse_weight: Annotated[float, Field(ge=0)] = 0.0
    logit_scale: Annotated[float, Field(gt=0)] = 1.0
    reward_logit_scale: Annotated[float, Field(gt=0)] | None = 10.0


class DifoUncondDiscriminator(DifoDiscriminator):
    def diffusion_shapes(self, obs: ObsSpace) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
        return obs.joint_shape(2), None

    def diffusion_inputs(
        self, obs: torch.Tensor, next_obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The joint (s, s') is denoised; nothing conditions it but the label."""
        return torch.cat([self.normalizer(obs), self.normalizer(next_obs)], dim=1), None
