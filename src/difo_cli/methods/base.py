"""What every adversarial method provides, and the pieces they share."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Annotated, ClassVar, Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np
import torch
import torch.nn.functional as F
from pydantic import BaseModel, ConfigDict, Field
from torch import nn

from difo_cli.data import ObsPairs, ObsSpace
from difo_cli.diffusion.unet2d import ConvEncoder

StateNormalizerKind = Literal["expert-range", "authors-minmax"]
"""How vector states are mapped into the discriminator: see ``make_normalizer``."""

Stats = dict[str, torch.Tensor]
"""Scalar training statistics as detached 0-d tensors: the trainer sums them on the device and
reads them once per log interval, so a gradient step never waits for the device."""


class TransitionBatch(NamedTuple):
    """A batch of state-only transitions: ``obs`` (B, *S), ``next_obs`` (B, *S), and
    ``terminals`` (B,), 1.0 where s' ends its episode by termination (not by a time limit);
    None when unknown (treated as no terminal)."""

    obs: torch.Tensor
    next_obs: torch.Tensor
    terminals: torch.Tensor | None = None


PIXEL_FEATURES = 512  # the conv trunk's output width (official notes §3, CnnRewardNet)


def input_net(obs: ObsSpace, n_inputs: int, hidden: list[int], out_dim: int) -> nn.Module:
    """A network on ``n_inputs`` normalised observations concatenated along dim 1: an MLP for
    vector states; for pixels the conv trunk, a linear layer to 512, then the MLP."""
    if not obs.is_pixels:
        return mlp(obs.joint_shape(n_inputs)[0], hidden, out_dim)
    c, h, w = obs.joint_shape(n_inputs)
    return nn.Sequential(ConvEncoder((c, h, w), PIXEL_FEATURES), mlp(PIXEL_FEATURES, hidden, out_dim))


class MethodSettings(BaseModel):
    """What every method's config is: frozen, refusing unknown keys, and saying what its budget
    counts and which ``rl.algo`` it trains with (the recipe checks both)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    budget_unit: ClassVar[str] = "env_steps"
    rl_algos: ClassVar[tuple[str, ...]] = ("sac", "ppo")

    def sized_by_budget(self, total: int, n_envs: int) -> str | None:
        """The key whose effect a run's budget ``total`` fixed when the run started (so the run
        cannot be extended to another budget), with why; None when there is none."""
        return None


class AdversarialConfig(MethodSettings):
    """Settings every adversarial method shares (official notes §2.1–2.2)."""

    disc_lr: Annotated[float, Field(gt=0)] = 1e-4
    batch_size: Annotated[int, Field(gt=0)] = Field(
        default=64, description="Expert rows per discriminator step (as many agent rows)."
    )
    n_disc_updates_per_round: Annotated[int, Field(ge=0)] = 8
    max_grad_norm: Annotated[float, Field(gt=0)] | None = Field(
        default=None, description="Clip the discriminator's gradient norm (none by default)."
    )
    state_normalizer: StateNormalizerKind = Field(
        default="expert-range", description="Vector states' map into the networks: the frozen "
        "expert range (``StateNormalizer``), or the authors' MinMaxNorm, which widens from [0, 1] "
        "with every discriminator batch (``WideningMinMaxNormalizer``)."
    )


class Discriminator(nn.Module, ABC):
    """Scores transitions; a high logit means 'looks like the expert'."""

    @abstractmethod
    def logits_expert_is_high(self, obs: torch.Tensor, next_obs: torch.Tensor,
                              terminals: torch.Tensor | None = None) -> torch.Tensor:
        """(B, *S), (B, *S) → (B,) logits. ``terminals`` (B,) matters only to a method whose
        logit bootstraps through s' (AIRLfO's γ·h(s')); the others ignore it."""

    @abstractmethod
    def loss(
        self, expert: TransitionBatch, agent: TransitionBatch
    ) -> tuple[torch.Tensor, Stats]:
        """The training loss on equal-sized expert and agent batches, and scalar stats."""

    @abstractmethod
    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor,
               terminals: torch.Tensor | None = None) -> torch.Tensor:
        """(B,) policy reward; called under ``torch.no_grad`` in eval mode."""


