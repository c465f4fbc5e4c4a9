"""B1: learning curves — evaluation success (or return) vs env steps, mean ± std over seeds.

Reads only run directories (``eval.csv``). Train first, e.g. three seeds side by side:

    for s in 0 1 2; do difo train recipes/pointmaze.yaml --seed $s \\
        --set budget.env_steps=200000 --set torch_threads=1 & done; wait
    python benchmarks/learning.py runs/pointmaze-difo
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from difo_cli.runs import RunDir


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", type=Path, help="a folder of run directories (one per seed)")
    parser.add_argument("--metric", choices=["success_rate", "return_mean"], default="success_rate")
    parser.add_argument("--curve", choices=["eval", "train"], default="eval",
                        help="eval.csv (separate env) or the training episodes (the paper's curves)")
    args = parser.parse_args()
    runs = RunDir.find(args.runs)
    if args.curve == "eval":
        curves = {run.meta()["seed"]: {int(e["env_steps"]): e[args.metric] for e in run.evals()}
                  for run in runs}
    else:
        key = f"train/{args.metric}"
        curves = {run.meta()["seed"]: {int(m["env_steps"]) // 10_000 * 10_000: m[key]
                                       for m in run.metrics()} for run in runs}
    steps = sorted(set.intersection(*(set(c) for c in curves.values())))
    seeds = ", ".join(map(str, sorted(curves)))
    print(f"{args.curve} {args.metric} of {len(curves)} seeds ({seeds}) in {args.runs}")
    print(f"{'env_steps':>9}  {'mean':>6}  {'std':>6}  per seed")
    for step in steps:
        vals = np.array([curves[s][step] for s in sorted(curves)])
        print(f"{step:>9}  {vals.mean():6.3f}  {vals.std():6.3f}  {np.round(vals, 3).tolist()}")
    wall = [max(e["wall_s"] for e in run.evals()) for run in runs]
    print(f"wall time per seed: {np.mean(wall) / 60:.1f} min (mean)")


if __name__ == "__main__":
    main()
