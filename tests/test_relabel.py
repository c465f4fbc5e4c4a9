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
    buf.reward_fn = lambda o, n: scale["k"] * (n - o).sum(-1)
    s = buf.sample(8)
    torch.testing.assert_close(s.rewards, torch.full((8, 1), 2.0))
    scale["k"] = -3.0  # a new discriminator changes the rewards of the very same data
    torch.testing.assert_close(buf.sample(8).rewards, torch.full((8, 1), -6.0))
    obs, nxt = buf.sample_obs_pairs(5)
    torch.testing.assert_close(nxt - obs, torch.ones(5, 2))
