"""AIRLfO: Adversarial Inverse Reinforcement Learning (Fu et al., 2018) from observation.

A shaped, state-only reward f(s, s') = g(s) + γ·(1 − d)·h(s') − h(s) is the discriminator's
logit, trained with binary cross-entropy (expert = 1, agent = 0); the policy's reward is
f(s, s'). d is 1 where s' ends the episode by termination (not by a time limit): there is no
future after a terminal state, so its potential is dropped, as ``imitation``'s shaped reward
net does (CarRacing ends early on a finished lap). On a one-step task every s' is terminal, so
f = g(s) − h(s) cannot see s' at all: this state-only AIRL has nothing to imitate on Sine.

AIRL's discriminator is D = exp(f) / (exp(f) + π(a|s)), i.e. logit f − log π(a|s), which needs
the action. Expert rows have no actions in learning from observation (the authors' code reads
them from the dataset, official notes §3.2 — action leakage), so the policy term is left out on
*both* expert and agent rows and the logit is f alone. What that means: without −log π the
discriminator is a plain classifier of transitions, so at its optimum f = log p_E(s, s') /
p_A(s, s') — GAIfO's log density ratio, here in shaped form (g + γh' − h) — rather than AIRL's
advantage; the reward recovered is that ratio, not a disentangled reward. In AIRL's reward,
log D − log(1 − D) = f − log π, the −log π part is an entropy bonus; SAC's maximum-entropy
objective already adds it, so the reward handed to SAC is f. (With PPO, ``rl.ent_coef`` plays
that part.) Unlike the authors' code, f really is shaped: their config replaced the shaped net
by an unshaped one. ``gamma`` should equal ``rl.gamma``.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.rewards.nets import BCEDiscriminator, input_net
from difo_cli.rewards.normalizers import Normalizer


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

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        s, s_next = self.normalizer(obs), self.normalizer(next_obs)
        h_next = self.h(s_next).squeeze(-1)
        if terminals is not None:
            h_next = h_next * (1.0 - terminals.to(h_next.dtype))
        return self.g(s).squeeze(-1) + self.gamma * h_next - self.h(s).squeeze(-1)

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        return self.logits_expert_is_high(obs, next_obs, terminals)
