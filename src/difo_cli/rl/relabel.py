"""Rewards from the *current* discriminator at replay-sample time (official notes §2.3).

SB3 stores the env reward in the buffer; every sampled batch has it replaced, so SAC never
learns from the env reward and always from the latest discriminator.

The discriminator does not change during a round's ``gradient_steps`` SAC updates, so the
round's batches can be drawn up front and relabelled in one call (:meth:`prepare_round`):
the same draws from NumPy's RNG in the same order, and the rewards the per-batch path gives
them, but one reward pass over ``gradient_steps × batch_size`` rows instead of
``gradient_steps`` small ones (issue 14: larger matrices run better on every backend).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

IndexDraw = Callable[[int, int], np.ndarray]
"""randint(high, n) → n integers in [0, high): the RNG a caller's draws come from."""


def numpy_randint(high: int, n: int) -> np.ndarray:
    return np.random.randint(0, high, size=n)


def uniform_indices(buffer: ReplayBuffer, n: int, randint: IndexDraw = numpy_randint,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(row, env) indices of ``n`` uniform draws over a buffer's stored transitions."""
    upper = buffer.buffer_size if buffer.full else buffer.pos
    return randint(upper, n), randint(buffer.n_envs, n)


RewardFn = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]
"""r(s, s', terminal): (B, *S), (B, *S), (B,) float (1 where s' ends its episode by
termination, not by a time limit) → (B,)."""


class RelabelingReplayBuffer(ReplayBuffer):
    """An SB3 replay buffer whose samples carry learned rewards r(s, s').

    Set :attr:`reward_fn` after the agent is built. It needs raw observations, so the env
    must not be a ``VecNormalize`` (observation normalisation belongs in the policy).
    """

    reward_fn: RewardFn | None = None
    last_reward_mean: torch.Tensor | float = float("nan")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._prepared: deque[ReplayBufferSamples] = deque()
        self._drawing = False

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        if env is not None:
            raise ValueError("RelabelingReplayBuffer needs raw observations; do not use VecNormalize")
        samples = super()._get_samples(batch_inds, env)
        return samples if self._drawing else self._relabel([samples])[0]

    def _relabel(self, batches: list[ReplayBufferSamples]) -> list[ReplayBufferSamples]:
        """``batches`` with their rewards replaced, from one call of the reward function."""
        if self.reward_fn is None:
            raise RuntimeError("reward_fn is not set: the buffer would hand out env rewards")
        # SB3's sampled ``dones`` are done · (1 − timeout): terminations only.
        rewards = self.reward_fn(torch.cat([b.observations for b in batches]),
                                 torch.cat([b.next_observations for b in batches]),
                                 torch.cat([b.dones for b in batches]).reshape(-1))
        self.last_reward_mean = rewards.mean()
        parts = rewards.reshape(-1, 1).split([len(b.observations) for b in batches])
        return [b._replace(rewards=r.to(b.rewards.dtype)) for b, r in zip(batches, parts, strict=True)]

    def prepare_round(self, n_batches: int, batch_size: int) -> None:
        """Draw the next ``n_batches`` samples of ``batch_size`` now and relabel them together;
        :meth:`sample` hands them out in order before drawing fresh ones."""
        self._drawing = True
        try:
            batches = [ReplayBuffer.sample(self, batch_size) for _ in range(n_batches)]
        finally:
            self._drawing = False
        self._prepared = deque(self._relabel(batches))

    def sample(self, batch_size: int, env: Any = None) -> ReplayBufferSamples:
        if self._prepared and len(self._prepared[0].observations) == batch_size:
            return self._prepared.popleft()
        self._prepared.clear()
        return super().sample(batch_size, env)

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Uniform (s, s', terminal) from all stored agent transitions, without rewards."""
        inds, env_inds = uniform_indices(self, batch_size)
        obs = self.observations[inds, env_inds]
        next_obs = self.next_observations[inds, env_inds]
        terminals = self.dones[inds, env_inds] * (1 - self.timeouts[inds, env_inds])
        return self.to_torch(obs), self.to_torch(next_obs), self.to_torch(terminals)
