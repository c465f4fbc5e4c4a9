"""The RL settings of a recipe's ``rl`` block, and the parts every agent difo builds shares: its
policy's setup, its observation normaliser, its envs (the agents themselves: ``rl/backends.py``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal, Protocol

import numpy as np
import torch
from gymnasium import spaces
from pydantic import BaseModel, ConfigDict, Field
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.preprocessing import get_flattened_obs_dim, is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PolicyPredictor
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor
from stable_baselines3.sac.policies import SACPolicy

from difo_cli.envs.registry import TaskSpec, env_factory


class RunningObsNorm(BaseFeaturesExtractor):
    """Observations standardised by running statistics inside the policy (the authors wrap every
    state-based policy in ``RunningNorm``, official notes §1.3, §5.1), clipped to ±10 as SB3's
    ``VecNormalize`` does.

    Statistics update on every forward pass in training mode — SB3 switches the policy to
    training mode only for its gradient updates, so they follow the batches the policy learns
    from — and are frozen in evaluation mode (collection, ``predict``). They are buffers named
    ``running_*``: they travel in the policy's state dict (checkpoints, resume points) and SAC
    copies them to its target critic. The env, and so the replay buffer the discriminator
    relabels from, keeps raw observations.
    """

    running_mean: torch.Tensor
    running_var: torch.Tensor
    running_count: torch.Tensor

    def __init__(self, observation_space: spaces.Box, clip: float = 10.0, eps: float = 1e-8) -> None:
        super().__init__(observation_space, features_dim=get_flattened_obs_dim(observation_space))
        self.clip, self.eps = clip, eps
        shape = observation_space.shape
        self.register_buffer("running_mean", torch.zeros(shape))
        self.register_buffer("running_var", torch.ones(shape))
        self.register_buffer("running_count", torch.tensor(1e-4, dtype=torch.float64))

    @torch.no_grad()
    def _update(self, x: torch.Tensor) -> None:
        """Chan et al.'s parallel mean/variance update with a batch, as SB3's RunningMeanStd."""
        total = self.running_count + len(x)
        w_old, w_new = (self.running_count / total).float(), (len(x) / total).float()
        delta = x.mean(dim=0) - self.running_mean
        self.running_var.copy_(self.running_var * w_old + x.var(dim=0, unbiased=False) * w_new
                               + delta.pow(2) * w_old * w_new)
        self.running_mean.add_(delta * w_new)
        self.running_count.copy_(total)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if self.training:
            self._update(obs)
        z = (obs - self.running_mean) / torch.sqrt(self.running_var + self.eps)
        return z.clamp(-self.clip, self.clip).flatten(1)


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
    normalize_obs: bool = Field(
        default=True, description="Running mean/std normalisation of vector observations inside "
        "the policy (the authors' RunningNorm); pixels are always scaled by 1/255 instead."
    )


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
    log_std_init: float = Field(
        default=0.0, description="The Gaussian policy's initial log action std (SB3's default 0, "
        "the authors'): with ent_coef 0 it barely moves in 100k steps, so it sets how far the "
        "sampled actions stray from the mean policy's."
    )
    disc_buffer_size: Annotated[int, Field(gt=0)] = 10_000
    normalize_obs: bool = Field(
        default=True, description="Running mean/std normalisation of vector observations inside "
        "the policy (the authors' RunningNorm); pixels are always scaled by 1/255 instead."
    )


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
    normalize_obs: bool = Field(
        default=True, description="Running mean/std normalisation of vector observations inside "
        "the policy (the authors' RunningNorm); pixels are always scaled by 1/255 instead."
    )


RLConfig = Annotated[SACConfig | PPOConfig | SupervisedPolicyConfig, Field(discriminator="algo")]


@dataclass(frozen=True)
class AgentClasses:
    """What a method swaps into SB3's SAC: its own subclass (a different update, e.g. IQ-Learn's
    critic objective) and its own policy class (DePO's planner + inverse model), with extra
    keyword arguments for that policy. The defaults are SB3's SAC and its Mlp/Cnn policy."""

    sac_class: type[SAC] = SAC
    policy_class: type[SACPolicy] | None = None
    policy_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def is_default(self) -> bool:
        return self == AgentClasses()


class Agent(PolicyPredictor, Protocol):
    """What difo asks of any agent it built: act (evaluation, films), its policy (checkpoints)
    and the envs and spaces it was built on."""

    @property
    def policy(self) -> BasePolicy: ...

    @property
    def observation_space(self) -> spaces.Space[Any]: ...

    @property
    def action_space(self) -> spaces.Space[Any]: ...

    def get_env(self) -> VecEnv | None: ...


def policy_setup(config: SACConfig | PPOConfig | SupervisedPolicyConfig, venv: VecEnv,
                 extra: dict[str, Any]) -> tuple[Literal["CnnPolicy", "MlpPolicy"], dict[str, Any]]:
    """SB3's policy for the observations, and the keyword arguments every backend's policy takes.
    Image observations get SB3's ``CnnPolicy`` (NatureCNN, pixels / 255, as the paper's
    CarRacing), with ``net_arch`` after the 512 CNN features; vector observations go through
    :class:`RunningObsNorm` when ``normalize_obs``."""
    pixels = is_image_space(venv.observation_space)
    # Fused Adam: one kernel per step instead of one per parameter tensor (CPU and CUDA).
    kwargs: dict[str, Any] = {"net_arch": list(config.net_arch), "optimizer_kwargs": {"fused": True}, **extra}
    if config.normalize_obs and not pixels:
        kwargs["features_extractor_class"] = RunningObsNorm
    return ("CnnPolicy" if pixels else "MlpPolicy"), kwargs


def quiet(agent: BaseAlgorithm) -> None:
    """An SB3 agent that logs nowhere (difo writes its own metrics)."""
    agent.set_logger(Logger(folder=None, output_formats=[]))


PPO_DEFAULT_LR = 3e-4  # what PPO gives the policy it builds, when not told otherwise


class SupervisedAgent:
    """A policy its method fits itself (BC, BCO): SB3's ``ActorCriticPolicy`` (PPO's), with no RL
    algorithm behind it. It is seeded and built as PPO builds its policy, so its initial weights
    are the ones PPO would draw, and it acts as an SB3 agent does."""

    def __init__(self, venv: VecEnv, seed: int, device: str, policy_class: type[ActorCriticPolicy],
                 kwargs: dict[str, Any]) -> None:
        set_random_seed(seed, using_cuda=torch.device(device).type == "cuda")
        venv.action_space.seed(seed)
        venv.seed(seed)
        self.env, self.observation_space, self.action_space = venv, venv.observation_space, venv.action_space
        self._policy = policy_class(venv.observation_space, venv.action_space, lambda _: PPO_DEFAULT_LR,
                                    **kwargs).to(device)

    @property
    def policy(self) -> ActorCriticPolicy:
        return self._policy

    def get_env(self) -> VecEnv:
        return self.env

    def predict(self, observation: np.ndarray | dict[str, np.ndarray],
                state: tuple[np.ndarray, ...] | None = None, episode_start: np.ndarray | None = None,
                deterministic: bool = False) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        return self._policy.predict(observation, state, episode_start, deterministic)


def derived_seed(seed: int, *stream: int) -> int:
    """A seed for one named stream of run ``seed`` (evaluation, a resumed segment), independent
    of every other run's and stream's."""
    return int(np.random.SeedSequence([seed, *stream]).generate_state(1)[0])


class IndependentlySeededVecEnv(DummyVecEnv):
    """``seed(s)`` gives env i the i-th child of ``SeedSequence(s)``, not SB3's ``s + i``: with
    ``s + i``, runs seeded s and s + 1 share 7 of their 8 env streams and the spread over seeds
    is understated (issue 12). SB3's algorithms call ``seed`` when built, so this is where the
    per-env seeds must come from."""

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is None:
            return super().seed(seed)
        children = np.random.SeedSequence(seed).spawn(self.num_envs)
        self._seeds = [int(c.generate_state(1)[0]) for c in children]
        return self._seeds


def make_vec_env(spec: TaskSpec, n_envs: int, seed: int) -> VecMonitor:
    """``n_envs`` copies of the task in one process (the envs are cheap next to the nets), with
    independent per-env seeds; VecMonitor records true returns for logging."""
    venv = VecMonitor(IndependentlySeededVecEnv([env_factory(spec)] * n_envs))
    venv.seed(seed)
    return venv
