"""Contract tests over the method registry: every method trains on the shared harness."""

from pathlib import Path

import pytest
import torch

from difo_cli import recipes
from difo_cli.experiment import load_task_demos, train
from difo_cli.methods.base import StateNormalizer, TransitionBatch
from difo_cli.methods.registry import METHODS

ROOT = Path(__file__).resolve().parents[1]


PPO_SMOKE = ("rl={algo: ppo, n_envs: 4, n_steps: 16, batch_size: 32, n_epochs: 2, "
             "net_arch: [32, 32], disc_buffer_size: 1000}")


def smoke_recipe(name: str, overrides: list[str] | None = None) -> recipes.Recipe:
    path = ROOT / "recipes" / "smoke" / f"sine-{name}.yaml"
    assert path.is_file(), f"every method needs a smoke recipe: add {path.relative_to(ROOT)}"
    return recipes.load(path, overrides)


@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.parametrize("name", sorted(METHODS))
def test_one_short_training_run_on_sine(
    name: str, algo: str, datasets_root: Path, tmp_path: Path
) -> None:
    recipe = smoke_recipe(name, [PPO_SMOKE] if algo == "ppo" else [])
    assert recipe.method.name == name and recipe.rl.algo == algo
    run, result = train(recipe, 0, tmp_path, datasets_root, "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows = run.metrics()
    assert any("disc/loss" in row for row in rows)
    assert any(f"{algo}/learning_rate" in row for row in rows)


@pytest.mark.parametrize("name", sorted(METHODS))
def test_discriminator_loss_falls_on_fixed_batches(name: str, datasets_root: Path) -> None:
    recipe = smoke_recipe(name)
    _, demos = load_task_demos(recipe, datasets_root)
    assert not demos.has_actions or METHODS[name].uses_expert_actions
    pairs = demos.obs_pairs()
    torch.manual_seed(0)
    disc = METHODS[name].build(recipe.method, demos.obs_shape, StateNormalizer.from_pairs(pairs))
    expert = TransitionBatch(torch.as_tensor(pairs.obs[:128]), torch.as_tensor(pairs.next_obs[:128]))
    agent_obs = torch.rand(128, 1)
    agent = TransitionBatch(agent_obs, (agent_obs + 0.3).clamp(0, 1))
    opt = torch.optim.Adam(disc.parameters(), lr=1e-3)
    losses = []
    for _ in range(200):
        loss, _ = disc.loss(expert, agent)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    first, last = sum(losses[:10]) / 10, sum(losses[-10:]) / 10
    assert last < first - 0.1 * abs(first), (first, last)
