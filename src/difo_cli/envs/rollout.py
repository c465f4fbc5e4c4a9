"""State-only transitions of a policy on vectorised envs: a uniformly random policy's are the
reference level of a task and the inputs a learned reward meets before the agent has learnt
anything; a trained policy's are what its reward is computed on."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from difo_cli.data import ObsPairs
from difo_cli.envs.registry import TaskSpec, env_factory


def rollout_pairs(venv: VecEnv, act: Callable[[np.ndarray], np.ndarray], n_steps: int) -> ObsPairs:
    """``n_steps`` steps of every env under ``act(obs)``, as (s, s', terminal); s' of a finished
    episode is its terminal observation, not the reset observation that replaces it, and a time
    limit is not a termination."""
    obs, next_obs, terminals = [], [], []
    current = np.asarray(venv.reset())
    for _ in range(n_steps):
        new, _, dones, infos = venv.step(act(current))
        successor = np.array(new, copy=True)
        for i in np.flatnonzero(dones):
            successor[i] = infos[i]["terminal_observation"]
        obs.append(np.array(current, copy=True))
        next_obs.append(successor)
        terminals.append(dones & ~np.array([i.get("TimeLimit.truncated", False) for i in infos]))
        current = np.asarray(new)
    return ObsPairs(np.concatenate(obs), np.concatenate(next_obs), np.concatenate(terminals))


def random_policy_pairs(spec: TaskSpec, n_envs: int, n_steps: int, seed: int) -> ObsPairs:
    """``n_envs × n_steps`` transitions of uniform random actions, seeded."""
    venv = DummyVecEnv([env_factory(spec)] * n_envs)
    venv.seed(seed)
    venv.action_space.seed(seed)
    try:
        return rollout_pairs(venv, lambda o: np.stack([venv.action_space.sample() for _ in o]), n_steps)
    finally:
        venv.close()
