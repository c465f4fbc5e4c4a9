"""Kinematics shared by the scripted arm controllers (door, microwave)."""

from __future__ import annotations

import mujoco
import numpy as np


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Axis-angle vector ω (world frame, rad) with exp([ω]) · current = target; (3, 3) → (3,)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (target @ current.T).reshape(-1))
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel
