"""CloseDrawer's random level and its expert for boxes of initial hand positions (issue 29).

Meta-World starts the hand at one pose, 5 cm above the open drawer's handle; the paper
randomizes the robot's initial pose, and its curves start near 5% where a random policy closes
our drawer in 11% of the episodes. For each box (``DrawerCloseEnv(hand_init_range=...)``), a
uniform-random policy's success at step 100 and the scripted expert's:

    python benchmarks/drawer_hand_boxes.py --episodes 200 --expert-episodes 20
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from functools import partial

import numpy as np

from difo_cli.envs.drawer import DrawerCloseEnv
from difo_cli.envs.experts.drawer import DrawerExpert
from difo_cli.envs.registry import get_task

BOXES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]] | None] = {
    "fixed (Meta-World's)": None,
    "x ± 0.1": ((-0.1, 0.6, 0.2), (0.1, 0.6, 0.2)),
    "z 0.2–0.25": ((0.0, 0.6, 0.2), (0.0, 0.6, 0.25)),
    "x ± 0.1, z 0.2–0.25": ((-0.1, 0.6, 0.2), (0.1, 0.6, 0.25)),
    "y 0.5–0.7": ((0.0, 0.5, 0.2), (0.0, 0.7, 0.2)),
    "x ± 0.1, y 0.55–0.65, z 0.2–0.25": ((-0.1, 0.55, 0.2), (0.1, 0.65, 0.25)),
    "x ± 0.1, y 0.5–0.7, z 0.15–0.3": ((-0.1, 0.5, 0.15), (0.1, 0.7, 0.3)),
}


def success_rate(env: DrawerCloseEnv, act: Callable[[], np.ndarray], episodes: int, seed: int) -> float:
    """Success at the task's last step, as training counts it, over seeded episodes."""
    horizon = get_task("drawer").horizon
    wins = 0
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        for _ in range(horizon):
            *_, info = env.step(act())
        wins += bool(info["success"])
    return wins / episodes


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=200, help="random-policy episodes per box")
    parser.add_argument("--expert-episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"{'initial hand box':36s} {'random policy':>14s} {'expert':>8s}")
    for name, box in BOXES.items():
        env = DrawerCloseEnv(hand_init_range=box)
        try:
            random = success_rate(env, lambda: rng.uniform(-1, 1, 4).astype(np.float32),
                                  args.episodes, args.seed)
            expert = partial(DrawerExpert(env, rng).act, np.empty(0))
            scripted = success_rate(env, expert, args.expert_episodes, args.seed)
        finally:
            env.close()
        print(f"{name:36s} {random:14.1%} {scripted:8.0%}", flush=True)


if __name__ == "__main__":
    main()
