"""Rewards from the *current* discriminator at replay-sample time (official notes §2.3).

SB3 stores the env reward in the buffer; every sampled batch has it replaced, so SAC never
learns from the env reward and always from the latest discriminator.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

RewardFn = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]
"""r(s, s', terminal): (B, *S), (B, *S), (B,) float (1 where s' ends its episode by
termination, not by a time limit) → (B,)."""


class RelabelingReplayBuffer(ReplayBuffer):
    """An SB3 replay buffer whose samples carry learned rewards r(s, s').

    Set :attr:`reward_fn` after the agent is built. It needs raw observations, so the env
    must not be a ``VecNormalize`` (observation normalisation belongs in the policy).
    """

    reward_fn: RewardFn | None = None
    last_reward_mean: float = float("nan")

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        if env is not None:
            raise ValueError("RelabelingReplayBuffer needs raw observations; do not use VecNormalize")
        samples = super()._get_samples(batch_inds, env)
        if self.reward_fn is None:
            raise RuntimeError("reward_fn is not set: the buffer would hand out env rewards")
        # SB3's sampled ``dones`` are done · (1 − timeout): terminations only.
        rewards = self.reward_fn(samples.observations, samples.next_observations,
                                 samples.dones.reshape(-1))
        self.last_reward_mean = float(rewards.mean())
        return samples._replace(rewards=rewards.reshape(-1, 1).to(samples.rewards.dtype))

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Uniform (s, s', terminal) from all stored agent transitions, without rewards."""
        upper = self.buffer_size if self.full else self.pos
        inds = np.random.randint(0, upper, size=batch_size)
        env_inds = np.random.randint(0, self.n_envs, size=batch_size)
        obs = self.observations[inds, env_inds]
        next_obs = self.next_observations[inds, env_inds]
        terminals = self.dones[inds, env_inds] * (1 - self.timeouts[inds, env_inds])
        return self.to_torch(obs), self.to_torch(next_obs), self.to_torch(terminals)
