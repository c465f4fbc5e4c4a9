"""Every task env passes gymnasium's and stable-baselines3's own env checkers, and its
``env.spec`` rebuilds it (issue 18).

The checkers run on the task env exactly as ``make_env`` builds it. Every warning they give
must be one listed in ``KNOWN`` for that task, with its reason, and every listed one must still
occur, so the list stays true; anything else fails the test.
"""

from __future__ import annotations

import pickle
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env as gym_check_env
from gymnasium.utils.env_checker import check_returned_data_not_reused
from gymnasium.utils.passive_env_checker import env_render_passive_checker
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from difo_cli.data import DemoSet, Trajectory, save_minari
from difo_cli.envs.registry import TASKS, make_env
from difo_cli.envs.wrappers import Float32Obs


@dataclass(frozen=True)
class Known:
    """A checker's finding on a task that is not difo's to fix, and why."""

    checker: Literal["gymnasium", "sb3"]
    pattern: str  # a regex searched in the warning (or, with ``stops``, the AssertionError)
    reason: str
    stops: bool = False  # the checker stops with this AssertionError instead of warning


WRAPPED = Known("gymnasium", "is different from the unwrapped version",
                "the checker runs on the task env as difo builds it (make_env), wrapped by design")
_INF_REASON = ("the third-party env's own observation Box is unbounded (the flattening keeps "
               "its bounds; difo normalises from the demos, not from the space)")
INFINITE_BOUNDS = (
    Known("gymnasium", "observation space minimum value is -infinity", _INF_REASON),
    Known("gymnasium", "observation space maximum value is infinity", _INF_REASON),
)
_KITCHEN_REASON = (
    "gymnasium's PassiveEnvChecker sits directly on FrankaKitchen (gym.make puts it there), whose "
    "raw dict observation hands out its goal array as desired_goal at every call; the task's "
    "observation drops desired_goal and is a new array every call, which "
    "check_returned_data_not_reused asserts at the task level")
KITCHEN_SHARED_GOAL = tuple(
    Known(checker, f"observations returned by `{first}` and the following `step` share an object",
          _KITCHEN_REASON)
    for checker in ("gymnasium", "sb3") for first in ("reset", "step")
)
KNOWN: dict[str, tuple[Known, ...]] = {
    "sine": (
        Known("gymnasium", "truncates after 1 step",
              "the paper's toy is one step by design (horizon 1): the TimeLimit truncates as the "
              "env terminates; the checks after this one are run below", stops=True),
        Known("sb3", "symmetric and normalized Box action space",
              "the paper's step bound, Δs in [-0.45, 0.45]"),
    ),
    "pointmaze": INFINITE_BOUNDS,
    "pointmaze-umaze": INFINITE_BOUNDS,
    "fetchpush": INFINITE_BOUNDS,
    "microwave": (*INFINITE_BOUNDS, *KITCHEN_SHARED_GOAL,
                  Known("sb3", "action space has dtype float64",
                        "FrankaKitchen's own action Box is float64 (the shipped demos' actions "
                        "are recorded in it)")),
    "door": INFINITE_BOUNDS,
    "walker": INFINITE_BOUNDS,
    "antmaze": INFINITE_BOUNDS,
    "antmaze-noisy": INFINITE_BOUNDS,
    "carracing": (Known("sb3", "symmetric and normalized Box action space",
                        "CarRacing's own action Box: steering [-1, 1], gas and brake [0, 1]"),),
    "drawer": (),
}
# gymnasium's render check also makes the env in each declared render mode; 'human' opens a
# window (MuJoCo's GLFW viewer aborts the process without a display). rgb_array rendering is
# checked on its own below.
SKIP_RENDER_REASON = "'human' rendering needs a display"


def test_every_task_is_listed() -> None:
    assert set(KNOWN) == set(TASKS)


