"""Rewards from the discriminator at collection time, for on-policy backends (PPO).

Official notes §2.3: PPO trains on rewards fixed when the rollout was collected; the next
state of a finished episode is SB3's ``terminal_observation``, not the reset observation
the VecEnv returns in its place.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from difo_cli.rl.relabel import RewardFn


class TransitionHistory:
    """The last ``capacity`` agent transitions (s, s', terminal), which the discriminator samples
    from; pixels stay uint8 (8192 CarRacing pairs: 134 MB, against 537 MB as float32)."""

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], dtype: np.dtype[Any], device: str
                 ) -> None:
        self.obs = np.zeros((capacity, *obs_shape), dtype)
        self.next_obs = np.zeros((capacity, *obs_shape), dtype)
        self.terminals = np.zeros(capacity, np.float32)
        self.capacity, self.device = capacity, device
        self.pos, self.full = 0, False

    def add(self, obs: np.ndarray, next_obs: np.ndarray, terminals: np.ndarray) -> None:
        for o, n, d in zip(obs, next_obs, terminals, strict=True):
            self.obs[self.pos], self.next_obs[self.pos], self.terminals[self.pos] = o, n, d
            self.pos = (self.pos + 1) % self.capacity
            self.full = self.full or self.pos == 0

    def size(self) -> int:
        return self.capacity if self.full else self.pos

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        inds = np.random.randint(0, self.size(), size=batch_size)
        return (torch.as_tensor(self.obs[inds], device=self.device),
                torch.as_tensor(self.next_obs[inds], device=self.device),
                torch.as_tensor(self.terminals[inds], device=self.device))


FIRST_STEPS = 3  # an episode's first steps, where the arm has not yet left the start pose


class LearnedRewardVecEnv(VecEnvWrapper):
    """Replaces every step's reward with ``reward_fn(s, s')`` and records the transition.

    Wrap it *outside* ``VecMonitor`` so logged episode returns stay the env's true returns.
    It keeps the sums of the rewards it gave since :meth:`take_reward_stats` was last called,
    in all and in each episode's first ``FIRST_STEPS`` steps (issue 29: on microwave 84% of a
    random episode's reward fell there, which a mean of the last step alone cannot show).
    """

    def __init__(self, venv: VecEnv, reward_fn: RewardFn, capacity: int, device: str) -> None:
        super().__init__(venv)
        self.reward_fn, self.device = reward_fn, device
        space = venv.observation_space
        self.dtype = np.dtype(np.uint8 if space.dtype == np.uint8 else np.float32)
        self.history = TransitionHistory(capacity, tuple(space.shape or ()), self.dtype, device)
        self._last_obs: np.ndarray | None = None
        self._episode_steps = np.zeros(venv.num_envs, np.int64)
        self._sums = {"steps": 0, "reward": 0.0, "first": 0.0}

    def take_reward_stats(self) -> tuple[float, float]:
        """(mean reward per env step, share of the summed reward given in episodes' first
        ``FIRST_STEPS`` steps) since the last call, NaN where no step (or no reward) was given;
        the sums start again."""
        sums, self._sums = self._sums, {"steps": 0, "reward": 0.0, "first": 0.0}
        mean = sums["reward"] / sums["steps"] if sums["steps"] else float("nan")
        share = sums["first"] / sums["reward"] if sums["reward"] else float("nan")
        return mean, share

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._last_obs = np.asarray(obs)
        self._episode_steps[:] = 0
        return obs

    def step_wait(self) -> VecEnvStepReturn:
        obs, _env_rewards, dones, infos = self.venv.step_wait()
        if self._last_obs is None:
            raise RuntimeError("step() before reset()")
        next_obs = np.array(obs, self.dtype, copy=True)
        terminals = np.zeros(len(dones), np.float32)
        for i in np.flatnonzero(dones):
            next_obs[i] = infos[i]["terminal_observation"]
            terminals[i] = not infos[i].get("TimeLimit.truncated", False)
        rewards = self.reward_fn(torch.as_tensor(self._last_obs, device=self.device),
                                 torch.as_tensor(next_obs, device=self.device),
                                 torch.as_tensor(terminals, device=self.device))
        self.history.add(self._last_obs, next_obs, terminals)
        self._last_obs = np.asarray(obs)
        rewards_np = rewards.detach().cpu().numpy().astype(np.float32)
        self._sums["steps"] += len(rewards_np)
        self._sums["reward"] += float(rewards_np.sum(dtype=np.float64))
        self._sums["first"] += float(rewards_np[self._episode_steps < FIRST_STEPS].sum(dtype=np.float64))
        self._episode_steps = np.where(dones, 0, self._episode_steps + 1)
        return obs, rewards_np, dones, infos
