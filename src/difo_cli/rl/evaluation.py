"""Policy evaluation on a separate vectorised env."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.type_aliases import PolicyPredictor
from stable_baselines3.common.vec_env import VecEnv


class EvalResult(NamedTuple):
    return_mean: float
    return_std: float
    success_rate: float
    length_mean: float
    n_episodes: int


def evaluate(agent: PolicyPredictor, venv: VecEnv, n_episodes: int, deterministic: bool) -> EvalResult:
    """Mean true return and success over ``n_episodes`` (success read at each episode's end;
    NaN for tasks without a success flag)."""
    successes: list[bool] = []

    def on_step(locals_: dict[str, Any], _globals: dict[str, Any]) -> None:
        if locals_["done"] and "is_success" in locals_["info"]:
            successes.append(bool(locals_["info"]["is_success"]))

    returns, lengths = evaluate_policy(
        agent, venv, n_eval_episodes=n_episodes, deterministic=deterministic,
        return_episode_rewards=True, callback=on_step, warn=False,
    )
    r = np.asarray(returns, np.float64)
    return EvalResult(
        return_mean=float(r.mean()), return_std=float(r.std()),
        success_rate=float(np.mean(successes)) if successes else float("nan"),
        length_mean=float(np.mean(lengths)), n_episodes=len(r),
    )
