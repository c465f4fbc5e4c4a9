"""How much of a PPO policy's success its sampling noise hides (issue 29): a run's checkpoint, its
mean policy sampled with the action std it learnt and with that std scaled down, and the share of
episodes that end in success for each, beside the mean action's.

    python benchmarks/success_by_action_std.py RUN --checkpoint at-80pct --episodes 24

With ``ent_coef`` 0 PPO's action std hardly moves in 100k steps (1.0 -> 0.98 on CloseDrawer), so
the training-episode curve, the paper's measure, is the success of the mean policy blurred by
noise of the size of the action range. Every row replays the same env seeds.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch

from difo_cli.rl.evaluation import evaluate
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows.evaluation import agent_envs, load_policy
from difo_cli.workflows.process import seed_everything


def success_rate(run: RunDir, checkpoint: str, log_std_shift: float | None, episodes: int,
                 n_envs: int, seed: int) -> tuple[float, float]:
    """(the share of ``episodes`` episodes that end in success, the mean action std);
    ``log_std_shift`` None takes the mean action."""
    seed_everything(seed)
    agent = load_policy(run, checkpoint, n_envs, seed)
    with torch.no_grad():
        agent.policy.log_std += log_std_shift or 0.0
        std = float(agent.policy.log_std.exp().mean())
    venv = agent_envs(agent)
    try:
        return evaluate(agent, venv, episodes, deterministic=log_std_shift is None).success_rate, std
    finally:
        venv.close()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run", type=Path)
    parser.add_argument("--checkpoint", default="last")
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--envs", type=int, default=4)
    parser.add_argument("--shifts", default="0,-1,-2", help="log-std shifts, comma-separated")
    parser.add_argument("--seed", type=int, default=777)
    args = parser.parse_args()
    torch.set_num_threads(1)
    run = RunDir.open(args.run)
    print(f"{run.path.name} {args.checkpoint}: success over {args.episodes} episodes")
    for shift in [float(s) for s in args.shifts.split(",")] + [None]:
        rate, std = success_rate(run, args.checkpoint, shift, args.episodes, args.envs, args.seed)
        label = "mean action" if shift is None else f"log std {shift:+.1f} (std {std:.2f})"
        half_width = 1.96 * math.sqrt(max(rate * (1 - rate), 1e-9) / args.episodes)
        print(f"  {label:<26} {rate:6.0%}  (± {half_width:.0%}, 95% binomial)")


if __name__ == "__main__":
    main()
