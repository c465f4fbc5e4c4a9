"""Wrappers that give every task a flat float32 ``Box`` observation (or stacked uint8 frames)
and ``info['is_success']``."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import cv2
import gymnasium as gym
import numpy as np


def flatten_obs(obs: Any, keys: Sequence[str] | None) -> np.ndarray:
    """Concatenate dict entries in ``keys`` order along the last axis (works for batches);
    arrays are taken as already flat."""
    if keys is None or not isinstance(obs, dict):
        return np.asarray(obs, np.float32)
    return np.concatenate([np.asarray(obs[k], np.float32) for k in keys], axis=-1)


class FlattenDictObs(gym.ObservationWrapper[np.ndarray, Any, Any]):
    """The paper's DictToVec: observation, desired_goal, achieved_goal (official notes §4.2)."""

    def __init__(self, env: gym.Env[Any, Any], keys: Sequence[str]) -> None:
        super().__init__(env)
        self.keys = tuple(keys)
        spaces = env.observation_space.spaces  # type: ignore[attr-defined]
        low = np.concatenate([np.broadcast_to(spaces[k].low, spaces[k].shape) for k in self.keys])
        high = np.concatenate([np.broadcast_to(spaces[k].high, spaces[k].shape) for k in self.keys])
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32))

    def observation(self, observation: Any) -> np.ndarray:
        return flatten_obs(observation, self.keys)


class Float32Obs(gym.ObservationWrapper[np.ndarray, Any, Any]):
    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        box = env.observation_space
        self.observation_space = gym.spaces.Box(
            box.low.astype(np.float32), box.high.astype(np.float32)  # type: ignore[attr-defined]
        )

    def observation(self, observation: Any) -> np.ndarray:
        return np.asarray(observation, np.float32)


class GaussianActionNoise(gym.ActionWrapper[Any, np.ndarray, np.ndarray]):
    """Stochastic dynamics: the env applies a + σ·N(0, I), clipped to the action box. The noise
    has its own generator, reseeded with the env, so a seeded episode is reproducible."""

    def __init__(self, env: gym.Env[Any, Any], sigma: float) -> None:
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


class SuccessInfo(gym.Wrapper[np.ndarray, Any, np.ndarray, Any]):
    """Expose the task's success as ``info['is_success']``, which SB3 reads at episode end.

    ``sticky`` keeps it True once reached (success at any step) instead of reading the
    current step (success at the final step).
    """

    def __init__(self, env: gym.Env[Any, Any], reader: SuccessReader, sticky: bool = False) -> None:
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


class PixelFrames(gym.Wrapper[np.ndarray, Any, Any, Any]):
    """Frame skip (the action repeated, rewards summed, stopping at an episode's end), then each
    RGB frame resized, optionally grayscaled, and the last ``n_frames`` stacked channel-first,
    oldest first, as uint8. Channel-first so SB3 takes it as an image without a transpose."""

    def __init__(self, env: gym.Env[Any, Any], layout: PixelObs) -> None:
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
