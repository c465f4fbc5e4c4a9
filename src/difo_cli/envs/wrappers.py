"""Wrappers that give every task a flat float32 ``Box`` observation (or stacked uint8 frames)
and ``info['is_success']``.

They follow gymnasium's wrapper conventions, so each task env passes gymnasium's and
stable-baselines3's env checkers (``tests/test_env_conformance.py``):

- every wrapper records its constructor arguments (``RecordConstructorArgs``) as JSON-ready
  values, so ``env.spec`` rebuilds the task with ``gym.make(env.spec)``, also after
  ``EnvSpec.to_json``/``from_json`` (how a Minari dataset stores it);
- every observation is a fresh array, never one a later ``reset``/``step`` changes;
- a wrapper that turns a goal env's dict observation into a flat array (or a Meta-World env's
  state into frames) hides the inner env's ``compute_reward``, so tools that look for the goal
  env API (SB3's checker and HER take ``env.unwrapped.compute_reward`` to mean "dict
  observations") do not find it on an env whose observation is no longer a goal dict.
"""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import cv2
import gymnasium as gym
import numpy as np
from gymnasium.utils import RecordConstructorArgs

_GOAL_API_OPEN = "_difo_goal_api_open"


class _HiddenComputeReward:
    """Stands in for an env class's ``compute_reward``: the env's own ``reset``/``step`` reach it
    while a hiding wrapper runs them (:func:`goal_api_open`); any other lookup raises
    ``AttributeError``, so ``hasattr(env.unwrapped, "compute_reward")`` is False."""

    def __init__(self, method: Any) -> None:
        self.method = method

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self.method
        if obj.__dict__.get(_GOAL_API_OPEN, 0) > 0:
            return self.method.__get__(obj, objtype)
        raise AttributeError(
            f"{type(obj).__name__}.compute_reward is hidden: a difo wrapper replaced this env's "
            "goal-dict observation, so the goal env API does not apply to the wrapped env")

    def __set__(self, obj: Any, value: Any) -> None:
        raise AttributeError("compute_reward is hidden by a difo wrapper")


_HIDING_CLASSES: dict[type, type] = {}


def _new_original(cls: type, *args: Any) -> Any:
    return cls.__new__(cls, *args)


def _reduce_as_original(self: Any, protocol: Any) -> Any:
    """Pickle (and deepcopy) a hiding env as its original class, which unpickling can find by
    name; the hiding wrapper hides it again as it is unpickled (``__setstate__``)."""
    hiding = type(self)
    reduced = super(hiding, self).__reduce_ex__(protocol)
    if isinstance(reduced, tuple) and len(reduced) > 1 and reduced[1] and reduced[1][0] is hiding:
        reduced = (_new_original, (hiding.__mro__[1], *reduced[1][1:]), *reduced[2:])
    return reduced


def hide_compute_reward(env: gym.Env[Any, Any]) -> None:
    """Hide ``env.unwrapped.compute_reward`` outside :func:`goal_api_open` (a no-op for an env
    without one). The base env's class becomes a same-named subclass whose only change is
    that attribute; its state, values and random streams are untouched."""
    base = env.unwrapped
    cls = type(base)
    if cls in _HIDING_CLASSES.values() or not hasattr(base, "compute_reward"):
        return
    if cls not in _HIDING_CLASSES:
        raw = next(k.__dict__["compute_reward"] for k in cls.__mro__ if "compute_reward" in k.__dict__)
        _HIDING_CLASSES[cls] = type(cls.__name__, (cls,), {
            "compute_reward": _HiddenComputeReward(raw), "__reduce_ex__": _reduce_as_original,
            "__module__": cls.__module__, "__qualname__": cls.__qualname__, "__doc__": cls.__doc__,
        })
    base.__class__ = _HIDING_CLASSES[cls]


@contextlib.contextmanager
def goal_api_open(env: gym.Env[Any, Any]) -> Iterator[None]:
    """Let the base env reach its own ``compute_reward`` (its ``step`` computes the reward with
    it) for the duration of a call."""
    base = env.unwrapped
    base.__dict__[_GOAL_API_OPEN] = base.__dict__.get(_GOAL_API_OPEN, 0) + 1
    try:
        yield
    finally:
        base.__dict__[_GOAL_API_OPEN] -= 1


