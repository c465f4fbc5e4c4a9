"""Walker2d expert: PPO on the true reward (expert-sources.md: ~1,500 PPO steps/s here).

It trains with the stock termination (falling ends the episode, so it learns to stay up) and
is rolled out in the task's fixed-horizon variant (``terminate_when_unhealthy=False``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from difo_cli.envs.experts.trained import ExpertPolicy, PPOExpertTraining, TrainedExpertSpec


def make_training_env() -> gym.Env[Any, Any]:
    return gym.make("Walker2d-v5")


class WalkerExpert:
    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator, policy: ExpertPolicy) -> None:
        self.policy = policy

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.act(obs)

    def reset(self) -> None:
        pass


WALKER = TrainedExpertSpec(PPOExpertTraining(total_steps=2_000_000), make_training_env, WalkerExpert)
