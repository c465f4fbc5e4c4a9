"""Learning curves from run directories: every seed's values grouped by task and recipe, on a
common step grid, with final and (oracle) best values and the expert's level from the demos'
metadata. Reads run directories only, so runs of any age plot.

Two sources (``curve``):

- ``train`` (the default, the paper's curves): ``train/success_rate`` or ``train/return_mean``
  from ``metrics.jsonl``, over the last 100 stochastic training episodes. BC trains on batches
  and has no training episodes; its curves fall back to ``eval.csv`` and say so
  (``Curve.fallback``: the legend and the table's source column).
- ``eval``: ``eval.csv``, the deterministic evaluation episodes on a separate env.

``best`` is a maximum over time of the ground-truth metric: an oracle's choice, not something a
learner from observation could select; ``final`` is the headline."""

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
Source = Literal["train", "eval"]
COLUMN = {"success": "success_rate", "return": "return_mean"}
TRAIN_KEY = {"success": "train/success_rate", "return": "train/return_mean"}
BEST_HEADER = "best (oracle: max over time)"
SOURCE_TEXT = {"train": "training episodes", "eval": "eval.csv"}
FALLBACK_TEXT = "eval.csv: no training episodes"


@dataclass(frozen=True)
class Curve:
    """One curve of one panel (by default: one recipe on one task): ``values[seed, i]`` at
    ``steps[i]``, read from ``source`` (``fallback``: eval.csv because the runs have no
    training episodes although training episodes were asked for)."""

    panel: str
    label: str
    unit: str
    metric: str
    steps: np.ndarray
    values: np.ndarray
    finals: np.ndarray
    bests: np.ndarray
    expert: float | None
    source: str = "eval"
    fallback: bool = False

    @property
    def n_seeds(self) -> int:
        return len(self.values)

    @property
    def source_text(self) -> str:
        return FALLBACK_TEXT if self.fallback else SOURCE_TEXT[self.source]


# One run's points: (step, success, return) rows, NaN where a value is not recorded.
Points = list[tuple[float, float, float]]


def _natural(key: tuple[str, str]) -> tuple[Any, ...]:
    """Numbers sort as numbers (25 < 100), so panels of a swept count come in order."""
    return tuple((0, float(k), "") if re.fullmatch(r"-?[0-9.]+", k) else (1, 0.0, k) for k in key)


def _label(recipe_name: str, task: str) -> str:
    """``pointmaze-difo`` → ``difo``; ``antmaze-difo-25`` → ``difo-25``."""
    return recipe_name[len(task) + 1:] if recipe_name.startswith(f"{task}-") else recipe_name


def _float(value: Any) -> float:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan


def _points(run: RunDir, source: str, unit: str) -> Points:
    """The run's (step, success, return) rows from ``eval.csv`` or from the training-episode
    rows of ``metrics.jsonl`` (those that carry a ``train/`` success or return key)."""
    if source == "eval":
        return [(r[unit], r["success_rate"], r["return_mean"]) for r in run.evals()]
    return [(float(r[unit]), _float(r.get(TRAIN_KEY["success"])), _float(r.get(TRAIN_KEY["return"])))
            for r in run.metrics() if unit in r and any(k in r for k in TRAIN_KEY.values())]


def _metric_of(points: list[Points], metric: Metric) -> str:
    if metric != "auto":
        return metric
    return "success" if any(not math.isnan(p[1]) for pts in points for p in pts) else "return"


