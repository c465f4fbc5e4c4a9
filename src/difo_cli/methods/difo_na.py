"""DIFO-NA: DIFO without the adversarial game (the paper's ablation, §5.5 / official notes §3.6).

The conditional diffusion model ε_φ(s'_t, t | s, c_E) is pre-trained on expert transitions
alone, with the expert label only:

    min_φ  E_expert[L^E(s, s')],   t ~ U{0, …, T−1},

for ``pretrain_steps`` steps; it is then frozen and the policy's reward is the negated
denoising loss

    r(s, s') = −L^E(s, s'),   t ~ U{250, …, 749},

averaged over ``n_reward_samples`` draws. Nothing is learned from the agent. As the authors
do, the reward is normalised by SB3's running discounted-return scaling (``VecNormalize``
with ``norm_obs=False``, clip 10) when ``normalize_reward`` is on.

The authors pre-train with Adam at its default lr 1e-3 (their ``diffusion.yaml`` with 1e-4 is
not used by any DIFO-NA command), batch 64, 100,000 steps, net [512]×4: those are the defaults.
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.diffusion.schedule import NoiseSchedule
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.methods.difo import (
    EXPERT,
    PixelDenoiserConfig,
    build_denoiser,
    check_reward_t_range,
    denoising_loss,
    next_state_given_state,
    tile,
)
from difo_cli.rewards.nets import FrozenReward, Stats, TransitionBatch
from difo_cli.rewards.normalizers import Normalizer


class DifoNaConfig(AdversarialConfig, PixelDenoiserConfig):
    name: Literal["difo-na"] = "difo-na"
    disc_lr: Annotated[float, Field(gt=0)] = Field(default=1e-3, description="Pre-training lr.")
    n_disc_updates_per_round: Literal[0] = Field(
        default=0, description="Always 0: the model is frozen once RL starts."
    )
    pretrain_steps: Annotated[int, Field(ge=1)] = 100_000
    normalize_reward: bool = True
    emb_dim: Annotated[int, Field(gt=1)] = 128
    units: list[Annotated[int, Field(gt=1)]] = Field(default=[512, 512, 512, 512], min_length=2)
    n_timesteps: Annotated[int, Field(gt=1)] = 1000
    reward_t_range: tuple[int, int] = (250, 750)
    n_reward_samples: Annotated[int, Field(ge=1)] = 1


class DifoNaReward(FrozenReward):
    def __init__(self, config: DifoNaConfig, obs: ObsSpace, normalizer: Normalizer) -> None:
        super().__init__()
        check_reward_t_range(config.reward_t_range, config.n_timesteps)
        self.config = config
        self.n_pretrain_steps, self.normalize_reward = config.pretrain_steps, config.normalize_reward
        self.normalizer = normalizer
        self.schedule = NoiseSchedule(config.n_timesteps)
        self.obs_space = obs
        self.denoiser = build_denoiser(config, config.emb_dim, config.units, obs.newest_frame_shape,
                                       obs.shape)

    def expert_label_loss(self, obs: torch.Tensor, next_obs: torch.Tensor, t_low: int,
                          t_high: int) -> torch.Tensor:
        """Per-transition L^E, shape (B,)."""
        x0, cond = next_state_given_state(self.obs_space, self.normalizer, obs, next_obs)
        t = self.schedule.sample_timesteps(len(x0), t_low, t_high, x0.device)
        labels = torch.full((len(x0),), EXPERT, device=x0.device)
        return denoising_loss(self.denoiser, self.schedule, x0, cond, labels, t, torch.randn_like(x0))

    def expert_loss(self, expert: TransitionBatch) -> tuple[torch.Tensor, Stats]:
        loss = self.expert_label_loss(expert.obs, expert.next_obs, 0, self.config.n_timesteps).mean()
        return loss, {"pretrain/loss_expert_label_on_expert": loss.detach()}

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        """−L^E at reward-time timesteps, averaged over ``n_reward_samples``."""
        n = self.config.n_reward_samples
        losses = self.expert_label_loss(tile(obs, n), tile(next_obs, n), *self.config.reward_t_range)
        return -losses.view(n, len(obs)).mean(dim=0)

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        return self.logits_expert_is_high(obs, next_obs)
