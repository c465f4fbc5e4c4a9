"""Sample next states from a trained model of s' given s: DIFO's (paper §5.4, Fig. 5 and 6b).

Trajectories are generated autoregressively — ŝ_{t+1} ~ p_φ(· | ŝ_t, c_E) — from the initial
states of expert demos, and saved next to the expert trajectories they start from.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from difo_cli.data import DemoSet
from difo_cli.envs.registry import TaskSpec, make_env
from difo_cli.rewards.nets import NextStateSampler


def rollouts(
    model: NextStateSampler, demos: DemoSet, n_trajectories: int, length: int, n_steps: int | None,
    device: str,
) -> tuple[np.ndarray, np.ndarray]:
    """(expert, generated), each (N, length + 1, D); generation starts at the expert's s_0."""
    trajs = demos.trajectories[:n_trajectories]
    length = min([length, *(len(t) for t in trajs)])
    expert = np.stack([t.obs[: length + 1] for t in trajs]).astype(np.float32)
    states = [torch.as_tensor(expert[:, 0], device=device)]
    for _ in range(length):
        states.append(model.sample_next_obs(states[-1], n_steps))
    return expert, torch.stack(states, dim=1).cpu().numpy()


def one_step_pairs(
    model: NextStateSampler, obs: np.ndarray, n_steps: int | None, device: str
) -> np.ndarray:
    """ŝ' for each given s (B, D): the generated distribution of Fig. 6b."""
    return model.sample_next_obs(torch.as_tensor(obs, device=device), n_steps).cpu().numpy()


def maze_walls(task: TaskSpec) -> np.ndarray:
    """Wall cells of a maze task as rectangles (K, 4) = x0, y0, x1, y1; empty otherwise."""
    env = make_env(task)
    maze: Any = getattr(env.unwrapped, "maze", None)
    walls = []
    if maze is not None:
        half = maze.maze_size_scaling / 2
        for r, row in enumerate(maze.maze_map):
            for c, cell in enumerate(row):
                if cell == 1:
                    x, y = maze.cell_rowcol_to_xy(np.array([r, c]))
                    walls.append([x - half, y - half, x + half, y + half])
    env.close()
    return np.asarray(walls, np.float32).reshape(-1, 4)

