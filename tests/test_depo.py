"""DePO: the planner's and the inverse model's losses against hand computations, the decoupled
update (the policy gradient moves the planner, never the IDM), the composed policy, the
planner's supervision, the true reward kept out, exact resume and learning on Sine."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from conftest import SMOKE
from gymnasium import spaces
from typer.testing import CliRunner

from difo_cli import recipes
from difo_cli.cli import app
from difo_cli.data import ObsPairs
from difo_cli.engine.context import ResumePoint
from difo_cli.engine.recording import EVAL_STREAM, RESUME_STREAM
from difo_cli.envs.sine import MAX_STEP, SineEnv, expert_curve
from difo_cli.errors import RecipeError
from difo_cli.methods.depo import DePOPolicy, DePOTrainer, idm_loss, planner_loss
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.rl.agents import derived_seed
from difo_cli.runfiles.layout import TIMING_COLUMNS
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows import training
from difo_cli.workflows.evaluation import load_policy
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import make_trainer


def tiny_policy(obs_dim: int = 2, act_dim: int = 1) -> DePOPolicy:
    """A DePO policy on a box with the expert range [0, 2] per feature (N(s) = s − 1)."""
    pairs = ObsPairs(np.zeros((2, obs_dim), np.float32), np.full((2, obs_dim), 2.0, np.float32),
                     np.zeros(2, bool))
    obs_space = spaces.Box(-10, 10, (obs_dim,), np.float32)
    act_space = spaces.Box(-1, 1, (act_dim,), np.float32)
    return DePOPolicy(obs_space, act_space, lambda _: 1e-3, net_arch=[8],
                      state_normalizer=StateNormalizer.from_pairs(pairs), idm_net_arch=[8])


def constant_head(linear: torch.nn.Linear, bias: list[float]) -> None:
    with torch.no_grad():
        linear.weight.zero_()
        linear.bias.copy_(torch.tensor(bias))


def smoke_trainer(datasets_root: Path, overrides: list[str] | None = None) -> DePOTrainer:
    recipe = recipes.load(SMOKE / "sine-depo.yaml", overrides or [])
    spec = resolve(recipe, datasets_root, "cpu")
    torch.manual_seed(0)
    trainer = make_trainer(spec, 0)
    assert isinstance(trainer, DePOTrainer)
    return trainer


def test_planner_loss_matches_a_hand_computation() -> None:
    actor = tiny_policy().actor
    constant_head(actor.plan_mean, [0.5, -0.25])  # ẑ' = N(s) + (0.5, −0.25)
    obs = torch.tensor([[1.0, 1.0], [2.0, 0.0]])
    next_obs = torch.tensor([[1.5, 2.0], [0.0, 0.0]])
    mse, stats = planner_loss(actor, obs, next_obs)
    # N(s) = s − 1: plans (0.5, −0.25), (1.5, −1.25); targets (0.5, 1), (−1, −1)
    want = ((0.5 - 0.5) ** 2 + (-0.25 - 1) ** 2 + (1.5 + 1) ** 2 + (-1.25 + 1) ** 2) / 4
    assert mse.item() == pytest.approx(want) and stats["depo/planner_mse"].item() == pytest.approx(want)


def test_idm_loss_is_the_squashed_gaussian_nll() -> None:
    actor = tiny_policy().actor
    m, log_std = 0.2, -0.5
    constant_head(actor.idm.net[-1], [m, log_std])  # I(a|·) = tanh(𝒩(0.2, e^−1))
    obs, next_obs = torch.zeros(3, 2), torch.ones(3, 2)
    actions = torch.tensor([[0.0], [0.5], [-0.9]])
    nll, stats = idm_loss(actor, obs, actions, next_obs)
    sigma = math.exp(log_std)

    def log_density(a: float) -> float:
        u = math.atanh(a)
        gauss = -((u - m) ** 2) / (2 * sigma**2) - math.log(sigma) - 0.5 * math.log(2 * math.pi)
        return gauss - math.log(1 - a**2 + 1e-6)

    want = -sum(log_density(a) for a in (0.0, 0.5, -0.9)) / 3
    assert nll.item() == pytest.approx(want, rel=1e-5)
    mse = sum((math.tanh(m) - a) ** 2 for a in (0.0, 0.5, -0.9)) / 3
    assert stats["depo/idm_action_mse"].item() == pytest.approx(mse, rel=1e-5)


def test_deterministic_action_is_the_idm_mean_at_the_planner_mean() -> None:
    policy = tiny_policy()
    actor = policy.actor
    obs = torch.tensor([[0.3, 1.7], [1.2, -0.4]])
    with torch.no_grad():
        plan, _ = actor.plan(obs)
        mean, _ = actor.idm(actor.normalized(obs), plan)
        got = actor(obs, deterministic=True)
        torch.testing.assert_close(got, torch.tanh(mean))
        predicted, _ = policy.predict(obs.numpy(), deterministic=True)
        np.testing.assert_allclose(predicted, torch.tanh(mean).numpy(), atol=1e-6)  # a [−1, 1] box
        torch.manual_seed(0)
        sampled = actor(obs, deterministic=False)
    assert not torch.allclose(sampled, got) and bool((sampled.abs() <= 1).all())


def test_the_policy_gradient_moves_the_planner_and_never_the_idm(datasets_root: Path) -> None:
    trainer = smoke_trainer(datasets_root)
    try:
        actor = trainer.actor
        idm_ids = {id(p) for p in actor.idm.parameters()}
        in_actor_opt = {id(p) for g in actor.optimizer.param_groups for p in g["params"]}
        assert not idm_ids & in_actor_opt
        assert {id(p) for p in actor.plan_mean.parameters()} <= in_actor_opt
        trainer.agent.learn(64)  # fills the replay buffer (and runs a few rounds)
        idm_before = [p.detach().clone() for p in actor.idm.parameters()]
        planner_before = [p.detach().clone() for p in actor.plan_mean.parameters()]
        steps_before = trainer.planner_steps
        trainer.agent.train(gradient_steps=3, batch_size=32)  # SAC's own update, alone
        assert all(torch.equal(a, b) for a, b in zip(idm_before, actor.idm.parameters(), strict=True))
        assert not all(torch.equal(a, b) for a, b in zip(planner_before, actor.plan_mean.parameters(),
                                                         strict=True))
        assert trainer.planner_steps == steps_before + 3  # the supervised term rode on each actor step
    finally:
        trainer.close()


def test_an_idm_step_on_agent_data_learns_the_inverse_dynamics(datasets_root: Path) -> None:
    """Replay rows with s' = s + 0.45·a: the policy's action, given the true s' as its plan,
    approaches a = (s' − s)/0.45."""
    trainer = smoke_trainer(datasets_root, ["method.idm_lr=3e-3"])
    try:
        buf, gen = trainer.buffer, torch.Generator().manual_seed(1)
        n = 512
        s = torch.rand(n, buf.n_envs, 1, generator=gen)
        a = torch.rand(n, buf.n_envs, 1, generator=gen) * 1.8 - 0.9
        buf.observations[:n], buf.actions[:n] = s.numpy(), a.numpy()
        buf.next_observations[:n] = (s + MAX_STEP * a).numpy()
        buf.pos = n
        obs, acts, next_obs = (torch.as_tensor(x.reshape(-1, 1)) for x in (s.numpy(), a.numpy(),
                                                                           (s + MAX_STEP * a).numpy()))

        actor = trainer.actor
        # Read through the acting path with the true s' as the plan, so that an IDM trained on
        # (s', s) swapped (in training only) fails here: forward() feeds it (N(s), plan).
        actor.sample_plan = lambda o, deterministic=False: actor.normalized(next_obs)  # type: ignore[method-assign]

        def error() -> float:
            with torch.no_grad():
                return (actor(obs, deterministic=True) - acts).pow(2).mean().item()

        before = error()
        for _ in range(300):
            trainer.train_idm()
        assert error() < 0.05 * before and error() < 0.01, (before, error())
    finally:
        trainer.close()


def test_planner_supervision_pulls_the_plan_toward_expert_next_states(datasets_root: Path) -> None:
    trainer = smoke_trainer(datasets_root, ["rl.lr=3e-3"])
    try:
        pairs = trainer.ctx.demos.obs_pairs()
        obs, next_obs = torch.as_tensor(pairs.obs[:500]), torch.as_tensor(pairs.next_obs[:500])
        optimizer = trainer.actor.optimizer
        # the hook adds exactly λ_h·∇MSE on its next expert batch to the actor's gradient
        state = trainer.planner_expert.state()
        batch = trainer.planner_expert.sample()
        trainer.planner_expert.restore(state)
        bias = trainer.actor.plan_mean.bias
        (want,) = torch.autograd.grad(0.1 * planner_loss(trainer.actor, batch.obs, batch.next_obs)[0], bias)
        optimizer.zero_grad()
        trainer._add_planner_supervision(optimizer, (), {})
        assert bias.grad is not None
        torch.testing.assert_close(bias.grad, want)
        trainer.planner_expert.restore(state)
        trainer.planner_steps = 0
        before = planner_loss(trainer.actor, obs, next_obs)[0].item()
        for _ in range(300):  # actor steps with no SAC gradient: the supervised term alone
            optimizer.zero_grad()
            optimizer.step()
        after = planner_loss(trainer.actor, obs, next_obs)[0].item()
        # (Sine's expert s' is f(s) + noise, three periods of a sine: a [32, 32] planner gets
        # there slowly; the MSE's floor from the noise alone is ~0.01)
        assert trainer.planner_steps == 300 and after < 0.7 * before, (before, after)
        # the policy's running statistics never saw the expert states
        assert float(trainer.actor.features_extractor.running_count) < 1
    finally:
        trainer.close()


def test_the_env_reward_never_reaches_the_learner(datasets_root: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    def train_with(scale: float) -> dict[str, torch.Tensor]:
        real = SineEnv.step

        def step(self: SineEnv, action: np.ndarray) -> Any:
            obs, reward, *rest = real(self, action)
            return (obs, scale * reward + 7.0, *rest)

        monkeypatch.setattr(SineEnv, "step", step)
        trainer = smoke_trainer(datasets_root, ["budget.env_steps=128"])
        try:
            trainer.learn()
            return {k: v.clone() for k, v in trainer.agent.policy.state_dict().items()}
        finally:
            trainer.close()

    a, b = train_with(1.0), train_with(-1000.0)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_depo_refuses_non_sac_backends() -> None:
    """(Pixels are refused before a run starts: tests/test_bad_inputs.py.)"""
    with pytest.raises(RecipeError, match="method depo trains with sac"):
        recipes.load(SMOKE / "sine-depo.yaml", ["rl={algo: ppo}"])


def rows(run: RunDir) -> tuple[list[str], list[float]]:
    """The run's metrics and eval rows without timing, as JSON text (NaN compares equal), and
    the training return apart: a resume point keeps episode returns as Python floats, so their
    mean can differ in the last bits."""
    texts = [json.dumps({k: v for k, v in r.items() if k not in TIMING_COLUMNS and k != "train/return_mean"},
                        sort_keys=True) for r in [*run.metrics(), *run.evals()]]
    return texts, [r["train/return_mean"] for r in run.metrics()]


class KilledError(Exception):
    pass


def test_resume_is_exact(datasets_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run killed after its resume point at step 256 (at two different steps) and resumed
    writes exactly the rows of an uninterrupted run whose envs are reseeded at step 256 as a
    resumed process seeds them (fresh training episodes, a fresh evaluation stream):
    everything else the rest depends on — the IDM's
    optimiser and generator, the planner's expert sampler, the stats since the last row — is in
    the resume point (rows every 96 steps: the stats since the last row are not empty there)."""
    overrides = ["budget.env_steps=512", "checkpoint.every=128", "eval.every=128", "log_every=96"]
    recipe = recipes.load(SMOKE / "sine-depo.yaml", overrides)
    real_point = DePOTrainer.resume_point

    def point_then_reseed(self: DePOTrainer) -> ResumePoint:
        point = real_point(self)
        steps = self.agent.num_timesteps
        if steps == 256:  # what restore() and SB3's learn do in a resumed process
            self.venv.seed(derived_seed(self.seed, RESUME_STREAM, steps))
            self.agent._last_obs = self.venv.reset()  # type: ignore[assignment]
            self.agent._last_episode_starts = np.ones(self.venv.num_envs, dtype=bool)
            self.recorder.eval_venv.seed(derived_seed(self.seed, EVAL_STREAM))  # a fresh recorder's
        return point

    monkeypatch.setattr(DePOTrainer, "resume_point", point_then_reseed)
    whole, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path / "whole", "pytest")
    monkeypatch.setattr(DePOTrainer, "resume_point", real_point)
    assert whole.meta()["status"] == "finished"
    assert [r["env_steps"] for r in whole.evals()] == [128, 256, 384, 512]
    assert any("depo/idm_nll" in r and "depo/planner_mse" in r and "disc/loss" in r for r in whole.metrics())
    assert {p.name for p in whole.checkpoint_dir("best").glob("*.pt")} == {"policy.pt", "discriminator.pt"}

    real_round = DePOTrainer.round
    for kill_at in (272, 368):
        def round_or_die(self: DePOTrainer, kill_at: int = kill_at) -> None:
            if self.agent.num_timesteps >= kill_at:
                raise KilledError
            real_round(self)

        monkeypatch.setattr(DePOTrainer, "round", round_or_die)
        with pytest.raises(KilledError):
            training.train(resolve(recipe, datasets_root), 0, tmp_path / f"killed-{kill_at}", "pytest")
        monkeypatch.setattr(DePOTrainer, "round", real_round)
        (run,) = RunDir.find(tmp_path / f"killed-{kill_at}")
        assert run.metrics()[-1]["env_steps"] == (192 if kill_at < 288 else 288)  # 288: rolled back
        training.resume(run, datasets_root, "pytest")
        assert run.meta()["status"] == "finished" and len(run.meta()["resumed"]) == 1
        (got, got_returns), (want, want_returns) = rows(run), rows(whole)
        assert len(got) == len(want)
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert g == w, (kill_at, i)
        assert got_returns == pytest.approx(want_returns, rel=1e-6)


@pytest.mark.slow
def test_depo_lands_the_sine_policy_on_the_expert_curve(datasets_root: Path) -> None:
    """12,000 env steps of the Sine recipe (about 35 s on one CPU thread)."""
    recipe = recipes.load(Path(__file__).parents[1] / "recipes/sine/depo.yaml",
                          ["budget.env_steps=12000", "eval.every=100000", "eval.episodes=20", "device=cpu"])
    spec = resolve(recipe, datasets_root, "cpu")
    trainer = make_trainer(spec, 0)
    try:
        trainer.learn()
        s = np.linspace(0, 1, 2001, dtype=np.float32)[:, None]

        def curve_error(actions: np.ndarray) -> float:
            return float(np.abs(np.clip(s + actions, 0, 1) - expert_curve(s)).mean())

        learned = curve_error(trainer.agent.predict(s, deterministic=True)[0])
        random_policy = curve_error(np.random.default_rng(0).uniform(-MAX_STEP, MAX_STEP, s.shape))
        standing_still = curve_error(np.zeros_like(s))
        assert learned < 0.4 * random_policy and learned < 0.5 * standing_still, (learned, random_policy)
    finally:
        trainer.close()


def test_a_checkpointed_policy_loads_for_evaluation(datasets_root: Path, tmp_path: Path) -> None:
    """``difo eval``'s loader rebuilds DePO's own policy from the registry's
    ``checkpoint_classes`` (an unset normaliser the state dict fills in); the loaded policy acts
    as the trained one, and the command evaluates the run."""
    recipe = recipes.load(SMOKE / "sine-depo.yaml", ["budget.env_steps=128"])
    run, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    agent = load_policy(run, "last")
    try:
        assert isinstance(agent.policy, DePOPolicy)
        assert float(agent.policy.actor.state_normalizer.half_range[0]) != 1.0  # the map came back
        s = np.linspace(0, 1, 11, dtype=np.float32)[:, None]
        assert np.all(np.abs(agent.predict(s, deterministic=True)[0]) <= MAX_STEP)
    finally:
        venv = agent.get_env()
        if venv is not None:
            venv.close()
    result = CliRunner().invoke(app, ["eval", str(run.path), "--episodes", "4"])
    assert result.exit_code == 0, result.output
