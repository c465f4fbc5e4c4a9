"""The task table: what env a task name builds, how its observation is flattened (or turned
into stacked frames), its horizon, how success is read, which expert collects its demos and
how many the paper used."""

from __future__ import annotations

import contextlib
import difflib
import io
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from difo_cli.data import ObsSpace
from difo_cli.envs.wrappers import (
    FlattenDictObs,
    Float32Obs,
    GaussianActionNoise,
    InfoContains,
    InfoFlag,
    ObsAtLeast,
    PixelFrames,
    PixelObs,
    SuccessInfo,
    SuccessReader,
    flatten_obs,
)
from difo_cli.errors import TaskError

_GOAL_KEYS = ("observation", "desired_goal", "achieved_goal")


@dataclass(frozen=True)
class TaskSpec:
    name: str
    env_id: str
    description: str
    horizon: int
    obs_dim: int
    metric: Literal["success", "return"]
    expert: str
    n_demos: int
    obs_keys: tuple[str, ...] | None = None
    success: SuccessReader | None = None
    sticky_success: bool = False
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    action_noise: float = 0.0
    demos_of: str | None = None
    demo_format: Literal["minari", "npz"] = "minari"
    pixels: PixelObs | None = None
    min_return: float | None = None

    @property
    def obs_shape(self) -> tuple[int, ...]:
        return self.pixels.shape if self.pixels else (self.obs_dim,)

    @property
    def obs_space(self) -> ObsSpace:
        return ObsSpace(self.obs_shape, self.pixels.frame_channels if self.pixels else 0)

    @property
    def obs_label(self) -> str:
        """The observation as ``difo tasks`` shows it: ``31`` or ``2×64×64 uint8``."""
        return "×".join(map(str, self.obs_shape)) + (" uint8" if self.pixels else "")

    @property
    def demos_task(self) -> str:
        """The task whose expert demos this one learns from (itself, unless it only changes the
        dynamics the agent meets, as ``antmaze-noisy`` does)."""
        return self.demos_of or self.name

    @property
    def dataset_id(self) -> str:
        """Where ``difo collect`` writes this task's demos, relative to the datasets root."""
        return (f"difo/{self.demos_task}/expert-v0" if self.demo_format == "minari"
                else f"difo/{self.demos_task}/expert.npz")

    def flatten(self, obs: Any) -> np.ndarray:
        """Turn a raw (possibly dict, possibly batched) observation into the flat state; pixel
        observations stay uint8 frames."""
        if self.pixels:
            frames = np.asarray(obs)
            if frames.dtype != np.uint8 or frames.shape[-3:] != self.obs_shape:
                raise ValueError(f"observations are {frames.dtype} {frames.shape[-3:]}, task "
                                 f"'{self.name}' expects uint8 {self.obs_shape}")
            return frames
        flat = flatten_obs(obs, self.obs_keys)
        if flat.shape[-1] != self.obs_dim:
            raise ValueError(f"flat observation has {flat.shape[-1]} features, task "
                             f"'{self.name}' expects {self.obs_dim}")
        return flat

    @property
    def collect_command(self) -> str:
        return f"difo collect {self.demos_task}"


