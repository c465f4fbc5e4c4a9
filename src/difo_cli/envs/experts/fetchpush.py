"""Scripted FetchPush expert: get behind the block on the block→goal line, then push along it.

Re-implemented from the prototype described in expert-sources.md §3 ("FetchPush pusher"; 94/100
there). With b the block's xy, g the goal's xy and d = unit(g − b), the gripper aims for
"behind" = b − 0.045·d, with the fingers always commanded closed (FetchPush blocks them anyway).

* Approach: (a) rise straight up first if the gripper is less than 4 cm above the block's top
  and within 10 cm of it (the fingertips hang below the grip site; with less clearance they
  clipped the block); (b) move in xy to "behind" at block height + 8 cm; (c) descend to
  block-centre height, and push once within 2 cm of it.
* Push: xy = 10·(behind − gripper) + d·min(0.8, 8·|g − b|), the forward term scaled down
  linearly to half at 4 cm off the push line (down to zero there, pushes ran out of time more
  often: 95/100 against 99/100, noise-free, env seeds 0–99); z held at block height. Fall back
  to the approach when the gripper gets ahead of the block or more than 4 cm off the line (a
  tolerance that large keeps it from re-approaching too eagerly near the goal); stop once
  |g − b| < 1.5 cm.

Actions move the gripper's mocap target by 0.05·a metres, so a gain of 10 closes half of a
position error per step. Optional Gaussian action noise adds the diversity the paper's demos have
(appendix, "Expert observations"); the position gains correct it. Measured with the default
noise 0.05 through ``difo collect``: 200/202 (seed 0) and 200/200 (seed 1000).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

# Indices into the flat 31-d state: observation (25) then desired_goal (3) then achieved_goal (3).
GRIP = slice(0, 3)
BLOCK = slice(3, 6)
GOAL = slice(25, 28)

BLOCK_HALF_SIZE = 0.025  # the block is a 5 cm cube
BEHIND = 0.045  # how far behind the block's centre the gripper pushes from
HOVER = 0.08  # approach height above the block's centre
LIFT_RADIUS = 0.10  # near the block a low gripper lifts before moving sideways
CLEARANCE = 0.04  # above the block's top: the fingertips hang this far below the grip site
MAX_OFF_LINE = 0.04  # lateral drift that sends the pusher back to the approach
DONE_RADIUS = 0.015  # stop pushing once the block is this close to the goal
GAIN = 10.0


class FetchPushExpert:
    """Acts on the flat 31-d FetchPush state; the two phases are its only memory."""

    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator, action_noise: float = 0.05) -> None:
        del env  # everything the pusher needs is in the observation
        self.rng = rng
        self.action_noise = action_noise
        self.pushing = False

    def reset(self) -> None:
        self.pushing = False

    def act(self, obs: np.ndarray) -> np.ndarray:
        grip, block, goal = obs[GRIP], obs[BLOCK], obs[GOAL]
        to_goal = goal[:2] - block[:2]
        dist = float(np.linalg.norm(to_goal))
        direction = to_goal / max(dist, 1e-6)
        behind = block[:2] - BEHIND * direction
        # The gripper's position relative to the block, along and across the push line.
        rel = grip[:2] - block[:2]
        along = float(rel @ direction)
        across = float(abs(rel[0] * direction[1] - rel[1] * direction[0]))
        if self.pushing and (along > -BLOCK_HALF_SIZE or across > MAX_OFF_LINE):
            self.pushing = False  # ahead of the block or off the line: go round again
        move = np.zeros(3)
        if dist < DONE_RADIUS:
            move[2] = GAIN * (block[2] - grip[2])  # there: hold still at block height
        elif self.pushing:
            # Half speed at the fall-back limit: slower pushes let the P term re-centre the gripper.
            forward = min(0.8, 8.0 * dist) * (1.0 - across / (2 * MAX_OFF_LINE))
            move[:2] = GAIN * (behind - grip[:2]) + forward * direction
            move[2] = GAIN * (block[2] - grip[2])
        else:
            move = self._approach(grip, block, behind)
        action = np.append(move, -1.0)  # fingers closed
        action[:3] += self.action_noise * self.rng.standard_normal(3)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def _approach(self, grip: np.ndarray, block: np.ndarray, behind: np.ndarray) -> np.ndarray:
        """Position error × gain towards the approach's current waypoint; may start the push."""
        off_behind = float(np.linalg.norm(grip[:2] - behind))
        near_block = float(np.linalg.norm(grip[:2] - block[:2])) < LIFT_RADIUS
        low = grip[2] < block[2] + BLOCK_HALF_SIZE + CLEARANCE
        if off_behind > 0.01 and low and near_block:
            target = np.array([grip[0], grip[1], block[2] + HOVER])  # (a) lift clear first
        elif off_behind > 0.01:
            target = np.array([behind[0], behind[1], block[2] + HOVER])  # (b) over "behind"
        else:
            target = np.array([behind[0], behind[1], block[2]])  # (c) down behind the block
            if abs(grip[2] - block[2]) < 0.02:
                self.pushing = True
        return GAIN * (target - grip)
