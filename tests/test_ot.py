"""OT (methods/ot.py): the Sinkhorn reward against a hand computation, episodes rewarded at their
own ends in each env, the replay mask (no row is sampled before its OT reward is written, the
env's reward never is), a sine run, and exact resume."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import ot as pot
import pytest
import torch
from conftest import ROOT, SMOKE
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

from difo_cli import recipes
from difo_cli.data import DemoSet, Trajectory
from difo_cli.envs import sine
from difo_cli.methods.ot import (
    OTSAC,
    OTConfig,
    OTReplayBuffer,
    OTReward,
    OTRewarder,
    OTTrainer,
    ot_rewards,
    transport_costs,
)
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.rl.agents import SACConfig
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows import training
from difo_cli.workflows.spec import resolve

CONFIG = OTConfig()


def hand_costs(agent: np.ndarray, expert: np.ndarray) -> np.ndarray:
    """Σ_j P[t, j] C[t, j] written out: the cosine cost entry by entry, the plan from POT's
    log-domain Sinkhorn on C / max C between uniform marginals (NumPy backend)."""
    cost = np.array([[1 - x @ y / (np.linalg.norm(x) * np.linalg.norm(y)) for y in expert] for x in agent])
    a, b = np.full(len(agent), 1 / len(agent)), np.full(len(expert), 1 / len(expert))
    plan = pot.sinkhorn(a, b, cost / cost.max(), 0.01, method="sinkhorn_log", numItermax=1000, warn=False)
    return (plan * cost).sum(axis=1)


def rows(obs: np.ndarray) -> np.ndarray:
    """A trajectory's states (T+1, D) → its (s, s') rows (T, 2D)."""
    return np.concatenate([obs[:-1], obs[1:]], axis=1)


EXPERT_A = np.array([[0.1, 0.9], [0.4, 0.7], [0.8, 0.2], [0.9, -0.3], [0.5, -0.8]])  # 4 transitions
EXPERT_B = np.array([[-0.7, 0.1], [-0.2, -0.6], [0.3, -0.9]])  # 2 transitions


def test_reward_matches_a_hand_computation_and_picks_the_closest_expert() -> None:
    agent_obs = np.array([[0.2, 0.8], [0.45, 0.65], [0.7, 0.25], [0.95, -0.2]])  # near A, 3 steps
    agent = rows(agent_obs)
    experts = [rows(EXPERT_B), rows(EXPERT_A)]
    want = [hand_costs(agent, e) for e in experts]
    assert want[1].sum() < want[0].sum()  # the agent follows A
    got = ot_rewards(torch.as_tensor(agent), [torch.as_tensor(e) for e in experts], CONFIG)
    assert got.expert_index == 1
    np.testing.assert_allclose(got.rewards, -100 * want[1], rtol=1e-9, atol=1e-12)
    assert got.total_cost == pytest.approx(want[1].sum(), rel=1e-9)
    # per-expert costs too, and the plan uses the max-scaled cost but the sum the raw one
    for e, w in zip(experts, want, strict=True):
        c = transport_costs(torch.as_tensor(agent), torch.as_tensor(e), 0.01, 1000).numpy()
        np.testing.assert_allclose(c, w, rtol=1e-9, atol=1e-12)


def test_the_plain_and_the_log_domain_solver_give_the_same_costs() -> None:
    """difo's default solver (POT's plain Sinkhorn) against the authors' log-domain one, on an
    episode-sized pair: with the cost scaled to [0, 1] and ε 0.01 the kernel cannot underflow."""
    gen = torch.Generator().manual_seed(0)
    agent = torch.randn(200, 8, generator=gen, dtype=torch.float64)
    expert = torch.randn(150, 8, generator=gen, dtype=torch.float64)
    plain = transport_costs(agent, expert, 0.01, 1000, method="sinkhorn")
    log_domain = transport_costs(agent, expert, 0.01, 1000, method="sinkhorn_log")
    assert CONFIG.sinkhorn_method == "sinkhorn"
    np.testing.assert_allclose(plain.numpy(), log_domain.numpy(), rtol=1e-8, atol=1e-12)


def test_expert_like_episodes_get_higher_rewards_than_reversed_or_shifted_ones() -> None:
    """Orientation: an episode equal to an expert trajectory has (nearly) zero cost; the same
    states reversed in time, or shifted, pay more: a flipped sign or a cost that ignored
    direction fails here."""
    experts = [torch.as_tensor(rows(EXPERT_A)), torch.as_tensor(rows(EXPERT_B))]
    same = ot_rewards(torch.as_tensor(rows(EXPERT_A)), experts, CONFIG)
    reversed_ = ot_rewards(torch.as_tensor(rows(EXPERT_A[::-1].copy())), experts, CONFIG)
    shifted = ot_rewards(torch.as_tensor(rows(EXPERT_A + np.array([0.6, -0.6]))), experts, CONFIG)
    assert same.expert_index == 0 and same.rewards.sum() > -1.0  # 4 steps, ≈ 0 each
    assert same.rewards.sum() > reversed_.rewards.sum() + 10
    assert same.rewards.sum() > shifted.rewards.sum() + 10
    assert (same.rewards <= 1e-9).all() and (reversed_.rewards < 0).all()


# --------------------------------------------------------------------------- the buffer by hand

class Walk(gym.Env[np.ndarray, np.ndarray]):
    """A 1-D walk s' = clip(s + a), truncated after ``horizon`` steps; it records its episodes
    (what the buffer must hand to OT) and its reward is a marker the agent must never see."""

    def __init__(self, horizon: int, start: float) -> None:
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.action_space = gym.spaces.Box(-0.2, 0.2, (1,), np.float32)
        self.horizon, self.start = horizon, start
        self.episodes: list[list[float]] = []
        self.reward = 1234.5

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.s = np.array([self.start], np.float32)
        self.t = 0
        self.episodes.append([float(self.s[0])])
        return self.s.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.s = np.clip(self.s + np.asarray(action, np.float32).reshape(1), -1, 1).astype(np.float32)
        self.t += 1
        self.episodes[-1].append(float(self.s[0]))
        return self.s.copy(), self.reward, False, self.t >= self.horizon, {}


def walk_demos() -> DemoSet:
    return DemoSet(tuple(Trajectory(np.linspace(-0.5 + 0.1 * i, 0.5, 6, dtype=np.float32)[:, None])
                         for i in range(4)))


def walk_source(horizons: list[int], buffer_size: int = 10_000, seed: int = 0) -> tuple[OTReward, list[Walk]]:
    envs = [Walk(h, -0.3 + 0.2 * i) for i, h in enumerate(horizons)]
    venv = VecMonitor(DummyVecEnv([lambda e=e: e for e in envs]))  # type: ignore[misc]
    venv.seed(seed)
    demos = walk_demos()
    normalizer = StateNormalizer.from_pairs(demos.obs_pairs())
    rewarder = OTRewarder(CONFIG, demos, normalizer, seed, "cpu")
    rl = SACConfig(batch_size=16, net_arch=[16], n_envs=len(horizons), train_freq=2, gradient_steps=1,
                   learning_starts=0, buffer_size=buffer_size * len(horizons))
    return OTReward(venv, rl, rewarder, seed, "cpu"), envs


def test_episodes_of_different_lengths_are_rewarded_at_their_own_ends() -> None:
    """Three envs whose episodes last 3, 5 and 7 steps: each episode is rewarded in the round it
    ends, with its own (s, s') rows (the true final s', not the reset state), into its own env's
    rows; rows of episodes still running stay unrewarded and are never sampled."""
    source, envs = walk_source([3, 5, 7])
    agent, buffer = source.agent, source.buffer
    assert isinstance(agent, OTSAC) and isinstance(agent.replay_buffer, OTReplayBuffer)
    seen: list[tuple[np.ndarray, np.ndarray, Any]] = []
    real = source.rewarder.episode

    def spy(obs: np.ndarray, next_obs: np.ndarray) -> Any:
        seen.append((obs, next_obs, result := real(obs, next_obs)))
        return result

    source.rewarder.episode = spy  # type: ignore[method-assign]
    rounds: list[int] = []
    agent.learn(total_timesteps=3 * 2 * 1, log_interval=None)  # one round of 2 steps: nobody done
    assert not seen and buffer.n_rewarded == 0 and agent._n_updates == 0  # SAC waited, no crash
    with pytest.raises(RuntimeError, match="no replay row"):
        buffer.sample(4)
    for _ in range(10):  # 20 more steps per env, in rounds of 2
        n_before = len(seen)
        source.after_round()  # (learn's own rounds call it through the trainer; here by hand)
        rounds.append(len(seen) - n_before)
        agent.learn(total_timesteps=6, log_interval=None, reset_num_timesteps=False)
    source.after_round()
    # every finished episode was rewarded, with its env's recorded states
    finished = {i: e.episodes[:-1] for i, e in enumerate(envs)}
    assert [len(v) for v in finished.values()] == [22 // 3, 22 // 5, 22 // 7]
    by_len: dict[int, list[tuple[np.ndarray, np.ndarray, Any]]] = {3: [], 5: [], 7: []}
    for obs, next_obs, result in seen:
        by_len[len(obs)].append((obs, next_obs, result))
    for i, h in enumerate([3, 5, 7]):
        assert len(by_len[h]) == len(finished[i])
        for (obs, next_obs, _), states in zip(by_len[h], finished[i], strict=True):
            np.testing.assert_allclose(obs[:, 0], states[:-1], rtol=0, atol=1e-7)
            np.testing.assert_allclose(next_obs[:, 0], states[1:], rtol=0, atol=1e-7)
    # each env's rows: rewarded exactly for its finished episodes, with those rewards
    for i, h in enumerate([3, 5, 7]):
        n_done = len(finished[i]) * h
        assert buffer.rewarded[:n_done, i].all() and not buffer.rewarded[n_done:, i].any()
        want = np.concatenate([r.rewards for _, _, r in by_len[h]])
        np.testing.assert_allclose(buffer.rewards[:n_done, i], want, rtol=1e-6)
        assert np.isnan(buffer.rewards[n_done:buffer.pos, i]).all()  # the env's 1234.5 is never stored
    assert buffer.n_rewarded == int(buffer.rewarded.sum())
    assert agent._n_updates > 0
    # samples come only from rewarded rows: every sampled reward is an OT one
    ot_values = set(np.round(buffer.rewards[buffer.rewarded], 5).tolist())
    np.random.seed(0)
    for _ in range(50):
        batch = buffer.sample(64)
        r = batch.rewards.numpy().ravel()
        assert np.isfinite(r).all() and set(np.round(r, 5).tolist()) <= ot_values


def test_a_wrap_around_clears_the_rows_it_overwrites() -> None:
    """A buffer of 4 rows per env and episodes of 3 (env 0) and 6 (env 1) steps: rows a new
    step overwrites lose their reward mark; an episode longer than the buffer is rewarded from
    its own recorded rows, in the rows it still holds."""
    source, _ = walk_source([3, 6], buffer_size=4)
    buffer = source.buffer
    assert buffer.buffer_size == 4
    act = np.zeros((2, 1), np.float32)
    obs = np.zeros((2, 1), np.float32)
    seen: list[np.ndarray] = []
    real = source.rewarder.episode

    def spy(obs: np.ndarray, next_obs: np.ndarray) -> Any:
        seen.append(next_obs[:, 0])
        return real(obs, next_obs)

    source.rewarder.episode = spy  # type: ignore[method-assign]
    for step in range(6):
        done = np.array([step % 3 == 2, step == 5])
        nxt = obs + 0.1
        buffer.add(obs, nxt, act, np.array([9.0, 9.0]), done, [{}, {}])
        obs = nxt
        if step == 2:
            source.after_round()  # env 0's first episode: rows 0..2
            assert buffer.rewarded[:, 0].tolist() == [True, True, True, False]
        if step == 4:  # row 0 was overwritten by step 4: its mark is gone
            assert buffer.rewarded[:, 0].tolist() == [False, True, True, False]
    assert buffer.rewarded[:, 0].tolist() == [False, False, True, False]  # rows 0, 1 overwritten
    source.after_round()  # env 0's second episode (steps 3..5 = rows 3, 0, 1), env 1's (steps 0..5)
    assert buffer.rewarded[:, 0].tolist() == [True, True, True, True]  # row 2: episode 1's last step
    assert buffer.rewarded[:, 1].tolist() == [True, True, True, True]  # steps 2..5 survive
    assert buffer.n_rewarded == int(buffer.rewarded.sum()) == 8
    # env 1's episode was costed on all its 6 steps, not on the rows that overwrote its first two
    np.testing.assert_allclose(seen[-1], 0.1 * np.arange(1, 7), rtol=1e-6)


def test_the_env_reward_never_reaches_sac(datasets_root: Path, tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The sine smoke run writes metrics, evaluations and checkpoints; run again with the env's
    reward replaced, every SAC loss and OT statistic is the same (only the logged return moves)."""
    recipe = recipes.load(SMOKE / "sine-ot.yaml")
    run, result = training.train(resolve(recipe, datasets_root), 0, tmp_path / "a", "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows_a = run.metrics()
    assert rows_a[-1]["env_steps"] == 256 and len(run.evals()) == 2
    assert {p.name for p in (run.path / "checkpoints/best").glob("*.pt")} == {"policy.pt"}
    assert sum(r["ot/episodes_rewarded"] for r in rows_a) > 0 and "sac/critic_loss" in rows_a[-1]

    real_step = sine.SineEnv.step

    def other_reward(self: sine.SineEnv, action: np.ndarray) -> Any:
        s, r, term, trunc, info = real_step(self, action)
        return s, 1000.0 * r + 7.0, term, trunc, info

    monkeypatch.setattr(sine.SineEnv, "step", other_reward)
    run_b, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path / "b", "pytest")
    rows_b = run_b.metrics()
    assert rows_b[-1]["train/return_mean"] != rows_a[-1]["train/return_mean"]
    for a, b in zip(rows_a, rows_b, strict=True):
        for key in a:
            if key.startswith(("sac/", "ot/")) or key == "train/learned_reward_mean":
                assert a[key] == b[key], key


