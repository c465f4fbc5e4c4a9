"""Keep rate of the scripted CarRacing expert: return, agent steps and time per episode, per env seed.

The env is ``CarRacing-v3`` (no window; it still renders its 96x96 state pixels every frame) under
a frame-skip-2 wrapper, so an episode is at most 500 agent steps (the 1000-frame time limit).
An episode is kept as a demonstration when its return is at least 900.

    python benchmarks/carracing_expert.py --seeds 0-19
"""

from __future__ import annotations

import argparse
import time
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from difo_cli.envs.experts.carracing import CarRacingExpert

KEEP_RETURN = 900.0
FRAME_SKIP = 2


class FrameSkip(gym.Wrapper[Any, Any, Any, Any]):
    """Repeats each action for FRAME_SKIP frames, summing rewards and stopping at episode end."""

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        total = 0.0
        for _ in range(FRAME_SKIP):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            if terminated or truncated:
                break
        return obs, total, terminated, truncated, info


def parse_seeds(spec: str) -> list[int]:
    """'0-19' or '0,3,7' or a mix ('0-4,9')."""
    seeds: list[int] = []
    for part in spec.split(","):
        lo, _, hi = part.partition("-")
        seeds.extend(range(int(lo), int(hi or lo) + 1))
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", default="0-19", help="env seeds, e.g. 0-19 or 0,3,7")
    args = parser.parse_args()

    env = FrameSkip(gym.make("CarRacing-v3"))
    expert = CarRacingExpert(env, np.random.default_rng(0))
    returns = []
    print(f"{'seed':>4} {'return':>8} {'steps':>5} {'tiles':>9} {'s':>5}")
    for seed in parse_seeds(args.seeds):
        start = time.perf_counter()
        obs, _ = env.reset(seed=seed)
        expert.reset()
        episode_return, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(expert.act(obs))
            episode_return += float(reward)
            steps += 1
            done = terminated or truncated
        base: Any = env.unwrapped
        tiles = f"{base.tile_visited_count}/{len(base.track)}"
        print(f"{seed:>4} {episode_return:8.1f} {steps:>5} {tiles:>9} {time.perf_counter() - start:5.1f}")
        returns.append(episode_return)
    kept = np.asarray(returns) >= KEEP_RETURN
    print(f"keep rate (return >= {KEEP_RETURN:.0f}): {kept.mean():.0%} ({kept.sum()}/{len(returns)}), "
          f"mean return {np.mean(returns):.1f}")


if __name__ == "__main__":
    main()
