"""OpenMicrowave: the paper's 59-d state and 60-step horizon, success is sticky and read from the
kitchen's task completions, the scripted expert opens the door, DIFO trains on it, and the
shipped demos are what `difo collect microwave` makes."""

import mujoco
import numpy as np
import pytest
from conftest import ROOT, run_episode

from difo_cli import data
from difo_cli.envs.experts.microwave import MICROWAVE_OBS, OPEN_ANGLE, MicrowaveExpert
from difo_cli.envs.registry import get_task, make_env

SPEC = get_task("microwave")


def completed(door: float) -> bool:
    """The env's completion test: hinge within 0.3 of the goal angle −0.75."""
    return abs(door - (-0.75)) < 0.3


def test_layout_and_fixed_horizon() -> None:
    env = make_env(SPEC)
    obs, _ = env.reset(seed=3)
    inner = env.unwrapped
    assert obs.shape == (59,) and obs.dtype == np.float32
    assert env.spec is not None and env.spec.max_episode_steps == 60
    np.testing.assert_allclose(obs[0:9], inner.data.qpos[:9], atol=2e-3)  # robot qpos, noise 1e-3
    np.testing.assert_allclose(obs[9:18], inner.data.qvel[:9], atol=2e-3)  # robot qvel
    np.testing.assert_allclose(obs[18:39], inner.data.qpos[9:], atol=1e-6)  # objects: no noise
    np.testing.assert_allclose(obs[39:59], inner.data.qvel[9:], atol=1e-6)
    assert inner.model.jnt_qposadr[inner.model.joint("microwave").id] == MICROWAVE_OBS - 9
    ep = run_episode(env, obs, lambda _: np.zeros(9))
    assert ep.length == 60 and ep.truncated and not ep.terminated and ep.info["is_success"] is False
    env.close()


def test_success_turns_on_when_the_hinge_passes_the_threshold_and_sticks() -> None:
    """Drive the expert: is_success switches on at the first step the door is open, the
    kitchen's own per-step flag fires only then (the task is removed), and closing the door
    again by hand does not switch it off."""
    env = make_env(SPEC)
    expert = MicrowaveExpert(env, np.random.default_rng(0), action_noise=0.0)
    obs, _ = env.reset(seed=0)
    expert.reset()
    doors, flags, raw = [], [], []
    for _ in range(50):
        obs, _, _, _, info = env.step(expert.act(obs))
        doors.append(float(obs[MICROWAVE_OBS]))
        flags.append(info["is_success"])
        raw.append("microwave" in info["step_task_completions"])
    first = next(i for i, d in enumerate(doors) if completed(d))
    assert doors[first] < OPEN_ANGLE < doors[first - 1]
    assert flags == [i >= first for i in range(len(flags))] and raw.count(True) == 1 and raw[first]
    inner = env.unwrapped
    inner.data.qpos[MICROWAVE_OBS - 9] = 0.0  # slam the door shut
    mujoco.mj_forward(inner.model, inner.data)
    obs, _, _, _, info = env.step(np.zeros(9))
    assert obs[MICROWAVE_OBS] > OPEN_ANGLE and info["is_success"] is True
    env.close()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_expert_opens_the_microwave(seed: int) -> None:
    env = make_env(SPEC)
    expert = MicrowaveExpert(env, np.random.default_rng(seed))  # with its default action noise
    obs, _ = env.reset(seed=seed)
    expert.reset()
    ep = run_episode(env, obs, expert.act)
    assert ep.info["is_success"] is True and completed(float(ep.obs[MICROWAVE_OBS]))
    env.close()


def test_shipped_demos_reach_the_goal() -> None:
    """Beyond test_envs.py's checks of every shipped dataset:
    the microwave is opened in every demo."""
    demos = data.load_demos(SPEC.dataset_id, ROOT / "datasets", SPEC.flatten, hint=SPEC.collect_command)
    for traj in demos.trajectories:
        assert any(completed(d) for d in traj.obs[:, MICROWAVE_OBS])
