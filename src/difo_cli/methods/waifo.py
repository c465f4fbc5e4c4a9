"""WAIfO: Wasserstein Adversarial Imitation from Observation (Xiao et al., 2019).

A critic f(s, s') estimates the Wasserstein-1 distance between expert and agent transitions
through the L2-regularised (smoothed) optimal-transport dual (Seguy et al., 2018):

    min_f  E_agent[f] − E_expert[f] + 1/(4ε) · E_pairs[ max(0, f(x_E) − f(x_A) − ‖x_E − x_A‖₂)² ],

with x = (norm(s), norm(s')) and pairs formed row by row. The policy's reward is f(s, s').

What the authors' code gets wrong (official notes §3.3), and what this does instead: their
squared term has no positive part (it also penalises pairs that satisfy the constraint), and
their gradient clipping and gradient penalty never run. Here the penalty is the hinge above,
and the critic's gradient norm is clipped at ``max_grad_norm`` = 1 (the paper's table).
ε = 1e-3 as in the paper. The cost is measured on normalised states, the critic's own input.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.rewards.nets import Discriminator, Stats, TransitionBatch, input_net
from difo_cli.rewards.normalizers import Normalizer


class WaifoConfig(AdversarialConfig):
    name: Literal["waifo"] = "waifo"
    hidden: list[Annotated[int, Field(gt=0)]] = Field(default=[128] * 5, min_length=1)
    epsilon: Annotated[float, Field(gt=0)] = 1e-3
    max_grad_norm: Annotated[float, Field(gt=0)] | None = 1.0


class WaifoCritic(Discriminator):
    def __init__(self, config: WaifoConfig, obs: ObsSpace, normalizer: Normalizer) -> None:
        super().__init__()
        self.epsilon = config.epsilon
        self.normalizer = normalizer
        self.net = input_net(obs, 2, list(config.hidden), 1)

    def features(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return torch.cat([self.normalizer(obs), self.normalizer(next_obs)], dim=1)

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        return self.net(self.features(obs, next_obs)).squeeze(-1)

    def loss(
        self, expert: TransitionBatch, agent: TransitionBatch
    ) -> tuple[torch.Tensor, Stats]:
        x_e, x_a = self.features(expert.obs, expert.next_obs), self.features(agent.obs, agent.next_obs)
        f_e, f_a = self.net(x_e).squeeze(-1), self.net(x_a).squeeze(-1)
        n = min(len(f_e), len(f_a))
        cost = (x_e[:n] - x_a[:n]).flatten(1).norm(dim=1)
        regulariser = torch.relu(f_e[:n] - f_a[:n] - cost).pow(2).mean() / (4 * self.epsilon)
        distance = f_e.mean() - f_a.mean()
        total = -distance + regulariser
        stats = {"disc/loss": total.detach(), "disc/wasserstein": distance.detach(),
                 "disc/regulariser": regulariser.detach()}
        return total, stats

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        return self.logits_expert_is_high(obs, next_obs)