@runtime_checkable
class NextStateSampler(Protocol):
    """A capability: a model of s' given s that can be sampled (DIFO's conditional diffusion),
    which ``difo generate`` and the reward landscape's generated pairs need."""

    def sample_next_obs(self, obs: torch.Tensor, n_steps: int | None = None) -> torch.Tensor:
        """(B, *S) states → (B, *S) sampled next states."""
        ...


class FrozenReward(Discriminator):
    """A reward learned from expert rows alone before RL and frozen after (DIFO-NA).

    The trainer runs ``n_pretrain_steps`` steps of :meth:`expert_loss`, then applies
    :meth:`reward` at collection time and never updates the model again; agent data is
    never seen, so :meth:`loss` ignores its agent batch.
    """

    n_pretrain_steps: int
    normalize_reward: bool

    @abstractmethod
    def expert_loss(self, expert: TransitionBatch) -> tuple[torch.Tensor, Stats]:
        """The pre-training loss on an expert batch, and scalar stats."""

    def loss(
        self, expert: TransitionBatch, agent: TransitionBatch
    ) -> tuple[torch.Tensor, Stats]:
        return self.expert_loss(expert)


def bce_expert_vs_agent(logits: torch.Tensor, n_expert: int) -> tuple[torch.Tensor, Stats]:
    """BCE of (B,) logits whose first ``n_expert`` rows are expert (label 1) and the rest agent
    (label 0), with its accuracy stats (logit > 0 means 'expert')."""
    labels = torch.zeros_like(logits)
    labels[:n_expert] = 1.0
    bce = F.binary_cross_entropy_with_logits(logits, labels)
    with torch.no_grad():
        correct = ((logits > 0) == labels.bool()).float()
        stats = {
            "disc/bce": bce.detach(), "disc/accuracy": correct.mean(),
            "disc/expert_accuracy": correct[:n_expert].mean(),
            "disc/agent_accuracy": correct[n_expert:].mean(),
        }
    return bce, stats


class BCEDiscriminator(Discriminator):
    """A discriminator trained by BCE on its logits alone (GAIfO, AIRLfO): only the logit and
    the reward are method-specific."""

    def loss(
        self, expert: TransitionBatch, agent: TransitionBatch
    ) -> tuple[torch.Tensor, Stats]:
        terminals = (None if expert.terminals is None or agent.terminals is None
                     else torch.cat([expert.terminals, agent.terminals]))
        logits = self.logits_expert_is_high(torch.cat([expert.obs, agent.obs]),
                                            torch.cat([expert.next_obs, agent.next_obs]), terminals)
        bce, stats = bce_expert_vs_agent(logits, len(expert.obs))
        return bce, {"disc/loss": bce.detach(), **stats}


