"""Tasks build with the paper's dims, horizons and success semantics."""

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SMOKE, run_episode

from difo_cli import data, recipes
from difo_cli.envs.collect import TRAINED_EXPERTS, collect
from difo_cli.envs.experts.pointmaze import PointMazeExpert, shortest_path_successors
from difo_cli.envs.registry import TASKS, get_task, make_env
from difo_cli.envs.sine import MAX_STEP, SineEnv, expert_curve
from difo_cli.errors import TaskError
from difo_cli.versions import package_versions
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train


@pytest.mark.parametrize("name", list(TASKS))
def test_task_builds_with_paper_dims(name: str) -> None:
    spec = get_task(name)
    env = make_env(spec)
    obs, _ = env.reset(seed=0)
    assert obs.shape == spec.obs_shape and env.observation_space.shape == spec.obs_shape
    assert obs.dtype == (np.uint8 if spec.pixels else np.float32)
    frames_per_step = spec.pixels.frame_skip if spec.pixels else 1
    assert env.spec is not None and env.spec.max_episode_steps == spec.horizon * frames_per_step
    env.close()


def test_unknown_task_suggests_a_name() -> None:
    with pytest.raises(TaskError, match="did you mean 'pointmaze'"):
        get_task("pointmase")


def test_sine_env_semantics() -> None:
    env = SineEnv()
    s, _ = env.reset(seed=3)
    s2, r, term, trunc, _ = env.step(np.array([10.0], np.float32))  # clipped to +0.45
    assert term and not trunc
    assert s2[0] == pytest.approx(min(s[0] + MAX_STEP, 1.0))
    assert r == pytest.approx(-abs(s2[0] - expert_curve(s)[0]), abs=1e-6)
    a, _ = SineEnv().reset(seed=3)
    b, _ = SineEnv().reset(seed=3)
    assert a == b  # seeded through the env's own RNG
    assert np.all(np.abs(expert_curve(np.linspace(0, 1, 1001)) - np.linspace(0, 1, 1001)) < MAX_STEP)


def test_pointmaze_layout_and_fixed_horizon() -> None:
    spec = get_task("pointmaze")
    env = make_env(spec)
    obs, _ = env.reset(seed=1)
    inner = env.unwrapped
    np.testing.assert_allclose(obs[0:2], inner.point_env.data.qpos[:2], atol=1e-6)  # observation
    np.testing.assert_allclose(obs[4:6], inner.goal, atol=1e-6)  # desired_goal
    np.testing.assert_allclose(obs[6:8], obs[0:2])  # achieved_goal
    ep = run_episode(env, obs, lambda _: np.zeros(2, np.float32))
    assert ep.length == 600 and ep.truncated and not ep.terminated and "is_success" in ep.info


def test_pointmaze_expert_succeeds_at_the_final_step() -> None:
    spec = get_task("pointmaze")
    env = make_env(spec)
    expert = PointMazeExpert(env, np.random.default_rng(0))
    obs, _ = env.reset(seed=5)
    ep = run_episode(env, obs, expert.act)
    final_distance = np.linalg.norm(ep.obs[0:2] - ep.obs[4:6])
    assert ep.info["is_success"] == (final_distance <= 0.45) and ep.info["is_success"]


def test_bfs_successors_follow_shortest_paths() -> None:
    maze = [[1, 1, 1, 1], [1, 0, 0, 1], [1, 1, 0, 1], [1, 1, 1, 1]]
    nxt = shortest_path_successors(maze, (2, 2))
    assert nxt[(1, 1)] == (1, 2) and nxt[(1, 2)] == (2, 2) and (0, 0) not in nxt


def test_collect_measures_success_over_at_least_50_episodes() -> None:
    result = collect(get_task("pointmaze-umaze"), 3, 0, "pytest", ROOT / "datasets")
    meta = result.demos.metadata
    assert len(result.demos.trajectories) == 3 and result.n_attempted >= 50
    assert meta["measured_success"] == result.n_successful / result.n_attempted >= 0.9
    assert all(t.success for t in result.demos.trajectories)
    assert {"task", "env_id", "expert", "seed", "command", "versions"} <= set(meta)


