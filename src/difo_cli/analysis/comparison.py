"""Our runs against the paper's curves, as numbers: which runs count, how they group into the
rows of a report, and each row's value, the paper's band at the same env steps and the verdict.

A row is one recipe as it ran: the runs of a task in one folder that share a recipe name and
agree on every recipe key both record (except :data:`recipe_keys.IGNORED_KEYS`; one in
:data:`ADDED_KEYS` that a run does not record counts at the value it keeps), so runs of one
recipe at two budgets, or with another ``precision``, are two rows, each compared at its own
budget, and so are the same recipe's runs kept in two folders (two experiments). Finished runs
count, and so do stopped and running ones, at the steps they reached (their row's label says
so: partial evidence is evidence), one run per seed (a finished one, else the latest); a run
extended to a larger budget is also compared at each budget it had before. Damaged and failed
runs, and earlier runs of a seed, are listed with the reason instead. :data:`RULE` is the
verdict's rule."""

from __future__ import annotations

import dataclasses
import json
import re
import shlex
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from difo_cli.analysis import paper
from difo_cli.analysis.curves import EXPERT, Curve, collect_curves, one_run_per_seed, paper_of, recipe_label
from difo_cli.analysis.levels import Levels
from difo_cli.analysis.recipe_keys import counted, flat_keys
from difo_cli.analysis.text import steps_text
from difo_cli.errors import DifoError, RunError
from difo_cli.runfiles.layout import METRICS, RunFiles

# Our curve is averaged over this many of the paper's logging intervals before the budget.
SMOOTHING_POINTS = 5
MIN_SEEDS = 3  # fewer seeds than this: a verdict that rests on them says so
TAKEOFF = 0.05  # the paper's DIFO within this share of (expert − random) of random: not off yet
RANDOM = "random"  # the reference level (levels.yaml) the qualifiers hold the band against
QUALIFIER_RULES = (
    "**When a verdict cannot tell.** A verdict carries a qualifier where it cannot discriminate: "
    "*band holds random* — the paper's band at those steps contains the task's random level "
    "(`random` in the task's levels.yaml), so a run that learned nothing is inside too; "
    f"*before the paper's take-off* — the paper's DIFO mean on that panel is still within "
    f"{TAKEOFF:.0%} of the way from the random level to the expert's at those steps (AntMaze: to "
    "~626k), where the paper tells no method apart either; "
    f"*n < {MIN_SEEDS} seeds* — fewer than {MIN_SEEDS} seeds; *random level not measured* — the "
    "task has no random level, so the first two cannot be checked. Our spread is the sample std "
    "over seeds (ddof 1), and [low, high] the 95% percentile-bootstrap interval of our mean over "
    "seeds (2,000 resamples; none for one seed).")
# Keys difo added after runs began recording their recipes, at the value that keeps what those
# runs did (a key is added with such a default): a run that does not record one ran with it, so
# it does not share a row with a run that set the key otherwise. The report reads run files
# without the recipe schema (and torch); tests/test_report.py holds this against the schema's
# defaults and the committed runs.
ADDED_KEYS: dict[str, Any] = {
    "compile": False,
    "precision": "auto",
    "demos.allow_other_task": False,
    "method.condition_crop_mode": "translate",
    "method.mse_average": "expert",
    "method.state_normalizer": "expert-range",
    "method.unet_time_scale_shift": "default",
    "rl.log_std_init": 0.0,
}
TASK_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,79}")
Members = list[tuple[RunFiles, dict[str, str]]]  # a group's runs, each with its flat recipe
Outcome = Literal["inside", "above", "below", "not compared", "no paper curve"]
RULE = (
    "**How the verdict is computed.** B is the budget a recipe's runs reached: the last env step "
    "that every seed counted logged. Each seed's training-episode curve (`train/success_rate` or "
    "`train/return_mean` in `metrics.jsonl`, itself a mean over the last 100 training episodes; "
    "BC, which has no training episodes, its `eval.csv`) is averaged over its k logged points in "
    f"the last W env steps up to B, where W is {SMOOTHING_POINTS} of the paper's logging intervals "
    f"in that panel ({SMOOTHING_POINTS} of our own where the paper has no panel, or for BC, "
    "which counts batches). The paper's band (mean ± 1 std over its 5 seeds) is averaged at the "
    "same k steps, interpolated between its plotted points. The verdict compares our mean over "
    "seeds with that band: **inside** (low ≤ ours ≤ high), **above** or **below**.\n\n"
    "Why a window: the authors smoothed their curves before drawing them (successive differences "
    "are strongly correlated) and do not say how. One logged point of ours is noisier than their "
    f"drawn curve; a mean over the span of about {SMOOTHING_POINTS} of their logged points, the "
    "smoothing their figures are read to carry, puts both on the same footing. The band is a "
    "spread of seeds, not the error of a mean: *inside* says our mean is within one of the paper's "
    "seed standard deviations of its mean, not that the two means agree.\n\n"
    "Not compared: a budget past the paper's last plotted point (by more than "
    f"{paper.END_TOLERANCE:.1%} of it: nothing is extrapolated) or before its first logged point; "
    "a task, method or demo count the paper has no curve of says so.")


