"""B2: env steps/s of DIFO-SAC vs plain SAC on the true reward, side by side in one process.

Both use the recipe's envs, networks and round schedule (n_envs × train_freq transitions, then
gradient_steps SAC updates); DIFO adds its discriminator steps and replay-time relabelling.
Prints the two speeds, their ratio and where DIFO's time goes (cProfile, cumulative seconds).

    python benchmarks/speed.py recipes/pointmaze.yaml --steps 12800
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from pathlib import Path

import torch

from difo_cli import recipes
from difo_cli.experiment import load_task_demos
from difo_cli.methods.adversarial import AdversarialTrainer
from difo_cli.methods.base import StateNormalizer
from difo_cli.methods.registry import METHODS
from difo_cli.rl.agents import build_agent, make_vec_env
from difo_cli.runs import resolve_device, seed_everything

WHERE = {  # label: (file suffix, function)
    "discriminator steps": ("methods/adversarial.py", "train_discriminator"),
    "SAC gradient steps (incl. relabelling)": ("sac/sac.py", "train"),
    "  of which reward relabelling": ("rl/relabel.py", "_get_samples"),
    "rollouts (env steps, policy, callback)": ("common/off_policy_algorithm.py", "collect_rollouts"),
    "final 1-episode evaluation": ("rl/evaluation.py", "evaluate"),
}


def plain_sac(recipe: recipes.Recipe, steps: int, device: str) -> float:
    task, _ = load_task_demos(recipe, Path("datasets"))
    seed_everything(0)
    venv = make_vec_env(task, recipe.rl.n_envs, 0)
    agent = build_agent(recipe.rl, venv, 0, device)
    start = time.perf_counter()
    agent.learn(steps, log_interval=None)  # type: ignore[arg-type]
    return steps / (time.perf_counter() - start)


def difo(recipe: recipes.Recipe, steps: int, device: str, profile: bool) -> tuple[float, pstats.Stats | None]:
    task, demos = load_task_demos(recipe, Path("datasets"))
    seed_everything(0)
    disc = METHODS[recipe.method.name].build(recipe.method, demos.obs_shape,
                                             StateNormalizer.from_pairs(demos.obs_pairs()))
    trainer = AdversarialTrainer(recipe, task, demos, disc, 0, device)
    prof = cProfile.Profile() if profile else None
    start = time.perf_counter()
    if prof:
        prof.enable()
    trainer.learn()
    if prof:
        prof.disable()
    elapsed = time.perf_counter() - start
    return steps / elapsed, (pstats.Stats(prof) if prof else None)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("recipe", type=Path)
    parser.add_argument("--steps", type=int, default=12_800)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    # One evaluation episode at the very end: the comparison is about the training loop.
    recipe = recipes.load(args.recipe, [f"budget.env_steps={args.steps}",
                                        f"eval.every={10 * args.steps}", "eval.episodes=1"])
    device = resolve_device(recipe.device)
    sac = plain_sac(recipe, args.steps, device)
    ours, _ = difo(recipe, args.steps, device, profile=False)
    _, stats = difo(recipe, args.steps, device, profile=True)
    print(f"recipe {args.recipe}, {args.steps} env steps, device {device}, "
          f"torch threads {torch.get_num_threads()}")
    print(f"plain SAC (true reward): {sac:8.1f} env steps/s")
    print(f"DIFO-SAC               : {ours:8.1f} env steps/s")
    print(f"ratio DIFO / SAC       : {ours / sac:8.2f}")
    assert stats is not None
    total = stats.total_tt  # type: ignore[attr-defined]
    print(f"where DIFO's time goes (profiled run, {total:.1f} s):")
    cum = {label: sum(v[3] for k, v in stats.stats.items()  # type: ignore[attr-defined]
                      if k[0].endswith(suffix) and k[2] == func)
           for label, (suffix, func) in WHERE.items()}
    # SB3 runs the discriminator steps inside collect_rollouts (the end-of-rollout callback).
    cum["  env steps + policy inference"] = (cum["rollouts (env steps, policy, callback)"]
                                             - cum["discriminator steps"])
    del cum["rollouts (env steps, policy, callback)"]
    for label, seconds in cum.items():
        print(f"  {label:42s} {seconds:7.1f} s  ({seconds / total:5.1%})")


if __name__ == "__main__":
    main()
