"""PPO's rewards: computed at collection time, with s' = terminal_observation at episode ends."""

import numpy as np
import pytest
import torch

from difo_cli.envs.registry import get_task
from difo_cli.rl.agents import make_vec_env
from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv


def test_terminal_observation_is_the_next_state_at_episode_ends() -> None:
    # Sine episodes end after every step, so every s' must come from terminal_observation.
    seen: list[tuple[torch.Tensor, torch.Tensor]] = []

    def reward(obs: torch.Tensor, next_obs: torch.Tensor, terminals: torch.Tensor) -> torch.Tensor:
        seen.append((obs.clone(), next_obs.clone()))
        assert terminals.tolist() == [1.0, 1.0, 1.0]  # Sine terminates (no time limit)
        return next_obs[:, 0] - obs[:, 0]

    venv = LearnedRewardVecEnv(make_vec_env(get_task("sine"), 3, 0), reward, capacity=10, device="cpu")
    first = venv.reset()
    actions = np.full((3, 1), 0.2, np.float32)
    venv.step_async(actions)
    second, rewards, dones, infos = venv.step_wait()
    assert dones.all()
    terminal = np.stack([info["terminal_observation"] for info in infos])
    np.testing.assert_allclose(terminal, np.clip(first + 0.2, 0, 1), atol=1e-6)
    np.testing.assert_allclose(rewards, (terminal - first)[:, 0], atol=1e-6)  # not second − first
    assert not np.allclose(second, terminal)
    obs, nxt, terminals = venv.history.sample_obs_pairs(50)
    assert venv.history.size() == 3
    torch.testing.assert_close(nxt, (obs + 0.2).clamp(0, 1))  # s' is the terminal obs, not the reset one
    assert torch.all(terminals == 1)
    venv.step_async(actions)
    venv.step_wait()
    np.testing.assert_allclose(seen[1][0].numpy(), second)  # the next step starts from the reset obs
    assert venv.history.size() == 6


def test_history_keeps_only_the_latest_transitions() -> None:
    from difo_cli.rl.reward_wrapper import TransitionHistory

    h = TransitionHistory(4, (1,), np.dtype(np.float32), "cpu")
    h.add(np.arange(6, dtype=np.float32)[:, None], np.arange(6, dtype=np.float32)[:, None] + 10,
          np.zeros(6, np.float32))
    assert h.size() == 4 and sorted(h.obs[:, 0].tolist()) == [2, 3, 4, 5]
    np.testing.assert_array_equal(h.next_obs, h.obs + 10)  # each s' stays with its s


def test_history_state_holds_the_filled_rows_only_and_restores_them() -> None:
    from difo_cli.engine.resume import restore_ring, ring_state
    from difo_cli.engine.reward_sources import HISTORY_ARRAYS
    from difo_cli.rl.reward_wrapper import TransitionHistory

    def filled(capacity: int, rows: int) -> TransitionHistory:
        h = TransitionHistory(capacity, (2,), np.dtype(np.uint8), "cpu")
        obs = np.arange(2 * rows, dtype=np.uint8).reshape(rows, 2)
        h.add(obs, obs + 100, (np.arange(rows) % 2).astype(np.float32))
        return h

    def state(h: TransitionHistory) -> tuple[dict[str, np.ndarray], dict]:
        return ring_state(h, HISTORY_ARRAYS, h.capacity, "history")

    def restore(h: TransitionHistory, arrays: dict[str, np.ndarray], st: dict) -> None:
        restore_ring(h, HISTORY_ARRAYS, h.capacity, "history", arrays, st)

    for capacity, rows in ((1000, 6), (4, 6)):  # a history sized for a whole run, and a full ring
        h = filled(capacity, rows)
        arrays, st = state(h)
        assert len(arrays["history/obs"]) == len(arrays["history/terminals"]) == min(capacity, rows)
        fresh = TransitionHistory(capacity, (2,), np.dtype(np.uint8), "cpu")
        restore(fresh, {k: v.copy() for k, v in arrays.items()}, st)
        assert (fresh.pos, fresh.full, fresh.size()) == (h.pos, h.full, h.size())
        for name in ("obs", "next_obs", "terminals"):
            np.testing.assert_array_equal(getattr(fresh, name), getattr(h, name))
    old_format = {f"history/{k}": getattr(h, k).copy() for k in HISTORY_ARRAYS}
    fresh = TransitionHistory(4, (2,), np.dtype(np.uint8), "cpu")
    restore(fresh, old_format, {"history": {"pos": h.pos, "full": h.full}})  # every row, as written before
    np.testing.assert_array_equal(fresh.obs, h.obs)
    with pytest.raises(ValueError, match="holds 3 history rows"):
        restore(TransitionHistory(1000, (2,), np.dtype(np.uint8), "cpu"),
                {k: v[:3] for k, v in state(h)[0].items()}, {"history": {"pos": 6, "full": False}})


def test_reward_stats_cover_every_step_since_the_last_read_and_the_episodes_first_steps() -> None:
    from difo_cli.rl.reward_wrapper import FIRST_STEPS

    def reward(obs: torch.Tensor, next_obs: torch.Tensor, terminals: torch.Tensor) -> torch.Tensor:
        return torch.arange(1, len(obs) + 1, dtype=torch.float32)  # env i earns i + 1 each step

    # PointMaze U-maze episodes last hundreds of steps: 10 steps stay within the first episode.
    venv = LearnedRewardVecEnv(make_vec_env(get_task("pointmaze-umaze"), 2, 0), reward, 100, "cpu")
    venv.reset()
    for _ in range(10):
        venv.step_async(np.zeros((2, 2), np.float32))
        venv.step_wait()
    mean, share = venv.take_reward_stats()
    assert mean == 1.5  # the mean over all 20 env steps, not the last step's
    assert share == FIRST_STEPS / 10
    assert all(np.isnan(v) for v in venv.take_reward_stats())  # the sums start again


def test_every_step_is_an_episodes_first_when_episodes_last_one_step() -> None:
    venv = LearnedRewardVecEnv(make_vec_env(get_task("sine"), 3, 0),
                               lambda o, n, t: torch.ones(len(o)), capacity=10, device="cpu")
    venv.reset()
    for _ in range(5):
        venv.step_async(np.full((3, 1), 0.2, np.float32))
        venv.step_wait()
    assert venv.take_reward_stats() == (1.0, 1.0)
