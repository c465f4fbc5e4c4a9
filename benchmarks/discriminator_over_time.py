"""The figures that decide a discriminator arm (issue 43), over training, from run files alone:
its accuracy, the expert-label loss on agent rows (how far agent transitions are from what the
expert label denoises), the learned reward per step and the share of it earned in an episode's
first steps, and the training success or return. One table per run, at about ``--rows`` steps; a
column the run never logged is left out.

    python benchmarks/discriminator_over_time.py docs/results/microwave/microwave-difo-*/ --rows 12

A discriminator that separates everything (accuracy near 1, loss on agent rows far above the
expert rows') pays a reward near zero everywhere, most of it at the start pose, and the policy
has nothing to climb; the arm that learns keeps accuracy below that and the reward away from the
first steps.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from difo_cli.runfiles.layout import RunFiles, find_runs

COLUMNS = {
    "disc/accuracy": ("accuracy", "{:.2f}"),
    "disc/loss_expert_label_on_agent": ("L_E on agent", "{:.2f}"),
    "disc/loss_expert_label_on_expert": ("L_E on expert", "{:.3f}"),
    "train/learned_reward_mean": ("reward/step", "{:.3f}"),
    "train/learned_reward_first_steps_share": ("first-steps share", "{:.2f}"),
    "train/success_rate": ("success", "{:.0%}"),
    "train/return_mean": ("return", "{:.0f}"),
}


def shown(value: object) -> bool:
    return isinstance(value, int | float) and not math.isnan(value)


def table(run: RunFiles, n_rows: int) -> list[str]:
    """Markdown rows of ``run`` at about ``n_rows`` evenly spaced metrics rows (and its last)."""
    unit = run.unit()
    rows = [r for r in run.metrics() if unit in r]
    if not rows:
        return [f"{run.path}: no metrics rows yet"]
    stride = max(1, math.ceil(len(rows) / n_rows))
    picked = rows[stride - 1::stride]
    if picked[-1] is not rows[-1]:
        picked.append(rows[-1])
    columns = {key: how for key, how in COLUMNS.items() if any(shown(row.get(key)) for row in picked)}
    recipe, meta = run.recipe_data(), run.meta()
    lines = [f"**{recipe.get('name')}** seed {meta.get('seed')} ({run.status()}, {run.path.name})", "",
             "| " + " | ".join([unit.replace("_", " "), *(name for name, _ in columns.values())]) + " |",
             "|---" * (len(columns) + 1) + "|"]
    for row in picked:
        cells = [f"{int(row[unit]):,}"]
        for key, (_, fmt) in columns.items():
            value = row.get(key)
            cells.append(fmt.format(value) if shown(value) else "–")
        lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories or folders of runs")
    parser.add_argument("--rows", type=int, default=10, help="rows per run (about)")
    args = parser.parse_args()
    found = {run.path.resolve(): run for path in args.runs for run in find_runs(path)}
    for run in sorted(found.values(), key=lambda r: (str(r.recipe_data().get("name")), str(r.path))):
        print("\n".join(table(run, args.rows)))


if __name__ == "__main__":
    main()
