"""B2: env steps/s of DIFO vs its plain RL backend on the true reward, side by side in one process.

Both use the recipe's envs, networks and round schedule (SAC: n_envs × train_freq transitions,
then gradient_steps updates; PPO: one rollout, then its epochs); DIFO adds its discriminator
steps and its rewards (SAC: replay-time relabelling; PPO: at collection). For one recipe it
prints the two speeds, their ratio and where DIFO's time goes (cProfile, cumulative seconds);
for several (one per task), a table of the three.

    python benchmarks/speed.py recipes/pointmaze.yaml --steps 12800
    python benchmarks/speed.py recipes/{pointmaze,antmaze,fetchpush,door,walker,microwave}.yaml --steps 4096
    python benchmarks/speed.py recipes/{carracing,drawer}.yaml --steps 2048 --rounds-of 1024

``--rounds-of N`` shrinks a PPO round to N transitions and the discriminator steps with it
(the pixel recipes' 64 steps per 8192 become 8 per 1024): the same work per transition, in
rounds short enough to time. The table also gives the process's peak resident memory.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import resource
import time
from pathlib import Path

import torch

from difo_cli import recipes
from difo_cli.rl.agents import make_vec_env
from difo_cli.rl.backends import build_agent
from difo_cli.workflows.process import resolve_device, seed_everything
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import make_trainer

WHERE = {  # backend: {label: (file suffix, function)}
    "sac": {
        "discriminator steps": ("engine/adversarial.py", "train_discriminator"),
        "reward relabelling (one call per round)": ("rl/relabel.py", "_relabel"),
        "SAC gradient steps": ("sac/sac.py", "train"),
        "rollouts (env steps, policy, callback)": ("common/off_policy_algorithm.py", "collect_rollouts"),
        "final 1-episode evaluation": ("rl/evaluation.py", "evaluate"),
    },
    "ppo": {
        "discriminator steps": ("engine/adversarial.py", "train_discriminator"),
        "PPO epochs": ("ppo/ppo.py", "train"),
        "rollouts (env steps, policy, callback)": ("common/on_policy_algorithm.py", "collect_rollouts"),
        "learned rewards": ("engine/adversarial.py", "reward"),
        "final 1-episode evaluation": ("rl/evaluation.py", "evaluate"),
    },
}


def plain_rl(recipe: recipes.Recipe, steps: int, device: str) -> float:
    spec = resolve(recipe, Path("datasets"), device)
    seed_everything(0)
    venv = make_vec_env(spec.task, recipe.rl.n_envs, 0)
    agent = build_agent(recipe.rl, venv, 0, device)
    start = time.perf_counter()
    agent.learn(steps, log_interval=None)  # type: ignore[arg-type]
    return steps / (time.perf_counter() - start)


def difo(recipe: recipes.Recipe, steps: int, device: str, profile: bool
         ) -> tuple[float, float, pstats.Stats | None]:
    """Env steps/s over the whole run, over its last 90% (after compilation and warm-up), and
    the profile when asked."""
    spec = resolve(recipe, Path("datasets"), device)
    seed_everything(0)
    reports: list[tuple[float, int]] = []
    trainer = make_trainer(spec, 0,
                           progress=lambda p: reports.append((time.perf_counter(), p.steps)))
    prof = cProfile.Profile() if profile else None
    start = time.perf_counter()
    if prof:
        prof.enable()
    trainer.learn()
    if prof:
        prof.disable()
    end = time.perf_counter()
    warm_t, warm_steps = next((t, n) for t, n in reports if n >= steps // 10)
    stats = pstats.Stats(prof) if prof else None
    return steps / (end - start), (steps - warm_steps) / (end - warm_t), stats


def variant_overrides(variant: str) -> list[str]:
    """``bf16`` → precision=bf16; ``bf16+compile`` also compiles the discriminator's networks."""
    precision, *rest = variant.split("+")
    return [f"precision={precision}", f"compile={'true' if rest == ['compile'] else 'false'}"]


