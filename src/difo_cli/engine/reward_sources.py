"""How the agent gets its reward from the discriminator: chosen once per run, each source
building the agent it needs and owning its part of a resume point.

- :class:`ReplayRelabelling` (SAC): rewards are recomputed by the *current* discriminator
  whenever SAC samples a batch, one call per round; agent rows for the discriminator come
  uniformly from the whole replay history (official notes §2.3).
- :class:`CollectionTimeReward` (PPO): rewards are fixed when the rollout is collected; agent
  rows come from the last ``disc_buffer_size`` collected transitions.
- :class:`EnvReward` (the ``true-reward`` reference): the env's own reward; no discriminator.
- :class:`FrozenPretrainedReward` (DIFO-NA): a reward pre-trained on expert rows before RL and
  never updated after, applied at collection time for either backend (it cannot go stale),
  with SB3's ``VecNormalize`` return scaling when the method asks for it (official notes §3.6).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Protocol, cast

import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from difo_cli.engine.resume import replay_state, restore_replay, restore_ring, ring_state
from difo_cli.rewards.nets import Discriminator, FrozenReward
from difo_cli.rl.agents import AgentClasses, PPOConfig, RLConfig, SACConfig
from difo_cli.rl.backends import ONLINE, backend_of, build_agent, online
from difo_cli.rl.relabel import RelabelingReplayBuffer, RewardFn
from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv


class AgentTransitions(Protocol):
    """Where the discriminator's agent rows come from (SAC's replay buffer or PPO's history)."""

    def size(self) -> int: ...

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]: ...


class Pretrainer(Protocol):
    def pretrain(self, model: FrozenReward) -> None: ...


class RewardSource(ABC):
    """The agent, the envs it steps (wrapped as the source needs), and where the
    discriminator's agent rows come from (None: it never trains on agent data)."""

    agent: SAC | PPO
    venv: VecEnv
    agent_transitions: AgentTransitions | None = None

    @abstractmethod
    def learned_reward_stats(self) -> tuple[float, float]:
        """The learned reward (before any normalisation) since the last metrics row: its mean
        (over the last SAC batch, or every env step where rewards are fixed at collection), and
        the share of it given in episodes' first steps (NaN where rewards are relabelled)."""

    def before_learning(self, trainer: Pretrainer) -> None:  # noqa: B027 (an optional hook)
        """Called once, before the first round of a run that is not resumed."""

    def after_round(self) -> None:  # noqa: B027 (an optional hook)
        """Called at the end of each rollout, after the discriminator's steps."""

    @abstractmethod
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """This source's part of a resume point: arrays and JSON state."""

    @abstractmethod
    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None: ...


class ReplayRelabelling(RewardSource):
    def __init__(self, venv: VecEnv, rl: SACConfig, reward: RewardFn, seed: int, device: str,
                 classes: AgentClasses | None = None) -> None:
        agent = build_agent(rl, venv, seed, device, RelabelingReplayBuffer, classes)
        buffer = backend_of(agent).replay(agent)
        if not isinstance(buffer, RelabelingReplayBuffer):
            raise TypeError("replay relabelling needs SAC with a RelabelingReplayBuffer")
        self.agent, self.sac, self.venv = agent, cast(SAC, agent), venv
        self.buffer: RelabelingReplayBuffer = buffer
        self.buffer.reward_fn = reward
        self.agent_transitions = self.buffer

    def learned_reward_stats(self) -> tuple[float, float]:
        return float(self.buffer.last_reward_mean), float("nan")

    def after_round(self) -> None:
        # SB3 trains next (same condition, same counts): its batches, relabelled by the
        # discriminator that the round's updates just left, in one call.
        if self.sac.num_timesteps > self.sac.learning_starts:
            self.buffer.prepare_round(self.sac.gradient_steps, self.sac.batch_size)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return replay_state(self.buffer)

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        restore_replay(self.buffer, arrays, state)


HISTORY_ARRAYS = ("obs", "next_obs", "terminals")


class CollectionTimeReward(RewardSource):
    def __init__(self, venv: VecEnv, rl: PPOConfig, reward: RewardFn, seed: int, device: str,
                 classes: AgentClasses | None = None) -> None:
        self.rewarded = LearnedRewardVecEnv(venv, reward, rl.disc_buffer_size, device)
        self.venv = self.rewarded
        self.agent = build_agent(rl, self.venv, seed, device, classes=classes)
        self.agent_transitions = self.history = self.rewarded.history

    def learned_reward_stats(self) -> tuple[float, float]:
        return self.rewarded.take_reward_stats()

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return ring_state(self.history, HISTORY_ARRAYS, self.history.capacity, "history")

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        restore_ring(self.history, HISTORY_ARRAYS, self.history.capacity, "history", arrays, state)


class EnvReward(RewardSource):
    def __init__(self, venv: VecEnv, rl: SACConfig | PPOConfig, seed: int, device: str,
                 classes: AgentClasses | None = None) -> None:
        self.venv, self.agent = venv, build_agent(rl, venv, seed, device, classes=classes)

    def learned_reward_stats(self) -> tuple[float, float]:
        return float("nan"), float("nan")

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        replay = backend_of(self.agent).replay(self.agent)
        return ({}, {}) if replay is None else replay_state(replay)

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        replay = backend_of(self.agent).replay(self.agent)
        if replay is not None:
            restore_replay(replay, arrays, state)


class FrozenPretrainedReward(RewardSource):
    def __init__(self, venv: VecEnv, rl: SACConfig | PPOConfig, model: FrozenReward, reward: RewardFn,
                 seed: int, device: str, classes: AgentClasses | None = None) -> None:
        self.model = model
        self.rewarded = LearnedRewardVecEnv(venv, reward, 1, device)
        self.normalized = (VecNormalize(self.rewarded, norm_obs=False, norm_reward=True, gamma=rl.gamma)
                           if model.normalize_reward else None)
        self.venv = self.normalized or self.rewarded
        self.agent = build_agent(rl, self.venv, seed, device, classes=classes)

    def learned_reward_stats(self) -> tuple[float, float]:
        return self.rewarded.take_reward_stats()

    def before_learning(self, trainer: Pretrainer) -> None:
        trainer.pretrain(self.model)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if self.normalized is None:
            return {}, {}
        rms = self.normalized.ret_rms
        return {"ret_rms/mean": np.asarray(rms.mean), "ret_rms/var": np.asarray(rms.var),
                "ret_rms/count": np.asarray(rms.count)}, {}

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        self.model.requires_grad_(False)
        if self.normalized is not None:
            rms = self.normalized.ret_rms
            rms.mean, rms.var = arrays["ret_rms/mean"], arrays["ret_rms/var"]
            rms.count = float(arrays["ret_rms/count"])


def reward_source(discriminator: Discriminator, venv: VecEnv, rl: RLConfig, reward: RewardFn, seed: int,
                  device: str, classes: AgentClasses | None = None) -> RewardSource:
    """The one place the source is chosen: by the model (frozen or learned) and the backend.
    ``classes`` (a method's own SAC variant or policy) reaches ``build_agent``, which refuses it
    for a backend other than SAC."""
    config = online(rl, "adversarial training")
    if isinstance(discriminator, FrozenReward):
        return FrozenPretrainedReward(venv, config, discriminator, reward, seed, device, classes)
    if ONLINE[config.algo].rewards_at == "replay":
        return ReplayRelabelling(venv, cast(SACConfig, config), reward, seed, device, classes)
    return CollectionTimeReward(venv, cast(PPOConfig, config), reward, seed, device, classes)
