"""Scripted Adroit door expert: reach over the lever, grasp it, turn it down, pull the door open.

The door (AdroitHandDoor-v1) is held shut by a bolt on the latch: measured with the hand away, a
hinge torque opens the door only once the latch is turned past about 1.2 rad (1.15 → 0.12 rad of
door, 1.2 → 0.84, 1.25 → 1.49). The latch lever points toward the hand, 15 cm off the latch
axis (world y), so turning it moves its end down and in along an arc. The controller therefore
works in the latch body's frame: the grasp point is a fixed point on the lever in that frame and
the hand's target pose is that point (with the hand's rest orientation carried along) at a latch
or door angle a little ahead of the current one, so the palm moves on the arc around the latch
axis and then along the door's swing around its hinge. Phases: reach above the lever with the
fingers hooked, descend onto it, close the fingers, turn the latch to 1.2 rad, pull the door
open (toward 1.57 rad). A grasp that slips (5 cm off the lever) or stalls (no progress for 12
steps) is retried from the reach; once the door is past 1.0 rad and the arm is at the edge of
its workspace the hand just keeps still.

Each step solves damped-least-squares IK on a scratch ``MjData`` over the six arm and wrist
joints for the ``S_grasp`` site; only the 39-d observation is read (plus the env's model, for
the kinematics and the door's randomised position). ARTz is not in the observation; it is read
off the palm position, since it slides the whole arm along world y. Two facts of the actuators
shape the commands:
- the position servos settle at q = ctrl·gainprm₀/(−biasprm₁): 2.5 × ctrl on the arm (gain 500,
  bias −200), 1:1 on the wrist and fingers, so ctrl = q·(−biasprm₁/gainprm₀);
- without gravity compensation the arm sags 15 cm below its target, so each command adds the
  gravity torque at the target pose (``mj_rne``) over the actuator gain; and the servos close
  only about a tenth of a gap per env step, so commands lead the joints by 5 × the gap.

Measured through the ``door`` task's env (episodes reset with seeds 0…99, 200 steps, one expert
and rng seeded 0, as ``difo collect`` runs it; gymnasium-robotics 1.4.2, MuJoCo 3.3.0):
- no action noise: 100/100 reach hinge ≥ 0.5 rad (the paper's success) and 100/100 still hold
  it at step 200; the stock 1.35 rad is reached at some step in 38/100 and held at step 200 in
  8/100 (the arm's reach ends near there: ARRy is at its −0.75 rad limit);
- σ = 0.05 (the default, for diverse demos): 96/100 at some step, 95/100 at step 200; 1.35 rad:
  17/100 at some step, 1/100 at step 200. ``difo collect door`` measured 50/52. Of the five
  misses, four turn the latch to 1.6–1.8 rad but lose the lever before the door moves past
  0.21 rad and end still re-grasping; one opens to 0.93 rad, loses the lever and the door swings
  back to 0.31;
- the door first passes 0.5 rad at step 93–97 (median); with more noise (seeds 0…59, one rng
  per episode, last step) σ = 0.1 gives 55/60 and σ = 0.2 16/60.
"""

from __future__ import annotations

from enum import Enum
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from difo_cli.envs.experts.kinematics import rotation_error

N_POSE = 6  # ARTz, ARRx, ARRy, ARRz, WRJ1, WRJ0: the joints the IK moves (qpos 0…5)
N_HAND = 22  # finger and thumb joints, qpos 6…27
LATCH_OBS, HINGE_OBS, PALM_OBS = 27, 28, slice(29, 32)  # in the 39-d observation (qpos[1:28] first)
HINGE_QPOS, LATCH_QPOS = 28, 29
UNLATCHED = 1.2  # latch angle from which the bolt clears the frame (measured, see above)
LATCH_HOLD = 1.7  # latch target while pulling (range 0…1.8): keeps the lever pressed down
HINGE_GOAL = 1.57  # the hinge's upper limit
OPEN_ENOUGH = 1.0  # past this door angle a lost grasp is not retried
GRASP_LEVER = np.array([0.12, -0.17, 0.0])  # latch frame: on the lever (y −0.15), 2 cm short of it
ABOVE = np.array([0.0, 0.0, 0.07])  # latch frame: the reach ends this far above the grasp point
REACH_STEP = 0.08  # largest planned move of the grasp site per env step (m)
TURN_LEAD, PULL_LEAD = 0.3, 0.3  # targets lead the latch / door angle by this much (rad)
CLOSE_STEPS = 5
REGRASP_DIST, STALL_STEPS = 0.05, 12
SERVO_LEAD = 5.0
ROT_WEIGHT = 0.3  # orientation vs position in the IK (rad vs m); 0 while pulling: the hand
# cannot follow the door's yaw, and with any weight the door stalls lower (0.03: 1.14 rad mean)
IK_ITERS, IK_DAMPING = 15, 1e-3


