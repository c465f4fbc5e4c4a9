"""IQ-Learn (state-only): the critic objective by hand, what one update feeds it, its orientation
(V high on expert states), that the env's reward never reaches it, a Sine run, exact resume."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import SMOKE
from stable_baselines3.common.vec_env import DummyVecEnv

from difo_cli import recipes
from difo_cli.envs.sine import expert_curve
from difo_cli.methods import iq_learn
from difo_cli.methods.iq_learn import IQLearnConfig, IQLearnSAC, IQLearnTrainer, iq_critic_loss
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rl.agents import AgentClasses, SACConfig
from difo_cli.rl.backends import build_agent
from difo_cli.runfiles.layout import TIMING_COLUMNS
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows import training
from difo_cli.workflows.spec import resolve


def test_critic_loss_matches_hand_computation() -> None:
    q_e = v_e = torch.tensor([1.0, 2.0])  # state-only: the expert's Q is its soft value
    y_e = torch.tensor([0.5, 0.0])
    q_a, v_a, y_a = torch.tensor([0.0, 1.0]), torch.tensor([-1.0, 0.5]), torch.tensor([0.5, -0.5])
    loss, stats = iq_critic_loss(q_e, v_e, y_e, q_a, v_a, y_a, chi2_weight=0.5)
    # r_E = [0.5, 2.0], r_A = [-0.5, 1.5]; expert term -(0.5 + 2)/2 = -1.25;
    # value term (0.5 + 2.0 - 1.5 + 1.0)/4 = 0.5; chi2 0.5·(0.25 + 4 + 0.25 + 2.25)/4 = 0.84375
    torch.testing.assert_close(loss, torch.tensor(-1.25 + 0.5 + 0.84375))
    torch.testing.assert_close(stats["iq/expert_term"], torch.tensor(-1.25))
    torch.testing.assert_close(stats["iq/value_term"], torch.tensor(0.5))
    torch.testing.assert_close(stats["iq/chi2_term"], torch.tensor(0.84375))
    torch.testing.assert_close(stats["iq/reward_expert"], torch.tensor(1.25))
    torch.testing.assert_close(stats["iq/reward_agent"], torch.tensor(0.5))
    torch.testing.assert_close(stats["iq/reward_agent_state_only"], torch.tensor(-0.25))
    # The authors' pairing: Q(s_E, a_A) = [3, 0] replaces V(s_E) in r_E only, r_E = [2.5, 0]:
    # expert term -1.25 again; chi2 0.5·(6.25 + 0 + 0.25 + 2.25)/4 = 1.09375
    loss, _ = iq_critic_loss(torch.tensor([3.0, 0.0]), v_e, y_e, q_a, v_a, y_a, chi2_weight=0.5)
    torch.testing.assert_close(loss, torch.tensor(-1.25 + 0.5 + 1.09375))


class Plane(gym.Env[np.ndarray, np.ndarray]):
    """A 2-D state and action space to build SAC on; the tests feed it batches directly."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(-2, 2, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return np.zeros(2, np.float32), 0.0, False, False, {}


class FixedExpert:
    """Minibatches drawn from fixed expert transitions (the ExpertSampler's interface)."""

    def __init__(self, obs: torch.Tensor, next_obs: torch.Tensor, n: int, seed: int) -> None:
        self.obs, self.next_obs, self.n = obs, next_obs, n
        self.gen = torch.Generator().manual_seed(seed)

    def sample(self) -> TransitionBatch:
        i = torch.randint(0, len(self.obs), (self.n,), generator=self.gen)
        return TransitionBatch(self.obs[i], self.next_obs[i], torch.zeros(self.n))


def plane_sac(expert: FixedExpert, normalize_obs: bool = True, **config: Any) -> IQLearnSAC:
    rl = SACConfig(net_arch=[64, 64], n_envs=1, ent_coef=0.01, tau=0.05, learning_starts=0,
                   buffer_size=2048, normalize_obs=normalize_obs)
    sac = build_agent(rl, DummyVecEnv([Plane]), 0, "cpu",
                      classes=AgentClasses(IQLearnSAC, policy_kwargs={"n_critics": 1}))
    assert isinstance(sac, IQLearnSAC)
    sac.configure(IQLearnConfig(**config), expert)
    return sac


