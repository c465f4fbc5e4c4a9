"""Scripted Franka Kitchen microwave expert: end-effector IK, grasp the handle bar, pull it open.

The Franka is commanded by joint velocities (the env turns an action a ∈ [−1, 1]⁹ into the
position target q_obs + 2a·dt, dt = 0.08 s), so each step solves damped-least-squares IK on a
scratch ``MjData`` for a gripper pose a few centimetres along the planned path and sends the
joint change as a velocity. The handle is a vertical bar standing 6 cm off the door's front
face. The gripper faces the door with its fingers open on either side of the bar, moves in until
the bar sits between the pads, closes, and then follows the hinge arc (the bar's position at a
door angle a little more open than now) until the door is past the goal, where it holds. Only the
flat 59-d state is read (robot joints 0:9, the microwave hinge 31) plus the env's kinematic model.

Three facts of this model shape the controller (measured, see tests/test_microwave.py):
- the arm's position servos (kp, damping b, no armature) close only 1 − exp(−dt·kp/b) of a
  target gap per step and sag under gravity by τ/kp, so commands are scaled by the first and
  offset by the second (a plain proportional command stalls 3 cm short of the handle);
- from the env's fixed start posture the handle is only reachable with the shoulder (joint 2)
  at its bound, so the IK has no null-space posture term (one stalled it 3 cm short too);
- the arm cannot follow the door's full rotation along the arc, so while pulling the gripper's
  yaw is left free (the bar is a vertical cylinder; it turns between the pads). With a yaw
  weight of 0.1 the door got to −0.54 rad, with none to −1.17.
"""

from __future__ import annotations

from enum import Enum
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from difo_cli.envs.experts.kinematics import rotation_error

N_ARM = 7
MICROWAVE_OBS = 31  # 59-d observation: robot qpos 9, qvel 9, then object qpos from qpos[9]
MICROWAVE_QPOS = 22
OPEN_ANGLE = -0.45  # the env's completion: hinge within 0.3 of the goal angle −0.75
HOLD_ANGLE = -0.9  # where the expert stops pulling and holds the door
# Where the bar's centre sits in the end-effector site frame when grasped: midway between the
# pads (which span z −0.01…0.05 along the approach axis), well short of the fingertips.
GRASP_OFFSET = np.array([0.0, 0.0, 0.01])
STANDOFF = 0.06  # the approach ends this far in front of the bar: the last move is straight in
APPROACH_STEP, PULL_STEP = 0.05, 0.03  # largest planned gripper move per env step (m); faster
# pulls outrun the bar, which is held by friction only, and slide off it
PULL_LEAD = 0.25  # the pull target is the bar at a door angle this much more open (rad)
CLOSE_STEPS = 3  # the fingers (damping 100, kp 500) take about two steps to close on the bar
IK_ITERS, IK_DAMPING, IK_MAX_ERROR = 20, 1e-2, 0.05


class Phase(Enum):
    APPROACH = "approach"  # to a few cm in front of the bar, fingers open
    INSERT = "insert"  # forward until the bar is between the finger pads
    CLOSE = "close"  # close the fingers around the bar
    PULL = "pull"  # follow the hinge arc, then hold the door open


