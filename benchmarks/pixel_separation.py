"""How many rounds a pixel discriminator takes to tell the demo's frames from a random policy's
(issue 29): the discriminator alone, the recipe's updates per round, before any long run.

    python benchmarks/pixel_separation.py --task drawer --rounds 8
    python benchmarks/pixel_separation.py --task drawer --set method.paired_noise=false

Per round it prints the training accuracy and, in eval mode on held-out frames (demo pairs and
random pairs the discriminator never trained on), the mean logit and reward of each side, and
the share of held-out random pairs whose logit is below the median expert logit.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from difo_cli.engine.offline import fit_offline
from difo_cli.envs.rollout import random_policy_pairs
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import load
from difo_cli.rewards.normalizers import make_normalizer
from difo_cli.workflows.inputs import load_task_demos

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--task", default="drawer")
    parser.add_argument("--method", default="difo")
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--steps", type=int, default=128, help="random-policy steps per env (8 envs)")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    recipe = load(ROOT / "recipes" / args.task / f"{args.method}.yaml", args.overrides)
    task, demos = load_task_demos(recipe, ROOT / "datasets")
    random = random_policy_pairs(task, 8, args.steps, seed=args.seed)
    held = random_policy_pairs(task, 2, 64, seed=args.seed + 1000)
    expert = demos.obs_pairs()
    torch.manual_seed(args.seed)
    config = recipe.method
    model = METHODS[args.method].build(config, task.obs_space, make_normalizer(task.obs_space, expert))
    e_obs, e_next = torch.as_tensor(expert.obs), torch.as_tensor(expert.next_obs)
    a_obs, a_next = torch.as_tensor(held.obs), torch.as_tensor(held.next_obs)

    columns = ["disc/accuracy", "disc/loss_expert_label_on_expert", "disc/loss_agent_label_on_expert",
               "disc/loss_expert_label_on_agent", "disc/loss_agent_label_on_agent"]
    start = time.perf_counter()
    done = 0

    @torch.no_grad()
    def held_out(m: dict[str, float]) -> dict[str, float]:
        """The round's held-out measures, printed as each round ends (rounds take minutes)."""
        nonlocal done
        le, la = model.logits_expert_is_high(e_obs, e_next), model.logits_expert_is_high(a_obs, a_next)
        row = {"logit_expert": float(le.mean()), "logit_agent": float(la.mean()),
               "ranked": float((la < le.median()).float().mean())}
        done += 1
        print(f"{done:5d} " + " ".join(f"{m.get(k, float('nan')):8.4f}" for k in columns) + " "
              + " ".join(f"{row[k]:8.3f}" for k in row) + f" {time.perf_counter() - start:6.0f}", flush=True)
        return row

    print(f"{args.task} {args.method} {' '.join(args.overrides) or '(recipe)'}: {len(expert.obs)} demo "
          f"pairs, {len(random.obs)} random pairs; {config.n_disc_updates_per_round} updates a round")
    print(f"{'round':>5} {'acc':>8} {'L^E exp':>8} {'L^A exp':>8} {'L^E agt':>8} {'L^A agt':>8} "
          f"{'logit E':>8} {'logit A':>8} {'ranked':>8} {'s':>6}", flush=True)
    fit_offline(model, demos, random, args.rounds, config.n_disc_updates_per_round,
                config.batch_size, config.disc_lr, args.seed, held_out)


if __name__ == "__main__":
    main()