def _hand(j2: float, j1: float, j0: float, thumb: tuple[float, float, float, float, float]) -> np.ndarray:
    """Finger joint targets (22,): the same flexion (J2, J1, J0) on all four fingers, no
    spread, and the five thumb joints THJ4…THJ0."""
    fingers = np.zeros(N_HAND)
    for j2_index in (1, 5, 9, 14):  # FFJ2, MFJ2, RFJ2, LFJ2 (hand index = qpos index − 6)
        fingers[j2_index:j2_index + 3] = (j2, j1, j0)
    fingers[17:22] = thumb
    return fingers


GRIP = _hand(1.4, 1.4, 1.0, (0.0, 1.0, 0.0, 0.0, -0.5))  # wrapped round the lever
HOOK = _hand(0.0, 1.0, 1.0, (0.0, 0.0, 0.0, 0.0, 0.0))  # fingertips curled: they clear the door


class Phase(Enum):
    REACH = "reach"  # above the grasp point, fingers hooked
    DESCEND = "descend"  # onto the lever
    CLOSE = "close"  # wrap the fingers round it
    TURN = "turn"  # press the lever down along its arc until the latch is open
    PULL = "pull"  # swing the door open along its arc
    HOLD = "hold"  # the door is wide open and the arm at its reach: keep still


