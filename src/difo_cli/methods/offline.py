"""A discriminator trained alone, on expert transitions against a fixed set of agent ones.

Before a long run, a change to a discriminator or its input map is measured offline: how fast
it separates the demos from a random policy's transitions, and what it then rewards. The
updates are the training loop's (the model's own ``loss``, Adam at the recipe's ``disc_lr``,
``batch_size`` rows of each side); only the agent rows are fixed instead of the agent's.
"""

from __future__ import annotations

import torch

from difo_cli.data import DemoSet, ObsPairs
from difo_cli.methods.adversarial import ExpertSampler
from difo_cli.methods.base import Discriminator, TransitionBatch


def fit_offline(model: Discriminator, demos: DemoSet, agent: ObsPairs, n_updates: int,
                batch_size: int, lr: float, seed: int = 0) -> list[dict[str, float]]:
    """``n_updates`` discriminator steps on ``demos`` against rows drawn from ``agent``; the
    model is left in eval mode (as at reward time). Returns each step's stats."""
    expert = ExpertSampler(demos, batch_size, seed, "cpu")
    obs, next_obs = torch.as_tensor(agent.obs), torch.as_tensor(agent.next_obs)
    generator = torch.Generator().manual_seed(seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    model.train()
    history = []
    for _ in range(n_updates):
        pick = torch.randint(0, len(obs), (batch_size,), generator=generator)
        loss, stats = model.loss(expert.sample(), TransitionBatch(obs[pick], next_obs[pick]))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        history.append({k: float(v) for k, v in stats.items()})
    model.eval()
    return history


@torch.no_grad()
def mean_reward(model: Discriminator, obs: torch.Tensor, next_obs: torch.Tensor,
                batch_size: int = 1024) -> float:
    """The model's mean reward over transitions, in batches (pixel rows are large)."""
    total = 0.0
    for i in range(0, len(obs), batch_size):
        total += float(model.reward(obs[i:i + batch_size], next_obs[i:i + batch_size]).sum())
    return total / len(obs)
