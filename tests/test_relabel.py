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
