"""Demo sets: the state-only view, validation, and the Minari / .npz files."""

from pathlib import Path
from typing import Any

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


def _box(n: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, (n,), np.float64)


def _goal_layout(obs_dim: int, goal_dim: int) -> gym.spaces.Dict:
    """D4RL's maze layout (Minari ``D4RL/pointmaze/*``, ``D4RL/antmaze/*``)."""
    return gym.spaces.Dict({"achieved_goal": _box(goal_dim), "desired_goal": _box(goal_dim),
                            "observation": _box(obs_dim)})


def _kitchen_layout() -> gym.spaces.Dict:
    """``D4RL/kitchen/*``: a 59-d observation and per-task goal dicts."""
    goals = gym.spaces.Dict({"microwave": _box(1), "kettle": _box(7)})
    return gym.spaces.Dict({"achieved_goal": goals, "desired_goal": goals, "observation": _box(59)})


MAZE_ORDER = ("observation", "desired_goal", "achieved_goal")  # the paper's DictToVec
# (task, Minari dataset id, its observation space, action dim, the flat state's parts in order)
D4RL_LAYOUTS = [
    ("pointmaze", "D4RL/pointmaze/medium-v2", _goal_layout(4, 2), 2, MAZE_ORDER),
    ("antmaze", "D4RL/antmaze/umaze-v1", _goal_layout(27, 2), 8, MAZE_ORDER),
    ("door", "D4RL/door/human-v2", _box(39), 28, None),
    ("microwave", "D4RL/kitchen/complete-v2", _kitchen_layout(), 9, ("observation",)),
]


@pytest.mark.parametrize(("task", "dataset_id", "obs_space", "act_dim", "order"), D4RL_LAYOUTS,
                         ids=[t[0] for t in D4RL_LAYOUTS])
def test_d4rl_layout_dataset_made_with_minari_loads_flat(
    task: str, dataset_id: str, obs_space: gym.spaces.Space[Any], act_dim: int,
    order: tuple[str, ...] | None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A small dataset in each D4RL layout, made with Minari's own API, loads in the task's flat
    layout: observation, desired_goal, achieved_goal (only the observation for the kitchen)."""
    import minari
    from minari.data_collector.episode_buffer import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    n = 6
    obs_space.seed(0)
    steps = [obs_space.sample() for _ in range(n + 1)]
    stacked = _stack(steps)
    buf = EpisodeBuffer(id=0, observations=stacked,
                        actions=np.zeros((n, act_dim), np.float32), rewards=[0.0] * n,
                        terminations=[False] * n, truncations=[False] * (n - 1) + [True], infos={})
    minari.create_dataset_from_buffers(dataset_id, [buf], observation_space=obs_space,
                                       action_space=gym.spaces.Box(-1, 1, (act_dim,)),
                                       data_format="arrow")
    spec = get_task(task)
    demos = data.load_demos(dataset_id, tmp_path, spec.flatten, hint="")
    flat = demos.trajectories[0].obs
    assert flat.shape == (n + 1, spec.obs_dim) and demos.has_actions
    expected = stacked if order is None else np.concatenate([stacked[k] for k in order], axis=-1)
    np.testing.assert_allclose(flat, expected, rtol=1e-6)


def _stack(samples: list[Any]) -> Any:
    if isinstance(samples[0], dict):
        return {k: _stack([s[k] for s in samples]) for k in samples[0]}
    return np.stack(samples)


def test_missing_demo_set_names_the_collect_command(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="difo collect pointmaze"):
        data.load_demos("difo/pointmaze/expert-v0", tmp_path, lambda o: o, hint="difo collect pointmaze")
