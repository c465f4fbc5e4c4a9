"""Learning curves from run directories: every seed's values grouped by task and recipe, on a
common step grid, with final and (oracle) best values and the expert's level from the demos'
metadata and any reference levels given (:mod:`difo_cli.analysis.levels`). Reads run files as plain data
(:mod:`difo_cli.runfiles.layout`) and imports no training code, so runs of any age plot.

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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from difo_cli.analysis import paper
from difo_cli.analysis.levels import Levels
from difo_cli.analysis.recipe_keys import flat_keys
from difo_cli.analysis.stats import seed_std
from difo_cli.analysis.text import mean_std, metric_text
from difo_cli.errors import RunError
from difo_cli.runfiles.layout import RunFiles

Metric = Literal["auto", "success", "return"]
Source = Literal["train", "eval"]
TRAIN_KEY = {"success": "train/success_rate", "return": "train/return_mean"}
BEST_HEADER = "best (oracle: max over time)"
SOURCE_TEXT = {"train": "training episodes", "eval": "eval.csv"}
FALLBACK_TEXT = "eval.csv: no training episodes"
EXPERT = "expert"
TABLE_COLUMNS = ("panel", "curve", "seeds", "metric", "source", "steps", "final_mean", "final_std",
                 "oracle_best_mean", "oracle_best_std", EXPERT)


class HasPath(Protocol):
    """A run directory: a RunFiles, or anything else that knows its path (a RunDir)."""

    @property
    def path(self) -> Path: ...


@dataclass(frozen=True)
class Curve:
    """One curve of one panel (by default: one recipe on one task): ``values[seed, i]`` at
    ``steps[i]``, read from ``source`` (``fallback``: eval.csv because the runs have no
    training episodes although training episodes were asked for); ``levels``: the reference
    levels of its panel by name (``expert`` from the demos' metadata unless given)."""

    panel: str
    label: str
    unit: str
    metric: str
    steps: np.ndarray
    values: np.ndarray
    finals: np.ndarray
    bests: np.ndarray
    levels: dict[str, float]
    source: str = "eval"
    fallback: bool = False
    identity: Identity = (None, None, None)
    keys: tuple[tuple[str, str], ...] = ()  # the recipe keys (JSON text) all its runs share

    @property
    def task(self) -> str | None:
        return self.identity[0]

    @property
    def method(self) -> str | None:
        return self.identity[1]

    @property
    def demos(self) -> int | None:
        return self.identity[2]

    @property
    def n_seeds(self) -> int:
        return len(self.values)

    @property
    def source_text(self) -> str:
        return FALLBACK_TEXT if self.fallback else SOURCE_TEXT[self.source]


# One run's points: (step, success, return) rows, NaN where a value is not recorded.
Points = list[tuple[float, float, float]]
# What a curve's runs share, for finding the paper's curve: task, method name, number of demos
# (None where its runs differ or do not say).
Identity = tuple[str | None, str | None, int | None]


def _natural(key: tuple[str, str]) -> tuple[Any, ...]:
    """Numbers sort as numbers (25 < 100), so panels of a swept count come in order."""
    return tuple((0, float(k), "") if re.fullmatch(r"-?[0-9.]+", k) else (1, 0.0, k) for k in key)


def recipe_label(recipe_name: str, task: str) -> str:
    """``pointmaze-difo`` → ``difo``; ``antmaze-difo-25`` → ``difo-25``."""
    return recipe_name[len(task) + 1:] if recipe_name.startswith(f"{task}-") else recipe_name


def _float(value: Any) -> float:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else math.nan


def _points(run: RunFiles, source: str, unit: str) -> Points:
    """The run's (step, success, return) rows from ``eval.csv`` or from the training-episode
    rows of ``metrics.jsonl`` (those that carry a ``train/`` success or return key)."""
    if source == "eval":
        rows = run.evals()
        if rows and unit not in rows[0]:
            raise RunError(f"{run.path / 'eval.csv'}: counts no '{unit}' as its recipe says; restore "
                           "the run or remove it")
        return [(r[unit], r["success_rate"], r["return_mean"]) for r in rows]
    return [(float(r[unit]), _float(r.get(TRAIN_KEY["success"])), _float(r.get(TRAIN_KEY["return"])))
            for r in run.metrics() if unit in r and any(k in r for k in TRAIN_KEY.values())]


def _metric_of(points: list[Points], metric: Metric) -> str:
    if metric != "auto":
        return metric
    return "success" if any(not math.isnan(p[1]) for pts in points for p in pts) else "return"


def _expert_level(run: RunFiles, metric: str) -> float | None:
    demos = run.meta().get("demos")
    demos = demos.get("metadata") if isinstance(demos, dict) else None
    if not isinstance(demos, dict):
        return None
    value = demos.get("measured_success" if metric == "success" else "measured_return")
    return float(value) if isinstance(value, int | float) else None


def identity(run: RunFiles) -> Identity:
    """The run's task, method and number of demos (meta.json's count, else the recipe's)."""
    recipe = run.recipe_data()
    method = recipe.get("method")
    demos = [d.get("n_trajectories") for d in (run.meta().get("demos"), recipe.get("demos"))
             if isinstance(d, dict) and isinstance(d.get("n_trajectories"), int)]
    return (str(recipe["task"]) if "task" in recipe else None,
            str(method["name"]) if isinstance(method, dict) and "name" in method else None,
            demos[0] if demos else None)


def _common(runs: list[RunFiles]) -> Identity:
    found = [identity(run) for run in runs]
    return tuple(v[0] if len(set(v)) == 1 else None for v in zip(*found, strict=True))  # type: ignore[return-value]


def _shared_keys(runs: list[RunFiles]) -> tuple[tuple[str, str], ...]:
    """The flat recipe keys every run records with the same value."""
    common = set(flat_keys(runs[0].recipe_data()).items())
    for run in runs[1:]:
        common &= set(flat_keys(run.recipe_data()).items())
    return tuple(sorted(common))


def paper_of(curve: Curve) -> paper.Match:
    """The paper's curve for ``curve`` (its task, method and number of demos), or why none."""
    if curve.task is None or curve.method is None:
        return paper.Match(None, f"no paper curve for {curve.label}: its runs differ in task or method")
    match = paper.find(curve.task, curve.method, curve.demos, dict(curve.keys))
    if match.curve is not None and match.curve.metric != curve.metric:
        return paper.Match(None, f"no paper curve for {curve.label}'s {curve.metric}: the paper draws "
                                 f"{curve.task}'s {match.curve.metric}")
    return match


def recipe_value(recipe: dict[str, Any], key: str, run: HasPath) -> str:
    """A key of a run's recipe file as text (``demos.n_trajectories`` → ``"25"``), or a RunError
    naming it and the file."""
    node: Any = recipe
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise RunError(f"recipe key '{key}' not found in run recipe '{recipe.get('name', '?')}' "
                           f"({run.path / 'recipe.yaml'}); give a key such as task, method.name or "
                           "demos.n_trajectories")
        node = node[part]
    return str(node)


def _levels(panel: str, metric: str, expert: float | None, levels: Levels) -> dict[str, float]:
    """The panel's reference levels: the demos' expert level, replaced by an explicit one."""
    found = {} if expert is None else {EXPERT: expert}
    for level in levels.of_panel(panel):
        if level.name in TABLE_COLUMNS and level.name != EXPERT:
            raise RunError(f"{level.where}: level name '{level.name}' is a column of the summary "
                           "table; choose another name")
        if metric == "success" and not 0 <= level.value <= 1:
            raise RunError(f"{level.where}: level '{level.name}' = {level.value:g} on panel '{panel}' "
                           "is not a success rate; give success as a fraction from 0 to 1 (0.93 for 93%)")
        found[level.name] = level.value
    return found


def collect_curves(runs: Sequence[HasPath], metric: Metric = "auto", panel_key: str = "task",
                   label_key: str | None = None, curve: Source = "train",
                   levels: Levels | None = None) -> list[Curve]:
    """Group runs into panels by ``panel_key`` and curves by ``label_key`` (default: the recipe
    name without its task prefix); seeds are interpolated onto the first seed's steps, cut to
    the shortest seed (a run still training shortens its group's curve). ``curve`` picks the
    source (module docstring); a run without points yet (or without a value of the metric, e.g.
    before its first training episode ends) is left out. ``levels`` are drawn in every panel."""
    groups: dict[tuple[str, str], list[tuple[RunFiles, Points, str, str]]] = defaultdict(list)
    for run in (RunFiles(r.path) for r in runs):
        unit = run.unit()
        # BC counts batches and runs no training episodes: only its evaluations exist.
        source = "eval" if curve == "eval" or unit == "batches" else "train"
        points = _points(run, source, unit)
        if points:
            groups[_curve_of(run, panel_key, label_key)].append((run, points, source, unit))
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
        for run in one_run_per_seed([m[0] for m in members]):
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
            levels=_levels(panel, chosen, _expert_level(members[0][0], chosen), levels or Levels()),
            source=source, fallback=source != curve, identity=_common([m[0] for m in members]),
            keys=_shared_keys([m[0] for m in members]),
        ))
    if not curves:
        if curve == "eval":
            raise RunError("none of the runs has an evaluation yet (eval.csv); plot after the first one")
        raise RunError("none of the runs has a training-episode value yet (train/success_rate or "
                       "train/return_mean in metrics.jsonl, after the first finished training "
                       f"episode{'' if metric == 'auto' else f' with a {metric} value'}); plot later, "
                       "or plot the evaluations with --curve eval")
    return curves