def flatten_obs(obs: Any, keys: Sequence[str] | None) -> np.ndarray:
    """Concatenate dict entries in ``keys`` order along the last axis (works for batches);
    arrays are taken as already flat."""
    if keys is None or not isinstance(obs, dict):
        return np.asarray(obs, np.float32)
    return np.concatenate([np.asarray(obs[k], np.float32) for k in keys], axis=-1)


class FlattenDictObs(gym.ObservationWrapper[np.ndarray, Any, Any], RecordConstructorArgs):
    """The paper's DictToVec: observation, desired_goal, achieved_goal (official notes §4.2).

    The flat observation is no goal dict, so the inner env's ``compute_reward`` is hidden
    (:func:`hide_compute_reward`). Each observation is a new array (``np.concatenate``)."""

    def __init__(self, env: gym.Env[Any, Any], keys: Sequence[str]) -> None:
        RecordConstructorArgs.__init__(self, keys=list(keys))
        super().__init__(env)
        self.keys = tuple(keys)
        hide_compute_reward(env)
        spaces = env.observation_space.spaces  # type: ignore[attr-defined]
        low = np.concatenate([np.broadcast_to(spaces[k].low, spaces[k].shape) for k in self.keys])
        high = np.concatenate([np.broadcast_to(spaces[k].high, spaces[k].shape) for k in self.keys])
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        with goal_api_open(self.env):
            return super().reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[np.ndarray, Any, bool, bool, dict[str, Any]]:
        with goal_api_open(self.env):
            return super().step(action)

    def observation(self, observation: Any) -> np.ndarray:
        return flatten_obs(observation, self.keys)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        hide_compute_reward(self.env)


class Float32Obs(gym.ObservationWrapper[np.ndarray, Any, Any], RecordConstructorArgs):
    """The inner env's Box observation as float32, copied: a fresh array per call even where
    the inner env hands out (and later changes) one it keeps."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        RecordConstructorArgs.__init__(self)
        super().__init__(env)
        box = env.observation_space
        self.observation_space = gym.spaces.Box(
            box.low.astype(np.float32), box.high.astype(np.float32)  # type: ignore[attr-defined]
        )

    def observation(self, observation: Any) -> np.ndarray:
        return np.array(observation, np.float32)


class GaussianActionNoise(gym.ActionWrapper[Any, np.ndarray, np.ndarray], RecordConstructorArgs):
    """Stochastic dynamics: the env applies a + σ·N(0, I), clipped to the action box. The noise
    has its own generator, reseeded with the env, so a seeded episode is reproducible."""

    def __init__(self, env: gym.Env[Any, Any], sigma: float) -> None:
        RecordConstructorArgs.__init__(self, sigma=float(sigma))
        super().__init__(env)
        self.sigma = sigma
        self._rng = np.random.default_rng(0)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        if kwargs.get("seed") is not None:
            self._rng = np.random.default_rng([kwargs["seed"], 1])
        return self.env.reset(**kwargs)

    def action(self, action: np.ndarray) -> np.ndarray:
        box = self.action_space
        noisy = np.asarray(action) + self.sigma * self._rng.standard_normal(box.shape)
        return np.clip(noisy, box.low, box.high).astype(box.dtype)  # type: ignore[attr-defined]


class SuccessReader(Protocol):
    """How a task says a step is a success, from the step's flat observation and info."""

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> bool: ...


@dataclass(frozen=True)
class InfoFlag:
    """``info[key]`` is truthy (PointMaze's ``success``, Fetch's ``is_success``)."""

    key: str

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> bool:
        return bool(info.get(self.key, False))


@dataclass(frozen=True)
class InfoContains:
    """``item`` is in the collection ``info[key]`` (FrankaKitchen lists each step's completed tasks)."""

    key: str
    item: str

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> bool:
        return self.item in info.get(self.key, ())


@dataclass(frozen=True)
class ObsAtLeast:
    """``obs[index] >= threshold`` (the paper's Adroit door: hinge ≥ 0.5 rad, where the env's own
    ``info['success']`` uses 1.35)."""

    index: int
    threshold: float

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> bool:
        return bool(obs[self.index] >= self.threshold)


