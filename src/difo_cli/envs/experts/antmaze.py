"""AntMaze expert: a goal-reaching ant trained with PPO, driven by the maze's BFS waypoints.

As in the authors' expert (official notes §4.3), the low-level policy sees the 27-d ant
observation and the vector to its current waypoint, and a planner over the maze grid hands it
the waypoints. Ours differs in two ways, both to make it cheap to train here: the waypoint
vector is given in the torso's heading frame (so walking toward a target is the same skill in
every direction), and the policy is PPO, not SAC (expert-sources.md: SAC trains at ~91 steps/s
on this CPU).

The training env is an empty 7 × 7-cell arena (28 m square) with the maze's own ant, so the
physics and observation are exactly those of AntMaze. Each target lies 1–6 m away in a random
direction and lasts 100–300 steps, after which a new one is drawn; the reward is the speed
toward the target, plus Ant-v4's healthy bonus, minus half Ant-v4's control cost, plus a bonus
for standing within 0.5 m of it (the maze's success needs the ant to stay at the goal until the
last step). Turning over ends the episode. The first attempt used Ant-v4's termination (torso
height outside [0.2, 1.0]) and full control cost: random actions lift this ant's torso above 1.0
within ~100 steps, every step cost more than the healthy bonus paid, and PPO learned to hop at
the target and end the episode (500k steps, episodes of ~25 steps). Ending only on a flip,
halving the control cost and starting from a smaller action noise (σ 0.6) fix that.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from difo_cli.envs.experts.pointmaze import Cell, shortest_path_successors
from difo_cli.envs.experts.trained import ExpertPolicy, PPOExpertTraining, TrainedExpertSpec

ANT_OBS = 27
MAX_TARGET_DISTANCE = 6.0
ARENA = [[1] * 9] + [[1] + [0] * 7 + [1] for _ in range(7)] + [[1] * 9]


def heading(ant_obs: np.ndarray) -> float:
    """Torso yaw from the quaternion (w, x, y, z) at ant_obs[1:5] (ant_obs[0] is the height)."""
    w, x, y, z = ant_obs[1:5]
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def upright(ant_obs: np.ndarray) -> float:
    """The z component of the torso's up axis: 1 standing, below 0 on its back."""
    _, x, y, _ = ant_obs[1:5]
    return float(1 - 2 * (x * x + y * y))