def _curve_of(run: RunFiles, panel_key: str, label_key: str | None) -> tuple[str, str]:
    """The (panel, curve label) a run is drawn in: by the recipe keys given, the label by default
    the recipe's name without its task prefix."""
    recipe = run.recipe_data()
    label = (recipe_value(recipe, label_key, run) if label_key else
             recipe_label(recipe_value(recipe, "name", run), recipe_value(recipe, "task", run)))
    return recipe_value(recipe, panel_key, run), label


def superseded_seeds(runs: Sequence[HasPath], panel_key: str, label_key: str | None
                     ) -> list[tuple[RunFiles, RunFiles]]:
    """The runs :func:`collect_curves` leaves out because their curve has a run of the same seed
    that counts instead (:func:`one_run_per_seed`), each with that run."""
    groups: dict[tuple[str, str], list[RunFiles]] = defaultdict(list)
    for run in (RunFiles(r.path) for r in runs):
        groups[_curve_of(run, panel_key, label_key)].append(run)
    found = []
    for members in groups.values():
        kept = {int(r.meta().get("seed", 0)): r for r in one_run_per_seed(members)}
        found += [(r, kept[int(r.meta().get("seed", 0))]) for r in members
                  if r.path != kept[int(r.meta().get("seed", 0))].path]
    return found


