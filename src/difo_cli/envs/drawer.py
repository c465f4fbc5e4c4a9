"""Meta-World drawer-close-v3 as a pixel task (the paper's CloseDrawer, Fig. 3h).

The authors' code has no Meta-World env (official notes §4.1), so this is designed from the
paper: 64×64 RGB frames from a fixed camera and a new drawer position at every reset, drawn
from the env's own seeded generator. Meta-World starts the hand at one fixed pose, 5 cm above
the open drawer's handle; the paper says the robot's initial pose is randomized too, which
``hand_init_range`` does (a box of initial hand positions, drawn from the same generator).
Rendering is set up for speed: shadows, reflections and multisampling off, 151 against 11
frames/s with the defaults (expert-sources.md §1). The 39-d state stays available as
``state`` for the scripted expert; the agent and the demos see pixels only.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import RecordConstructorArgs

from difo_cli.envs.wrappers import goal_api_open, hide_compute_reward

# Its observations are renderings: headless EGL unless the user chose a backend (the CLI does
# the same for every command).
os.environ.setdefault("MUJOCO_GL", "egl")

CAMERA = "corner"  # sees the gripper and the drawer's front; MuJoCo renders it upside down


def fast_rendering(model: mujoco.MjModel) -> None:
    model.vis.quality.shadowsize = 0
    model.vis.quality.offsamples = 0
    model.mat_reflectance[:] = 0


class DrawerCloseEnv(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray], RecordConstructorArgs):
    """Observations are (size, size, 3) uint8 frames, a new array each call; ``render()``
    returns the same frame. Meta-World's ``compute_reward(action, obs)`` is hidden from outside
    (SB3 would take it for the goal env API); the env's own step still computes its reward."""

    def __init__(self, size: int = 64, render_mode: str | None = None,
                 hand_init_range: tuple[Sequence[float], Sequence[float]] | None = None) -> None:
        from metaworld.envs.sawyer_drawer_close_v3 import SawyerDrawerCloseEnvV3

        # Not render_mode: the frames are always rgb_array, whatever it says.
        RecordConstructorArgs.__init__(self, size=size, hand_init_range=hand_init_range)
        self.hand_init_range = None if hand_init_range is None else tuple(
            np.asarray(bound, dtype=np.float64) for bound in hand_init_range)

        env = SawyerDrawerCloseEnvV3(render_mode="rgb_array", width=size, height=size, camera_name=CAMERA)
        env._partially_observable = False  # the state carries the goal, which the expert reads
        env._freeze_rand_vec = False  # a new initial pose at each reset...
        env.seeded_rand_vec = True  # ...drawn from the env's seeded generator
        env._set_task_called = True  # no benchmark task object: the env's own ranges
        fast_rendering(env.model)
        super().__init__(env)
        hide_compute_reward(env)
        del render_mode  # always rgb_array: the frames are the observation
        self.observation_space = gym.spaces.Box(0, 255, (size, size, 3), np.uint8)
        self.state = np.zeros(39)

    def _image(self) -> np.ndarray:
        # Several MuJoCo envs in one process each own a GL context, and only one is current:
        # make this env's current before rendering (after another env made its own current, or
        # closed it, the frame would come from the wrong context, black after a close).
        renderer = self.env.unwrapped.mujoco_renderer  # type: ignore[attr-defined]
        renderer._get_viewer("rgb_array").make_context_current()
        frame = np.asarray(self.env.render())
        return np.ascontiguousarray(frame[::-1])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        with goal_api_open(self.env):
            if seed is not None:
                self.env.unwrapped.seed(seed)  # type: ignore[attr-defined]  # its reset ignores seed
            if self.hand_init_range is not None:
                unwrapped: Any = self.env.unwrapped
                unwrapped.hand_init_pos = unwrapped.np_random.uniform(*self.hand_init_range)
            self.state, info = self.env.reset()
        return self._image(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        with goal_api_open(self.env):
            self.state, rew, term, trunc, info = self.env.step(action)
        return self._image(), float(rew), term, trunc, info

    def render(self) -> np.ndarray:  # type: ignore[override]
        return self._image()

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        hide_compute_reward(self.env)
