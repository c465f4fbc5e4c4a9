"""Random-policy transitions meet the learned rewards as bounded inputs (issue 12).

On microwave the kettle and the other objects barely move in the 5 demos, so an expert-range
map with a tiny floor sent a random policy's knocks to ~3,000; Walker's falls leave the expert
range too. Every discriminator must see bounded inputs and give finite rewards there, before
and after a few updates.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import torch
from conftest import ROOT

from difo_cli.engine.adversarial import ExpertSampler
from difo_cli.engine.offline import fit_offline, mean_reward
from difo_cli.envs.rollout import random_policy_pairs
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import load
from difo_cli.rewards.nets import FrozenReward, TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer, make_normalizer
from difo_cli.workflows.inputs import load_task_demos

BOUND = 5.0
DISCRIMINATORS = [name for name, info in METHODS.items() if info.discriminator_cls is not None]


# microwave's 8 × 450 random steps take ~12 s to collect
@pytest.fixture(scope="module", params=[pytest.param("microwave", marks=pytest.mark.slow), "walker"])
def task_data(request: pytest.FixtureRequest) -> Iterator[tuple[str, object, object, object]]:
    name = request.param
    task, demos = load_task_demos(load(ROOT / "recipes" / name / "difo.yaml"), ROOT / "datasets")
    steps = 450 if name == "microwave" else 1000
    yield name, task, demos, random_policy_pairs(task, 8, steps, seed=0)


def test_random_transitions_stay_bounded_after_normalisation(task_data) -> None:  # type: ignore[no-untyped-def]
    name, _task, demos, random = task_data
    norm = StateNormalizer.from_pairs(demos.obs_pairs())
    z = norm(torch.as_tensor(np.concatenate([random.obs, random.next_obs])))
    assert z.abs().max() <= BOUND
    assert (z.abs() > 1).any(), "the random policy should leave the expert range somewhere"
    # What the guards prevent: the map without floor and clamp goes far beyond the bound.
    unguarded = StateNormalizer.from_pairs(demos.obs_pairs(), floor_fraction=0.0, bound=float("inf"))
    raw = unguarded(torch.as_tensor(random.next_obs)).abs().max()
    assert raw > 2 * BOUND, f"{name}: unguarded max {raw:.1f}"


@pytest.mark.parametrize("method", DISCRIMINATORS)
def test_every_discriminator_gives_finite_rewards_out_of_range(task_data, method: str) -> None:  # type: ignore[no-untyped-def]
    name, task, demos, random = task_data
    torch.manual_seed(0)
    config = load(ROOT / "recipes" / name / f"{method}.yaml").method
    model = METHODS[method].build(config, task.obs_space, make_normalizer(task.obs_space, demos.obs_pairs()))
    obs, next_obs = torch.as_tensor(random.obs), torch.as_tensor(random.next_obs)
    terminals = torch.as_tensor(random.dones, dtype=torch.float32)

    def rewards() -> torch.Tensor:
        model.eval()
        with torch.no_grad():
            r = model.reward(obs, next_obs, terminals)
        model.train()
        return r

    before = rewards()
    expert = ExpertSampler(demos, 64, 0, "cpu")
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    for _ in range(5):
        e = expert.sample()
        idx = torch.randint(0, len(obs), (64,), generator=generator)
        agent = TransitionBatch(obs[idx], next_obs[idx], terminals[idx])
        loss, _ = model.expert_loss(e) if isinstance(model, FrozenReward) else model.loss(e, agent)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    after = rewards()
    for label, r in (("at initialisation", before), ("after 5 updates", after)):
        assert r.shape == (len(obs),)
        assert torch.isfinite(r).all(), f"{method} on {name} {label}: non-finite rewards"
        assert r.abs().max() < 100, f"{method} on {name} {label}: |reward| up to {r.abs().max():.1f}"


@pytest.mark.slow
def test_difo_reward_survives_a_3mm_knock_of_the_objects_the_expert_never_touches(task_data) -> None:  # type: ignore[no-untyped-def]
    # Issue 29: with the old floor (0.1 × the median of all half-ranges, itself a still
    # feature's on microwave) moving the 31 still features by 3 mm took DIFO's reward of random
    # transitions from 0.03 to 0; a scale from the moving features keeps most of it.
    name, task, demos, random = task_data
    if name != "microwave":
        pytest.skip("the still objects are microwave's")
    pairs = demos.obs_pairs()
    both = np.concatenate([pairs.obs, pairs.next_obs])
    still = torch.as_tensor((both.max(0) - both.min(0)) / 2 < 1.2e-3)
    assert int(still.sum()) == 31
    recipe = load(ROOT / "recipes" / "microwave.yaml")
    torch.manual_seed(0)
    model = METHODS["difo"].build(recipe.method, task.obs_space, StateNormalizer.from_pairs(pairs))
    fit_offline(model, demos, random, 10, 64, recipe.method.batch_size, recipe.method.disc_lr)
    obs, next_obs = torch.as_tensor(random.obs), torch.as_tensor(random.next_obs)
    torch.manual_seed(1)
    level = mean_reward(model, obs, next_obs)
    torch.manual_seed(1)
    knocked = mean_reward(model, obs + 0.003 * still, next_obs + 0.003 * still)
    assert level > 1e-3, f"the discriminator gives random transitions no reward at all ({level:.2g})"
    assert knocked >= 0.5 * level, f"a 3 mm knock takes the reward from {level:.3g} to {knocked:.3g}"
