"""Meta-World's own scripted drawer-closing policy, driven by the env's hidden 39-d state.

``SawyerDrawerCloseV3Policy`` ships with metaworld; it closed the drawer in 20/20 episodes in
expert-sources.md §1 (first success at step 78). It reads the state that
:class:`~difo_cli.envs.drawer.DrawerCloseEnv` keeps beside its pixel observation; the demos
store the pixels only.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np


class DrawerExpert:
    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator) -> None:
        from metaworld.policies import SawyerDrawerCloseV3Policy

        del rng  # the policy is deterministic; the initial poses vary
        self.env = env
        self.policy = SawyerDrawerCloseV3Policy()

    def reset(self) -> None:
        """The policy has no memory."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        del obs  # pixels; the policy needs the state
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "Constant(s) may be too high": the env clips to [-1, 1]
            action = self.policy.get_action(self.env.get_wrapper_attr("state"))
        return np.clip(action, -1.0, 1.0).astype(np.float32)