def _expert_level(run: RunDir, metric: str) -> float | None:
    demos = run.meta().get("demos")
    demos = demos.get("metadata") if isinstance(demos, dict) else None
    if not isinstance(demos, dict):
        return None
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
                   label_key: str | None = None, curve: Source = "train") -> list[Curve]:
    """Group runs into panels by ``panel_key`` and curves by ``label_key`` (default: the recipe
    name without its task prefix); seeds are interpolated onto the first seed's steps, cut to
    the shortest seed (a run still training shortens its group's curve). ``curve`` picks the
    source (module docstring); a run without points yet (or without a value of the metric, e.g.
    before its first training episode ends) is left out."""
    groups: dict[tuple[str, str], list[tuple[RunDir, Points, str, str]]] = defaultdict(list)
    for run in runs:
        recipe = run.recipe()
        unit = recipe.budget.unit
        # BC counts batches and runs no training episodes: only its evaluations exist.
        source = "eval" if curve == "eval" or unit == "batches" else "train"
        points = _points(run, source, unit)
        if points:
            label = (recipe_value(recipe, label_key) if label_key
                     else _label(recipe.name, recipe.task))
            groups[(recipe_value(recipe, panel_key), label)].append((run, points, source, unit))
    curves = []
    for (panel, label), members in sorted(groups.items(), key=lambda kv: _natural(kv[0])):
        kinds = {(source, unit) for _, _, source, unit in members}
        if len(kinds) > 1:
            raise RunError(f"curve '{label}' of panel '{panel}' mixes runs counting env steps and "
                           "BC's batches; plot them as separate curves (--label method.name)")
        ((source, unit),) = kinds
        chosen = _metric_of([pts for _, pts, _, _ in members], metric)
        col = 1 if chosen == "success" else 2
        per_seed = []
        for run in _one_run_per_seed([m[0] for m in members]):
            pts = next(p for r, p, _, _ in members if r is run)
            kept = np.array([(p[0], p[col]) for p in pts if not math.isnan(p[col])]).reshape(-1, 2)
            if len(kept):
                per_seed.append((kept[:, 0], kept[:, 1]))
        if not per_seed:
            continue
        end = min(s[-1] for s, _ in per_seed)
        grid = per_seed[0][0][per_seed[0][0] <= end]
        values = np.stack([np.interp(grid, s, v) for s, v in per_seed])
        curves.append(Curve(
            panel=panel, label=label, unit=unit, metric=chosen, steps=grid, values=values,
            finals=np.array([v[-1] for _, v in per_seed]), bests=np.array([np.max(v) for _, v in per_seed]),
            expert=_expert_level(members[0][0], chosen), source=source,
            fallback=source != curve,
        ))
    if not curves:
        if curve == "eval":
            raise RunError("none of the runs has an evaluation yet (eval.csv); plot after the first one")
        raise RunError("none of the runs has a training-episode value yet (train/success_rate or "
                       "train/return_mean in metrics.jsonl, after the first finished training "
                       f"episode{'' if metric == 'auto' else f' with a {metric} value'}); plot later, "
                       "or plot the evaluations with --curve eval")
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
    """Markdown and CSV of the final value (the headline) and the oracle best value per curve
    (mean ± std over seeds), with the source each curve was read from."""
    lines = [f"| panel | curve | seeds | metric | source | final | {BEST_HEADER} | expert |",
             "|---|---|---|---|---|---|---|---|"]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["panel", "curve", "seeds", "metric", "source", "steps", "final_mean", "final_std",
                     "oracle_best_mean", "oracle_best_std", "expert"])
    for c in curves:
        pct = c.metric == "success"
        expert = "" if c.expert is None else (f"{c.expert:.1%}" if pct else f"{c.expert:.3f}")
        lines.append(f"| {c.panel} | {c.label} | {c.n_seeds} | {c.metric} | {c.source_text} | "
                     f"**{_mean_std(c.finals, pct)}** | {_mean_std(c.bests, pct)} | {expert} |")
        writer.writerow([c.panel, c.label, c.n_seeds, c.metric, "eval-fallback" if c.fallback else c.source,
                         int(c.steps[-1]), np.mean(c.finals), np.std(c.finals), np.mean(c.bests),
                         np.std(c.bests), "" if c.expert is None else c.expert])
    return "\n".join(lines) + "\n", buf.getvalue()
