"""AIRLfO: Adversarial Inverse Reinforcement Learning (Fu et al., 2018) from observation.

A shaped, state-only reward f(s, s') = g(s) + γ·h(s') − h(s) is the discriminator's logit,
trained with binary cross-entropy (expert = 1, agent = 0); the policy's reward is f(s, s').

AIRL's discriminator is D = exp(f) / (exp(f) + π(a|s)), i.e. logit f − log π(a|s), which needs
the action. Expert rows have no actions in learning from observation (the authors' code reads
them from the dataset, official notes §3.2 — action leakage), so the policy term is left out on
*both* expert and agent rows and the logit is f alone. Its role in AIRL's reward,
log D − log(1 − D) = f − log π, is an entropy bonus; SAC's maximum-entropy objective already adds
it, so the reward handed to SAC is f. (With PPO, ``rl.ent_coef`` plays that part.)
Unlike the authors' code, f really is shaped: their config replaced the shaped net by an
unshaped one. ``gamma`` should equal ``rl.gamma``.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.methods.base import AdversarialConfig, BCEDiscriminator, Normalizer, ObsSpace, input_net


class AirlfoConfig(AdversarialConfig):
    name: Literal["airlfo"] = "airlfo"
    hidden: list[Annotated[int, Field(gt=0)]] = Field(default=[128] * 5, min_length=1)
    potential_hidden: list[Annotated[int, Field(gt=0)]] = Field(default=[128, 128], min_length=1)
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.99


class AirlfoDiscriminator(BCEDiscriminator):
    def __init__(self, config: AirlfoConfig, obs: ObsSpace, normalizer: Normalizer) -> None:
        super().__init__()
        self.gamma = config.gamma
        self.normalizer = normalizer
        self.g = input_net(obs, 1, list(config.hidden), 1)
        self.h = input_net(obs, 1, list(config.potential_hidden), 1)

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        s, s_next = self.normalizer(obs), self.normalizer(next_obs)
        return (self.g(s) + self.gamma * self.h(s_next) - self.h(s)).squeeze(-1)

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.logits_expert_is_high(obs, next_obs)
