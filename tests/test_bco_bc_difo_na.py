"""BCO's inverse model, BC's loss, DIFO-NA's frozen reward and the recipe checks they need."""

from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import ROOT, SMOKE

from difo_cli import recipes
from difo_cli.data import ObsSpace
from difo_cli.engine.adversarial import AdversarialTrainer
from difo_cli.envs.registry import get_task
from difo_cli.errors import RecipeError
from difo_cli.methods.bc import actor_parameters, bc_loss
from difo_cli.methods.bco import BCOTrainer, InverseDynamics, fit_inverse_dynamics, r2_score
from difo_cli.methods.difo import DifoConfig, DifoDiscriminator
from difo_cli.methods.difo_na import DifoNaConfig, DifoNaReward
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.rl.agents import SupervisedPolicyConfig, make_vec_env
from difo_cli.rl.backends import build_agent
from difo_cli.workflows.inputs import load_task_demos
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import make_trainer


@pytest.mark.slow
def test_bco_inverse_model_recovers_pointmaze_actions(datasets_root: Path) -> None:
    """Trained on the initial policy's own PointMaze transitions, the inverse model predicts
    the actions of later, held-out transitions with R² > 0.9."""
    recipe = recipes.load(ROOT / "recipes/pointmaze/bco.yaml",
                          ["demos.n_trajectories=3", "method.inverse_lr=1e-3", "device=cpu"])
    spec = resolve(recipe, datasets_root, "cpu")
    assert not spec.demos.has_actions
    trainer = make_trainer(spec, 0)
    assert isinstance(trainer, BCOTrainer)
    try:
        torch.manual_seed(0)
        trainer.collect(1250)  # 8 envs: 10,000 transitions, the last 2,000 held out
        buf = trainer.buffer
        assert buf.size() == 10_000
        rows = slice(8000, 10_000)
        held_out = (buf.obs[rows].clone(), buf.acts[rows].clone(), buf.next_obs[rows].clone())
        buf.pos = 8000
        model = trainer.inverse
        assert [m.out_features for m in model.net if isinstance(m, torch.nn.Linear)] == [128, 128, 2]
        generator = torch.Generator().manual_seed(0)
        fit_inverse_dynamics(model, trainer.inverse_optimizer, buf, 5000, 64, generator)
        with torch.no_grad():
            r2 = r2_score(model(held_out[0], held_out[2]), held_out[1])
        assert r2 > 0.9, r2
    finally:
        trainer.close()


def test_bco_honours_the_inverse_width() -> None:
    model = InverseDynamics(ObsSpace((3,)), 2, [17, 5], StateNormalizer((3,)))
    assert [m.out_features for m in model.net if isinstance(m, torch.nn.Linear)] == [17, 5, 2]


def test_r2_score() -> None:
    target = torch.randn(100, 2)
    assert r2_score(target, target) == pytest.approx(1.0)
    assert r2_score(target.mean(dim=0).expand(100, 2), target) == pytest.approx(0.0, abs=1e-6)


def test_bc_loss_is_negative_log_likelihood_minus_entropy_plus_l2() -> None:
    venv = make_vec_env(get_task("sine"), 1, 0)
    policy = build_agent(SupervisedPolicyConfig(net_arch=[8]), venv, 0, "cpu").policy
    obs, acts = torch.rand(16, 1), torch.rand(16, 1) * 0.2
    loss, stats = bc_loss(policy, obs, acts, ent_weight=0.5, l2_weight=0.1)  # type: ignore[arg-type]
    dist = policy.get_distribution(obs)  # type: ignore[operator]
    l2 = 0.5 * sum(p.pow(2).sum() for p in actor_parameters(policy))  # type: ignore[arg-type]
    expected = -dist.log_prob(acts).mean() - 0.5 * dist.entropy().mean() + 0.1 * l2
    assert loss.item() == pytest.approx(expected.item(), rel=1e-5)
    assert stats["bc/loss"] == pytest.approx(loss.item())
    names = {n for n, p in policy.named_parameters() if any(p is q for q in actor_parameters(policy))}  # type: ignore[arg-type]
    assert "log_std" in names and not any("value" in n for n in names)
    venv.close()


