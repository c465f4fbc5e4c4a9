"""The reward models every learned-reward method builds on (as imitation's ``reward_nets``):
the discriminator interface, its input networks and the BCE objective they share."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple, Protocol, runtime_checkable

import torch
import torch.nn.functional as F
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.diffusion.unet2d import ConvEncoder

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