class DoorExpert:
    """Acts on the 39-d door state (the ``door`` task's observation).

    Args:
        env: the task env; only its MuJoCo model is read, and kinematics run on a private
            ``MjData`` (the model holds the door's position, randomised at each reset).
        rng: draws the action noise.
        action_noise: std of Gaussian noise added to every action before clipping, for diverse
            demos (measured success in the module docstring).
    """

    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator, action_noise: float = 0.05) -> None:
        self.model = env.unwrapped.model  # type: ignore[attr-defined]
        self.data = mujoco.MjData(self.model)
        self.rng, self.action_noise = rng, action_noise
        self.action_dtype = env.action_space.dtype
        m = self.model
        self.ctrl_per_q = -m.actuator_biasprm[:, 1] / m.actuator_gainprm[:, 0]  # 0.4 arm, 1 others
        self.act_mean = m.actuator_ctrlrange.mean(axis=1)
        self.act_rng = 0.5 * (m.actuator_ctrlrange[:, 1] - m.actuator_ctrlrange[:, 0])
        self.site = m.site("S_grasp").id
        self.latch_body = m.body("latch").id
        self.q_low = m.jnt_range[:N_POSE, 0] + 0.01
        self.q_high = m.jnt_range[:N_POSE, 1] - 0.01
        # The grasp orientation: the hand's own at rest (palm down, fingers toward the door).
        self._forward(self.model.qpos0.copy())
        self.rest_rot = self.data.site_xmat[self.site].reshape(3, 3).copy()
        self.phase, self._phase_steps = Phase.REACH, 0
        self._best: float = -np.inf  # progress (latch or door angle) in this phase, for stalls
        self._since_best = 0
        self._hold: np.ndarray | None = None
        self.reset()

    def reset(self) -> None:
        self._enter(Phase.REACH)
        self.regrasps = 0
        self._hold = None

    def _forward(self, qpos: np.ndarray) -> None:
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def _qpos_from_obs(self, obs: np.ndarray) -> np.ndarray:
        """The full qpos (30,) behind an observation; leaves the scratch data at it."""
        q = np.zeros(self.model.nq)
        q[1:28] = obs[:27]
        q[LATCH_QPOS], q[HINGE_QPOS] = obs[LATCH_OBS], obs[HINGE_OBS]
        self._forward(q)  # ARTz slides the whole arm along world y: read it off the palm
        q[0] = float(obs[PALM_OBS][1] - self.data.site_xpos[self.site][1])
        self._forward(q)
        return q

    def _latch_frame(self, qpos: np.ndarray, hinge: float, latch: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of the latch body at the given door and latch angles."""
        q = qpos.copy()
        q[HINGE_QPOS], q[LATCH_QPOS] = hinge, latch
        self._forward(q)
        return self.data.xpos[self.latch_body].copy(), self.data.xmat[self.latch_body].reshape(3, 3).copy()

    def _ik(self, qpos: np.ndarray, pos: np.ndarray, rot: np.ndarray, rot_weight: float) -> np.ndarray:
        """Arm and wrist joints (6,) that put the grasp site at ``pos`` with orientation ``rot``."""
        q = qpos.copy()
        jp = np.zeros((3, self.model.nv))
        jr = np.zeros((3, self.model.nv))
        for _ in range(IK_ITERS):
            self._forward(q)
            p = self.data.site_xpos[self.site]
            r = self.data.site_xmat[self.site].reshape(3, 3)
            err = np.concatenate([pos - p, rot_weight * rotation_error(rot, r)])
            mujoco.mj_jacSite(self.model, self.data, jp, jr, self.site)
            jac = np.vstack([jp[:, :N_POSE], rot_weight * jr[:, :N_POSE]])
            step = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING * np.eye(6), err)
            q[:N_POSE] = np.clip(q[:N_POSE] + step, self.q_low, self.q_high)
        return q[:N_POSE]

    def act(self, obs: np.ndarray) -> np.ndarray:
        """One action (28,) in [−1, 1] for the 39-d state ``obs``."""
        obs = np.asarray(obs, float)
        qpos = self._qpos_from_obs(obs)
        grasp = self.data.site_xpos[self.site].copy()
        latch, hinge = float(obs[LATCH_OBS]), float(obs[HINGE_OBS])
        self._phase_steps += 1
        fingers = HOOK
        lpos, lrot = self._latch_frame(qpos, hinge, latch)
        on_lever = lpos + lrot @ GRASP_LEVER
        lever_rot = lrot @ self.rest_rot  # the grasp orientation, carried along with the lever
        progress = latch if self.phase is Phase.TURN else hinge
        if self.phase in (Phase.TURN, Phase.PULL) and progress > self._best + 0.01:
            self._best, self._since_best = progress, 0
        self._since_best += 1
        lost = np.linalg.norm(on_lever - grasp) > REGRASP_DIST or self._since_best > STALL_STEPS
        if self.phase in (Phase.TURN, Phase.PULL) and lost:
            if hinge >= OPEN_ENOUGH:
                self._enter(Phase.HOLD)
            else:
                self.regrasps += 1
                self._enter(Phase.REACH)
        if self.phase is Phase.HOLD:
            self._hold = self._hold if self._hold is not None else qpos[:N_POSE].copy()
            q_des = np.concatenate([self._hold, GRIP])
            return self._action(qpos, q_des)
        target, rot, limit, rot_weight = on_lever + lrot @ ABOVE, lever_rot, REACH_STEP, ROT_WEIGHT
        if self.phase is Phase.REACH and np.linalg.norm(target - grasp) < 0.02:
            self._enter(Phase.DESCEND)
        if self.phase is Phase.DESCEND:
            target = on_lever
            if np.linalg.norm(target - grasp) < 0.015:
                self._enter(Phase.CLOSE)
        if self.phase is Phase.CLOSE:
            target, fingers = on_lever, GRIP
            if self._phase_steps >= CLOSE_STEPS:
                self._enter(Phase.TURN)
        if self.phase is Phase.TURN:
            fingers = GRIP
            p, r = self._latch_frame(qpos, hinge, min(latch + TURN_LEAD, LATCH_HOLD))
            target, rot = p + r @ GRASP_LEVER, r @ self.rest_rot
            if latch >= UNLATCHED:
                self._enter(Phase.PULL)
        if self.phase is Phase.PULL:
            fingers = GRIP
            p, r = self._latch_frame(qpos, min(hinge + PULL_LEAD, HINGE_GOAL), LATCH_HOLD)
            target, rot = p + r @ GRASP_LEVER, r @ self.rest_rot
            rot_weight = 0.0
        step = target - grasp
        dist = np.linalg.norm(step)
        if dist > limit:
            step *= limit / dist
        q_des = np.concatenate([self._ik(qpos, grasp + step, rot, rot_weight), fingers])
        return self._action(qpos, q_des)

    def _action(self, qpos: np.ndarray, q_des: np.ndarray) -> np.ndarray:
        ctrl = self._servo_ctrl(qpos, q_des)
        action = (ctrl - self.act_mean) / self.act_rng
        action += self.action_noise * self.rng.standard_normal(action.shape)
        return np.clip(action, -1.0, 1.0).astype(self.action_dtype)

    def _servo_ctrl(self, qpos: np.ndarray, q_des: np.ndarray) -> np.ndarray:
        """Actuator controls (28,) that drive the joints toward ``q_des`` and hold them against
        gravity there."""
        m = self.model
        q_act = qpos[:m.nu]
        q_cmd = q_act + SERVO_LEAD * (q_des - q_act)
        q = qpos.copy()
        q[:m.nu] = q_des
        self._forward(q)
        grav = np.zeros(m.nv)
        mujoco.mj_rne(m, self.data, 0, grav)
        return q_cmd * self.ctrl_per_q + grav[:m.nu] / m.actuator_gainprm[:, 0]

    def _enter(self, phase: Phase) -> None:
        self.phase, self._phase_steps = phase, 0
        self._best, self._since_best = -np.inf, 0
