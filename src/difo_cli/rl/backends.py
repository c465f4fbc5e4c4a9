"""What differs between the algorithms difo's loops run, in one place (as SB3 splits its off-
and on-policy base classes): how each builds its agent; for the RL algorithms, which optimisers
and extra tensors a resume point holds, where the learned reward reaches the agent, whether a
round is long enough that a copy of its resume point is held, and how to copy a config for
evaluation. Outside ``rl/`` nothing asks which algorithm an agent or a config is
(tests/test_layout.py holds it); it asks its backend."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal, overload

import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from difo_cli.rl.agents import (
    Agent,
    AgentClasses,
    PPOConfig,
    RLConfig,
    SACConfig,
    SupervisedAgent,
    SupervisedPolicyConfig,
    policy_setup,
    quiet,
)


class Backend(ABC):
    """One algorithm as difo's trainers use it."""

    algo: ClassVar[str]

    @abstractmethod
    def build(self, config: Any, venv: VecEnv, seed: int, device: str,
              replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
              classes: AgentClasses | None = None) -> Agent:
        """The agent on ``venv``. ``replay_buffer_class`` and ``classes`` (a method's own SAC
        variant and policy) are SAC's; another backend refuses a ``classes`` that is not SB3's."""

    def for_evaluation(self, config: Any) -> Any:
        """The config an evaluation copy of the agent is built with (nothing it does not use)."""
        return config

    def _sb3_classes_only(self, classes: AgentClasses | None) -> None:
        if classes is not None and not classes.is_default:
            raise ValueError(f"this method's agent is a SAC variant; rl.algo {self.algo} cannot host it")


class OnlineBackend(Backend):
    """An RL algorithm: SB3's own ``learn`` trains the agent on the reward difo gives it."""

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

    def restore_extra(self, agent: Any, state: dict[str, Any]) -> None:
        """Put back what :meth:`extra_state` saved."""

    def replay(self, agent: Any) -> ReplayBuffer | None:
        """The agent's replay buffer, which a resume point keeps; None for on-policy agents."""
        return None


class SACBackend(OnlineBackend):
    algo = "sac"
    rewards_at = "replay"
    long_rounds = False

    def build(self, config: SACConfig, venv: VecEnv, seed: int, device: str,
              replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
              classes: AgentClasses | None = None) -> SAC:
        classes = classes or AgentClasses()
        policy, kwargs = policy_setup(config, venv, classes.policy_kwargs)
        agent = classes.sac_class(
            classes.policy_class or policy, venv, learning_rate=config.lr, buffer_size=config.buffer_size,
            learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
            gamma=config.gamma, train_freq=(config.train_freq, "step"),
            gradient_steps=config.gradient_steps, ent_coef=config.ent_coef,
            replay_buffer_class=replay_buffer_class, policy_kwargs=kwargs, seed=seed,
            device=device, verbose=0,
        )
        quiet(agent)
        return agent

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


class PPOBackend(OnlineBackend):
    algo = "ppo"
    rewards_at = "collection"
    long_rounds = True

    def build(self, config: PPOConfig, venv: VecEnv, seed: int, device: str,
              replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
              classes: AgentClasses | None = None) -> PPO:
        """PPO gets its rewards from the env it is given and takes no other classes."""
        self._sb3_classes_only(classes)
        policy, kwargs = policy_setup(config, venv, {"log_std_init": config.log_std_init})
        agent = PPO(
            policy, venv, learning_rate=config.lr, n_steps=config.n_steps,
            batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=config.gamma,
            gae_lambda=config.gae_lambda, clip_range=config.clip_range, ent_coef=config.ent_coef,
            vf_coef=config.vf_coef, max_grad_norm=config.max_grad_norm, policy_kwargs=kwargs,
            seed=seed, device=device, verbose=0,
        )
        quiet(agent)
        return agent

    def optimizers(self, agent: PPO) -> dict[str, torch.optim.Optimizer]:
        return {"policy": agent.policy.optimizer}


class SupervisedBackend(Backend):
    """No RL: the method fits the policy itself (BC, BCO); it never learns from a reward."""

    algo = "supervised"

    def build(self, config: SupervisedPolicyConfig, venv: VecEnv, seed: int, device: str,
              replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
              classes: AgentClasses | None = None) -> SupervisedAgent:
        self._sb3_classes_only(classes)
        activation = {"tanh": nn.Tanh, "relu": nn.ReLU}[config.activation]
        policy, kwargs = policy_setup(config, venv, {"activation_fn": activation})
        policy_class = ActorCriticCnnPolicy if policy == "CnnPolicy" else ActorCriticPolicy
        return SupervisedAgent(venv, seed, device, policy_class, kwargs)


SAC_BACKEND, PPO_BACKEND, SUPERVISED_BACKEND = SACBackend(), PPOBackend(), SupervisedBackend()
BACKENDS: dict[str, Backend] = {b.algo: b for b in (SAC_BACKEND, PPO_BACKEND, SUPERVISED_BACKEND)}
ONLINE: dict[str, OnlineBackend] = {b.algo: b for b in (SAC_BACKEND, PPO_BACKEND)}


@overload
def build_agent(config: SACConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ..., classes: AgentClasses | None = ...) -> SAC: ...
@overload
def build_agent(config: PPOConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ..., classes: AgentClasses | None = ...) -> PPO: ...
@overload
def build_agent(config: SACConfig | PPOConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ..., classes: AgentClasses | None = ...
                ) -> SAC | PPO: ...
@overload
def build_agent(config: SupervisedPolicyConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ..., classes: AgentClasses | None = ...
                ) -> SupervisedAgent: ...
@overload
def build_agent(config: RLConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ..., classes: AgentClasses | None = ...
                ) -> Agent: ...
def build_agent(config: RLConfig, venv: VecEnv, seed: int, device: str,
                replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
                classes: AgentClasses | None = None) -> Agent:
    """The agent the config's backend builds on ``venv``."""
    return BACKENDS[config.algo].build(config, venv, seed, device, replay_buffer_class, classes)


def backend_of(agent: BaseAlgorithm) -> OnlineBackend:
    """The backend of an RL agent difo built (a method's own SAC variant is SAC's)."""
    for cls, backend in ((SAC, SAC_BACKEND), (PPO, PPO_BACKEND)):
        if isinstance(agent, cls):
            return backend
    raise TypeError(f"no RL backend for {type(agent).__name__}")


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


def supervised(config: RLConfig, method: str) -> SupervisedPolicyConfig:
    """``config`` where a method fits its policy itself; else a ValueError naming it."""
    if isinstance(config, SupervisedPolicyConfig):
        return config
    raise ValueError(f"{method} fits its policy itself; rl.algo {config.algo} is an RL algorithm")


def for_evaluation(config: RLConfig) -> RLConfig:
    """The config an evaluation copy of a run's agent is built with."""
    return BACKENDS[config.algo].for_evaluation(config)