def one_run_per_seed(runs: list[RunFiles]) -> list[RunFiles]:
    """A seed trained again after a crash (or a sweep rerun) counts once: its finished run, else
    its latest."""
    chosen: dict[int, RunFiles] = {}
    for run in sorted(runs, key=lambda r: (r.status() == "finished", str(r.meta().get("started", "")))):
        chosen[int(run.meta().get("seed", 0))] = run
    return [chosen[seed] for seed in sorted(chosen)]


def summary_table(curves: list[Curve]) -> tuple[str, str]:
    """Markdown and CSV of the final value (the headline) and the oracle best value per curve
    (mean ± std over seeds), with the source each curve was read from and the reference levels
    of its panel (a column per level name)."""
    others = list(dict.fromkeys(n for c in curves for n in c.levels if n != EXPERT))
    lines = [f"| panel | curve | seeds | metric | source | final | {BEST_HEADER} | {EXPERT} |"
             + "".join(f" {n} |" for n in others), "|---" * (8 + len(others)) + "|"]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow([*TABLE_COLUMNS, *others])
    for c in curves:
        pct = c.metric == "success"
        shown = [metric_text(c.levels[n], pct) if n in c.levels else "" for n in (EXPERT, *others)]
        lines.append(f"| {c.panel} | {c.label} | {c.n_seeds} | {c.metric} | {c.source_text} | "
                     f"**{mean_std(c.finals, pct)}** | {mean_std(c.bests, pct)} | "
                     + " | ".join(shown) + " |")
        writer.writerow([c.panel, c.label, c.n_seeds, c.metric, "eval-fallback" if c.fallback else c.source,
                         int(c.steps[-1]), np.mean(c.finals), seed_std(c.finals), np.mean(c.bests),
                         seed_std(c.bests), *[c.levels.get(n, "") for n in (EXPERT, *others)]])
    return "\n".join(lines) + "\n", buf.getvalue()
