"""B4: every method on one task at one budget, several seeds — a table and a plot.

Runs ``difo train recipes/<task>/<method>.yaml --seed S`` for each (method, seed) as separate
processes, ``--jobs`` at a time, and skips pairs that already have a finished run, so an
interrupted benchmark continues where it stopped. Then summarises the runs' ``eval.csv``:

    python benchmarks/methods.py run --task pointmaze-umaze --env-steps 60000 --seeds 0 1 2 \\
        --set-for difo-na method.pretrain_steps=20000
    python benchmarks/methods.py summary --task pointmaze-umaze \\
        --csv docs/results/methods-pointmaze-umaze.csv --plot docs/methods-pointmaze-umaze.png

BC's budget is its recipe's ``budget.batches`` (it never steps the env to learn).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from difo_cli.methods.registry import METHODS
from difo_cli.runfiles.rundir import RunDir

ROOT = Path(__file__).resolve().parents[1]


def counts_env_steps(method: str) -> bool:
    """False for a method whose budget is gradient batches (BC): it never steps an env to learn."""
    return METHODS[method].config_cls.budget_unit == "env_steps"


def finished(runs_root: Path, task: str, method: str, seed: int) -> bool:
    folder = runs_root / f"{task}-{method}"
    return any(r.meta().get("status") == "finished" and r.meta().get("seed") == seed
               for r in (RunDir.find(folder) if folder.exists() else []))


def command(args: argparse.Namespace, method: str, seed: int) -> list[str]:
    cmd = [sys.executable, "-m", "difo_cli.cli", "train", f"recipes/{args.task}/{method}.yaml",
           "--seed", str(seed), "--runs", str(args.runs), "--set", "torch_threads=1"]
    if counts_env_steps(method):
        cmd += ["--set", f"budget.env_steps={args.env_steps}"]
    for spec in args.set_for or []:
        name, override = spec
        if name == method:
            cmd += ["--set", override]
    return cmd


def run(args: argparse.Namespace) -> None:
    skip = {(m, int(s)) for m, s in (x.split(":") for x in args.exclude or [])}
    todo = [(m, s) for s in args.seeds for m in args.methods
            if (m, s) not in skip and not finished(args.runs, args.task, m, s)]
    print(f"{len(todo)} runs to do, {args.jobs} at a time", flush=True)
    active: list[tuple[str, int, subprocess.Popen[bytes], float]] = []
    logs = args.runs / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    while todo or active:
        while todo and len(active) < args.jobs:
            method, seed = todo.pop(0)
            with open(logs / f"{args.task}-{method}-s{seed}.log", "wb") as log:
                proc = subprocess.Popen(command(args, method, seed), cwd=ROOT, stdout=log,
                                        stderr=subprocess.STDOUT)
            active.append((method, seed, proc, time.perf_counter()))
        time.sleep(5)
        for item in list(active):
            method, seed, proc, start = item
            if proc.poll() is not None:
                active.remove(item)
                print(f"{method} seed {seed}: exit {proc.returncode} after "
                      f"{(time.perf_counter() - start) / 60:.1f} min", flush=True)


def summary(args: argparse.Namespace) -> None:
    rows = []
    curves: dict[str, dict[int, list[float]]] = {}
    for method in args.methods:
        folder = args.runs / f"{args.task}-{method}"
        runs = [r for r in (RunDir.find(folder) if folder.exists() else [])
                if r.meta().get("status") == "finished"]
        if not runs:
            continue
        finals, bests, walls, trains = [], [], [], []
        for r in runs:
            evals = r.evals()
            finals.append(evals[-1]["success_rate"])
            trains.append(r.metrics()[-1].get("train/success_rate", float("nan")))
            bests.append(max(e["success_rate"] for e in evals))
            walls.append(evals[-1]["wall_s"] / 60)
            unit = "env_steps" if "env_steps" in evals[0] else "batches"
            for e in evals:
                curves.setdefault(method, {}).setdefault(int(e[unit]), []).append(e["success_rate"])
        budget = runs[0].recipe().budget
        rows.append({
            "method": method, "seeds": len(runs),
            "budget": f"{budget.total} {'env steps' if budget.env_steps else 'batches'}",
            "final_success_mean": np.mean(finals), "final_success_std": np.std(finals),
            "oracle_best_success_mean": np.mean(bests),
            "per_seed_final": " ".join(f"{v:.2f}" for v in finals),
            "train_success_mean": np.mean(trains), "train_success_std": np.std(trains),
            "wall_min_per_seed": np.mean(walls),
        })
    print(f"{'method':<12} {'seeds':>5} {'budget':>20} {'final eval success':>18} {'oracle best':>11} "
          f"{'train success':>14}  per seed (final eval)  min/seed")
    for r in rows:
        print(f"{r['method']:<12} {r['seeds']:>5} {r['budget']:>20} {r['final_success_mean']:10.2f} ± "
              f"{r['final_success_std']:.2f} {r['oracle_best_success_mean']:11.2f} "
              f"{r['train_success_mean']:7.2f} ± "
              f"{r['train_success_std']:.2f}  {r['per_seed_final']:<21}  {r['wall_min_per_seed']:.1f}")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    if args.plot:
        plot(curves, args.plot, args.task)


def plot(curves: dict[str, dict[int, list[float]]], path: Path, task: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_bc) = plt.subplots(1, 2, figsize=(11, 4), width_ratios=[3, 1])
    for method, curve in curves.items():
        target = ax if counts_env_steps(method) else ax_bc
        steps = sorted(curve)
        mean = np.array([np.mean(curve[s]) for s in steps])
        std = np.array([np.std(curve[s]) for s in steps])
        target.plot(steps, mean, label=method)
        target.fill_between(steps, mean - std, mean + std, alpha=0.15)
    ax.set(xlabel="env steps", ylabel="eval success rate", title=f"{task}: mean ± std over seeds",
           ylim=(0, 1.02))
    ax_bc.set(xlabel="gradient batches", title="BC (privileged)", ylim=(0, 1.02))
    ax.legend(fontsize=8)
    ax_bc.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="mode", required=True)
    for name in ("run", "summary"):
        p = sub.add_parser(name)
        p.add_argument("--task", default="pointmaze-umaze")
        p.add_argument("--methods", nargs="+", default=list(METHODS))
        p.add_argument("--runs", type=Path, default=ROOT / "runs" / "bench-methods")
        if name == "run":
            p.add_argument("--env-steps", type=int, default=60_000)
            p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
            p.add_argument("--jobs", type=int, default=2)
            p.add_argument("--set-for", nargs=2, action="append", metavar=("METHOD", "KEY=VALUE"))
            p.add_argument("--exclude", nargs="+", metavar="METHOD:SEED",
                           help="pairs to leave out (e.g. one already running elsewhere)")
        else:
            p.add_argument("--csv", type=Path)
            p.add_argument("--plot", type=Path)
    args = parser.parse_args(argv)
    run(args) if args.mode == "run" else summary(args)


if __name__ == "__main__":
    main()
