"""What a 3 mm knock of the objects the expert never touches does to DIFO's reward (issue 29).

On microwave 31 of the 59 state features barely move in the 5 demos (half-range under 1.2e-3).
DIFO's discriminator (the shipped recipe) takes ``--updates`` steps on the demos against a random
policy's transitions, once with the expert-range map's old floor (0.1 × the median of *all*
half-ranges, itself a still feature's) and once with the new one (0.1 × the median of the
moving features'). Then the mean reward of the random transitions is printed as they are and
with every still feature shifted by 3 mm and 1 cm (in s and s'), beside the expert-label loss
on those rows.

    python benchmarks/still_features.py --task microwave
    python benchmarks/still_features.py --maps      # the floor, old and new, on every state task
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from difo_cli.engine.offline import fit_offline, mean_reward
from difo_cli.envs.rollout import random_policy_pairs
from difo_cli.methods.difo import AGENT, EXPERT
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import load
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.workflows.inputs import load_task_demos

ROOT = Path(__file__).resolve().parents[1]
MAPS = {"old floor (median of all)": {"moving_fraction": 0.0}, "new floor (median of moving)": {}}
STILL = 1.2e-3
STATE_TASKS = ["sine", "pointmaze", "pointmaze-umaze", "antmaze", "fetchpush", "door", "walker", "microwave"]


def map_table() -> None:
    """Per state task (its shipped DIFO recipe's demos): the floor under each map, how many
    features it lifts, and how many half-ranges the change alters."""
    print("| task | features | old floor | floored (old) | new floor | floored (new) | half-ranges changed |")
    print("|---|---|---|---|---|---|---|")
    for name in STATE_TASKS:
        _task, demos = load_task_demos(load(ROOT / "recipes" / f"{name}.yaml"), ROOT / "datasets")
        pairs = demos.obs_pairs()
        both = np.concatenate([pairs.obs, pairs.next_obs])
        half = (both.max(0) - both.min(0)) / 2
        old, new = (StateNormalizer.from_pairs(pairs, **settings) for settings in MAPS.values())
        floors = [m.floor_of(half) for m in (old, new)]
        changed = int((old.half_range != new.half_range).sum())
        print(f"| {name} | {len(half)} | {floors[0]:.3g} | {int((half < floors[0]).sum())} | "
              f"{floors[1]:.3g} | {int((half < floors[1]).sum())} | {changed} |")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--task", default="microwave")
    parser.add_argument("--method", default="difo")
    parser.add_argument("--updates", type=int, default=640)
    parser.add_argument("--steps", type=int, default=450)
    parser.add_argument("--maps", action="store_true", help="only the per-task floor table")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.maps:
        map_table()
        return
    recipe = load(ROOT / "recipes" / args.task / f"{args.method}.yaml")
    task, demos = load_task_demos(recipe, ROOT / "datasets")
    pairs = demos.obs_pairs()
    both = np.concatenate([pairs.obs, pairs.next_obs])
    still = torch.as_tensor((both.max(0) - both.min(0)) / 2 < STILL)
    random = random_policy_pairs(task, 8, args.steps, seed=0)
    obs, next_obs = torch.as_tensor(random.obs), torch.as_tensor(random.next_obs)
    print(f"{args.task}: {int(still.sum())} of {len(still)} features with a demo half-range under "
          f"{STILL}; {len(obs)} random-policy transitions; {args.method}, {args.updates} updates")
    print(f"{'map':<30} {'floor':>8} {'reward':>8} {'+3 mm':>8} {'+1 cm':>8} "
          f"{'L^E agent':>10} {'+3 mm':>8} {'+1 cm':>8}")
    for label, settings in MAPS.items():
        torch.manual_seed(0)
        norm = StateNormalizer.from_pairs(pairs, **settings)
        model = METHODS[args.method].build(recipe.method, task.obs_space, norm)
        fit_offline(model, demos, random, args.updates // 64, 64, recipe.method.batch_size,
                    recipe.method.disc_lr)
        rewards, losses = [], []
        for shift in (0.0, 0.003, 0.01):
            s, s2 = obs + shift * still, next_obs + shift * still
            torch.manual_seed(1)
            rewards.append(mean_reward(model, s, s2))
            if hasattr(model, "denoising_losses"):
                torch.manual_seed(1)
                with torch.no_grad():
                    pair = model.denoising_losses(s, s2, *model.config.reward_t_range)
                losses.append(float(pair[EXPERT].mean()))
            else:
                losses.append(float("nan"))
        floor = float(norm.floor_of((both.max(0) - both.min(0)) / 2))
        print(f"{label:<30} {floor:8.2g} " + " ".join(f"{r:8.3g}" for r in rewards)
              + f" {losses[0]:10.3g} " + " ".join(f"{v:8.3g}" for v in losses[1:]))
    print(f"\nreward: mean over the random transitions; L^E agent: the expert-label denoising loss on "
          f"them (label {EXPERT}; the agent label is {AGENT})")


if __name__ == "__main__":
    main()