def half_plane(n: int, side: float, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """States uniform on the half x·side > 0 of [-1, 1]², s' = s + 0.2·side along x."""
    s = torch.rand(n, 2, generator=gen) * 2 - 1
    s[:, 0] = s[:, 0].abs() * side
    return s, s + torch.tensor([0.2 * side, 0.0])


def fill(sac: IQLearnSAC, obs: torch.Tensor, next_obs: torch.Tensor, actions: torch.Tensor,
         rewards: float = 0.0) -> None:
    assert sac.replay_buffer is not None
    for i in range(len(obs)):
        sac.replay_buffer.add(obs[i : i + 1].numpy(), next_obs[i : i + 1].numpy(), actions[i : i + 1].numpy(),
                              np.full(1, rewards), np.zeros(1), [{}])


@pytest.mark.parametrize("expert_q", ["soft_value", "agent_actions"])
def test_one_step_feeds_the_objective_what_it_says(expert_q: str) -> None:
    """The update's critic loss equals the docstring's formula computed here from SAC's own nets:
    the online critic for V(s) and Q(s_A, a_A), the target critic for V̄(s'), done masks, α;
    the authors' form pairs expert row i with agent row i's action (i mod 6)."""
    gen = torch.Generator().manual_seed(0)
    e_s, e_n = half_plane(8, 1.0, gen)
    a_s, a_n = half_plane(6, -1.0, gen)
    acts = torch.rand(6, 2, generator=gen) * 2 - 1
    e_done, a_done = torch.tensor([0.0] * 7 + [1.0]), torch.tensor([0.0] * 5 + [1.0])
    sac = plane_sac(FixedExpert(e_s, e_n, 8, 0), normalize_obs=False, expert_q=expert_q)
    with torch.no_grad():  # make the target differ from the online critic
        for p in sac.critic_target.parameters():
            p.add_(0.1 * torch.randn(p.shape, generator=gen))
    gamma, alpha = sac.gamma, 0.01
    torch.manual_seed(3)
    with torch.no_grad():
        states, nexts = torch.cat([e_s, a_s]), torch.cat([e_n, a_n])
        a_pi, logp = sac.actor.action_log_prob(states)
        a_next, logp_next = sac.actor.action_log_prob(nexts)
        v = sac.critic(states, a_pi)[0].reshape(-1) - alpha * logp
        v_bar = sac.critic_target(nexts, a_next)[0].reshape(-1) - alpha * logp_next
        y = (1 - torch.cat([e_done, a_done])) * gamma * v_bar
        q_a = sac.critic(a_s, acts)[0].reshape(-1)
        q_e = v[:8] if expert_q == "soft_value" else sac.critic(e_s, acts[torch.arange(8) % 6])[0].reshape(-1)
        r_e, r_a = q_e - y[:8], q_a - y[8:]
        expected = -r_e.mean() + (v - y).mean() + 1 / (4 * alpha) * torch.cat([r_e, r_a]).pow(2).mean()
        assert expert_q == "soft_value" or not torch.allclose(q_e, v[:8])
    target_before = [p.clone() for p in sac.critic_target.parameters()]
    torch.manual_seed(3)
    stats = sac.step(TransitionBatch(e_s, e_n, e_done), a_s, acts, a_n, a_done, sac.ent_coef_tensor)
    torch.testing.assert_close(stats["iq/critic_loss"], expected)
    torch.testing.assert_close(stats["iq/reward_expert"], r_e.mean())
    torch.testing.assert_close(stats["iq/reward_agent"], r_a.mean())
    assert all(torch.equal(a, b) for a, b in zip(target_before, sac.critic_target.parameters(), strict=True))
    assert [g["lr"] for g in sac.actor.optimizer.param_groups] == [3e-5]
    assert [g["lr"] for g in sac.critic.optimizer.param_groups] == [3e-4]
    assert sac.critic.n_critics == 1 and sac.ent_coef_optimizer is None


@pytest.mark.parametrize("expert_q", ["soft_value", "agent_actions"])
@pytest.mark.parametrize("swap", [False, True])
def test_critic_values_expert_states_above_agent_ones(swap: bool, expert_q: str) -> None:
    """Separable fixed batches (expert states on the right half, s' = s + 0.2 x̂; agent states on
    the left, s' = s − 0.2 x̂, random actions): after training, held-out expert states have the
    higher soft value V in both forms. ``swap`` trains on the mirrored data: the orientation must
    follow the labels, so swapped expert/agent terms in the loss fail here.

    In the state-only form the objective's implied rewards also settle at r_E > 0 > r_A (the χ²
    optimum is ±2·chi2_alpha). In the authors' form they do not on these batches, whose actions carry
    no information: Q(s_E, a_A) at random actions sits below V(s_E) at the actor's (near-argmax)
    action, a gap the bootstrapped target passes on; on a real task (the U-maze recipe, 40k
    steps) both forms reach r_E ≈ +0.8, r_A ≈ −0.8."""
    gen = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    side = -1.0 if swap else 1.0
    e_s, e_n = half_plane(512, side, gen)
    a_s, a_n = half_plane(512, -side, gen)
    # χ² weight 1/(4·0.5) (IQ-Learn's offline default), not the authors' 1/(4·ent_coef) = 25:
    # that pins the implied rewards at ±0.02, and V then separates only through bootstrapping over
    # many target updates, far more than these 300 steps.
    sac = plane_sac(FixedExpert(e_s, e_n, 128, 0), batch_size=128, critic_lr=1e-3, actor_lr=1e-3,
                    expert_q=expert_q, chi2_alpha=0.5)
    fill(sac, a_s, a_n, torch.rand(512, 2, generator=gen) * 2 - 1)
    sac.train(300, 128)
    row = sac.pop_stats()
    if expert_q == "soft_value":  # a fifth of the χ² optimum ±2·chi2_alpha
        assert row["iq/reward_expert"] > 0.2 and row["iq/reward_agent"] < -0.2, row
    held = torch.Generator().manual_seed(1)
    v_expert = sac.soft_value(half_plane(1000, side, held)[0])
    v_agent = sac.soft_value(half_plane(1000, -side, held)[0])
    assert v_expert.mean() > v_agent.mean() + 1.0, (v_expert.mean(), v_agent.mean())
    assert (v_expert > v_agent.median()).float().mean() >= 0.9


def test_the_replay_buffers_rewards_are_never_read() -> None:
    """Two identical agents, one whose buffer holds NaN rewards: the same losses and parameters
    after some updates."""
    gen = torch.Generator().manual_seed(0)
    e_s, e_n = half_plane(256, 1.0, gen)
    a_s, a_n = half_plane(256, -1.0, gen)
    acts = torch.rand(256, 2, generator=gen) * 2 - 1
    stats, params = [], []
    for reward in (0.0, float("nan")):
        torch.manual_seed(0)
        sac = plane_sac(FixedExpert(e_s, e_n, 32, 0), batch_size=32)
        fill(sac, a_s, a_n, acts, rewards=reward)
        np.random.seed(0)
        torch.manual_seed(1)
        sac.train(5, 32)
        stats.append(sac.pop_stats())
        params.append(torch.cat([p.detach().flatten() for p in sac.policy.parameters()]))
    assert stats[0] == stats[1] and all(np.isfinite(list(stats[0].values())))
    assert torch.equal(params[0], params[1])


def spy_trainers(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    made: list[Any] = []
    real = training.make_trainer

    def spy(*args: Any, **kwargs: Any) -> Any:
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(training, "make_trainer", spy)
    return made


def test_sine_run_stores_no_env_reward_and_logs_the_true_return(
    datasets_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    made = spy_trainers(monkeypatch)
    recipe = recipes.load(SMOKE / "sine-iq-learn.yaml")
    run, result = training.train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows = run.metrics()
    assert rows[-1]["env_steps"] == 256 and all("iq/critic_loss" in r for r in rows)
    assert [int(r["env_steps"]) for r in run.evals()] == [128, 256]
    assert {p.name for p in (run.path / "checkpoints/best").glob("*.pt")} == {"policy.pt"}
    (trainer,) = made
    assert isinstance(trainer, IQLearnTrainer) and isinstance(trainer.venv, iq_learn.ZeroRewardVecEnv)
    buffer = trainer.agent.replay_buffer
    assert buffer.pos == 64 and not buffer.full  # 256 steps / 4 envs
    assert not buffer.rewards[:64].any()  # the true reward was never even stored
    # The logged training return is the env's: Sine's reward −|s' − f(s)| of the last 100
    # one-step episodes, which are the buffer's last 25 rows × 4 envs.
    obs, next_obs = buffer.observations[39:64, :, 0], buffer.next_observations[39:64, :, 0]
    true = -np.abs(next_obs - expert_curve(obs)).reshape(-1)
    logged = np.array([ep["r"] for ep in trainer.agent.ep_info_buffer])
    np.testing.assert_allclose(np.sort(logged), np.sort(true), rtol=1e-5, atol=1e-6)
    assert rows[-1]["train/return_mean"] == pytest.approx(true.mean(), abs=1e-6) and true.mean() < 0


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def same(a: Any, b: Any) -> bool:
    """Exact equality through dicts, lists, tensors and arrays (NaN equal to NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, torch.Tensor):
        return isinstance(b, torch.Tensor) and a.shape == b.shape and torch.equal(
            torch.nan_to_num(a.cpu(), 7.0), torch.nan_to_num(b.cpu(), 7.0))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    return bool(a == b or (a != a and b != b))


def test_a_stopped_run_resumes_exactly(datasets_root: Path, tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Stopped past its resume point (256 steps) and resumed: the restored trainer's state is
    the saved one, the rows before the resume point are the uninterrupted run's, resuming twice
    gives the same rows, and the steps run on to the budget without duplicates. (Resumed envs
    start fresh episodes, reseeded, so rows after the resume point differ from an uninterrupted
    run's by design.)"""
    recipe = recipes.load(SMOKE / "sine-iq-learn.yaml", ["budget.env_steps=512", "checkpoint.every=256"])
    saved: list[Any] = []
    restored: list[Any] = []
    real_point, real_restore, real_round = (IQLearnTrainer.resume_point, IQLearnTrainer.restore,
                                            IQLearnTrainer.round)

    def point(self: IQLearnTrainer) -> Any:
        got = real_point(self)
        saved.append(copy.deepcopy(got))  # the state dicts hold the live tensors
        return got

    def restore(self: IQLearnTrainer) -> None:
        real_restore(self)
        restored.append(copy.deepcopy(real_point(self)))

    def stop(self: IQLearnTrainer) -> None:
        if self.agent.num_timesteps >= 336:
            raise KeyboardInterrupt("stopped")
        real_round(self)

    whole, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path / "whole", "pytest")
    monkeypatch.setattr(IQLearnTrainer, "resume_point", point)
    monkeypatch.setattr(IQLearnTrainer, "restore", restore)
    monkeypatch.setattr(IQLearnTrainer, "round", stop)
    with pytest.raises(KeyboardInterrupt):
        training.train(resolve(recipe, datasets_root), 0, tmp_path / "stopped", "pytest")
    (run,) = RunDir.find(tmp_path / "stopped")
    assert run.meta()["status"] == "failed" and run.metrics()[-1]["env_steps"] == 320
    monkeypatch.setattr(IQLearnTrainer, "round", real_round)
    twin = RunDir(Path(shutil.copytree(run.path, tmp_path / "twin" / run.path.name)))
    training.resume(run, datasets_root, "pytest")
    training.resume(twin, datasets_root, "pytest")

    assert len(saved) == 3 and len(restored) == 2  # the point at 256, then each resumed run's at 512
    for again in restored:  # every part of the resume point comes back exactly
        assert same(again.tensors, saved[0].tensors) and same(again.arrays, saved[0].arrays)
        assert again.state == saved[0].state
    rows = comparable(run.metrics())
    assert [r["env_steps"] for r in rows] == list(range(64, 513, 64))
    assert same(rows, comparable(twin.metrics())) and same(comparable(run.evals()), comparable(twin.evals()))
    assert same(rows[:4], comparable(whole.metrics())[:4])
    assert same(comparable(run.evals())[:2], comparable(whole.evals())[:2])  # up to the resume point at 256
    assert run.meta()["status"] == "finished" and len(run.meta()["resumed"]) == 1


def test_train_moves_the_target_critic_toward_the_critic_by_tau() -> None:
    """SAC's Polyak update after every critic step: Q̄ ← τ·Q + (1 − τ)·Q̄ (the Sine smoke run
    never bootstraps, so only this catches a missing update)."""
    gen = torch.Generator().manual_seed(0)
    e_s, e_n = half_plane(64, 1.0, gen)
    a_s, a_n = half_plane(64, -1.0, gen)
    sac = plane_sac(FixedExpert(e_s, e_n, 16, 0), batch_size=16)
    fill(sac, a_s, a_n, torch.rand(64, 2, generator=gen) * 2 - 1)
    before = [p.detach().clone() for p in sac.critic_target.parameters()]
    sac.train(1, 16)
    after = list(sac.critic_target.parameters())
    critic = list(sac.critic.parameters())
    assert sac.tau == 0.05
    for old, new, online in zip(before, after, critic, strict=True):
        torch.testing.assert_close(new, sac.tau * online + (1 - sac.tau) * old)
    assert any(not torch.equal(old, new) for old, new in zip(before, after, strict=True))
