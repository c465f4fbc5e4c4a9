"""Scripted PointMaze expert: breadth-first search over the maze grid, then a PD controller.

Each step the ball heads for the centre of the next cell on a shortest path to the goal cell
(the exact goal once it is in or next to the goal cell): a = clip(10·(target − pos) − vel).
Optional waypoint jitter and Gaussian action noise add diversity (official notes §4.3;
expert-sources.md measured 30/30 successes without either).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np

Cell = tuple[int, int]


def shortest_path_successors(maze_map: list[list[int]], goal: Cell) -> dict[Cell, Cell]:
    """For every free cell, the neighbour one step closer to ``goal`` (BFS from the goal)."""
    rows, cols = len(maze_map), len(maze_map[0])
    nxt: dict[Cell, Cell] = {goal: goal}
    queue = deque([goal])
    while queue:
        r, c = queue.popleft()
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            n = (r + dr, c + dc)
            if 0 <= n[0] < rows and 0 <= n[1] < cols and maze_map[n[0]][n[1]] != 1 and n not in nxt:
                nxt[n] = (r, c)
                queue.append(n)
    return nxt


class PointMazeExpert:
    """Acts on the flat 8-d state (x, y, vx, vy, goal_x, goal_y, achieved_x, achieved_y)."""

    def __init__(
        self, env: gym.Env[Any, Any], rng: np.random.Generator,
        action_noise: float = 0.1, waypoint_jitter: float = 0.1,
    ) -> None:
        self.maze = env.unwrapped.maze  # type: ignore[attr-defined]
        self.rng = rng
        self.action_noise, self.waypoint_jitter = action_noise, waypoint_jitter
        self._goal: np.ndarray | None = None
        self._successors: dict[Cell, Cell] = {}
        self._offsets: dict[Cell, np.ndarray] = {}

    def _cell(self, xy: np.ndarray) -> Cell:
        r, c = self.maze.cell_xy_to_rowcol(xy)
        return int(r), int(c)

    def _plan(self, goal: np.ndarray) -> None:
        self._goal = goal.copy()
        self._successors = shortest_path_successors(self.maze.maze_map, self._cell(goal))
        j = self.waypoint_jitter
        self._offsets = {c: self.rng.uniform(-j, j, 2) for c in self._successors}

    def act(self, obs: np.ndarray) -> np.ndarray:
        pos, vel, goal = obs[0:2], obs[2:4], obs[4:6]
        if self._goal is None or np.linalg.norm(goal - self._goal) > 1e-3:
            self._plan(goal)
        here = self._cell(pos)
        goal_cell = self._cell(goal)
        step = self._successors.get(here, goal_cell)
        if here == goal_cell or step == goal_cell:
            target = goal
        else:
            target = self.maze.cell_rowcol_to_xy(np.array(step)) + self._offsets[step]
        action = 10.0 * (target - pos) - 1.0 * vel
        action = action + self.action_noise * self.rng.standard_normal(2)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def reset(self) -> None:
        self._goal = None
