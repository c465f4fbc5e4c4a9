"""Transitions of a uniformly random policy: the reference level of a task, and the inputs a
learned reward meets before the agent has learnt anything."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from difo_cli.data import ObsPairs
from difo_cli.envs.registry import TaskSpec, env_factory


def random_policy_pairs(spec: TaskSpec, n_envs: int, n_steps: int, seed: int) -> ObsPairs:
    """``n_envs × n_steps`` (s, s', terminal) of uniform random actions; s' of a finished episode
    is its terminal observation, not the reset observation that replaces it."""
    venv = DummyVecEnv([env_factory(spec)] * n_envs)
    venv.seed(seed)
    venv.action_space.seed(seed)
    obs, next_obs, terminals = [], [], []
    try:
        current = venv.reset()
        for _ in range(n_steps):
            actions = np.stack([venv.action_space.sample() for _ in range(n_envs)])
            new, _, dones, infos = venv.step(actions)
            successor = np.array(new, copy=True)
            for i in np.flatnonzero(dones):
                successor[i] = infos[i]["terminal_observation"]
            obs.append(np.array(current, copy=True))
            next_obs.append(successor)
            terminals.append(dones & ~np.array([i.get("TimeLimit.truncated", False) for i in infos]))
            current = new
    finally:
        venv.close()
    return ObsPairs(np.concatenate(obs), np.concatenate(next_obs), np.concatenate(terminals))