def policy_input(ant_obs: np.ndarray, xy: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 27-d ant observation and the target in the torso's heading frame, at most 6 m long."""
    d = target - xy
    dist = float(np.linalg.norm(d))
    if dist > MAX_TARGET_DISTANCE:
        d = d * (MAX_TARGET_DISTANCE / dist)
    yaw = heading(ant_obs)
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    return np.concatenate([ant_obs, local]).astype(np.float32)


class AntGoalReachEnv(gym.Env[np.ndarray, np.ndarray]):
    """Walk to a moving target in an empty arena (the expert policy's training env)."""

    HOLD_RADIUS, HOLD_BONUS, HEALTHY, CTRL_COST = 0.5, 1.0, 1.0, 0.25

    def __init__(self, max_steps: int = 1000) -> None:
        from gymnasium_robotics.envs.maze.ant_maze_v4 import AntMazeEnv

        self.maze_env = AntMazeEnv(maze_map=ARENA, continuing_task=True)
        self.action_space = self.maze_env.action_space
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (ANT_OBS + 2,), np.float32)
        self.max_steps = max_steps
        half = (len(ARENA) - 2) * self.maze_env.maze.maze_size_scaling / 2
        self.bound = half - 1.0
        self._target = np.zeros(2)
        self._t = self._switch_at = 0
        self._obs: dict[str, np.ndarray] = {}

    def _new_target(self, xy: np.ndarray) -> None:
        for _ in range(100):
            angle = self.np_random.uniform(-np.pi, np.pi)
            distance = self.np_random.uniform(1.0, MAX_TARGET_DISTANCE)
            target = xy + distance * np.array([np.cos(angle), np.sin(angle)])
            if np.all(np.abs(target) <= self.bound):
                break
        self._target = np.clip(target, -self.bound, self.bound)
        self._switch_at = self._t + int(self.np_random.integers(100, 301))

    def _policy_obs(self) -> np.ndarray:
        return policy_input(self._obs["observation"], self._obs["achieved_goal"], self._target)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._obs, _ = self.maze_env.reset(seed=int(self.np_random.integers(2**31)))
        self._t = 0
        self._new_target(self._obs["achieved_goal"])
        return self._policy_obs(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        before = float(np.linalg.norm(self._target - self._obs["achieved_goal"]))
        self._obs, *_ = self.maze_env.step(action)
        self._t += 1
        after = float(np.linalg.norm(self._target - self._obs["achieved_goal"]))
        ant = self.maze_env.ant_env
        reward = ((before - after) / ant.dt + self.HEALTHY + self.HOLD_BONUS * (after < self.HOLD_RADIUS)
                  - self.CTRL_COST * float(np.sum(np.square(action))))
        if self._t >= self._switch_at:
            self._new_target(self._obs["achieved_goal"])
        flipped = upright(self._obs["observation"]) < 0
        return self._policy_obs(), reward, flipped, self._t >= self.max_steps, {}

    def close(self) -> None:
        self.maze_env.close()


class AntMazeExpert:
    """Acts on the 31-d AntMaze state (27 ant, desired goal 2, achieved goal 2).

    At each new goal it plans the centreline of a shortest cell path (BFS over the maze grid,
    cell centres moved by a small random offset, then the exact goal) and then pursues the point
    ``lookahead`` metres ahead of the ant's closest point on it, which keeps the ant near the
    corridor's middle and off the walls. Within ``hold_distance`` of the goal it feeds the
    policy the goal vector times ``hold_gain``: the policy was trained to stand within 0.5 m of
    its target, and the maze's success needs 0.45. ``action_noise`` adds Gaussian noise to the
    policy's (deterministic) action, for diverse demos.

    Measured before choosing these (policy at 4M steps, 30 episodes each, env seeds 1000+):
    cell-centre waypoints switched within 1 m gave 15/20 with σ 0.1 and 11/20 without noise;
    pursuit with lookahead 2 m 15/30, 3 m with hold gain 2 23/30, 4 m with gain 3 21/30.
    """

    def __init__(self, env: gym.Env[Any, Any], rng: np.random.Generator, policy: ExpertPolicy,
                 action_noise: float = 0.1, waypoint_jitter: float = 0.2, lookahead: float = 3.0,
                 hold_distance: float = 1.5, hold_gain: float = 2.0) -> None:
        self.maze = env.unwrapped.maze  # type: ignore[attr-defined]
        self.rng, self.policy = rng, policy
        self.action_noise, self.waypoint_jitter = action_noise, waypoint_jitter
        self.lookahead, self.hold_distance, self.hold_gain = lookahead, hold_distance, hold_gain
        self._goal: np.ndarray | None = None
        self._path = np.zeros((0, 2))

    def _rowcol(self, xy: np.ndarray) -> Cell:
        r, c = self.maze.cell_xy_to_rowcol(xy)
        return int(r), int(c)

    def _plan(self, goal: np.ndarray, xy: np.ndarray) -> None:
        self._goal = goal.copy()
        successors = shortest_path_successors(self.maze.maze_map, self._rowcol(goal))
        cell, goal_cell = self._rowcol(xy), self._rowcol(goal)
        points = [np.asarray(xy, float)]
        while cell != goal_cell and cell in successors:
            cell = successors[cell]
            if cell != goal_cell:
                centre = np.asarray(self.maze.cell_rowcol_to_xy(np.array(cell)), float)
                points.append(centre + self.rng.uniform(-self.waypoint_jitter, self.waypoint_jitter, 2))
        points.append(np.asarray(goal, float))
        self._path = np.array(points)

    def _pursuit_point(self, xy: np.ndarray) -> np.ndarray:
        """The point ``lookahead`` metres along the path beyond the one closest to ``xy``."""
        starts, ends = self._path[:-1], self._path[1:]
        seg = ends - starts
        lengths2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-9)
        t = np.clip(np.einsum("ij,ij->i", xy - starts, seg) / lengths2, 0, 1)
        closest = starts + t[:, None] * seg
        i = int(np.argmin(np.linalg.norm(closest - xy, axis=1)))
        point, left = closest[i], self.lookahead
        for end in self._path[i + 1:]:
            step = float(np.linalg.norm(end - point))
            if step >= left:
                return point + (end - point) * (left / step)
            left -= step
            point = end
        return self._path[-1]

    def act(self, obs: np.ndarray) -> np.ndarray:
        ant_obs, goal, xy = obs[:ANT_OBS], obs[ANT_OBS:ANT_OBS + 2], obs[ANT_OBS + 2:ANT_OBS + 4]
        if self._goal is None or np.linalg.norm(goal - self._goal) > 1e-3:
            self._plan(goal, xy)
        target = self._pursuit_point(xy)
        if np.linalg.norm(goal - xy) < self.hold_distance and np.allclose(target, goal):
            target = xy + self.hold_gain * (goal - xy)
        action = self.policy.act(policy_input(ant_obs, xy, target))
        action = action + self.action_noise * self.rng.standard_normal(action.shape)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def reset(self) -> None:
        self._goal = None


ANTMAZE = TrainedExpertSpec(
    PPOExpertTraining(total_steps=4_000_000, n_envs=8, n_steps=256, batch_size=256,
                      net_arch=(256, 256), log_std_init=-0.5, checkpoint_every=100_000),
    AntGoalReachEnv, AntMazeExpert,
)
