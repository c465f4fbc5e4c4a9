"""DIFO: Diffusion Imitation from Observation (Huang et al., NeurIPS 2024).

A conditional diffusion model ε_φ(s'_t, t | s, c) denoises the next state s' given the state s
and a label c ∈ {c_A = 0 (agent), c_E = 1 (expert)}. Its single-step denoising losses

    L^c(s, s') = mean_d (ε − ε_φ(sqrt(ᾱ_t)·s' + sqrt(1 − ᾱ_t)·ε, t | s, c))²

give the discriminator D = σ(λ_σ · (L^A − L^E)) (Eq. 4), so the logit is λ_σ·(L^A − L^E).
The discriminator minimises (Eq. 8)

    L_D = λ_MSE · E_expert[L^E] + λ_BCE · BCE(D; expert = 1, agent = 0),

with t ~ U{0, …, T−1} in training, and the policy's reward is the GAIL reward (Eq. 9)

    r(s, s') = −log(1 − D) = softplus(λ_σ·(L^A − L^E)),  t ~ U{250, …, 749},

averaged over ``n_reward_samples`` draws of (t, ε).

Choices, with reasons:
- ``paired_noise`` (default on): within a transition, L^A and L^E use the same t and ε, so
  their difference measures the label and not the sampling noise. The authors draw them
  independently (official notes §1.5 quirk); ``paired_noise: false`` reproduces that. On
  CloseDrawer paired losses separate the labels by ~33k env steps and DIFO stayed near the
  random level, where with independent ones the discriminator is near chance to ~50k and DIFO
  takes off as the paper's does (docs/benchmarks.md, issue 29). The shipped recipes take the
  authors' three forms (this one, ``state_normalizer: authors-minmax`` and ``mse_average:
  batch``) on the state tasks but Sine: issue 43's A/B found them not below difo's at the budget
  on PointMaze and Walker, and on Kitchen only they make DIFO learn (docs/benchmarks.md).
- L_MSE is the mean of L^E over expert rows, as Eq. 7 writes it. The authors' code averages
  over expert and (zeroed) agent rows, i.e. half of that (official notes §1.6):
  ``mse_average: batch`` reproduces it with the paper's λ_MSE, so Fig. 7's ratios keep their
  numbers. ``mse_on_agent: true`` adds L^A over agent rows (the appendix ablation): its mean,
  or its share of the batch mean.
- One logit scale λ_σ serves training and reward unless ``reward_logit_scale`` is set (the
  authors' reward path hard-codes 10; DIFO-Uncond uses that, see ``difo_uncond.py``).
- Inputs are normalised by a frozen expert-range map (see ``StateNormalizer``).
- On pixels (official notes §1.8) the newest frame of s' is denoised by a 2D U-Net
  (``diffusion/unet2d.py``) whose every block gets label_table(c) + CNN(s); ``condition_crop``
  crops s in training, at reward time too with ``crop_at_reward``: by a random shift
  (``condition_crop_mode: translate``) or the authors' RandomResizedCrop (``resized``).
"""

from __future__ import annotations

from typing import Annotated, Literal

import torch
import torch.nn.functional as F
from pydantic import BaseModel, ConfigDict, Field, model_validator
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.diffusion.mlp_unet import ConditionalMLPUNet
from difo_cli.diffusion.schedule import NoiseSchedule
from difo_cli.diffusion.unet2d import ConditionalUNet2D
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.rewards.nets import Discriminator, Stats, TransitionBatch, bce_expert_vs_agent
from difo_cli.rewards.normalizers import Normalizer, StateNormalizer

AGENT, EXPERT = 0, 1


def check_reward_t_range(t_range: tuple[int, int], n_timesteps: int) -> None:
    lo, hi = t_range
    if not 0 <= lo < hi <= n_timesteps:
        raise ValueError(f"method.reward_t_range {t_range} must lie in [0, {n_timesteps}]")


def tile(x: torch.Tensor, n: int) -> torch.Tensor:
    """``n`` copies of the batch one after another: (B, …) → (n·B, …)."""
    return x.repeat(n, *([1] * (x.dim() - 1)))


def denoising_loss(
    denoiser: nn.Module, schedule: NoiseSchedule, x0: torch.Tensor, cond: torch.Tensor | None,
    labels: torch.Tensor, t: torch.Tensor, noise: torch.Tensor,
) -> torch.Tensor:
    """Per-row single-step loss, the mean over features (or pixels) of (ε − ε_φ(x_t, t | cond,
    label))², shape (B,)."""
    eps_hat = denoiser(schedule.add_noise(x0, noise, t), t, labels, cond)
    return (eps_hat - noise).pow(2).flatten(1).mean(dim=1)


