"""AdroitDoor: the paper's 39-d state and 200-step horizon, success read from the hinge angle with
the paper's 0.5 rad threshold (not the env's 1.35) at every step, not sticky; the scripted
expert unlatches and opens the door, DIFO trains on it, and the shipped demos are what
`difo collect door` makes."""

import mujoco
import numpy as np
import pytest
from conftest import ROOT, run_episode

from difo_cli import data
from difo_cli.envs.experts.door import HINGE_OBS, HINGE_QPOS, LATCH_OBS, LATCH_QPOS, UNLATCHED, DoorExpert
from difo_cli.envs.registry import get_task, make_env

SPEC = get_task("door")
PAPER_THRESHOLD, STOCK_THRESHOLD = 0.5, 1.35


def test_layout_and_fixed_horizon() -> None:
    env = make_env(SPEC)
    obs, _ = env.reset(seed=3)
    inner = env.unwrapped
    d = inner.data
    assert obs.shape == (39,) and obs.dtype == np.float32
    assert env.spec is not None and env.spec.max_episode_steps == 200
    assert inner.model.jnt_qposadr[inner.model.joint("door_hinge").id] == HINGE_QPOS
    assert inner.model.jnt_qposadr[inner.model.joint("latch").id] == LATCH_QPOS
    np.testing.assert_allclose(obs[0:27], d.qpos[1:28], atol=1e-6)  # arm (less ARTz) and hand
    assert obs[LATCH_OBS] == pytest.approx(d.qpos[LATCH_QPOS])
    assert obs[HINGE_OBS] == pytest.approx(d.qpos[HINGE_QPOS])
    palm, handle = d.site("S_grasp").xpos, d.site("S_handle").xpos
    np.testing.assert_allclose(obs[29:32], palm, atol=1e-6)
    np.testing.assert_allclose(obs[32:35], handle, atol=1e-6)
    np.testing.assert_allclose(obs[35:38], palm - handle, atol=1e-6)
    assert obs[38] == -1.0  # door-open flag (hinge > 1 rad)
    ep = run_episode(env, obs, lambda _: np.zeros(28, np.float32))
    assert ep.length == 200 and ep.truncated and not ep.terminated and ep.info["is_success"] is False
    env.close()


def test_success_is_the_hinge_at_half_a_radian_each_step() -> None:
    """Drive the expert: is_success follows hinge ≥ 0.5 rad at every step, while the env's own
    info['success'] (1.35 rad) is still off in between; shutting the door switches it off."""
    env = make_env(SPEC)
    expert = DoorExpert(env, np.random.default_rng(0), action_noise=0.0)
    obs, _ = env.reset(seed=0)
    expert.reset()
    hinges, flags, stock = [], [], []
    for _ in range(200):
        obs, _, _, _, info = env.step(expert.act(obs))
        hinges.append(float(obs[HINGE_OBS]))
        flags.append(info["is_success"])
        stock.append(bool(info["success"]))
    assert flags == [h >= PAPER_THRESHOLD for h in hinges] and any(flags)
    assert stock == [h >= STOCK_THRESHOLD for h in hinges]
    assert any(f and not s for f, s in zip(flags, stock, strict=True))  # 0.5 ≤ hinge < 1.35
    inner = env.unwrapped
    inner.data.qpos[HINGE_QPOS] = 0.0  # slam the door shut
    inner.data.qvel[:] = 0.0
    mujoco.mj_forward(inner.model, inner.data)
    obs, _, _, _, info = env.step(np.zeros(28, np.float32))
    assert obs[HINGE_OBS] < PAPER_THRESHOLD and info["is_success"] is False  # read now, not sticky
    env.close()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_expert_unlatches_and_opens_the_door(seed: int) -> None:
    env = make_env(SPEC)
    expert = DoorExpert(env, np.random.default_rng(seed))  # with its default action noise
    obs, _ = env.reset(seed=seed)
    expert.reset()
    latches, done = [], False
    while not done:
        obs, _, term, trunc, info = env.step(expert.act(obs))
        latches.append(float(obs[LATCH_OBS]))
        done = term or trunc
    assert max(latches) >= UNLATCHED
    assert info["is_success"] is True and obs[HINGE_OBS] >= PAPER_THRESHOLD  # at step 200
    env.close()


def test_shipped_demos_reach_the_goal() -> None:
    """Beyond test_envs.py's checks of every shipped dataset:
    the door ends open past the paper's threshold, with the latch turned."""
    demos = data.load_demos(SPEC.dataset_id, ROOT / "datasets", SPEC.flatten, hint=SPEC.collect_command)
    for traj in demos.trajectories:
        assert traj.obs[-1, HINGE_OBS] >= PAPER_THRESHOLD and traj.obs[:, LATCH_OBS].max() >= UNLATCHED