@dataclass(frozen=True)
class Entry:
    """One run directory as a report lists it: its status, and why it is left out, if it is."""

    run: RunFiles
    status: str
    left_out: str = ""


@dataclass(frozen=True)
class Group:
    """The runs of one row: one finished run per seed of one recipe as it ran."""

    task: str
    label: str
    runs: list[RunFiles]


@dataclass(frozen=True)
class Row:
    """One row of a report: ``ours`` (one window mean per seed) over the steps ``window`` up to
    ``reached``, and the paper's ``band`` at the same steps with the ``outcome``; ``note`` says
    why there is no comparison, when there is none."""

    task: str
    curve: Curve
    runs: list[RunFiles]
    reached: float
    window: np.ndarray
    ours: np.ndarray
    match: paper.Match
    band: paper.Band | None
    outcome: Outcome
    note: str = ""
    before_extension: bool = False  # the row of a budget its runs were extended from
    qualifiers: tuple[str, ...] = ()  # why the verdict cannot discriminate (QUALIFIER_RULES)
    full_label: str = ""  # the whole label, where ``curve.label`` is its short form (a letter)
    partial: str = ""  # what the label ends with when some runs have not finished

    @property
    def percent(self) -> bool:
        return self.curve.metric == "success"


def read_entries(runs: list[RunFiles]) -> list[Entry]:
    """Every run with its status; a run whose files do not read is ``damaged``, with the reason."""
    entries = []
    for run in runs:
        try:
            status = run.status()
            recipe = run.recipe_data()
            for key in ("name", "task"):
                if not isinstance(recipe.get(key), str):
                    raise RunError(f"{run.path / 'recipe.yaml'}: no '{key}'; restore the run's recipe")
            if not TASK_NAME.fullmatch(recipe["task"]):  # it names a page of the report
                raise RunError(f"{run.path / 'recipe.yaml'}: task {recipe['task'][:40]!r} is not a task "
                               "name; restore the run's recipe")
            run.unit()
            run.metrics()
            run.evals()
        except DifoError as err:
            entries.append(Entry(run, "damaged", str(err)))
            continue
        left_out = "" if status in ("finished", "running", "stopped") else (
            "failed" if status == "failed" else f"status '{status}'")
        if not left_out and not (run.path / METRICS).is_file():
            left_out = "no metrics.jsonl (a copy without it, or a run stopped before its first row)"
        entries.append(Entry(run, status, left_out))
    return entries


def _as_ran(run: RunFiles) -> dict[str, str]:
    """The run's recipe flat, with the keys an older difo did not write at the value they keep,
    and its precision as the run resolved it (meta.json), not the recipe's ``auto``."""
    added = {k: json.dumps(v, sort_keys=True) for k, v in ADDED_KEYS.items()}
    flat = {**added, **flat_keys(run.recipe_data())}
    resolved = run.meta().get("precision")
    if resolved in ("fp32", "bf16"):
        flat["precision"] = json.dumps(resolved)
    return flat


LABEL_MAX = 40  # a longer row label is shown as a letter, with a key table beside the figure


