"""RL experts (Walker, AntMaze): checkpointed training that resumes, the shipped policies, the
ant's goal frame and the noisy AntMaze."""

import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, run_episode

from difo_cli import recipes
from difo_cli.envs.experts.antmaze import ANTMAZE, AntMazeExpert, heading, policy_input, upright
from difo_cli.envs.experts.trained import (
    PPOExpertTraining,
    TrainingProgress,
    _read_tensors,
    is_trained,
    load_expert_policy,
    policy_dir,
    train_expert,
)
from difo_cli.envs.experts.walker import WALKER, make_training_env
from difo_cli.envs.registry import get_task, make_env
from difo_cli.workflows.inputs import task_of

TINY = PPOExpertTraining(total_steps=512, n_envs=2, n_steps=64, batch_size=64, n_epochs=1,
                         net_arch=(16, 16), checkpoint_every=256)


def test_expert_training_checkpoints_and_resumes(tmp_path: Path) -> None:
    seen: list[TrainingProgress] = []
    state = train_expert(TINY, make_training_env, tmp_path, on_progress=seen.append)
    assert state["steps"] == 512 and is_trained(tmp_path, TINY)
    assert [row[0] for row in state["curve"]] == [256, 512]
    assert [p.steps for p in seen] == [128, 256, 384, 512]
    with zipfile.ZipFile(tmp_path / "policy.zip") as z:  # an SB3 PPO zip
        assert {"data", "policy.pth", "policy.optimizer.pth"} <= set(z.namelist())
    saved = _read_tensors(tmp_path / "policy.zip", "policy.pth")

    longer = replace(TINY, total_steps=1024)
    assert not is_trained(tmp_path, longer)
    resumed: list[TrainingProgress] = []
    state = train_expert(longer, make_training_env, tmp_path, on_progress=resumed.append)
    assert state["steps"] == 1024 and [row[0] for row in state["curve"]] == [256, 512, 768, 1024]
    assert resumed[0].steps == 640  # continued from 512, not from 0
    after = _read_tensors(tmp_path / "policy.zip", "policy.pth")
    assert any(not np.allclose(saved[k], after[k]) for k in saved)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp")]


def test_finished_training_is_not_repeated(tmp_path: Path) -> None:
    train_expert(TINY, make_training_env, tmp_path)
    before = (tmp_path / "policy.zip").read_bytes()
    assert train_expert(TINY, make_training_env, tmp_path)["steps"] == 512
    assert (tmp_path / "policy.zip").read_bytes() == before


def test_loaded_policy_is_deterministic_and_in_range(tmp_path: Path) -> None:
    train_expert(TINY, make_training_env, tmp_path)
    policy = load_expert_policy(TINY, make_training_env, tmp_path)
    obs = np.random.default_rng(0).normal(size=17).astype(np.float32)
    a, b = policy.act(obs), policy.act(obs)
    assert a.shape == (6,) and np.array_equal(a, b) and np.all(np.abs(a) <= 1)


def test_walker_runs_the_fixed_horizon_even_when_it_falls() -> None:
    env = make_env(get_task("walker"))
    obs, _ = env.reset(seed=0)
    ep = run_episode(env, obs, lambda _: env.action_space.sample())
    assert ep.length == 1000 and ep.truncated and not ep.terminated  # a random walker falls within ~30 steps
    env.close()


def test_shipped_walker_expert_meets_the_return_bar() -> None:
    folder = policy_dir(ROOT / "datasets", "walker")
    assert is_trained(folder, WALKER.training)
    spec = get_task("walker")
    env = make_env(spec)
    expert = WALKER.expert(env, np.random.default_rng(0),
                           load_expert_policy(WALKER.training, WALKER.make_env, folder))
    obs, _ = env.reset(seed=123)
    ep = run_episode(env, obs, expert.act)
    env.close()
    assert ep.total_reward >= 3500


def test_heading_frame_of_the_ant() -> None:
    yaw = 0.7
    obs = np.zeros(27)
    obs[1:5] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]  # a rotation by yaw about z
    assert heading(obs) == pytest.approx(yaw) and upright(obs) == pytest.approx(1.0)
    xy = np.array([1.0, 2.0])
    ahead = xy + 3 * np.array([np.cos(yaw), np.sin(yaw)])
    np.testing.assert_allclose(policy_input(obs, xy, ahead)[-2:], [3, 0], atol=1e-6)
    left = xy + 10 * np.array([-np.sin(yaw), np.cos(yaw)])
    np.testing.assert_allclose(policy_input(obs, xy, left)[-2:], [0, 6], atol=1e-6)  # capped at 6 m
    obs[1:5] = [0, 1, 0, 0]  # turned over about x
    assert upright(obs) == pytest.approx(-1.0)


def test_antmaze_layout() -> None:
    env = make_env(get_task("antmaze"))
    obs, _ = env.reset(seed=2)
    inner = env.unwrapped
    qpos = inner.ant_env.data.qpos
    np.testing.assert_allclose(obs[:27], np.concatenate([qpos[2:], inner.ant_env.data.qvel]), atol=1e-6)
    np.testing.assert_allclose(obs[27:29], inner.goal, atol=1e-6)  # desired_goal
    np.testing.assert_allclose(obs[29:31], qpos[:2], atol=1e-6)  # achieved_goal
    env.close()


def test_antmaze_noisy_adds_seeded_gaussian_noise_to_actions() -> None:
    spec = get_task("antmaze-noisy")
    assert spec.action_noise == 0.5 and spec.dataset_id == get_task("antmaze").dataset_id

    def applied(seed: int) -> np.ndarray:
        env = make_env(spec)
        env.reset(seed=seed)
        ctrl = []
        for _ in range(200):
            env.step(np.zeros(8, np.float32))
            ctrl.append(env.unwrapped.ant_env.data.ctrl.copy())
        env.close()
        return np.array(ctrl)

    a, b, c = applied(0), applied(0), applied(1)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.std(a) == pytest.approx(0.5, abs=0.05) and np.all(np.abs(a) <= 1)


def test_recipe_action_noise_overrides_the_task(tmp_path: Path) -> None:
    recipe = recipes.load(ROOT / "recipes" / "antmaze-noisy.yaml", ["action_noise=0.2"])
    assert task_of(recipe).action_noise == 0.2
    assert task_of(recipes.load(ROOT / "recipes" / "antmaze-noisy.yaml")).action_noise == 0.5
    assert task_of(recipes.load(ROOT / "recipes" / "antmaze.yaml")).action_noise == 0.0


def test_shipped_ant_expert_reaches_goals_in_the_umaze() -> None:
    """Drive the expert: success (within 0.45 of the goal at step 700) is read from the env."""
    folder = policy_dir(ROOT / "datasets", "antmaze")
    assert is_trained(folder, ANTMAZE.training)
    env = make_env(get_task("antmaze"))
    expert = AntMazeExpert(env, np.random.default_rng(0),
                           load_expert_policy(ANTMAZE.training, ANTMAZE.make_env, folder))
    successes = 0
    for seed in range(5):
        obs, _ = env.reset(seed=100 + seed)
        expert.reset()
        ep = run_episode(env, obs, expert.act)
        assert ep.truncated and not ep.terminated
        assert ep.info["is_success"] == (np.linalg.norm(ep.obs[29:31] - ep.obs[27:29]) <= 0.45)
        successes += ep.info["is_success"]
    env.close()
    assert successes >= 3  # the expert succeeds in 63% of `difo collect`'s episodes (docs/benchmarks.md)
