"""SB3 agents built from a recipe's ``rl`` block."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor
from torch import nn

from difo_cli.envs.registry import TaskSpec, env_factory


class SACConfig(BaseModel):
    """SAC with the paper's round schedule: ``n_envs × train_freq`` transitions per round,
    then ``gradient_steps`` updates (official notes §2.1: 8 × 8 = 64 transitions, 8 steps)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    algo: Literal["sac"] = "sac"
    lr: Annotated[float, Field(gt=0)] = 3e-4
    batch_size: Annotated[int, Field(gt=0)] = 256
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.99
    tau: Annotated[float, Field(gt=0, le=1)] = 0.005
    buffer_size: Annotated[int, Field(gt=0)] = 1_000_000
    learning_starts: Annotated[int, Field(ge=0)] = 100
    ent_coef: str | float = "auto"
    net_arch: list[Annotated[int, Field(gt=0)]] = [256, 256, 256]
    n_envs: Annotated[int, Field(gt=0)] = 8
    train_freq: Annotated[int, Field(gt=0)] = Field(
        default=8, description="Env steps per env between updates (a round)."
    )
    gradient_steps: Annotated[int, Field(gt=0)] = 8


class PPOConfig(BaseModel):
    """PPO with the authors' imitation settings (official notes §5.4, ``ppo_il_door``): a round
    is one rollout of ``n_envs × n_steps`` transitions whose rewards the discriminator fixes at
    collection time; the discriminator samples the last ``disc_buffer_size`` transitions."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    algo: Literal["ppo"] = "ppo"
    lr: Annotated[float, Field(gt=0)] = 1e-4
    n_envs: Annotated[int, Field(gt=0)] = 8
    n_steps: Annotated[int, Field(gt=0)] = 256
    batch_size: Annotated[int, Field(gt=0)] = 128
    n_epochs: Annotated[int, Field(gt=0)] = 5
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.99
    gae_lambda: Annotated[float, Field(ge=0, le=1)] = 0.95
    clip_range: Annotated[float, Field(gt=0)] = 0.2
    ent_coef: Annotated[float, Field(ge=0)] = 0.0
    vf_coef: Annotated[float, Field(ge=0)] = 0.5
    max_grad_norm: Annotated[float, Field(gt=0)] = 0.6
    net_arch: list[Annotated[int, Field(gt=0)]] = [64, 64]
    disc_buffer_size: Annotated[int, Field(gt=0)] = 10_000


class SupervisedPolicyConfig(BaseModel):
    """No RL: a Gaussian MLP policy (SB3's ``ActorCriticPolicy``, as PPO's) fitted by the
    method itself (BC, BCO). ``n_envs`` is how many envs BCO collects its own data with."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    algo: Literal["supervised"] = "supervised"
    net_arch: list[Annotated[int, Field(gt=0)]] = [256, 256, 256]
    activation: Literal["tanh", "relu"] = Field(
        default="tanh", description="Hidden activation (SB3's default tanh; the paper's PointMaze uses relu)."
    )
    n_envs: Annotated[int, Field(gt=0)] = 8


RLConfig = Annotated[SACConfig | PPOConfig | SupervisedPolicyConfig, Field(discriminator="algo")]


def build_agent(
    config: SACConfig | PPOConfig | SupervisedPolicyConfig, venv: VecEnv, seed: int, device: str,
    replay_buffer_class: type[ReplayBuffer] = ReplayBuffer,
) -> SAC | PPO:
    """An SB3 agent that logs nowhere (difo writes its own metrics).

    ``replay_buffer_class`` is SAC's; PPO gets its rewards from the env it is given. A
    supervised policy is hosted by a PPO object that is never asked to learn, for its
    ``predict`` and its policy class. Image observations get SB3's ``CnnPolicy`` (NatureCNN,
    pixels / 255, as the paper's CarRacing), with ``net_arch`` after the 512 CNN features.
    """
    policy = "CnnPolicy" if is_image_space(venv.observation_space) else "MlpPolicy"
    # Fused Adam: one kernel per step instead of one per parameter tensor (CPU and CUDA).
    kwargs: dict[str, Any] = {"net_arch": list(config.net_arch), "optimizer_kwargs": {"fused": True}}
    agent: SAC | PPO
    if isinstance(config, SACConfig):
        agent = SAC(
            policy, venv, learning_rate=config.lr, buffer_size=config.buffer_size,
            learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
            gamma=config.gamma, train_freq=(config.train_freq, "step"),
            gradient_steps=config.gradient_steps, ent_coef=config.ent_coef,
            replay_buffer_class=replay_buffer_class, policy_kwargs=kwargs, seed=seed,
            device=device, verbose=0,
        )
    elif isinstance(config, SupervisedPolicyConfig):
        kwargs["activation_fn"] = {"tanh": nn.Tanh, "relu": nn.ReLU}[config.activation]
        agent = PPO(policy, venv, n_steps=2, batch_size=2, policy_kwargs=kwargs,
                    seed=seed, device=device, verbose=0)
    else:
        agent = PPO(
            policy, venv, learning_rate=config.lr, n_steps=config.n_steps,
            batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=config.gamma,
            gae_lambda=config.gae_lambda, clip_range=config.clip_range, ent_coef=config.ent_coef,
            vf_coef=config.vf_coef, max_grad_norm=config.max_grad_norm, policy_kwargs=kwargs,
            seed=seed, device=device, verbose=0,
        )
    agent.set_logger(Logger(folder=None, output_formats=[]))
    return agent


def make_vec_env(spec: TaskSpec, n_envs: int, seed: int) -> VecMonitor:
    """``n_envs`` copies of the task in one process (the envs are cheap next to the nets),
    seeded ``seed, seed + 1, …``; VecMonitor records true returns for logging."""
    venv = VecMonitor(DummyVecEnv([env_factory(spec)] * n_envs))
    venv.seed(seed)
    return venv