def load(path: Path, steps: int, round_size: int | None = None, extra: list[str] | None = None
         ) -> recipes.Recipe:
    # One evaluation episode at the very end: the comparison is about the training loop.
    overrides = [f"budget.env_steps={steps}", f"eval.every={10 * steps}", "eval.episodes=1", *(extra or [])]
    recipe = recipes.load(path, overrides)
    if round_size is not None and recipe.rl.algo == "ppo":
        rl, method = recipe.rl, recipe.method
        per_env = round_size // rl.n_envs
        disc_steps = max(1, method.n_disc_updates_per_round * round_size // (rl.n_envs * rl.n_steps))  # type: ignore[union-attr]
        overrides += [f"rl.n_steps={per_env}", f"method.n_disc_updates_per_round={disc_steps}"]
        recipe = recipes.load(path, overrides)
    return recipe


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def table(paths: list[Path], steps: int, round_size: int | None) -> None:
    print(f"{steps} env steps per run, torch threads {torch.get_num_threads()}")
    print("| task | backend | plain RL (steps/s) | DIFO (steps/s) | ratio | peak RSS so far (MB) |")
    print("|---|---|---|---|---|---|")
    for path in paths:
        recipe = load(path, steps, round_size)
        device = resolve_device(recipe.device)
        base = plain_rl(recipe, steps, device)
        ours, _, _ = difo(recipe, steps, device, profile=False)
        print(f"| {recipe.task} | {recipe.rl.algo.upper()} | {base:.0f} | {ours:.0f} | {ours / base:.2f} "
              f"| {peak_rss_mb():.0f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("recipe", type=Path, nargs="+")
    parser.add_argument("--steps", type=int, default=12_800)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--rounds-of", type=int, default=None, help="PPO transitions per round")
    parser.add_argument("--precision", nargs="+", default=["fp32"],
                        choices=["fp32", "bf16", "fp32+compile", "bf16+compile"],
                        help="DIFO measured once per variant (precision, optionally with the "
                             "discriminator compiled), beside the same plain-RL run")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    if len(args.recipe) > 1:
        table(args.recipe, args.steps, args.rounds_of)
        return
    recipe = load(args.recipe[0], args.steps, args.rounds_of)
    device = resolve_device(recipe.device)
    base = plain_rl(recipe, args.steps, device)
    algo = recipe.rl.algo.upper()
    print(f"recipe {args.recipe[0]}, {args.steps} env steps, device {device}, "
          f"torch threads {torch.get_num_threads()}")
    print(f"plain {algo} (true reward): {base:8.1f} env steps/s")
    for variant in args.precision:
        ours, warm, _ = difo(load(args.recipe[0], args.steps, args.rounds_of, variant_overrides(variant)),
                             args.steps, device, profile=False)
        print(f"DIFO-{algo} ({variant:12s}): {ours:8.1f} env steps/s, ratio {ours / base:.2f}; "
              f"after the first 10%: {warm:8.1f} env steps/s")
    _, _, stats = difo(load(args.recipe[0], args.steps, args.rounds_of, variant_overrides(args.precision[0])),
                       args.steps, device, profile=True)
    assert stats is not None
    total = stats.total_tt  # type: ignore[attr-defined]
    print(f"where DIFO's time goes ({args.precision[0]}, profiled run, {total:.1f} s):")
    cum = {label: sum(v[3] for k, v in stats.stats.items()  # type: ignore[attr-defined]
                      if k[0].endswith(suffix) and k[2] == func)
           for label, (suffix, func) in WHERE[recipe.rl.algo].items()}
    # SB3 runs the discriminator steps, SAC's round relabelling and PPO's learned rewards inside
    # collect_rollouts (the end-of-rollout callback and the reward wrapper).
    inside = ("discriminator steps", "reward relabelling (one call per round)", "learned rewards")
    cum["env steps + policy inference"] = (cum.pop("rollouts (env steps, policy, callback)")
                                           - sum(cum.get(k, 0.0) for k in inside))
    for label, seconds in cum.items():
        print(f"  {label:42s} {seconds:7.1f} s  ({seconds / total:5.1%})")


if __name__ == "__main__":
    main()