@pytest.mark.slow
def test_sac_learns_to_lower_the_transport_cost_on_sine(datasets_root: Path, tmp_path: Path) -> None:
    """SAC on the OT reward lowers what OT measures: the mean transport cost of its episodes
    falls clearly within 6k steps. (Not a curve-learning test: on a one-step task the reward is
    the cosine cost to the nearest of 10 random expert pairs, which does not pin s' to f(s);
    a 16k-step run ends no closer to the curve than standing still.)"""
    recipe = recipes.load(ROOT / "recipes" / "sine" / "ot.yaml",
                          ["budget.env_steps=6000", "eval.every=100000", "eval.episodes=10",
                           "log_every=1000", "device=cpu", "precision=fp32"])
    run, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    costs = [r["ot/transport_cost_mean"] for r in run.metrics()]
    assert costs[-1] < 0.75 * costs[0], costs


# --------------------------------------------------------------------------- resume

def test_resume_restores_the_ot_state_exactly_and_repeats(datasets_root: Path, tmp_path: Path) -> None:
    """The resume point holds the mask, the episode bookkeeping, the expert-draw generator and
    the replay buffer: a fresh trainer restored from it gives back the same state; resuming the
    run twice from it writes the same rows, and keeps the rows before it."""
    recipe = recipes.load(SMOKE / "sine-ot.yaml", ["checkpoint.every=64", "precision=fp32"])
    run, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path / "runs", "pytest")
    shutil.rmtree(run.checkpoint_dir("resume"))  # the one at its end (256): take the one before it
    run.checkpoint_dir("resume-previous").rename(run.checkpoint_dir("resume"))
    _, arrays, state = run.load_resume_point()
    step = int(state["step"])
    assert 0 < step < 256 and "ot/rewarded" in arrays

    spec = resolve(recipe, datasets_root, "cpu")
    fresh = training.make_trainer(spec, 0)
    assert isinstance(fresh, OTTrainer)
    fresh.ot_source.restore(arrays, state)
    again_arrays, again_state = fresh.ot_source.state()
    assert set(again_arrays) == {k for k in arrays if k.startswith(("replay/", "ot/"))}
    for k, v in again_arrays.items():
        np.testing.assert_array_equal(v, arrays[k])
    saved = {k: state[k] for k in again_state}
    assert json.loads(json.dumps(again_state)) == saved
    assert again_state["rewarder"]["generator"] == state["rewarder"]["generator"]
    fresh.close()

    before = [r for r in run.metrics() if r["env_steps"] <= step]
    copies = []
    for name in ("first", "second"):
        copy = RunDir(shutil.copytree(run.path, tmp_path / name))
        copy.update_meta(status="failed")
        training.resume(copy, datasets_root, "pytest")
        copies.append(copy)
    strip = [[{k: v for k, v in r.items() if k not in ("wall_s", "train/steps_per_s")} for r in c.metrics()]
             for c in copies]
    assert strip[0] == strip[1] and copies[0].metrics()[-1]["env_steps"] == 256
    assert copies[0].metrics()[: len(before)] == before
    assert [e["env_steps"] for e in copies[0].evals()] == [e["env_steps"] for e in run.evals()]


