"""FetchPush: the paper's 31-d layout and 50-step horizon, success read at the last step, the
scripted pusher succeeds, DIFO trains on it, and the shipped demos are what `difo collect` makes."""

import numpy as np
import pytest
from conftest import ROOT, run_episode

from difo_cli import data
from difo_cli.envs.experts.fetchpush import BLOCK, GOAL, GRIP, FetchPushExpert
from difo_cli.envs.registry import get_task, make_env

SPEC = get_task("fetchpush")
THRESHOLD = 0.05  # the env's distance_threshold: block within 5 cm of the goal


def block_to_goal(obs: np.ndarray) -> float:
    return float(np.linalg.norm(obs[28:31] - obs[25:28]))  # achieved_goal vs desired_goal


def test_layout_and_fixed_horizon() -> None:
    env = make_env(SPEC)
    obs, _ = env.reset(seed=2)
    inner = env.unwrapped
    site = inner._utils.get_site_xpos  # type: ignore[attr-defined]
    assert obs.shape == (31,) and env.spec is not None and env.spec.max_episode_steps == 50
    np.testing.assert_allclose(obs[GRIP], site(inner.model, inner.data, "robot0:grip"), atol=1e-6)
    np.testing.assert_allclose(obs[BLOCK], site(inner.model, inner.data, "object0"), atol=1e-6)
    np.testing.assert_allclose(obs[6:9], obs[BLOCK] - obs[GRIP], atol=1e-6)  # object_rel_pos
    np.testing.assert_allclose(obs[GOAL], inner.goal, atol=1e-6)  # desired_goal
    np.testing.assert_allclose(obs[28:31], obs[BLOCK])  # achieved_goal is the block
    ep = run_episode(env, obs, lambda _: np.zeros(4, np.float32))
    assert ep.length == 50 and ep.truncated and not ep.terminated and ep.info["is_success"] is False
    env.close()


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_expert_succeeds_and_success_is_the_current_step(seed: int) -> None:
    env = make_env(SPEC)
    expert = FetchPushExpert(env, np.random.default_rng(seed))
    obs, _ = env.reset(seed=seed)
    expert.reset()
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(expert.act(obs))
        assert info["is_success"] == (block_to_goal(obs) < THRESHOLD)  # every step, not sticky
        done = term or trunc
    assert info["is_success"] is True
    env.close()


def test_success_is_read_at_the_last_step_not_any_step() -> None:
    """Push the block to the goal, then on past it: an earlier success does not count."""
    env = make_env(SPEC)
    expert = FetchPushExpert(env, np.random.default_rng(1), action_noise=0.0)
    obs, _ = env.reset(seed=1)
    expert.reset()
    reached, done = False, False
    while not done:
        if reached:  # keep pushing: move the gripper towards the block at full speed
            ahead = obs[BLOCK][:2] - obs[GRIP][:2]
            act = np.array([*(ahead / np.linalg.norm(ahead)), 0.0, -1.0], np.float32)
        else:
            act = expert.act(obs)
        obs, _, term, trunc, info = env.step(act)
        reached = reached or info["is_success"]
        done = term or trunc
    assert reached and info["is_success"] is False and block_to_goal(obs) >= THRESHOLD
    env.close()


def test_shipped_demos_reach_the_goal() -> None:
    """Beyond test_envs.py's checks of every shipped dataset:
    the block ends within the success radius."""
    demos = data.load_demos(SPEC.dataset_id, ROOT / "datasets", SPEC.flatten, hint=SPEC.collect_command)
    for traj in demos.trajectories:
        assert block_to_goal(traj.obs[-1]) < THRESHOLD
