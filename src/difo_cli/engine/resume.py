"""The state a resume point holds beyond the networks: SB3's counters, optimisers, replay
buffer and episode statistics, and the global RNGs. Everything is tensors, plain Python values
or NumPy arrays, so it loads with ``weights_only=True`` and ``allow_pickle=False``.

What is not restored is the envs' mid-episode state (MuJoCo's, the time limits'): a resumed run
starts fresh episodes, with the env seeds offset by the step count so that it is reproducible.
"""

from __future__ import annotations

import random
from collections import deque
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.buffers import ReplayBuffer

from difo_cli.rl.backends import backend_of

REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def rng_state() -> dict[str, Any]:
    np_state = np.random.get_state(legacy=False)
    return {
        "python": random.getstate(),
        "numpy": {"state": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                            for k, v in np_state["state"].items()},
                  **{k: v for k, v in np_state.items() if k != "state"}},
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else [],
    }


def restore_rng(state: dict[str, Any]) -> None:
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    np_state = dict(state["numpy"])
    np_state["state"] = {k: (np.asarray(v, np.uint32) if k == "key" else v)
                         for k, v in np_state["state"].items()}
    np.random.set_state(np_state)
    torch.set_rng_state(state["torch"])
    if state["cuda"] and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def agent_state(agent: SAC | PPO) -> dict[str, Any]:
    backend = backend_of(agent)
    state: dict[str, Any] = {
        "policy": agent.policy.state_dict(),
        "optimizers": {k: opt.state_dict() for k, opt in backend.optimizers(agent).items()},
        "num_timesteps": agent.num_timesteps, "n_updates": agent._n_updates,
        "episode_num": agent._episode_num,
        "ep_info": [{k: int(v) if k == "l" else float(v) for k, v in ep.items()}
                    for ep in agent.ep_info_buffer or []],
        "ep_success": [bool(s) for s in agent.ep_success_buffer or []],
        # PPO updates after the rollout whose row is logged: a resumed run's first row reads the
        # update before the resume point from here, as the uninterrupted run's does.
        "update_stats": {k: float(v) for k, v in agent.logger.name_to_value.items()
                         if k.startswith("train/")},
    }
    return {**state, **backend.extra_state(agent)}


def restore_agent(agent: SAC | PPO, state: dict[str, Any]) -> None:
    backend = backend_of(agent)
    agent.policy.load_state_dict(state["policy"])
    for name, opt in backend.optimizers(agent).items():
        opt.load_state_dict(state["optimizers"][name])
    backend.restore_extra(agent, state)
    agent.num_timesteps, agent._n_updates = state["num_timesteps"], state["n_updates"]
    agent._episode_num = state["episode_num"]
    window = agent._stats_window_size
    agent.ep_info_buffer = deque(state["ep_info"], maxlen=window)
    agent.ep_success_buffer = deque(state["ep_success"], maxlen=window)
    agent.logger.name_to_value.update(state.get("update_stats", {}))  # absent from older points


def ring_state(ring: Any, names: tuple[str, ...], capacity: int, prefix: str
               ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A ring buffer's part of a resume point: the filled rows of its arrays ``names`` (a buffer
    sized for a whole run, as the paper's 1M, is mostly empty for most of it), and where it stands
    (under ``prefix`` in the JSON state)."""
    upper = capacity if ring.full else ring.pos
    arrays = {f"{prefix}/{k}": getattr(ring, k)[:upper] for k in names}
    return arrays, {prefix: {"pos": ring.pos, "full": ring.full}}


def restore_ring(ring: Any, names: tuple[str, ...], capacity: int, prefix: str,
                 arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
    """Refill ``ring`` from what :func:`ring_state` saved, or from a resume point that holds
    every row (PPO's history before it held the filled rows alone)."""
    ring.pos, ring.full = int(state[prefix]["pos"]), bool(state[prefix]["full"])
    filled = capacity if ring.full else ring.pos
    for k in names:
        rows = arrays[f"{prefix}/{k}"]
        if len(rows) not in (filled, capacity):
            raise ValueError(f"the resume point holds {len(rows)} {prefix} rows; this buffer of "
                             f"capacity {capacity} has {filled} filled")
        getattr(ring, k)[: len(rows)] = rows


def replay_state(buffer: ReplayBuffer) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    return ring_state(buffer, REPLAY_ARRAYS, buffer.buffer_size, "replay")


def restore_replay(buffer: ReplayBuffer, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
    restore_ring(buffer, REPLAY_ARRAYS, buffer.buffer_size, "replay", arrays, state)