def test_a_resumed_run_abandons_the_episodes_in_progress() -> None:
    """A resumed run's envs start fresh episodes: the ones open at the resume point can never
    end, so their rows are left unrewarded (never sampled) and new episodes start at the next row."""
    source, _ = walk_source([5, 5])
    buffer = source.buffer
    for _ in range(3):
        buffer.add(np.zeros((2, 1), np.float32), np.zeros((2, 1), np.float32), np.zeros((2, 1), np.float32),
                   np.zeros(2), np.array([False, False]), [{}, {}])
    arrays, state = source.state()
    assert [len(e) for e in buffer.open] == [3, 3]
    restored, _ = walk_source([5, 5])
    restored.restore(arrays, state)
    assert [len(e) for e in restored.buffer.open] == [0, 0]
    assert all(e.start == 3 for e in restored.buffer.open) and restored.buffer.n_rewarded == 0



def test_time_outs_are_not_terminals_and_terminations_are() -> None:
    """SAC's target bootstraps through a time limit, not through a termination: a row whose
    episode was truncated samples with done 0, one whose episode terminated with done 1."""
    source, _ = walk_source([5, 5])
    buffer = source.buffer
    zeros = np.zeros((2, 1), np.float32)
    buffer.add(zeros, zeros, zeros, np.zeros(2), np.array([True, True]),
               [{}, {"TimeLimit.truncated": True}])  # env 0 terminates, env 1 times out
    batch = buffer.samples_at(np.array([0, 0]), np.array([0, 1]))
    assert batch.dones.reshape(-1).tolist() == [1.0, 0.0]