def mlp(in_dim: int, hidden: list[int], out_dim: int) -> nn.Sequential:
    """Linear layers with ReLU between them."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    return nn.Sequential(*layers, nn.Linear(in_dim, out_dim))


class StateNormalizer(nn.Module):
    """Maps each state feature's expert range to [−1, 1], clamped to [−``bound``, ``bound``];
    fixed once built.

    Computed once from the expert demos (s and s' together) and frozen, unlike the authors'
    MinMaxNorm, which widens with every agent batch (official notes §1.3): a frozen map keeps
    the discriminator's input — and so the reward — from drifting with the agent's history and
    outliers, and it puts expert states in the [−1, 1] range the noise schedule assumes.

    Two guards keep inputs the nets can have learnt something about (issues 12 and 29): a
    feature that barely moves in the demos (the kettle and the other untouched objects in the
    microwave demos) gets a half-range of at least ``floor_fraction`` of the median half-range
    *of the features that move* (those within ``moving_fraction`` of the largest half-range),
    so a 3 mm knock of a still object is a small step in normalised units, not several expert
    ranges; and every value is clamped to ±``bound`` (5: two expert ranges beyond either edge),
    so a transition far outside the demos is "far", not an extrapolation the nets never saw.
    Within the expert range of a moving feature the map is unchanged.

    The floor is taken from the moving features alone because on microwave the median of all
    59 features is itself a still one (1.1e-3 m): 0.1 × that median floored nothing
    (``docs/benchmarks.md``, issue 29, shows the map before and after on every state task).
    """

    center: torch.Tensor
    half_range: torch.Tensor

    def __init__(self, obs_shape: tuple[int, ...], bound: float = 5.0, floor_fraction: float = 0.1,
                 moving_fraction: float = 0.01, min_half_range: float = 1e-3) -> None:
        super().__init__()
        self.bound, self.floor_fraction, self.min_half_range = bound, floor_fraction, min_half_range
        self.moving_fraction = moving_fraction
        self.register_buffer("center", torch.zeros(obs_shape))
        self.register_buffer("half_range", torch.ones(obs_shape))

    @classmethod
    def from_pairs(cls, pairs: ObsPairs, **settings: float) -> StateNormalizer:
        both = np.concatenate([pairs.obs, pairs.next_obs])
        lo, hi = both.min(axis=0), both.max(axis=0)
        norm = cls(tuple(both.shape[1:]), **settings)
        half = (hi - lo) / 2
        norm.center.copy_(torch.as_tensor((hi + lo) / 2))
        norm.half_range.copy_(torch.as_tensor(np.maximum(half, norm.floor_of(half))))
        return norm

    def floor_of(self, half: np.ndarray) -> float:
        """The smallest half-range any feature gets: ``floor_fraction`` × the median half-range
        of the moving features, and at least ``min_half_range``."""
        moving = half[half >= self.moving_fraction * half.max()]
        return max(self.min_half_range, self.floor_fraction * float(np.median(moving)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.center) / self.half_range).clamp(-self.bound, self.bound)

    def inverse(self, z: torch.Tensor) -> torch.Tensor:
        return z * self.half_range + self.center


class WideningMinMaxNormalizer(StateNormalizer):
    """The authors' MinMaxNorm (official notes §1.3): each feature's range starts at [0, 1] and,
    in train mode, widens to every batch it normalises (the discriminator's expert and agent rows,
    s and s'); in eval mode (reward time) it is frozen, and nothing is clamped.

    Every range is at least 1 wide in raw units, so a feature that barely moves in the demos is
    not magnified; the price is a map, and so a reward, that drifts with the agent's history.
    The range is kept as ``center`` ± ``half_range``, so its state dict is a StateNormalizer's.
    """

    def __init__(self, obs_shape: tuple[int, ...]) -> None:
        super().__init__(obs_shape, bound=math.inf)
        self.center.fill_(0.5)
        self.half_range.fill_(0.5)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.training:
            with torch.no_grad():
                lo = torch.minimum(self.center - self.half_range, x.float().amin(dim=0))
                hi = torch.maximum(self.center + self.half_range, x.float().amax(dim=0))
                self.center.copy_((hi + lo) / 2)
                self.half_range.copy_((hi - lo) / 2)
        return super().forward(x)


class PixelNormalizer(nn.Module):
    """uint8 pixels [0, 255] → [−1, 1], the range the noise schedule assumes; the same for every
    task (an expert range per pixel would blow up pixels the expert never changes)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.float() / 127.5 - 1.0


Normalizer = StateNormalizer | PixelNormalizer


def state_normalizer_of(config: object) -> StateNormalizerKind:
    """A method config's vector-state map; methods without a discriminator use the default."""
    return config.state_normalizer if isinstance(config, AdversarialConfig) else "expert-range"


def make_normalizer(obs: ObsSpace, pairs: ObsPairs | None,
                    kind: StateNormalizerKind = "expert-range") -> Normalizer:
    """The fixed pixel map for images; for vector states the expert-range map (from ``pairs``;
    unset, to load weights into, when None) or the authors' widening min-max map."""
    if obs.is_pixels:
        if kind != "expert-range":
            raise ValueError(f"method.state_normalizer {kind!r} is for vector states; pixel tasks "
                             "always map [0, 255] to [-1, 1] (remove the key)")
        return PixelNormalizer()
    if kind == "authors-minmax":
        return WideningMinMaxNormalizer(obs.shape)
    return StateNormalizer(obs.shape) if pairs is None else StateNormalizer.from_pairs(pairs)
