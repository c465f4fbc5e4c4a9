"""SAC learns only from the discriminator: every replay sample's reward is recomputed."""

import numpy as np
import torch
from gymnasium import spaces

from difo_cli.rl.relabel import RelabelingReplayBuffer


def test_samples_carry_current_learned_rewards_not_env_rewards() -> None:
    box = spaces.Box(-10, 10, (2,), np.float32)
    buf = RelabelingReplayBuffer(100, box, box, device="cpu", n_envs=2)
    for i in range(20):
        obs = np.full((2, 2), i, np.float32)
        buf.add(obs, obs + 1, np.zeros((2, 2), np.float32), np.array([1e6, 1e6]),
                np.array([False, False]), [{}, {}])
    scale = {"k": 1.0}
    buf.reward_fn = lambda o, n, d: scale["k"] * (n - o).sum(-1)
    s = buf.sample(8)
    torch.testing.assert_close(s.rewards, torch.full((8, 1), 2.0))
    scale["k"] = -3.0  # a new discriminator changes the rewards of the very same data
    torch.testing.assert_close(buf.sample(8).rewards, torch.full((8, 1), -6.0))
    obs, nxt, terminals = buf.sample_obs_pairs(5)
    torch.testing.assert_close(nxt - obs, torch.ones(5, 2))
    assert not terminals.any()


def test_reward_sees_terminations_but_not_time_limits() -> None:
    # Env 0 terminates at every step, env 1 is cut by its time limit: only env 0's s' is terminal.
    box = spaces.Box(-100, 100, (1,), np.float32)
    buf = RelabelingReplayBuffer(100, box, box, device="cpu", n_envs=2)
    for i in range(10):
        obs = np.array([[10.0 * i], [10.0 * i + 1]], np.float32)
        buf.add(obs, obs, np.zeros((2, 1), np.float32), np.zeros(2), np.array([True, True]),
                [{}, {"TimeLimit.truncated": True}])
    seen = []
    buf.reward_fn = lambda o, n, d: seen.append((o[:, 0] % 10, d)) or d
    samples = buf.sample(64)
    env_of_row, terminals = seen[0]
    torch.testing.assert_close(terminals, (env_of_row == 0).float())
    torch.testing.assert_close(samples.rewards[:, 0], terminals)
    obs, _, terminals = buf.sample_obs_pairs(64)
    torch.testing.assert_close(terminals, (obs[:, 0] % 10 == 0).float())


def filled_buffer() -> RelabelingReplayBuffer:
    box = spaces.Box(-1000, 1000, (2,), np.float32)
    buf = RelabelingReplayBuffer(500, box, box, device="cpu", n_envs=4)
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs = rng.normal(size=(4, 2)).astype(np.float32)
        buf.add(obs, obs + rng.normal(size=(4, 2)).astype(np.float32), np.zeros((4, 2), np.float32),
                np.zeros(4), rng.random(4) < 0.1, [{}] * 4)
    return buf


def test_a_round_relabelled_in_one_call_gives_the_per_batch_rewards() -> None:
    calls: list[int] = []

    def reward(o: torch.Tensor, n: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
        calls.append(len(o))
        return (n - o).pow(2).sum(-1) - 3 * d + o[:, 0]

    per_batch, batched = filled_buffer(), filled_buffer()
    per_batch.reward_fn = batched.reward_fn = reward
    np.random.seed(7)
    expected = [per_batch.sample(32) for _ in range(8)]
    assert calls == [32] * 8
    calls.clear()
    np.random.seed(7)
    batched.prepare_round(8, 32)
    got = [batched.sample(32) for _ in range(8)]
    assert calls == [8 * 32]  # one reward pass for the round
    for e, g in zip(expected, got, strict=True):
        torch.testing.assert_close(g.observations, e.observations)  # the same draws, in order
        torch.testing.assert_close(g.rewards, e.rewards)
        torch.testing.assert_close(g.dones, e.dones)
    batched.sample(32)  # the round is used up: a fresh, separately relabelled draw
    assert calls == [8 * 32, 32]
