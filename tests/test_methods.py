"""Contract tests over the method registry: every method trains on the shared harness."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from conftest import ROOT, SMOKE

from difo_cli import recipes
from difo_cli.data import ObsPairs, ObsSpace
from difo_cli.errors import DataError
from difo_cli.methods.registry import METHODS
from difo_cli.rewards.nets import FrozenReward, TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows.evaluation import load_policy
from difo_cli.workflows.inputs import load_task_demos
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train

PPO_SMOKE = ("rl={algo: ppo, n_envs: 4, n_steps: 16, batch_size: 32, n_epochs: 2, "
             "net_arch: [32, 32], disc_buffer_size: 1000}")


def smoke_recipe(name: str, overrides: list[str] | None = None) -> recipes.Recipe:
    path = SMOKE / f"sine-{name}.yaml"
    assert path.is_file(), f"every method needs a smoke recipe: add {path.relative_to(ROOT)}"
    return recipes.load(path, overrides)


DISCRIMINATOR_METHODS = sorted(n for n, m in METHODS.items() if m.discriminator_cls is not None)
OWN_LOOP_METHODS = sorted(n for n, m in METHODS.items() if m.discriminator_cls is None)


@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.parametrize("name", DISCRIMINATOR_METHODS)
def test_one_short_training_run_on_sine(
    name: str, algo: str, datasets_root: Path, tmp_path: Path
) -> None:
    recipe = smoke_recipe(name, [PPO_SMOKE] if algo == "ppo" else [])
    assert recipe.method.name == name and recipe.rl.algo == algo
    run, result = train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows = run.metrics()
    trained = "pretrain/loss_expert_label_on_expert" if name == "difo-na" else "disc/loss"
    assert any(trained in row for row in rows)
    assert any(f"{algo}/learning_rate" in row for row in rows)
    assert {"policy.pt", "discriminator.pt"} <= {p.name for p in (run.path / "checkpoints/best").iterdir()}
    assert_checkpoint_evaluates(run)


# Each own-loop method: a metrics key its training writes, and the modules its checkpoints hold.
OWN_LOOP = {
    "bc": ("bc/neglogp", {"policy.pt"}), "bco": ("bc/neglogp", {"policy.pt", "inverse_dynamics.pt"}),
    "true-reward": ("sac/actor_loss", {"policy.pt"}),
    "depo": ("depo/idm_nll", {"policy.pt", "discriminator.pt"}),
    "iq-learn": ("iq/critic_loss", {"policy.pt"}),
    "ot": ("ot/episodes_rewarded", {"policy.pt"}),
}


@pytest.mark.parametrize("name", OWN_LOOP_METHODS)
def test_own_loop_methods_train_on_sine(name: str, datasets_root: Path, tmp_path: Path) -> None:
    recipe = smoke_recipe(name)
    run, result = train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows = run.metrics()
    key, modules = OWN_LOOP[name]
    assert any(key in row for row in rows)
    assert rows[-1][recipe.budget.unit] >= recipe.budget.total
    assert {p.name for p in (run.path / "checkpoints/best").glob("*.pt")} == modules
    assert_checkpoint_evaluates(run)


def assert_checkpoint_evaluates(run: RunDir) -> None:
    """`difo eval`'s loader rebuilds the method's policy from its checkpoint and the recipe
    (its own classes where it has them: DePO's policy, IQ-Learn's single critic)."""
    agent = load_policy(run, "last")
    try:
        obs = agent.get_env().reset()  # type: ignore[union-attr]
        action, _ = agent.predict(obs, deterministic=True)
        assert agent.action_space.contains(action[0])
    finally:
        agent.get_env().close()  # type: ignore[union-attr]


@pytest.mark.parametrize("name", sorted(n for n, m in METHODS.items() if not m.uses_expert_actions))
def test_state_only_methods_never_get_expert_actions(name: str, datasets_root: Path) -> None:
    """State-only methods are handed demos with the actions stripped, so reading them would fail;
    the training runs above show each one trains to the end on them."""
    _, demos = load_task_demos(smoke_recipe(name), datasets_root)
    assert not demos.has_actions
    assert all(t.acts is None for t in demos.trajectories)


def test_bc_is_the_privileged_exception(datasets_root: Path, tmp_path: Path) -> None:
    assert [n for n, m in METHODS.items() if m.uses_expert_actions] == ["bc"]
    assert "PRIVILEGED" in METHODS["bc"].description and "PRIVILEGED" in METHODS["true-reward"].description
    _, demos = load_task_demos(smoke_recipe("bc"), datasets_root)
    assert demos.has_actions
    rng = np.random.default_rng(0)
    s = rng.uniform(0, 1, (200, 1))
    np.savez(tmp_path / "obs_only.npz", obs=np.stack([s, s], axis=1).astype(np.float32))
    recipe = smoke_recipe("bc", [f"demos.dataset={tmp_path / 'obs_only.npz'}"])
    with pytest.raises(DataError, match="bc reads the expert's actions"):
        train(resolve(recipe, datasets_root), 0, tmp_path / "runs", "pytest")
    assert not (tmp_path / "runs").exists()


def test_every_discriminator_method_is_covered() -> None:
    """The registry-driven tests above and below run for each of these (and any added later)."""
    assert {"difo", "difo-na", "difo-uncond", "gaifo", "waifo", "airlfo"} <= set(DISCRIMINATOR_METHODS)


# Small networks for the fixed-batch tests: each field is set where a method's Config has it.
SMALL_NETS = {"hidden": [32, 32], "potential_hidden": [16], "units": [64, 64], "emb_dim": 16}
SHIFT = 0.2  # expert s' = s + SHIFT, agent s' = s − SHIFT, s uniform in [−1, 1]²


def shifted(n: int, shift: float, gen: torch.Generator, device: str = "cpu") -> TransitionBatch:
    obs = (torch.rand(n, 2, generator=gen) * 2 - 1).to(device)
    return TransitionBatch(obs, obs + shift)


DEVICES = ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(not torch.cuda.is_available(),
                                                                 reason="no CUDA device visible"))]


def small_config(name: str) -> Any:
    config_cls = METHODS[name].config_cls
    return config_cls(**{k: v for k, v in SMALL_NETS.items() if k in config_cls.model_fields})


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", DISCRIMINATOR_METHODS)
def test_discriminator_learns_to_reward_expert_transitions_above_agent_ones(name: str, device: str) -> None:
    """Every registered discriminator, trained by its own loss on fixed batches of a separable
    2-D task, rewards held-out expert transitions above agent ones: swapped expert/agent labels
    or a flipped reward sign fail here. A frozen expert-only reward (DIFO-NA) trains on the
    expert batch alone, and must score the agent's off-manifold transitions lower."""
    gen = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    expert, agent = shifted(256, SHIFT, gen, device), shifted(256, -SHIFT, gen, device)
    pairs = ObsPairs(expert.obs.cpu().numpy(), expert.next_obs.cpu().numpy(), np.zeros(256, bool))
    config = small_config(name)
    disc = METHODS[name].build(config, ObsSpace((2,)), StateNormalizer.from_pairs(pairs)).to(device)
    opt = torch.optim.Adam(disc.parameters(), lr=3e-3)
    losses = []
    for _ in range(300):  # a frozen reward's pre-training sees the expert batch alone
        loss, _ = disc.expert_loss(expert) if isinstance(disc, FrozenReward) else disc.loss(expert, agent)
        opt.zero_grad()
        loss.backward()
        if config.max_grad_norm is not None:  # as the trainer does (WAIfO's default)
            torch.nn.utils.clip_grad_norm_(disc.parameters(), config.max_grad_norm)
        opt.step()
        losses.append(loss.item())
    first, last = sum(losses[:10]) / 10, sum(losses[-10:]) / 10
    assert last < first - 0.1 * abs(first), (first, last)
    disc.eval()
    held_out_expert, held_out_agent = shifted(512, SHIFT, gen, device), shifted(512, -SHIFT, gen, device)
    with torch.no_grad():  # diffusion rewards are noisy: average 8 reward-time draws
        r_expert, r_agent = (torch.stack([disc.reward(b.obs, b.next_obs) for _ in range(8)]).mean(0)
                             for b in (held_out_expert, held_out_agent))
    assert r_expert.mean() > r_agent.mean(), (r_expert.mean(), r_agent.mean())
    # most expert transitions outscore the typical agent one, not just on average
    assert (r_expert > r_agent.median()).float().mean() >= 0.9
