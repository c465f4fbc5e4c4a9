"""Demo sets: the state-only view, validation, and the Minari / .npz files."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from difo_cli import data
from difo_cli.data import DemoSet, Trajectory
from difo_cli.envs.registry import get_task
from difo_cli.errors import DataError


def traj(t: int, dim: int = 3, terminal: bool = False, acts: bool = True) -> Trajectory:
    obs = np.arange((t + 1) * dim, dtype=np.float32).reshape(t + 1, dim)
    return Trajectory(obs, np.ones((t, 2), np.float32) if acts else None, terminal=terminal,
                      success=True)


def test_obs_pairs_are_consecutive_states_and_mark_terminal_ends() -> None:
    demos = DemoSet((traj(3), traj(2, terminal=True)))
    pairs = demos.obs_pairs()
    assert pairs.obs.shape == (5, 3) and pairs.next_obs.shape == (5, 3)
    np.testing.assert_array_equal(pairs.obs[1], demos.trajectories[0].obs[1])
    np.testing.assert_array_equal(pairs.next_obs[1], demos.trajectories[0].obs[2])
    assert pairs.dones.tolist() == [False, False, False, False, True]
    assert "acts" not in pairs._fields  # the state-only view has no actions


def test_validation_errors() -> None:
    with pytest.raises(DataError, match="transitions"):
        Trajectory(np.zeros((4, 2)), np.zeros((2, 1)))
    with pytest.raises(DataError, match="observation shape"):
        DemoSet((traj(2, dim=3), traj(2, dim=4)))
    with pytest.raises(DataError, match="asked for 5"):
        DemoSet((traj(2),)).take(5)


def test_without_actions() -> None:
    demos = DemoSet((traj(2), traj(3))).without_actions()
    assert not demos.has_actions and all(t.acts is None for t in demos.trajectories)


def test_npz_round_trip_and_no_overwrite(tmp_path: Path) -> None:
    demos = DemoSet((traj(2), traj(4, terminal=True)), {"task": "x"})
    path = tmp_path / "d.npz"
    data.save_npz(demos, path)
    back = data.load_demos(str(path), tmp_path, lambda o: o, hint="difo collect x")
    assert [len(t) for t in back.trajectories] == [2, 4]
    np.testing.assert_array_equal(back.trajectories[1].obs, demos.trajectories[1].obs)
    assert back.trajectories[1].terminal and back.metadata["task"] == "x"
    with pytest.raises(DataError, match="--force"):
        data.save_npz(demos, path)
    assert not list(tmp_path.glob(".tmp-*"))


def test_plain_npz_of_observations_imports(tmp_path: Path) -> None:
    path = tmp_path / "mine.npz"
    np.savez(path, obs=np.random.default_rng(0).normal(size=(3, 11, 8)).astype(np.float32))
    demos = data.load_demos(str(path), tmp_path, get_task("pointmaze").flatten, hint="")
    assert len(demos.trajectories) == 3 and demos.obs_shape == (8,) and not demos.has_actions


def test_minari_round_trip(tmp_path: Path) -> None:
    demos = DemoSet((traj(3, dim=2), traj(5, dim=2)), {"task": "t", "expert": "e"})
    space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
    act = gym.spaces.Box(-1, 1, (2,), np.float32)
    path = tmp_path / "ns" / "set-v0"
    data.save_minari(demos, path, "ns/set-v0", space, act)
    back = data.load_demos("ns/set-v0", tmp_path, lambda o: o, hint="")
    assert [len(t) for t in back.trajectories] == [3, 5]
    np.testing.assert_allclose(back.trajectories[1].obs, demos.trajectories[1].obs)
    assert back.metadata["task"] == "t" and back.trajectories[0].success is True
    with pytest.raises(DataError, match="--force"):
        data.save_minari(demos, path, "ns/set-v0", space, act)
    data.save_minari(DemoSet((traj(1, dim=2),)), path, "ns/set-v0", space, act, force=True)
    assert len(data.load_demos(str(path), tmp_path, lambda o: o, hint="").trajectories) == 1
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".tmp")]


def test_foreign_minari_dataset_with_dict_observations_is_flattened(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A D4RL-style PointMaze dataset (dict obs) made with Minari's own API loads flat."""
    import minari
    from minari.data_collector.episode_buffer import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    box2 = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    obs_space = gym.spaces.Dict({"achieved_goal": box2, "desired_goal": box2,
                                 "observation": gym.spaces.Box(-np.inf, np.inf, (4,), np.float64)})
    rng = np.random.default_rng(0)
    n = 6
    obs = {"achieved_goal": rng.normal(size=(n + 1, 2)), "desired_goal": np.ones((n + 1, 2)),
           "observation": rng.normal(size=(n + 1, 4))}
    buf = EpisodeBuffer(id=0, observations=obs, actions=rng.normal(size=(n, 2)).astype(np.float32),
                        rewards=[0.0] * n, terminations=[False] * n,
                        truncations=[False] * (n - 1) + [True], infos={})
    minari.create_dataset_from_buffers("D4RL/pointmaze/tiny-v2", [buf], observation_space=obs_space,
                                       action_space=gym.spaces.Box(-1, 1, (2,)),
                                       data_format="arrow")
    demos = data.load_demos("D4RL/pointmaze/tiny-v2", tmp_path, get_task("pointmaze").flatten, hint="")
    flat = demos.trajectories[0].obs
    assert flat.shape == (n + 1, 8)
    np.testing.assert_allclose(flat[:, :4], obs["observation"], rtol=1e-6)  # observation first,
    np.testing.assert_allclose(flat[:, 4:6], obs["desired_goal"])  # then desired_goal,
    np.testing.assert_allclose(flat[:, 6:], obs["achieved_goal"], rtol=1e-6)  # then achieved


def test_missing_demo_set_names_the_collect_command(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="difo collect pointmaze"):
        data.load_demos("difo/pointmaze/expert-v0", tmp_path, lambda o: o, hint="difo collect pointmaze")