TASKS: dict[str, TaskSpec] = {
    t.name: t
    for t in [
        TaskSpec(
            # .npz: Minari's arrow writer needs ~20 s per 1,000 episodes, and these are 25,000.
            name="sine", env_id="difo/Sine-v0", horizon=1, obs_dim=1, metric="return",
            expert="sine", n_demos=25_000, demo_format="npz",
            description="1-D toy (appendix): reach s' = f(s) in one step; return = −|s' − f(s)|",
        ),
        TaskSpec(
            name="pointmaze", env_id="PointMaze_MediumDense-v3", horizon=600, obs_dim=8,
            metric="success", expert="pointmaze", n_demos=60, obs_keys=_GOAL_KEYS,
            success=InfoFlag("success"),
            description="PointMaze Medium, 8-d state, success = within 0.45 of goal at step 600",
        ),
        TaskSpec(
            name="pointmaze-umaze", env_id="PointMaze_UMazeDense-v3", horizon=300, obs_dim=8,
            metric="success", expert="pointmaze", n_demos=60, obs_keys=_GOAL_KEYS,
            success=InfoFlag("success"),
            description="PointMaze U-maze (CPU-sized variant), success at step 300",
        ),
        TaskSpec(
            # Official notes §4.1: stock FetchPushDense (v2 in the paper, v4 here, same layout);
            # the env's own is_success (block within 5 cm of the goal) read at step 50, not sticky.
            name="fetchpush", env_id="FetchPushDense-v4", horizon=50, obs_dim=31,
            metric="success", expert="fetchpush", n_demos=50, obs_keys=_GOAL_KEYS,
            success=InfoFlag("is_success"),
            description="FetchPush, 31-d state, success = block within 5 cm of the goal at step 50",
        ),
        TaskSpec(
            # Official notes §4.2 (FrankaKitchenCustom-v1): microwave only, completed tasks
            # removed, no termination on completion, object noise 0 (robot noise kept), 60 steps.
            name="microwave", env_id="FrankaKitchen-v1", horizon=60, obs_dim=59,
            metric="success", expert="microwave", n_demos=5, obs_keys=("observation",),
            success=InfoContains("step_task_completions", "microwave"), sticky_success=True,
            env_kwargs={"tasks_to_complete": ["microwave"], "terminate_on_tasks_completed": False,
                        "remove_task_when_completed": True, "object_noise_ratio": 0.0},
            description="Franka Kitchen microwave, 59-d state, success = door opened at any step",
        ),
        TaskSpec(
            # Official notes §4.1/§4.2 (AdroitHandDoorCustom-v1): the stock door, 39-d Box state,
            # 200 steps, never terminates; success is the hinge angle (obs[28]) >= 0.5 rad, the
            # paper's threshold (the env's own info['success'] uses 1.35), reported every step
            # and read at the last one, so not sticky.
            name="door", env_id="AdroitHandDoor-v1", horizon=200, obs_dim=39, metric="success",
            expert="door", n_demos=50, success=ObsAtLeast(28, 0.5),
            description="Adroit door, 39-d state, success = hinge >= 0.5 rad at step 200",
        ),
        TaskSpec(
            # Official notes §4.2 (Walker2d-fixed-v4): no termination when unhealthy, so every
            # episode is 1000 steps and survival does not leak through the episode length.
            name="walker", env_id="Walker2d-v5", horizon=1000, obs_dim=17, metric="return",
            expert="walker", n_demos=1, env_kwargs={"terminate_when_unhealthy": False},
            description="Walker2d, 17-d state, fixed 1000 steps (no termination), return",
        ),
        TaskSpec(
            # Official notes §4.1: stock AntMaze_UMazeDense-v4 (v5 adds contact forces, 105-d);
            # goal and start cells are drawn at reset. 200 demos are collected so the
            # data-efficiency recipes can take 200/100/50/25; the main recipe uses the paper's 100.
            # .npz: 140,000 transitions are 23 MB in Minari's uncompressed arrow, 19.6 MB here.
            name="antmaze", env_id="AntMaze_UMazeDense-v4", horizon=700, obs_dim=31,
            metric="success", expert="antmaze", n_demos=200, obs_keys=_GOAL_KEYS,
            success=InfoFlag("success"), demo_format="npz",
            description="AntMaze U-maze, 31-d state, success = within 0.45 of goal at step 700",
        ),
        TaskSpec(
            # Paper appendix "Stochastic environment": a + 0.5·N(0, I) applied inside the env;
            # the expert demos are antmaze's. The recipe key `action_noise` sets another σ.
            name="antmaze-noisy", env_id="AntMaze_UMazeDense-v4", horizon=700, obs_dim=31,
            metric="success", expert="antmaze", n_demos=200, obs_keys=_GOAL_KEYS,
            success=InfoFlag("success"), action_noise=0.5, demos_of="antmaze", demo_format="npz",
            description="AntMaze U-maze with Gaussian action noise σ 0.5 (antmaze's demos)",
        ),
        TaskSpec(
            # Official notes §4.1: frame skip 2 → resize 64 → grayscale → 2 frames stacked, so the
            # 1000-frame episode is 500 agent steps; the return is the metric. The privileged
            # expert's episodes are kept only at return >= 900 (the paper's expert ≈ 930).
            name="carracing", env_id="CarRacing-v3", horizon=500, obs_dim=0, metric="return",
            expert="carracing", n_demos=1, demo_format="npz", min_return=900.0,
            pixels=PixelObs(frame_skip=2, size=64, grayscale=True, n_frames=2),
            description="CarRacing from pixels (2×64×64 gray), frame skip 2, 500 steps, return",
        ),
        TaskSpec(
            # No reference code (official notes §4.1); see envs/drawer.py. Fixed 100 steps (the
            # expert closes the drawer by step 78); success = info['success'] at the last step.
            name="drawer", env_id="difo/DrawerClose-v0", horizon=100, obs_dim=0, metric="success",
            expert="drawer", n_demos=1, success=InfoFlag("success"), demo_format="npz",
            pixels=PixelObs(size=64),
            description="Meta-World drawer-close from pixels (3×64×64 RGB), success at step 100",
        ),
    ]
}

_registered = False


def _register() -> None:
    global _registered
    if _registered:
        return
    # gymnasium_robotics prints a notice about Adroit v1 rewards to stderr on import; difo's
    # tasks do not learn from env rewards, so it would only confuse.
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    if "difo/Sine-v0" not in gym.registry:
        gym.register("difo/Sine-v0", entry_point="difo_cli.envs.sine:SineEnv")
    if "difo/DrawerClose-v0" not in gym.registry:
        gym.register("difo/DrawerClose-v0", entry_point="difo_cli.envs.drawer:DrawerCloseEnv",
                     disable_env_checker=True)
    _registered = True


def get_task(name: str) -> TaskSpec:
    if name in TASKS:
        return TASKS[name]
    close = difflib.get_close_matches(name, list(TASKS), n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    raise TaskError(f"unknown task '{name}'; {hint}run `difo tasks` to list them")


def make_env(spec: TaskSpec, render_mode: str | None = None) -> gym.Env[np.ndarray, np.ndarray]:
    """Build the task's env: flat float32 Box obs (or uint8 frames), fixed horizon,
    ``info['is_success']``."""
    _register()
    with warnings.catch_warnings():
        # The paper's ids are deliberately not the newest (AntMaze v4: v5 adds contact forces).
        warnings.filterwarnings("ignore", message=".*is out of date.*")
        env: gym.Env[Any, Any] = gym.make(
            spec.env_id, max_episode_steps=spec.horizon * (spec.pixels.frame_skip if spec.pixels else 1),
            render_mode=render_mode, **dict(spec.env_kwargs),
        )
    if spec.action_noise > 0:
        env = GaussianActionNoise(env, spec.action_noise)
    if spec.pixels:
        env = PixelFrames(env, spec.pixels)
    else:
        env = FlattenDictObs(env, spec.obs_keys) if spec.obs_keys else Float32Obs(env)
    if spec.success is not None:
        env = SuccessInfo(env, spec.success, sticky=spec.sticky_success)
    return env


def env_factory(spec: TaskSpec, render_mode: str | None = None) -> partial[gym.Env[Any, Any]]:
    """A picklable zero-argument constructor, for vectorised envs."""
    return partial(make_env, spec, render_mode)