def short_labels(rows: list[Row]) -> list[Row]:
    """Rows whose label is longer than :data:`LABEL_MAX` get ``<recipe> [a]``, ``[b]``…, in
    order (the method's name where the recipe's is long itself), their whole label kept in
    ``full_label``."""
    out, n = [], 0
    for row in rows:
        label = row.curve.label.removesuffix(row.partial)
        if len(label) > LABEL_MAX:
            base = label.split()[0]
            if len(base) > LABEL_MAX // 2:
                base = row.curve.method or base[:LABEL_MAX // 2]
            short = f"{base} [{chr(ord('a') + n % 26)}{n // 26 or ''}]"
            n += 1
            curve = dataclasses.replace(row.curve, label=short + row.partial)
            row = dataclasses.replace(row, curve=curve, full_label=label)
        out.append(row)
    return out


def _conflicts(a: dict[str, str], b: dict[str, str]) -> set[str]:
    """Keys both recipes record with different values: a key only one of them has is one an
    older or newer difo did not write, and says nothing."""
    return {k for k in a.keys() & b.keys() if counted(k) and a[k] != b[k]}


def _difference(key: str, value: str) -> str:
    if key == "budget.env_steps" and value != "null":
        return f"@ {steps_text(float(value))}"
    return f"{key}={value.strip(chr(34))}"


def group_runs(entries: list[Entry]) -> tuple[list[Group], list[Entry]]:
    """The rows' groups of the finished entries, and the entries an earlier run of a seed leaves
    out (with the run that replaces it)."""
    by_name: dict[tuple[str, str], list[tuple[Path, Members]]] = defaultdict(list)
    for entry in entries:
        if entry.left_out:
            continue
        recipe = entry.run.recipe_data()
        flat, folder = _as_ran(entry.run), entry.run.path.parent
        sets = by_name[recipe["task"], recipe["name"]]
        home = next((m for f, m in sets if f == folder and not any(_conflicts(o, flat) for _, o in m)), None)
        if home is None:
            sets.append((folder, [(entry.run, flat)]))
        else:
            home.append((entry.run, flat))
    groups, superseded = [], []
    for (task, name), sets in sorted(by_name.items()):
        for folder, members in sets:
            differs = sorted({k for f, other in sets if other is not members
                              for _, a in members for _, b in other for k in _conflicts(a, b)})
            parts = [recipe_label(name, task), *(_difference(k, members[0][1][k]) for k in differs)]
            if len({f for f, _ in sets}) > 1:
                parts.append(f"({folder.name})")
            chosen = one_run_per_seed([run for run, _ in members])
            groups.append(Group(task, " ".join(parts), chosen))
            for run, _ in members:
                if run not in chosen:
                    seed = run.meta().get("seed", 0)
                    kept = next(r for r in chosen if r.meta().get("seed", 0) == seed)
                    why = f"seed {seed} ran again: {kept.path.name} counts"
                    superseded.append(Entry(run, run.status(), why))
    return groups, superseded


def _window(curve: Curve, match: paper.Match) -> np.ndarray:
    """Which of the curve's steps its value averages (see :data:`RULE`)."""
    steps = curve.steps
    interval = float(np.median(np.diff(steps))) if len(steps) > 1 else 0.0
    if match.curve is not None and not match.curve.flat and curve.unit == "env_steps":
        interval = match.curve.interval
    elif curve.unit == "env_steps" and curve.task is not None:
        panel = paper.find(curve.task, "difo", curve.demos).curve  # the panel's interval, if any
        interval = panel.interval if panel is not None else interval
    keep = steps > steps[-1] - SMOOTHING_POINTS * interval
    if match.curve is not None and not match.curve.flat:
        keep &= steps >= match.curve.first_logged
    keep[-1] = True  # at least the last point (before the paper's first one, nothing is compared)
    return keep


def partial_label(runs: list[RunFiles]) -> str:
    """What a row's label adds when some of its runs have not finished: ``stopped at 640k of
    1M`` (one seed), or each such seed's state and reach."""
    unfinished = [r for r in runs if r.status() != "finished"]
    if not unfinished:
        return ""
    budget = runs[0].recipe_data().get("budget", {}).get(runs[0].unit())
    of = f" of {steps_text(float(budget))}" if isinstance(budget, int | float) else ""
    if len(runs) == 1:
        return f"{unfinished[0].status()} at {steps_text(unfinished[0].progress())}{of}"
    return ", ".join(f"s{r.meta().get('seed', '?')} {r.status()} at {steps_text(r.progress())}"
                     for r in unfinished) + of


def extended_from(runs: list[RunFiles]) -> list[int]:
    """The budgets the runs had before they were extended (meta.json's ``extended``), that
    every one of them reached: the row is compared at each of them too."""
    budgets: set[int] = set()
    for run in runs:
        for step in run.meta().get("extended", []) or []:
            if isinstance(step, dict) and isinstance(step.get("from"), int):
                budgets.add(step["from"])
    reach = min(r.progress() for r in runs)
    return sorted(b for b in budgets if b <= reach)


def compare(group: Group, levels: Levels, at: int | None = None) -> Row | None:
    """The group's row (at the budget ``at`` it was extended from, when given); None when none
    of its runs has a training-episode value yet (by then)."""
    try:
        (curve,) = collect_curves(group.runs, levels=levels)
    except RunError:
        return None
    label = group.label
    if at is not None:
        shown = curve.steps <= at
        if not shown.any():
            return None
        curve = dataclasses.replace(curve, steps=curve.steps[shown], values=curve.values[:, shown])
        label += f" @ {steps_text(at)}, before its extension"
    partial = ""
    if at is None and (unfinished := partial_label(group.runs)):
        partial = f" ({unfinished})"
    curve = dataclasses.replace(curve, label=label + partial)
    match = paper_of(curve)
    keep = _window(curve, match)
    reached, window = float(curve.steps[-1]), curve.steps[keep]
    ours = curve.values[:, keep].mean(axis=1)
    row = Row(group.task, curve, group.runs, reached, window, ours, match, None, "no paper curve", match.note,
              before_extension=at is not None, partial=partial)
    found = match.curve
    if found is None:
        return row
    if not found.flat and curve.unit != "env_steps":
        note = f"not compared: {curve.label} counts {curve.unit}, the paper's curve env steps"
    elif not found.reaches(reached):
        note = (f"not compared: {steps_text(reached)} is past the paper's last point "
                f"({steps_text(found.last_step)}; nothing is extrapolated)")
    elif not found.logged(reached):
        note = (f"not compared: {steps_text(reached)} is before the paper's first logged point "
                f"({steps_text(found.first_logged)})")
    else:
        band = found.band_at(window)
        return dataclasses.replace(row, band=band, outcome=band.verdict(float(np.mean(ours))), note="",
                                   qualifiers=qualifiers(curve, band, window))
    return dataclasses.replace(row, outcome="not compared", note=note)


def qualifiers(curve: Curve, band: paper.Band, window: np.ndarray) -> tuple[str, ...]:
    """Why a verdict against ``band`` cannot discriminate (see :data:`QUALIFIER_RULES`)."""
    found = []
    random = curve.levels.get(RANDOM)
    if random is None:
        found.append("random level not measured")
    else:
        if band.low <= random <= band.high:
            found.append("band holds random")
        difo = paper.find(curve.task, "difo", curve.demos).curve if curve.task else None
        expert = curve.levels.get(EXPERT, 1.0 if curve.metric == "success" else None)
        if (curve.unit == "env_steps" and difo is not None and expert is not None and not difo.flat
                and difo.reaches(float(window[-1]))
                and abs(difo.band_at(window).mean - random) <= TAKEOFF * abs(expert - random)):
            found.append("before the paper's take-off")
    if curve.n_seeds < MIN_SEEDS:
        found.append(f"n < {MIN_SEEDS} seeds")
    return tuple(found)


def recipe_files(run: RunFiles) -> list[str]:
    """The shipped recipe files a run may come from, as ``recipes/…`` paths: the one its command
    names, and ``recipes/<task>/<method>.yaml``."""
    found = []
    try:
        words = shlex.split(str(run.meta().get("command", "")))
    except ValueError:
        words = []
    for word in words[2:3] if words[1:2] == ["train"] else []:
        parts = Path(word).parts
        if "recipes" in parts:
            found.append("/".join(parts[parts.index("recipes"):]))
    recipe = run.recipe_data()
    method = recipe.get("method")
    if isinstance(method, dict) and isinstance(method.get("name"), str):
        found.append(f"recipes/{recipe['task']}/{method['name']}.yaml")
    return found
