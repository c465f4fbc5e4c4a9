"""Learning curves from run directories: every seed's ``eval.csv`` grouped by task and recipe,
on a common step grid, with final/best values and the expert's level from the demos' metadata.
Reads run directories only, so runs of any age plot."""

from __future__ import annotations

import csv
import io
import math
import re
from collections import defaultdict
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from difo_cli.errors import RunError
from difo_cli.recipes import Recipe
from difo_cli.runs import RunDir

Metric = Literal["auto", "success", "return"]
COLUMN = {"success": "success_rate", "return": "return_mean"}


@dataclass(frozen=True)
class Curve:
    """One curve of one panel (by default: one recipe on one task): ``values[seed, i]`` at
    ``steps[i]``."""

    panel: str
    label: str
    unit: str
    metric: str
    steps: np.ndarray
    values: np.ndarray
    finals: np.ndarray
    bests: np.ndarray
    expert: float | None

    @property
    def n_seeds(self) -> int:
        return len(self.values)


def _natural(key: tuple[str, str]) -> tuple[Any, ...]:
    """Numbers sort as numbers (25 < 100), so panels of a swept count come in order."""
    return tuple((0, float(k), "") if re.fullmatch(r"-?[0-9.]+", k) else (1, 0.0, k) for k in key)


def _label(recipe_name: str, task: str) -> str:
    """``pointmaze-difo`` → ``difo``; ``antmaze-difo-25`` → ``difo-25``."""
    return recipe_name[len(task) + 1:] if recipe_name.startswith(f"{task}-") else recipe_name


def _metric_of(evals: list[dict[str, float]], metric: Metric) -> str:
    if metric != "auto":
        return metric
    return "success" if any(not math.isnan(r["success_rate"]) for r in evals) else "return"


def _expert_level(run: RunDir, metric: str) -> float | None:
    demos = run.meta().get("demos", {}).get("metadata", {})
    value = demos.get("measured_success" if metric == "success" else "measured_return")
    return float(value) if isinstance(value, int | float) else None


def recipe_value(recipe: Recipe, key: str) -> str:
    """A recipe key as text (``demos.n_trajectories`` → ``"25"``), or a RunError naming it."""
    node: Any = recipe.model_dump(mode="json")
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise RunError(f"recipe key '{key}' not found in run recipe '{recipe.name}'; give a key "
                           "such as task, method.name or demos.n_trajectories")
        node = node[part]
    return str(node)


def collect_curves(runs: list[RunDir], metric: Metric = "auto", panel_key: str = "task",
                   label_key: str | None = None) -> list[Curve]:
    """Group runs into panels by ``panel_key`` and curves by ``label_key`` (default: the recipe
    name without its task prefix); seeds are interpolated onto the first seed's eval steps, cut
    to the shortest seed (a run still training shortens its group's curve)."""
    groups: dict[tuple[str, str], list[RunDir]] = defaultdict(list)
    for run in runs:
        recipe = run.recipe()
        if run.evals():
            label = (recipe_value(recipe, label_key) if label_key
                     else _label(recipe.name, recipe.task))
            groups[(recipe_value(recipe, panel_key), label)].append(run)
    if not groups:
        raise RunError("none of the runs has an evaluation yet (eval.csv); plot after the first one")
    curves = []
    for (panel, label), members in sorted(groups.items(), key=lambda kv: _natural(kv[0])):
        unit = members[0].recipe().budget.unit
        chosen = _metric_of(members[0].evals(), metric)
        per_seed = []
        for run in _one_run_per_seed(members):
            rows = run.evals()
            per_seed.append((np.array([r[unit] for r in rows]), np.array([r[COLUMN[chosen]] for r in rows])))
        end = min(s[-1] for s, _ in per_seed)
        grid = per_seed[0][0][per_seed[0][0] <= end]
        values = np.stack([np.interp(grid, s, v) for s, v in per_seed])
        curves.append(Curve(
            panel=panel, label=label, unit=unit, metric=chosen, steps=grid, values=values,
            finals=np.array([v[-1] for _, v in per_seed]), bests=np.array([np.max(v) for _, v in per_seed]),
            expert=_expert_level(members[0], chosen),
        ))
    return curves


def _one_run_per_seed(runs: list[RunDir]) -> list[RunDir]:
    """A seed trained again after a crash (or a sweep rerun) counts once: its finished run, else
    its latest."""
    chosen: dict[int, RunDir] = {}
    for run in sorted(runs, key=lambda r: (r.status() == "finished", str(r.meta().get("started", "")))):
        chosen[int(run.meta().get("seed", 0))] = run
    return [chosen[seed] for seed in sorted(chosen)]


def _mean_std(values: np.ndarray, percent: bool) -> str:
    mean, std = float(np.mean(values)), float(np.std(values))
    return f"{mean:.1%} ± {std:.1%}" if percent else f"{mean:.3f} ± {std:.3f}"


def summary_table(curves: list[Curve]) -> tuple[str, str]:
    """Markdown and CSV of the final and best evaluation per curve (mean ± std over seeds)."""
    lines = ["| panel | curve | seeds | metric | final | best | expert |", "|---|---|---|---|---|---|---|"]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["panel", "curve", "seeds", "metric", "steps", "final_mean", "final_std",
                     "best_mean", "best_std", "expert"])
    for c in curves:
        pct = c.metric == "success"
        expert = "" if c.expert is None else (f"{c.expert:.1%}" if pct else f"{c.expert:.3f}")
        lines.append(f"| {c.panel} | {c.label} | {c.n_seeds} | {c.metric} | {_mean_std(c.finals, pct)} | "
                     f"{_mean_std(c.bests, pct)} | {expert} |")
        writer.writerow([c.panel, c.label, c.n_seeds, c.metric, int(c.steps[-1]), np.mean(c.finals),
                         np.std(c.finals), np.mean(c.bests), np.std(c.bests),
                         "" if c.expert is None else c.expert])
    return "\n".join(lines) + "\n", buf.getvalue()