class MicrowaveExpert:
    """Acts on the flat 59-d kitchen state (the ``microwave`` task's observation).

    Args:
        env: the task env; only its MuJoCo model and the robot's servo constants are read, and
            kinematics run on a private ``MjData``.
        rng: draws the action noise.
        action_noise: std of Gaussian noise added to every action before clipping: the paper
            adds a little to its experts' actions for diverse demos (appendix, expert data).
            Measured over 40 episodes: 40/40 successes at 0.1 and 0.15, 29/40 at 0.2.
    """

    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator, action_noise: float = 0.1) -> None:
        self.model = env.unwrapped.model  # type: ignore[attr-defined]
        self.data = mujoco.MjData(self.model)
        self.rng, self.action_noise = rng, action_noise
        # The kitchen's action Box is float64; demos are stored in the space's own dtype.
        self.action_dtype = env.action_space.dtype
        robot = env.unwrapped.robot_env  # type: ignore[attr-defined]
        self.rad_per_action = float(robot.act_rng[0] * robot.dt)  # target shift per action unit
        self.kp = self.model.actuator_gainprm[:N_ARM, 0].copy()
        self.servo_gain = 1.0 / (1.0 - np.exp(-robot.dt * self.kp / self.model.dof_damping[:N_ARM]))
        self.site = self.model.site("end_effector").id
        self.handle = self.model.site("microhandle_site").id
        self.door_body = int(self.model.joint("microwave").bodyid[0])
        # Inside both the MJCF joint ranges and the env's own clipping bounds.
        bounds = robot.robot_pos_bound[:N_ARM]
        self.q_low = np.maximum(self.model.jnt_range[:N_ARM, 0], bounds[:, 0]) + 0.02
        self.q_high = np.minimum(self.model.jnt_range[:N_ARM, 1], bounds[:, 1]) - 0.02
        self.reset()

    def reset(self) -> None:
        self.phase = Phase.APPROACH
        self._phase_steps = 0

    # --- kinematics on the scratch data -------------------------------------------------------
    def _forward(self, q_arm: np.ndarray, fingers: np.ndarray, door: float) -> None:
        self.data.qpos[:] = self.model.qpos0
        self.data.qpos[:N_ARM] = q_arm
        self.data.qpos[N_ARM:N_ARM + 2] = fingers
        self.data.qpos[MICROWAVE_QPOS] = door
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def _grasp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        rot = self.data.site_xmat[self.site].reshape(3, 3).copy()
        return self.data.site_xpos[self.site] + rot @ GRASP_OFFSET, rot

    def _bar_pose(self, door: float) -> tuple[np.ndarray, np.ndarray]:
        """The grasp target at door angle ``door``: the bar's centre, and site axes with the
        approach axis into the door and the finger-closing axis along it."""
        self.data.qpos[MICROWAVE_QPOS] = door
        mujoco.mj_kinematics(self.model, self.data)
        door_rot = self.data.xmat[self.door_body].reshape(3, 3)
        along, into = door_rot[:, 0], door_rot[:, 1]
        return self.data.site_xpos[self.handle].copy(), np.column_stack([np.cross(along, into), along, into])

    def _ik(self, q_arm: np.ndarray, fingers: np.ndarray, pos: np.ndarray, rot: np.ndarray,
            yaw_weight: float) -> np.ndarray:
        """Damped least squares on the grasp point and the site orientation, at most 5 cm of
        position error per iteration (the linearisation is poor further out); ``yaw_weight``
        scales the rotation error about the vertical."""
        weights = np.array([1.0, 1.0, 1.0, 1.0, 1.0, yaw_weight])
        q = q_arm.copy()
        jac_p = np.zeros((3, self.model.nv))
        jac_r = np.zeros((3, self.model.nv))
        for _ in range(IK_ITERS):
            self._forward(q, fingers, 0.0)
            p, r = self._grasp_pose()
            err_p = pos - p
            dist = np.linalg.norm(err_p)
            if dist > IK_MAX_ERROR:
                err_p *= IK_MAX_ERROR / dist
            err = weights * np.concatenate([err_p, rotation_error(rot, r)])
            mujoco.mj_jac(self.model, self.data, jac_p, jac_r, p, self.model.site_bodyid[self.site])
            jac = weights[:, None] * np.vstack([jac_p[:, :N_ARM], jac_r[:, :N_ARM]])
            step = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING * np.eye(6), err)
            q = np.clip(q + step, self.q_low, self.q_high)
        return q

    def _velocity_command(self, q_arm: np.ndarray, fingers: np.ndarray, q_des: np.ndarray) -> np.ndarray:
        """Arm actions that bring the servos to ``q_des`` in one step and hold them against
        gravity; the motion is scaled, not clipped, so the joints keep their direction."""
        self._forward(q_arm, fingers, 0.0)
        gravity = np.zeros(self.model.nv)
        mujoco.mj_rne(self.model, self.data, 0, gravity)  # qvel is 0: gravity torques only
        hold = gravity[:N_ARM] / self.kp / self.rad_per_action
        move = self.servo_gain * (q_des - q_arm) / self.rad_per_action
        room = np.maximum(np.where(move > 0, 1.0 - hold, 1.0 + hold), 0.0)  # left after the hold
        move *= min(1.0, float(np.min(room / np.maximum(np.abs(move), 1e-9))))
        return move + hold

    # --- policy -------------------------------------------------------------------------------
    def act(self, obs: np.ndarray) -> np.ndarray:
        """One action (9,) in [−1, 1] for the flat state ``obs`` (59,)."""
        q_arm = np.asarray(obs[:N_ARM], float)
        fingers = np.asarray(obs[N_ARM:N_ARM + 2], float)
        door = float(obs[MICROWAVE_OBS])
        self._forward(q_arm, fingers, door)
        grasp, grasp_rot = self._grasp_pose()
        bar, bar_rot = self._bar_pose(door)
        self._phase_steps += 1

        # Square to the door while reaching, loosely: the reach is at the edge of the workspace.
        grip, yaw_weight, limit = 1.0, 0.3, APPROACH_STEP
        target, rot = bar, bar_rot
        if self.phase is Phase.APPROACH:
            front = bar - STANDOFF * bar_rot[:, 2]
            if np.linalg.norm(front - grasp) < 0.015 and np.linalg.norm(
                    rotation_error(rot, grasp_rot)) < 0.08:
                self._enter(Phase.INSERT)
            else:
                target = front
        if self.phase is Phase.INSERT and np.linalg.norm(bar - grasp) < 0.012:
            self._enter(Phase.CLOSE)
        if self.phase is Phase.CLOSE:
            target, grip = bar, -1.0
            if self._phase_steps >= CLOSE_STEPS:
                self._enter(Phase.PULL)
        if self.phase is Phase.PULL:
            grip, yaw_weight, limit = -1.0, 0.0, PULL_STEP
            target, rot = self._bar_pose(max(door - PULL_LEAD, HOLD_ANGLE))

        step = target - grasp
        dist = np.linalg.norm(step)
        if dist > limit:
            step *= limit / dist
        q_des = self._ik(q_arm, fingers, grasp + step, rot, yaw_weight)
        action = np.concatenate([self._velocity_command(q_arm, fingers, q_des), [grip, grip]])
        action += self.action_noise * self.rng.standard_normal(action.shape)
        return np.clip(action, -1.0, 1.0).astype(self.action_dtype)

    def _enter(self, phase: Phase) -> None:
        self.phase, self._phase_steps = phase, 0