@pytest.mark.parametrize("task", ["fetchpush", "microwave", "door", "walker", "antmaze"])
def test_one_difo_round_per_task(task: str, tmp_path: Path) -> None:
    """DIFO trains on each task from the shipped demos (PPO on Door and Kitchen, SAC elsewhere)."""
    recipe = recipes.load(SMOKE / f"{task}-difo.yaml")
    run, result = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished" and result.n_episodes == recipe.eval.episodes
    rows = run.metrics()
    assert any("disc/loss" in row for row in rows) and rows[-1]["env_steps"] >= recipe.budget.total
    assert np.isfinite(rows[-1]["train/learned_reward_mean"])  # the agent's rewards came from DIFO
    assert (run.path / "checkpoints/best/discriminator.pt").is_file()


# Task, how many of its demos to collect again (None: all, re-measuring the success rate too;
# AntMaze's 200 × 700 steps take minutes, so only its first demos are checked) and the expert's
# measured success it must keep (AntMaze's misses the 0.9: see docs/benchmarks.md).
# A learned expert (Walker's, AntMaze's) repeats its demos step for step only on the CPU kernels
# it was collected with: elsewhere its network's last bits differ from the first steps and
# MuJoCo amplifies them (Walker: 1e-5 by step 8, 0.1 by step 132 on AVX2 against AVX-512), so
# there the recollection must match what the expert achieves, not its floats.
SHIPPED = [("fetchpush", None, 0.9), ("microwave", None, 0.9), ("door", None, 0.9),
           ("walker", None, None), ("antmaze", 3, 0.6)]


# FetchPush's re-collection takes 3 s, the others' 8–25 s each
@pytest.mark.parametrize(("task", "recollect", "bar"), [
    pytest.param(*case, id=case[0], marks=[] if case[0] == "fetchpush" else [pytest.mark.slow])
    for case in SHIPPED])
def test_shipped_demos_match_their_metadata_and_recollect(
    task: str, recollect: int | None, bar: float | None
) -> None:
    spec = get_task(task)
    demos = data.load_demos(spec.dataset_id, ROOT / "datasets", spec.flatten, hint=spec.collect_command)
    meta = demos.metadata
    assert (meta["task"], meta["env_id"], meta["expert"]) == (task, spec.env_id, spec.expert)
    assert len(demos.trajectories) == spec.n_demos and meta["n_attempted"] >= 50
    if spec.metric == "success":
        assert meta["measured_success"] == pytest.approx(1 - meta["n_dropped"] / meta["n_attempted"])
        assert bar is not None and meta["measured_success"] >= bar
    else:
        assert meta["measured_success"] is None and meta["n_dropped"] == 0
        assert meta["measured_return"] >= 3500
    env = make_env(spec)
    act_shape = env.action_space.shape
    env.close()
    for traj in demos.trajectories:
        assert traj.obs.shape == (spec.horizon + 1, spec.obs_dim)
        assert traj.acts is not None and traj.acts.shape == (spec.horizon, *act_shape)
        assert traj.success and not traj.terminal
    n = recollect or len(demos.trajectories)
    again = collect(spec, n, int(meta["seed"]), "pytest", ROOT / "datasets")
    recorded_cpu = meta["versions"].get("cpu")
    same_floats = spec.expert not in TRAINED_EXPERTS or recorded_cpu == package_versions()["cpu"]
    if not same_floats:
        fresh_meta = again.demos.metadata
        if spec.metric == "success":  # ≥ 50 episodes re-measured: 3 standard errors at the shipped rate
            assert fresh_meta["measured_success"] == pytest.approx(meta["measured_success"], abs=0.2)
        else:
            assert fresh_meta["measured_return"] == pytest.approx(meta["measured_return"], rel=0.05)
        return
    if recollect is None:
        assert again.n_attempted == meta["n_attempted"]
        assert again.demos.metadata["measured_success"] == meta["measured_success"]
    for shipped, fresh in zip(demos.trajectories[:n], again.demos.trajectories, strict=True):
        np.testing.assert_allclose(shipped.obs, fresh.obs, atol=1e-5)
