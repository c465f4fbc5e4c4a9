"""Issue 43's A/B of two DIFO arms (two sets of recipe settings on one task), over training and
at the budget both reached, by `difo report`'s window rule: at each of several step counts, each
seed's training curve averaged over the window that ends there (5 of the paper's logging
intervals), each arm's mean and sample std over its seeds, the paper's DIFO band at the same
steps, and the difference A − B with its 95% bootstrap interval.

    python benchmarks/discriminator_ab.py docs/results/pointmaze/pointmaze-difo-paired_noisefalse-* \\
        docs/results/pointmaze/pointmaze-difo --every 50000

The issue's rule: the shipped recipes take arm A (the authors' settings) unless it is below arm B
(difo's) by more than the seeds' spread, read here as B's mean minus A's larger than the larger of
the two arms' seed stds at the budget both reached; the last line says which.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from difo_cli.analysis import levels, stats
from difo_cli.analysis.comparison import Group, Row, compare
from difo_cli.analysis.curves import one_run_per_seed
from difo_cli.analysis.text import number, steps_text
from difo_cli.runfiles.layout import find_runs


def arm(folder: Path) -> Group:
    runs = one_run_per_seed(find_runs(folder))
    if not runs:
        raise SystemExit(f"{folder}: no runs")
    task = str(runs[0].recipe_data().get("task"))
    return Group(task, folder.name, runs)


def reach(group: Group) -> int:
    return min(run.progress() for run in group.runs)


def cell(row: Row) -> str:
    """Mean ± seed std (the seeds), in the report's digits (``text.number``)."""
    mean, pct = float(np.mean(row.ours)), row.percent
    seeds = ", ".join(number(v, pct, mean) for v in row.ours)
    spread = f" ± {number(float(stats.seed_std(row.ours)), pct, mean)}" if len(row.ours) > 1 else ""
    return f"{number(mean, pct)}{spread} ({seeds})"


def signed(value: float, percent: bool, scale: float) -> str:
    """A difference in the report's digits, with its sign."""
    return ("+" if value >= 0 else "") + number(value, percent, scale)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path, help="arm A: a folder of one recipe's runs (the authors' settings)")
    parser.add_argument("b", type=Path, help="arm B: a folder of the other recipe's runs (difo's)")
    parser.add_argument("--every", type=int, default=50_000, help="env steps between the rows")
    args = parser.parse_args()
    a, b = arm(args.a), arm(args.b)
    if a.task != b.task:
        raise SystemExit(f"the arms are of two tasks: {a.task}, {b.task}")
    found, _ = levels.beside([args.a.parent, args.b.parent])
    both = min(reach(a), reach(b))
    steps = [*(at for at in range(args.every, both, args.every) if at < 0.99 * both), both]
    print(f"A = {a.label} ({len(a.runs)} seeds), B = {b.label} ({len(b.runs)} seeds), {a.task}, "
          f"both reach {steps_text(both)}\n")
    print("| window ends at | A mean ± std (seeds) | B mean ± std (seeds) | A − B [95%] "
          "| paper DIFO [band] |")
    print("|---|---|---|---|---|")
    last: tuple[Row, Row] | None = None
    for at in steps:
        row_a, row_b = compare(a, found, at), compare(b, found, at)
        if row_a is None or row_b is None:
            continue
        pct = row_a.percent
        diff = float(np.mean(row_a.ours) - np.mean(row_b.ours))
        interval = stats.difference_interval(row_a.ours, row_b.ours)
        shown = signed(diff, pct, diff) + (
            f" [{signed(interval[0], pct, diff)}, {signed(interval[1], pct, diff)}]" if interval else "")
        band = row_a.band
        paper = "–"
        if band is not None:
            paper = (f"{number(band.mean, pct)} "
                     f"[{number(band.low, pct, band.mean)}, {number(band.high, pct, band.mean)}]")
        window = f"{steps_text(row_a.window[0])}–{steps_text(row_a.window[-1])}"
        arms = f"{cell(row_a)} | {cell(row_b)}"
        print(f"| {steps_text(at)} ({window}) | {arms} | {shown} | {paper} |")
        last = (row_a, row_b)
    if last is None:
        raise SystemExit("no step count where both arms have a training value")
    row_a, row_b = last
    if min(len(row_a.ours), len(row_b.ours)) < 2:
        print("\none arm has a single seed: no spread to decide by")
        return
    gap = float(np.mean(row_b.ours) - np.mean(row_a.ours))
    spread = float(max(stats.seed_std(row_a.ours), stats.seed_std(row_b.ours)))
    verdict = "below B by more than" if gap > spread else "not below B by more than"
    print(f"\nat {steps_text(both)}: A is {verdict} the seeds' spread (B − A = "
          f"{number(gap, row_a.percent)}, larger seed std {number(spread, row_a.percent, gap)})")


if __name__ == "__main__":
    main()
