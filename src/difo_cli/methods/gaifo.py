"""GAIfO: Generative Adversarial Imitation from Observation (Torabi et al., 2018).

An MLP discriminator D(s, s') = σ(f(s, s')) on state transitions is trained with binary
cross-entropy (expert = 1, agent = 0), and the policy's reward is the GAIL reward

    r(s, s') = −log(1 − D(s, s')) = softplus(f(s, s')).

Following the DIFO paper's baseline (official notes §3.1): 5 hidden layers of 128 ReLU units,
Adam lr 1e-4, 64 expert + 64 agent transitions per step, no gradient penalty. Inputs go through
the same frozen expert-range normaliser as DIFO's (the authors' RunningNorm keeps updating
from agent batches), so the two methods differ only in the discriminator. On pixels s and s' are
stacked as channels into the conv trunk (official notes §3, CnnRewardNet).
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
import torch.nn.functional as F
from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.rewards.nets import BCEDiscriminator, input_net
from difo_cli.rewards.normalizers import Normalizer


class GaifoConfig(AdversarialConfig):
    name: Literal["gaifo"] = "gaifo"
    hidden: list[Annotated[int, Field(gt=0)]] = Field(default=[128] * 5, min_length=1)


class GaifoDiscriminator(BCEDiscriminator):
    def __init__(self, config: GaifoConfig, obs: ObsSpace, normalizer: Normalizer) -> None:
        super().__init__()
        self.normalizer = normalizer
        self.net = input_net(obs, 2, list(config.hidden), 1)

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        x = torch.cat([self.normalizer(obs), self.normalizer(next_obs)], dim=1)
        return self.net(x).squeeze(-1)

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        return F.softplus(self.logits_expert_is_high(obs, next_obs, terminals))
