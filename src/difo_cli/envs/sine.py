"""The paper's 1-D toy task (appendix, Sine): reach s' = f(s) from s in one step.

The appendix writes s' = sin(6πs) + s + noise, which leaves the state space [0, 1] and cannot be
reached with steps clipped to ±0.45. The authors' generator (official notes §4.4) uses
sin(6πs) + 4s min-max normalised to [0, 1]; we take that curve, so every expert pair is
reachable, and add the appendix's N(0, 0.05²) noise, clipped to the state space.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

NOISE_STD = 0.05
MAX_STEP = 0.45
_GRID = np.linspace(0.0, 1.0, 100_001)
_RAW = np.sin(6 * np.pi * _GRID) + 4 * _GRID
_LO, _HI = float(_RAW.min()), float(_RAW.max())


def expert_curve(s: np.ndarray) -> np.ndarray:
    """f(s): the noise-free expert next state, in [0, 1]."""
    return (np.sin(6 * np.pi * s) + 4 * s - _LO) / (_HI - _LO)


class SineEnv(gym.Env[np.ndarray, np.ndarray]):
    """One decision per episode: from s ~ U[0, 1] choose Δs; s' = clip(s + Δs, 0, 1).

    The reward −|s' − f(s)| is logged only (no method learns from it); it makes a run's
    return a direct measure of how close the policy is to the expert curve.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's API)

    def __init__(self, render_mode: str | None = None) -> None:
        self.observation_space = gym.spaces.Box(0.0, 1.0, (1,), np.float32)
        self.action_space = gym.spaces.Box(-MAX_STEP, MAX_STEP, (1,), np.float32)
        self.render_mode = render_mode
        self._s = np.zeros(1, np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._s = self.np_random.uniform(0.0, 1.0, size=1).astype(np.float32)
        return self._s.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        delta = np.clip(np.asarray(action, np.float32).reshape(1), -MAX_STEP, MAX_STEP)
        s = self._s
        s_next = np.clip(s + delta, 0.0, 1.0).astype(np.float32)
        reward = -float(np.abs(s_next - expert_curve(s))[0])
        self._s = s_next
        return s_next.copy(), reward, True, False, {}


def generate_expert_pairs(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The appendix data set: ``n`` pairs (s, s'), s uniform, s' = clip(f(s) + noise)."""
    s = rng.uniform(0.0, 1.0, size=(n, 1))
    s_next = np.clip(expert_curve(s) + rng.normal(0.0, NOISE_STD, size=(n, 1)), 0.0, 1.0)
    return s.astype(np.float32), s_next.astype(np.float32)
