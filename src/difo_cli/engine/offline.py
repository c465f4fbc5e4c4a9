"""A discriminator trained alone, on expert transitions against a fixed set of agent ones.

Before a long run, a change to a discriminator or its input map is measured offline: how many
rounds it takes to separate the demos from a random policy's transitions, and what it then
rewards. The updates are the training loop's (the model's own ``loss``, Adam at the recipe's
``disc_lr``, ``batch_size`` rows of each side, ``n_disc_updates_per_round`` a round); only the
agent rows are a fixed set instead of the agent's latest.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from difo_cli.data import DemoSet, ObsPairs
from difo_cli.engine.adversarial import ExpertSampler
from difo_cli.rewards.nets import Discriminator, TransitionBatch

RoundStats = dict[str, float]


def fit_offline(model: Discriminator, demos: DemoSet, agent: ObsPairs, n_rounds: int,
                updates_per_round: int, batch_size: int, lr: float, seed: int = 0,
                after_round: Callable[[RoundStats], RoundStats] | None = None) -> list[RoundStats]:
    """``n_rounds × updates_per_round`` discriminator steps on ``demos`` against rows drawn from
    ``agent``. Returns each round's mean stats, with what ``after_round`` measured given them (the
    model is in eval mode then, as at reward time); the model is left in eval mode."""
    expert = ExpertSampler(demos, batch_size, seed, "cpu")
    obs, next_obs = torch.as_tensor(agent.obs), torch.as_tensor(agent.next_obs)
    generator = torch.Generator().manual_seed(seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    rounds = []
    for _ in range(n_rounds):
        model.train()
        sums: RoundStats = {}
        for _ in range(updates_per_round):
            pick = torch.randint(0, len(obs), (batch_size,), generator=generator)
            loss, stats = model.loss(expert.sample(), TransitionBatch(obs[pick], next_obs[pick]))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            for k, v in stats.items():
                sums[k] = sums.get(k, 0.0) + float(v) / updates_per_round
        model.eval()
        rounds.append({**sums, **(after_round(sums) if after_round else {})})
    return rounds


@torch.no_grad()
def mean_reward(model: Discriminator, obs: torch.Tensor, next_obs: torch.Tensor,
                batch_size: int = 1024) -> float:
    """The model's mean reward over transitions, in batches (pixel rows are large)."""
    total = 0.0
    for i in range(0, len(obs), batch_size):
        total += float(model.reward(obs[i:i + batch_size], next_obs[i:i + batch_size]).sum())
    return total / len(obs)
