"""B1: learning curves — training-episode success (or return) vs env steps, the paper's curves,
or evaluation success from ``eval.csv``; mean ± std over seeds.

Reads only run directories (``metrics.jsonl``, ``eval.csv``). Train first, e.g. three seeds side
by side:

    for s in 0 1 2; do difo train recipes/pointmaze.yaml --seed $s \\
        --set budget.env_steps=200000 --set torch_threads=1 & done; wait
    python benchmarks/learning.py runs/pointmaze-difo               # training episodes
    python benchmarks/learning.py runs/pointmaze-difo --curve eval  # eval.csv
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from difo_cli.runfiles.rundir import RunDir


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", type=Path, help="a folder of run directories (one per seed)")
    parser.add_argument("--metric", choices=["success_rate", "return_mean"], default="success_rate")
    parser.add_argument("--curve", choices=["train", "eval"], default="train",
                        help="the last 100 stochastic training episodes in metrics.jsonl (the "
                             "paper's curves, default) or eval.csv (deterministic, separate env)")
    args = parser.parse_args()
    runs = RunDir.find(args.runs)
    unit = runs[0].recipe().budget.unit
    if args.curve == "eval":
        curves = {run.meta()["seed"]: {int(e[unit]): e[args.metric] for e in run.evals()}
                  for run in runs}
    else:
        if unit == "batches":
            raise SystemExit(f"{args.runs}: BC runs have no training episodes; use --curve eval")
        key = f"train/{args.metric}"  # bucketed to 10k steps: the last row of each bucket
        curves = {run.meta()["seed"]: {int(m[unit]) // 10_000 * 10_000: m[key] for m in run.metrics()
                                       if isinstance(m.get(key), float) and not math.isnan(m[key])}
                  for run in runs}
    steps = sorted(set.intersection(*(set(c) for c in curves.values())))
    seeds = ", ".join(map(str, sorted(curves)))
    print(f"{args.curve} {args.metric} of {len(curves)} seeds ({seeds}) in {args.runs}")
    print(f"{unit:>9}  {'mean':>6}  {'std':>6}  per seed")
    for step in steps:
        vals = np.array([curves[s][step] for s in sorted(curves)])
        print(f"{step:>9}  {vals.mean():6.3f}  {vals.std():6.3f}  {np.round(vals, 3).tolist()}")
    wall = [max(e["wall_s"] for e in run.evals()) for run in runs]
    print(f"wall time per seed: {np.mean(wall) / 60:.1f} min (mean)")


if __name__ == "__main__":
    main()