def _checked(checker: Literal["gymnasium", "sb3"], task: str, run: Callable[[], None]) -> None:
    """Run a checker; every warning (or stopping error) must be a known one, and every known
    one for this checker must occur."""
    known = [k for k in KNOWN[task] if k.checker == checker] + ([WRAPPED] if checker == "gymnasium" else [])
    stop = next((k for k in known if k.stops), None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if stop is None:
            run()
        else:
            with pytest.raises(AssertionError, match=stop.pattern):
                run()
    messages = [str(w.message) for w in caught]
    unexpected = [m for m in messages if not any(re.search(k.pattern, m) for k in known)]
    assert not unexpected, f"{checker} on {task}: unlisted warnings {unexpected}"
    stale = [k.pattern for k in known if not k.stops and not any(re.search(k.pattern, m) for m in messages)]
    assert not stale, f"{checker} on {task}: listed exceptions no longer raised: {stale}"


@pytest.mark.parametrize("task", list(TASKS))
def test_gymnasium_check_env(task: str) -> None:
    env = make_env(TASKS[task])
    _checked("gymnasium", task, lambda: gym_check_env(env, skip_render_check=True))
    if any(k.stops for k in KNOWN[task] if k.checker == "gymnasium"):
        # The checks gymnasium's check_env runs after the one that stopped it.
        check_returned_data_not_reused(env)
        assert env.spec is not None
        again = env.spec.make()
        again.close()
        again.close()
    env.close()


@pytest.mark.parametrize("task", list(TASKS))
def test_sb3_check_env(task: str) -> None:
    env = make_env(TASKS[task])
    _checked("sb3", task, lambda: sb3_check_env(env, warn=True))
    env.close()


def _same_env(env: gym.Env[Any, Any], rebuilt: gym.Env[Any, Any]) -> None:
    assert str(rebuilt) == str(env)  # the same wrapper stack
    assert rebuilt.observation_space == env.observation_space
    assert rebuilt.action_space == env.action_space
    assert rebuilt.spec is not None and env.spec is not None
    assert rebuilt.spec.to_json() == env.spec.to_json()
    first, _ = env.reset(seed=11)
    again, _ = rebuilt.reset(seed=11)
    np.testing.assert_array_equal(again, first)
    action = env.action_space.sample()
    obs, rew, *_ = env.step(action)
    obs_again, rew_again, *_ = rebuilt.step(action)
    np.testing.assert_array_equal(obs_again, obs)
    assert rew_again == rew


# A fresh FrankaKitchen env warns once about its raw goal dict (KITCHEN_SHARED_GOAL).
@pytest.mark.filterwarnings("ignore:.*observations returned by .* share an object:UserWarning")
@pytest.mark.parametrize("task", list(TASKS))
def test_env_spec_rebuilds_the_task(task: str) -> None:
    """``gym.make(env.spec)`` rebuilds an equivalent env, also from the spec's JSON (how a
    Minari dataset records it)."""
    env = make_env(TASKS[task])
    assert env.spec is not None
    for spec in (env.spec, EnvSpec.from_json(env.spec.to_json())):
        rebuilt = gym.make(spec)
        _same_env(env, rebuilt)
        rebuilt.close()
    env.close()


@pytest.mark.parametrize("task", [t for t in TASKS if TASKS[t].pixels or t == "pointmaze-umaze"])
def test_rgb_array_rendering(task: str) -> None:
    """What ``skip_render_check`` leaves out, for the mode difo renders in."""
    env = make_env(TASKS[task])
    assert env.spec is not None
    rendering = gym.make(env.spec, render_mode="rgb_array")
    rendering.reset(seed=0)
    env_render_passive_checker(rendering)
    rendering.close()
    env.close()


def test_goal_api_is_hidden_but_rewards_are_the_envs() -> None:
    """The flat task env is no goal env for SB3 or HER, while the inner env still computes its
    own rewards (same values as the unwrapped gymnasium env)."""
    spec = TASKS["pointmaze-umaze"]
    env = make_env(spec)
    plain = gym.make(spec.env_id, max_episode_steps=spec.horizon)
    assert not hasattr(env.unwrapped, "compute_reward")
    assert hasattr(plain.unwrapped, "compute_reward")  # hidden on difo's instance only
    assert type(env.unwrapped).__name__ == type(plain.unwrapped).__name__
    obs, _ = env.reset(seed=4)
    raw, _ = plain.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(5):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        obs, rew, *_ = env.step(action)
        raw, raw_rew, *_ = plain.step(action)
        assert rew == raw_rew
        np.testing.assert_array_equal(obs, spec.flatten(raw))
    copied = pickle.loads(pickle.dumps(env))  # as the original class, hidden again on load
    assert not hasattr(copied.unwrapped, "compute_reward")
    np.testing.assert_array_equal(copied.reset(seed=4)[0], env.reset(seed=4)[0])
    env.close()
    plain.close()


class _BufferEnv(gym.Env[np.ndarray, np.ndarray]):
    """Hands out the same float32 array every call, as some simulators do."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.buffer = np.zeros(2, np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.buffer[:] = 0
        return self.buffer, {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.buffer += action
        return self.buffer, 0.0, False, False, {}


def test_observations_are_fresh_arrays() -> None:
    env = Float32Obs(_BufferEnv())
    first, _ = env.reset(seed=0)
    second, *_ = env.step(np.ones(2, np.float32))
    assert not np.shares_memory(first, second)
    np.testing.assert_array_equal(first, [0, 0])
    np.testing.assert_array_equal(second, [1, 1])


def _short_demos(task: str, steps: int) -> tuple[gym.Env[Any, Any], DemoSet]:
    env = make_env(TASKS[task])
    env.action_space.seed(0)
    trajs = []
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        obs_list, acts = [obs], []
        for _ in range(steps):
            act = env.action_space.sample()
            obs, *_ = env.step(act)
            obs_list.append(obs)
            acts.append(act)
        trajs.append(Trajectory(np.stack(obs_list), np.stack(acts), np.zeros(steps), success=True))
    return env, DemoSet(tuple(trajs), {"task": task, "env_id": TASKS[task].env_id, "expert": "pytest"})


@pytest.mark.parametrize("task", ["pointmaze-umaze", "drawer"])
def test_minari_records_the_env_spec(task: str, tmp_path: Path) -> None:
    """A dataset difo writes with Minari records the task's env spec, state or pixels, and
    Minari rebuilds the env from it; pixel frames are stored losslessly."""
    from minari import MinariDataset

    env, demos = _short_demos(task, 3)
    path = tmp_path / f"difo/{task}/expert-v0"
    save_minari(demos, path, f"difo/{task}/expert-v0", env.observation_space, env.action_space,
                env_spec=env.spec)
    dataset = MinariDataset(path / "data")
    assert dataset.env_spec is not None and env.spec is not None
    assert dataset.env_spec.id == TASKS[task].env_id
    assert dataset.env_spec.to_json() == env.spec.to_json()
    for episode, traj in zip(dataset.iterate_episodes(), demos.trajectories, strict=True):
        np.testing.assert_array_equal(episode.observations, traj.obs)
    recovered = dataset.recover_environment()
    _same_env(env, recovered)
    recovered.close()
    env.close()
