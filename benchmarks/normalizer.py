"""Out-of-range inputs: what a random policy's transitions look like to each discriminator,
with the expert-range map as it was (floor 1e-3, no clamp) and as it is (issue 12).

A uniformly random policy (8 envs × 450 steps on microwave) is split by the old map into
in-range transitions (every normalised feature within ±10) and out-of-range ones. Each
discriminator (the task's shipped recipes) takes 200 steps on expert vs in-range random
transitions; then the rewards of expert, in-range and out-of-range transitions are printed
side by side for the two maps.

    python benchmarks/normalizer.py --task microwave
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from difo_cli.engine.adversarial import ExpertSampler
from difo_cli.envs.rollout import random_policy_pairs
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import load
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer
from difo_cli.workflows.inputs import load_task_demos

ROOT = Path(__file__).resolve().parents[1]
MAPS = {"before (floor 1e-3, no clamp)": {"floor_fraction": 0.0, "bound": float("inf")},
        "after (floor 0.1 × median, clamp ±5)": {}}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--task", default="microwave")
    parser.add_argument("--methods", nargs="+", default=["gaifo", "waifo", "difo"])
    parser.add_argument("--steps", type=int, default=450)
    parser.add_argument("--updates", type=int, default=200)
    args = parser.parse_args()
    torch.set_num_threads(1)
    task, demos = load_task_demos(load(ROOT / "recipes" / args.task / "difo.yaml"), ROOT / "datasets")
    random = random_policy_pairs(task, 8, args.steps, seed=0)
    obs, next_obs = torch.as_tensor(random.obs), torch.as_tensor(random.next_obs)
    old = StateNormalizer.from_pairs(demos.obs_pairs(), **MAPS["before (floor 1e-3, no clamp)"])
    z_old = torch.maximum(old(obs).abs().amax(1), old(next_obs).abs().amax(1))
    far = z_old > 10
    print(f"{args.task}: {len(obs)} random-policy transitions, {far.float().mean():.1%} with a feature "
          f"beyond ±10 under the old map")
    expert_pairs = demos.obs_pairs()
    e_obs, e_next = torch.as_tensor(expert_pairs.obs), torch.as_tensor(expert_pairs.next_obs)
    for label, settings in MAPS.items():
        norm = StateNormalizer.from_pairs(demos.obs_pairs(), **settings)
        largest = max(norm(obs).abs().max().item(), norm(next_obs).abs().max().item())
        print(f"\n{label}: largest normalised input {largest:,.1f}")
        print(f"  {'method':<8} {'expert':>8} {'in-range':>9} {'out-of-range':>13} {'max out':>8}")
        near_idx = torch.nonzero(~far).squeeze(1)
        for method in args.methods:
            torch.manual_seed(0)
            config = load(ROOT / "recipes" / args.task / f"{method}.yaml").method
            model = METHODS[method].build(config, task.obs_space, StateNormalizer.from_pairs(
                demos.obs_pairs(), **settings))
            optimizer = torch.optim.Adam(model.parameters(), lr=config.disc_lr)
            expert = ExpertSampler(demos, config.batch_size, 0, "cpu")
            generator = torch.Generator().manual_seed(0)
            for _ in range(args.updates):
                pick = near_idx[torch.randint(0, len(near_idx), (config.batch_size,), generator=generator)]
                loss, _ = model.loss(expert.sample(), TransitionBatch(obs[pick], next_obs[pick]))
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            model.eval()
            with torch.no_grad():
                r_e, r = model.reward(e_obs, e_next), model.reward(obs, next_obs)
            print(f"  {method:<8} {r_e.mean():8.2f} {r[~far].mean():9.2f} {r[far].mean():13.2f} "
                  f"{r[far].max():8.2f}")
    print("\nrewards: mean over transitions; 'max out' is the largest reward of an out-of-range one")


if __name__ == "__main__":
    main()