def next_state_given_state(
    obs_space: ObsSpace, normalizer: Normalizer, obs: torch.Tensor, next_obs: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """(x0, condition) of the conditional model: s' (its newest frame, on pixels) given s."""
    return obs_space.newest_frame(normalizer(next_obs)), normalizer(obs)


class PixelDenoiserConfig(BaseModel):
    """The 2D U-Net of pixel tasks (official notes §1.8, the authors' small net); vector tasks
    ignore these."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    unet_channels: list[Annotated[int, Field(gt=0)]] = Field(default=[4, 8, 16], min_length=2)
    unet_groups: Annotated[int, Field(gt=0)] = 4
    unet_layers_per_block: Annotated[int, Field(gt=0)] = 2
    condition_dim: Annotated[int, Field(gt=0)] = Field(
        default=16, description="Width of the CNN encoding of s (the authors' encoder_hid_dim)."
    )
    condition_crop: Annotated[int, Field(ge=0)] = Field(
        default=0, description="s is randomly cropped to (H − this) × (W − this) in training."
    )
    condition_crop_mode: Literal["translate", "resized"] = Field(
        default="translate", description="translate: a shifted window per image; resized: the "
        "authors' RandomResizedCrop (scale 0.08–1, one region per batch), resized to that size."
    )
    crop_at_reward: bool = Field(default=False, description="Random crops at reward time too.")
    unet_time_scale_shift: Literal["default", "scale_shift"] = Field(
        default="default", description="How each ResNet block takes the time + label + state "
        "embedding: added before its GroupNorm (the authors') or as a FiLM scale and shift after it."
    )

    @model_validator(mode="after")
    def _groups_divide_channels(self) -> PixelDenoiserConfig:
        if any(c % self.unet_groups for c in self.unet_channels):
            raise ValueError(f"unet_groups {self.unet_groups} must divide every unet_channels entry "
                             f"{self.unet_channels}")
        return self


def build_denoiser(
    config: PixelDenoiserConfig, emb_dim: int, units: list[int], x_shape: tuple[int, ...],
    cond_shape: tuple[int, ...] | None,
) -> nn.Module:
    """The MLP U-Net for vectors (``emb_dim``, ``units``), the 2D U-Net for images."""
    if len(x_shape) == 1:
        return ConditionalMLPUNet(x_dim=x_shape[0], cond_dim=0 if cond_shape is None else cond_shape[0],
                                  emb_dim=emb_dim, units=tuple(units))
    return ConditionalUNet2D(
        x_shape, cond_shape, tuple(config.unet_channels), config.unet_groups,  # type: ignore[arg-type]
        config.unet_layers_per_block, config.condition_dim, config.condition_crop, config.crop_at_reward,
        config.unet_time_scale_shift, config.condition_crop_mode,
    )


class DifoConfig(AdversarialConfig, PixelDenoiserConfig):
    name: Literal["difo"] = "difo"
    bce_weight: Annotated[float, Field(ge=0)] = 0.1
    mse_weight: Annotated[float, Field(ge=0)] = 1.0
    logit_scale: Annotated[float, Field(gt=0)] = 10.0
    reward_logit_scale: Annotated[float, Field(gt=0)] | None = Field(
        default=None, description="λ_σ of the reward's logit; unset, ``logit_scale`` (the paper's "
        "DIFO-Uncond trains with 1 and rewards with 10)."
    )
    emb_dim: Annotated[int, Field(gt=1)] = Field(default=128, description="MLP U-Net (vector states).")
    units: list[Annotated[int, Field(gt=1)]] = Field(default=[256, 256, 256], min_length=2,
                                                     description="MLP U-Net (vector states).")
    n_timesteps: Annotated[int, Field(gt=1)] = 1000
    reward_t_range: tuple[int, int] = (250, 750)
    n_reward_samples: Annotated[int, Field(ge=1)] = 1
    paired_noise: bool = True
    mse_on_agent: bool = Field(
        default=False, description="Also minimise L^A on agent rows (the paper's appendix ablation)."
    )
    mse_average: Literal["expert", "batch"] = Field(
        default="expert", description="L_MSE's mean: over the expert rows (Eq. 7), or over the "
        "whole batch with the agent rows zero unless ``mse_on_agent`` (the authors' code; half of "
        "the expert-row mean for difo's equal halves)."
    )

    @model_validator(mode="after")
    def _even_emb_dim(self) -> DifoConfig:
        if self.emb_dim % 2:
            raise ValueError(f"emb_dim {self.emb_dim} must be even (sinusoidal time embedding: "
                             "half sines, half cosines)")
        return self


class DifoDiscriminator(Discriminator):
    def __init__(self, config: DifoConfig, obs: ObsSpace, normalizer: Normalizer) -> None:
        super().__init__()
        check_reward_t_range(config.reward_t_range, config.n_timesteps)
        self.config = config
        self.obs_space = obs
        self.normalizer = normalizer
        self.schedule = NoiseSchedule(config.n_timesteps)
        self.denoiser = build_denoiser(config, config.emb_dim, config.units, *self.diffusion_shapes(obs))

    def diffusion_shapes(self, obs: ObsSpace) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
        """Shapes of what is denoised and of its condition."""
        return obs.newest_frame_shape, obs.shape

    def diffusion_inputs(
        self, obs: torch.Tensor, next_obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """What is denoised (x0) and what conditions it: s' given s."""
        return next_state_given_state(self.obs_space, self.normalizer, obs, next_obs)

    def denoising_losses(
        self, obs: torch.Tensor, next_obs: torch.Tensor, t_low: int, t_high: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-transition (L^A, L^E), each (B,), from one denoiser call on 2B rows."""
        x0, s = self.diffusion_inputs(obs, next_obs)
        b = len(x0)
        if self.config.paired_noise:
            t = self.schedule.sample_timesteps(b, t_low, t_high, x0.device).repeat(2)
            noise = tile(torch.randn_like(x0), 2)
        else:
            t = self.schedule.sample_timesteps(2 * b, t_low, t_high, x0.device)
            noise = torch.randn(2 * b, *x0.shape[1:], device=x0.device)
        labels = torch.cat([torch.full((b,), AGENT), torch.full((b,), EXPERT)]).to(x0.device)
        losses = denoising_loss(self.denoiser, self.schedule, tile(x0, 2),
                                None if s is None else tile(s, 2), labels, t, noise)
        return losses[:b], losses[b:]

    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        """λ_σ·(L^A − L^E) with reward-time timesteps, averaged over ``n_reward_samples``; λ_σ is
        the reward's (``reward_logit_scale``)."""
        n = self.config.n_reward_samples
        loss_agent, loss_expert = self.denoising_losses(
            tile(obs, n), tile(next_obs, n), *self.config.reward_t_range
        )
        scale = self.config.reward_logit_scale or self.config.logit_scale
        logits = scale * (loss_agent - loss_expert)
        return logits.view(n, len(obs)).mean(dim=0)

    def loss(
        self, expert: TransitionBatch, agent: TransitionBatch
    ) -> tuple[torch.Tensor, Stats]:
        n_e = len(expert.obs)
        obs = torch.cat([expert.obs, agent.obs])
        next_obs = torch.cat([expert.next_obs, agent.next_obs])
        loss_agent, loss_expert = self.denoising_losses(obs, next_obs, 0, self.config.n_timesteps)
        logits = self.config.logit_scale * (loss_agent - loss_expert)
        bce, bce_stats = bce_expert_vs_agent(logits, n_e)
        if self.config.mse_average == "batch":
            on_agent = loss_agent[n_e:].sum() if self.config.mse_on_agent else 0.0
            mse = (loss_expert[:n_e].sum() + on_agent) / len(obs)
        else:
            mse = loss_expert[:n_e].mean()
            if self.config.mse_on_agent:
                mse = mse + loss_agent[n_e:].mean()
        total = self.config.mse_weight * mse + self.config.bce_weight * bce
        with torch.no_grad():
            stats = {
                "disc/loss": total.detach(), "disc/mse": mse.detach(), **bce_stats,
                "disc/loss_expert_label_on_expert": loss_expert[:n_e].mean(),
                "disc/loss_agent_label_on_expert": loss_agent[:n_e].mean(),
                "disc/loss_expert_label_on_agent": loss_expert[n_e:].mean(),
                "disc/loss_agent_label_on_agent": loss_agent[n_e:].mean(),
            }
        return total, stats

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        return F.softplus(self.logits_expert_is_high(obs, next_obs, terminals))

    @torch.no_grad()
    def sample_next_obs(self, obs: torch.Tensor, n_steps: int | None = None) -> torch.Tensor:
        """ŝ' ~ p_φ(s' | s, c_E) by DDPM ancestral sampling (all T steps, or ``n_steps`` strided).

        Predicted x_0 is clipped to [−1, 1] in normalised units (diffusers' default), i.e. to
        the expert range of every feature.
        """
        if not isinstance(self.normalizer, StateNormalizer):
            raise ValueError("sampling s' is implemented for vector states only")
        cond = self.normalizer(obs)
        labels = torch.full((len(obs),), EXPERT, device=obs.device)
        z = self.schedule.sample(lambda x_t, t: self.denoiser(x_t, t, labels, cond),
                                 tuple(cond.shape), obs.device, n_steps)
        return self.normalizer.inverse(z)