_READERS: dict[str, type] = {k.__name__: k for k in (InfoFlag, InfoContains, ObsAtLeast)}


def reader_args(reader: SuccessReader) -> dict[str, Any] | SuccessReader:
    """A success reader as JSON-ready constructor arguments (``{"type": "InfoFlag", "key":
    "success"}``); a reader of another kind stays as it is (its spec then does not serialise)."""
    if type(reader) in _READERS.values():
        return {"type": type(reader).__name__, **asdict(reader)}  # type: ignore[call-overload]
    return reader


def as_reader(reader: SuccessReader | Mapping[str, Any]) -> SuccessReader:
    """The inverse of :func:`reader_args`."""
    if isinstance(reader, Mapping):
        kwargs = dict(reader)
        kind = kwargs.pop("type")
        if kind not in _READERS:
            raise ValueError(f"unknown success reader {kind!r}; known: {', '.join(_READERS)}")
        built: SuccessReader = _READERS[kind](**kwargs)
        return built
    return reader


class SuccessInfo(gym.Wrapper[np.ndarray, Any, np.ndarray, Any], RecordConstructorArgs):
    """Expose the task's success as ``info['is_success']``, which SB3 reads at episode end.

    ``sticky`` keeps it True once reached (success at any step) instead of reading the
    current step (success at the final step). ``reader`` may also be given as
    :func:`reader_args` gives it (how ``env.spec`` records it).
    """

    def __init__(self, env: gym.Env[Any, Any], reader: SuccessReader | Mapping[str, Any],
                 sticky: bool = False) -> None:
        reader = as_reader(reader)
        RecordConstructorArgs.__init__(self, reader=reader_args(reader), sticky=bool(sticky))
        super().__init__(env)
        self.reader, self.sticky = reader, sticky
        self._reached = False

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        self._reached = False
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, rew, term, trunc, info = self.env.step(action)
        now = self.reader(obs, info)
        self._reached = self._reached or now
        info["is_success"] = self._reached if self.sticky else now
        return obs, float(rew), term, trunc, info


@dataclass(frozen=True)
class PixelObs:
    """How a pixel task's frames become its observation (official notes §4.1, CarRacing)."""

    frame_skip: int = 1
    size: int = 64
    grayscale: bool = False
    n_frames: int = 1

    @property
    def frame_channels(self) -> int:
        return 1 if self.grayscale else 3

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.n_frames * self.frame_channels, self.size, self.size)


class PixelFrames(gym.Wrapper[np.ndarray, Any, Any, Any], RecordConstructorArgs):
    """Frame skip (the action repeated, rewards summed, stopping at an episode's end), then each
    RGB frame resized, optionally grayscaled, and the last ``n_frames`` stacked channel-first,
    oldest first, as uint8. Channel-first so SB3 takes it as an image without a transpose.
    Each observation is a new array; ``layout`` may be given as a dict of :class:`PixelObs`'s
    fields (how ``env.spec`` records it)."""

    def __init__(self, env: gym.Env[Any, Any], layout: PixelObs | Mapping[str, Any]) -> None:
        layout = layout if isinstance(layout, PixelObs) else PixelObs(**layout)
        RecordConstructorArgs.__init__(self, layout=asdict(layout))
        super().__init__(env)
        self.layout = layout
        self.observation_space = gym.spaces.Box(0, 255, layout.shape, np.uint8)
        self._frames: deque[np.ndarray] = deque(maxlen=layout.n_frames)

    def _frame(self, image: np.ndarray) -> np.ndarray:
        size = self.layout.size
        if image.shape[:2] != (size, size):
            image = cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)
        if self.layout.grayscale:
            return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)[None]
        return np.ascontiguousarray(image.transpose(2, 0, 1))

    def _obs(self) -> np.ndarray:
        return np.concatenate(self._frames, axis=0)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        image, info = self.env.reset(**kwargs)
        first = self._frame(image)
        self._frames.extend([first] * self.layout.n_frames)
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        total = 0.0
        for _ in range(self.layout.frame_skip):
            image, rew, term, trunc, info = self.env.step(action)
            total += float(rew)
            if term or trunc:
                break
        self._frames.append(self._frame(image))
        return self._obs(), total, term, trunc, info
