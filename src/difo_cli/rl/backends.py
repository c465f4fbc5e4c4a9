"""What differs between the RL algorithms difo's loops run, in one place (as SB3 splits its
off- and on-policy base classes): which optimisers and extra tensors a resume point holds, where
the learned reward reaches the agent, whether a round is long enough that a copy of its resume
point is held, and how to copy a config for evaluation. Outside ``rl/`` nothing asks which
algorithm an agent or a config is (tests/test_layout.py holds it); it asks its backend."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal

import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer

from difo_cli.rl.agents import PPOConfig, RLConfig, SACConfig


class Backend(ABC):
    """One RL algorithm as difo's trainers use it."""

    algo: ClassVar[str]
    # "replay": the reward is computed when a batch is drawn from the replay buffer (SAC, by the
    # discriminator as it is then); "collection": when the env step is taken (PPO's rollout).
    rewards_at: ClassVar[Literal["replay", "collection"]]
    # A round lasts minutes (a PPO rollout and its epochs): a copy of the resume point taken at
    # the rollout's start is held, to write if the run must stop before the next one.
    long_rounds: ClassVar[bool]

    @abstractmethod
    def optimizers(self, agent: Any) -> dict[str, torch.optim.Optimizer]:
        """The agent's optimisers by name, as a resume point keeps them."""

    def extra_state(self, agent: Any) -> dict[str, Any]:
        """Tensors of the agent beyond its policy and optimisers (SAC: its entropy coefficient)."""
        return {}

    def restore_extra(self, agent: Any, state: dict[str, Any]) -> None:  # noqa: B027 (optional)
        """Put back what :meth:`extra_state` saved."""

    def replay(self, agent: Any) -> ReplayBuffer | None:
        """The agent's replay buffer, which a resume point keeps; None for on-policy agents."""
        return None

    def for_evaluation(self, config: Any) -> Any:
        """The config an evaluation copy of the agent is built with (nothing it does not use)."""
        return config


class SACBackend(Backend):
    algo = "sac"
    rewards_at = "replay"
    long_rounds = False

    def optimizers(self, agent: SAC) -> dict[str, torch.optim.Optimizer]:
        found = {"actor": agent.actor.optimizer, "critic": agent.critic.optimizer}
        if agent.ent_coef_optimizer is not None:
            found["ent_coef"] = agent.ent_coef_optimizer
        return found

    def extra_state(self, agent: SAC) -> dict[str, Any]:
        return {} if agent.log_ent_coef is None else {"log_ent_coef": agent.log_ent_coef.detach().clone()}

    def restore_extra(self, agent: SAC, state: dict[str, Any]) -> None:
        if "log_ent_coef" in state and agent.log_ent_coef is not None:
            with torch.no_grad():
                agent.log_ent_coef.copy_(state["log_ent_coef"])

    def replay(self, agent: SAC) -> ReplayBuffer | None:
        return agent.replay_buffer

    def for_evaluation(self, config: SACConfig) -> SACConfig:
        return config.model_copy(update={"buffer_size": 1})  # no 1M-row buffer to evaluate a policy


class PPOBackend(Backend):
    algo = "ppo"
    rewards_at = "collection"
    long_rounds = True

    def optimizers(self, agent: PPO) -> dict[str, torch.optim.Optimizer]:
        return {"policy": agent.policy.optimizer}


BACKENDS: dict[str, Backend] = {"sac": SACBackend(), "ppo": PPOBackend()}


def backend_of(agent: BaseAlgorithm) -> Backend:
    """The backend of an SB3 agent difo built (a method's own SAC variant is SAC's)."""
    for cls, backend in ((SAC, BACKENDS["sac"]), (PPO, BACKENDS["ppo"])):
        if isinstance(agent, cls):
            return backend
    raise TypeError(f"no backend for {type(agent).__name__}")


def online(config: RLConfig, method: str) -> SACConfig | PPOConfig:
    """``config`` where a method runs an RL agent (SAC or PPO); else a ValueError naming it."""
    if isinstance(config, SACConfig | PPOConfig):
        return config
    raise ValueError(f"{method} runs an RL agent, not rl.algo {config.algo}")


def sac(config: RLConfig, method: str) -> SACConfig:
    """``config`` where a method is a SAC variant; else a ValueError naming it."""
    if isinstance(config, SACConfig):
        return config
    raise ValueError(f"{method} is a SAC variant; rl.algo {config.algo} cannot host it")


def for_evaluation(config: RLConfig) -> RLConfig:
    """The config an evaluation copy of a run's agent is built with."""
    return BACKENDS[config.algo].for_evaluation(config) if config.algo in BACKENDS else config