def test_difo_na_reward_is_negated_expert_loss_and_prefers_expert_pairs() -> None:
    torch.manual_seed(0)
    model = DifoNaReward(DifoNaConfig(units=[64, 64], emb_dim=16), ObsSpace((1,)), StateNormalizer((1,)))
    s = torch.rand(256, 1) * 2 - 1
    expert = TransitionBatch(s, 0.5 * s)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    for _ in range(600):
        loss, _ = model.expert_loss(expert)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        torch.manual_seed(1)
        r_expert = model.reward(s, 0.5 * s)
        torch.manual_seed(1)
        r_other = model.reward(s, -0.5 * s)
        torch.manual_seed(1)
        losses = model.expert_label_loss(s, 0.5 * s, 250, 750)
    assert torch.equal(r_expert, -losses)
    assert r_expert.mean() > r_other.mean()


def test_difo_na_pretrains_then_freezes(datasets_root: Path) -> None:
    recipe = recipes.load(SMOKE / "sine-difo-na.yaml", ["method.pretrain_steps=30"])
    spec = resolve(recipe, datasets_root, "cpu")
    trainer = make_trainer(spec, 0)
    assert isinstance(trainer, AdversarialTrainer) and trainer.source.agent_transitions is None
    try:
        initial = [p.clone() for p in trainer.discriminator.parameters()]
        trainer.learn()
        params = list(trainer.discriminator.parameters())
        assert not any(p.requires_grad for p in params)
        assert not all(torch.equal(a, b) for a, b in zip(initial, params, strict=True))
        steps = {int(s["step"]) for s in trainer.disc_optimizer.state.values()}
        assert steps == {30}  # the pre-training steps, and none during RL
    finally:
        trainer.close()


def test_mse_on_agent_adds_the_agent_label_loss_on_agent_rows() -> None:
    batch = TransitionBatch(torch.rand(8, 2), torch.rand(8, 2))
    agent = TransitionBatch(torch.rand(8, 2), torch.rand(8, 2))
    stats = {}
    for flag in (False, True):
        torch.manual_seed(0)
        config = DifoConfig(units=[16, 16], emb_dim=8, mse_on_agent=flag)
        disc = DifoDiscriminator(config, ObsSpace((2,)), StateNormalizer((2,)))
        torch.manual_seed(1)
        _, stats[flag] = disc.loss(batch, agent)
    assert stats[False]["disc/mse"] == pytest.approx(stats[False]["disc/loss_expert_label_on_expert"])
    assert stats[True]["disc/mse"] == pytest.approx(
        stats[True]["disc/loss_expert_label_on_expert"] + stats[True]["disc/loss_agent_label_on_agent"])


@pytest.mark.parametrize(
    ("recipe", "overrides", "message"),
    [
        ("sine-bc.yaml", ["budget={env_steps: 100}"], "key 'budget.batches': method bc counts its budget"),
        ("sine-difo.yaml", ["budget={batches: 100}"], "key 'budget.env_steps': method difo counts"),
        ("sine-difo.yaml", ["budget.batches=100"], "remove budget.batches"),
        ("sine-bco.yaml", ["rl={algo: sac}"], "key 'rl.algo': method bco trains with supervised"),
        ("sine-gaifo.yaml", ["rl={algo: supervised}"], "method gaifo trains with sac or ppo"),
        ("sine-difo-na.yaml", ["method.n_disc_updates_per_round=4"], "method.n_disc_updates_per_round"),
    ],
)
def test_recipe_must_fit_its_method(recipe: str, overrides: list[str], message: str) -> None:
    with pytest.raises(RecipeError, match=message.replace("(", r"\(")):
        recipes.load(SMOKE / recipe, overrides)


def test_every_method_has_recipes_for_sine_and_pointmaze() -> None:
    from difo_cli.methods.registry import METHODS

    for task in ("sine", "pointmaze"):
        for name in METHODS:
            recipe = recipes.load(ROOT / "recipes" / task / f"{name}.yaml")
            assert recipe.method.name == name and recipe.task == task


def test_sine_bc_demos_keep_actions(datasets_root: Path) -> None:
    _, demos = load_task_demos(recipes.load(SMOKE / "sine-bc.yaml"), datasets_root)
    assert demos.has_actions and np.all(np.abs(demos.trajectories[0].acts) <= 0.45 + 1e-6)
