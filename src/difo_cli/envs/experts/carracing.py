"""CarRacing expert: a privileged path follower with a curvature-based speed profile.

Why: demonstrations are kept only when the return is >= 900, and the return is 1000 - 0.1 * frames
for a full lap within the 1000-frame limit, so the expert must visit every tile *and* average
~60 units/s. A pixel-free, scripted driver that reads the simulator state (``env.unwrapped``)
does this reliably.

Algorithm (once per agent step; the env repeats each action for 2 frames):

* ``reset`` turns the track polyline into a speed profile: curvature from the heading change over
  a window of ``2 * CURV_WINDOW + 1`` segments, corner speed ``sqrt(A_LAT / curvature)``, then a
  backward pass (twice, since the lap wraps) that caps each point by what braking at ``A_BRAKE``
  can reach before the next one, so the car slows *before* a sharp curve, not in it.
* Steering: pure pursuit toward the polyline point ``LOOKAHEAD_BASE + LOOKAHEAD_PER_SPEED * speed``
  units ahead of the nearest one, ``-STEER_GAIN * heading error`` plus yaw-rate damping (without
  it the lagging steering motor makes the car weave and spin).
* Speed: gas below the profile speed, reduced with steering (rear-wheel drive plus full gas in a
  hard turn spins the car), brake ``BRAKE`` when more than ``BRAKE_MARGIN`` above it (1.0 locks
  the wheels and slides).

Measured (benchmarks/carracing_expert.py: ``gym.make("CarRacing-v3")``, frame skip 2, render_mode
None, env seeds 0-19): 20/20 episodes with return >= 900, mean return 924.1 (907.6-937.9),
311-462 agent steps, 4-8 s per episode on a shared 2-core CPU (state-pixel rendering dominates).
Headless (rendering stubbed out, same physics) on seeds 0-299: 300/300 kept, mean 924.9; the
closest calls are the longest tracks (360-366 tiles: ~902 at 485-488 steps), which need the speed.
A_LAT = 155 also kept 300/300 (160 with the earlier, weaker damping and gas cut kept 58%), so 140
leaves a margin.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

A_LAT = 140.0  # lateral acceleration the corner speeds assume (units/s^2)
A_BRAKE = 75.0  # deceleration the braking pass assumes (units/s^2)
V_MAX = 120.0  # above the car's top speed (~100), so straights are full gas
CURV_WINDOW = 3  # segments either side when measuring curvature: the driven line is smoother
LOOKAHEAD_BASE = 14.0  # units; track half-width is 6.7, hairpin radius ~11
LOOKAHEAD_PER_SPEED = 0.15  # seconds: look further ahead when fast
STEER_GAIN = 2.0  # full lock at a 0.5 rad heading error
YAW_DAMPING = 0.3  # steer against the hull's angular velocity (rad/s)
GAS_STEER_CUT = 0.8  # gas = 1 - GAS_STEER_CUT * |steer|
BRAKE = 0.6
BRAKE_MARGIN = 3.0  # units/s above the profile before braking
SEARCH_BACK = 5  # nearest-point search window around the last index: never jumps across the track
SEARCH_AHEAD = 40


def _wrap(angle: Any) -> Any:
    """Angle(s) into [-pi, pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


class CarRacingExpert:
    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator) -> None:
        del rng  # deterministic: the tracks vary with the env seed
        self.env = env
        self.points = np.zeros((0, 2))
        self.seg_len = np.zeros(0)
        self.speed_profile = np.zeros(0)
        self.index = 0

    def reset(self) -> None:
        track = self.env.unwrapped.track  # type: ignore[attr-defined]
        self.points = np.array([(x, y) for _, _, x, y in track], dtype=np.float64)
        seg = np.roll(self.points, -1, axis=0) - self.points
        self.seg_len = np.linalg.norm(seg, axis=1)
        heading = np.arctan2(seg[:, 1], seg[:, 0])
        turn = _wrap(np.roll(heading, -1) - heading)
        offsets = range(-CURV_WINDOW, CURV_WINDOW + 1)
        window_turn = np.abs(sum(np.roll(turn, -k) for k in offsets))
        window_len = sum(np.roll(self.seg_len, -k) for k in offsets)
        curvature = np.maximum(window_turn / window_len, 1e-9)
        speed = np.minimum(np.sqrt(A_LAT / curvature), V_MAX)
        n = len(speed)
        for _ in range(2):
            for i in range(n - 1, -1, -1):
                reachable = math.sqrt(speed[(i + 1) % n] ** 2 + 2 * A_BRAKE * self.seg_len[i])
                speed[i] = min(speed[i], reachable)
        self.speed_profile = speed
        self.index = 0

    def _nearest(self, pos: np.ndarray) -> int:
        idx = (self.index + np.arange(-SEARCH_BACK, SEARCH_AHEAD)) % len(self.points)
        self.index = int(idx[int(np.argmin(np.linalg.norm(self.points[idx] - pos, axis=1)))])
        return self.index

    def act(self, obs: np.ndarray) -> np.ndarray:
        hull = self.env.unwrapped.car.hull  # type: ignore[attr-defined]
        pos = np.array(hull.position)
        speed = float(np.linalg.norm(np.array(hull.linearVelocity)))
        i = self._nearest(pos)
        j, dist = i, 0.0
        while dist < LOOKAHEAD_BASE + LOOKAHEAD_PER_SPEED * speed:
            dist += self.seg_len[j]
            j = (j + 1) % len(self.points)
        to_target = self.points[j] - pos
        # The hull's forward axis is its local +y, i.e. world angle hull.angle + pi/2.
        err = float(_wrap(math.atan2(to_target[1], to_target[0]) - (hull.angle + math.pi / 2)))
        # The env steers by -action[0]: a target to the left (err > 0) needs a negative action.
        steer = float(np.clip(-STEER_GAIN * err + YAW_DAMPING * hull.angularVelocity, -1.0, 1.0))
        gas, brake = 0.0, 0.0
        if speed < self.speed_profile[i]:
            gas = 1.0 - GAS_STEER_CUT * abs(steer)
        elif speed > self.speed_profile[i] + BRAKE_MARGIN:
            brake = BRAKE
        return np.array([steer, gas, brake], dtype=np.float32)
