"""What the commands that read finished runs orchestrate: ``difo runs`` (a listing),
``difo eval`` (reload and evaluate), ``difo plot`` (learning curves from run files) and
``difo report`` (the same runs against the paper)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

from difo_cli.analysis.text import success_or_return
from difo_cli.cli.render import console, print_problem, print_results, print_table, table
from difo_cli.errors import DifoError, RunError
from difo_cli.runfiles.layout import find_runs

if TYPE_CHECKING:
    from difo_cli.analysis.curves import Metric, Source
    from difo_cli.analysis.levels import Levels
    from difo_cli.recipes import Recipe
    from difo_cli.runfiles.layout import RunFiles
    from difo_cli.runfiles.rundir import RunDir


def list_runs(root: Path) -> None:
    """One row per run under ``root``; a damaged run is a row that says so, and a line below."""
    from difo_cli.runfiles.rundir import RunDir

    listing = table("run", "status", "progress", "last eval", "started", "command", wrap=("command",))
    damaged = []
    for run in RunDir.find(root):
        name = str(run.path.relative_to(root) if run.path.is_relative_to(root) else run.path)
        try:
            meta, recipe, evals = run.meta(), run.recipe(), run.evals()
            row = _run_row(run, meta, recipe, evals)
        except DifoError as err:
            damaged.append(str(err))
            listing.add_row(name, "damaged", "", "", "", "see below")
            continue
        listing.add_row(name, *row)
    print_table(listing)
    for message in damaged:
        print_problem("damaged run", message, colour="yellow")


def _run_row(run: RunDir, meta: dict[str, object], recipe: Recipe, evals: list[dict[str, float]]
             ) -> tuple[str, ...]:
    """The columns after the name of one `difo runs` row."""
    rows = run.metrics()
    unit = recipe.budget.unit
    try:
        done = max([int(r.get(unit, 0)) for r in rows[-1:]] + [int(e[unit]) for e in evals[-1:]] + [0])
    except (KeyError, TypeError, ValueError):
        raise DifoError(f"{run.path}: metrics.jsonl/eval.csv do not count '{unit}' as its recipe "
                        "says; restore the run or remove it") from None
    last = ""
    if evals:
        e = evals[-1]
        last = f"{success_or_return(e['success_rate'], e['return_mean'])} @ {int(e[unit]):,}"
    return (run.status(), f"{done:,}/{recipe.budget.total:,}", last,
            str(meta.get("started", "")), str(meta.get("command", "")))


def evaluate_runs(run_dir: Path, episodes: int, checkpoint: str, deterministic: bool, seed: int,
                  video_episodes: int | None) -> None:
    """Evaluate every run under ``run_dir`` from ``checkpoint`` (and record ``video_episodes``
    videos each, when given), after checking that all of them can be read."""
    from difo_cli.runfiles.rundir import RunDir, load_tensors
    from difo_cli.workflows.evaluation import evaluate_run, record_run_videos

    found = RunDir.find(run_dir)
    for run in found:  # every run readable before the first is evaluated (and videos written)
        run.meta()
        run.recipe()
        load_tensors(run.checkpoint_file(checkpoint, "policy.pt"))
    chosen = (" (oracle: selected by ground-truth evaluation during training)"
              if checkpoint == "best" else " (end of training)")
    actions = "deterministic" if deterministic else "stochastic"
    console.print(f"checkpoint '{checkpoint}'{chosen}; {actions} actions; "
                  f"{episodes} episodes per run, env seed {seed}", highlight=False, markup=False,
                  soft_wrap=True)
    results = []
    for run in found:
        result = evaluate_run(run, episodes, checkpoint, deterministic, seed)
        results.append((run.meta().get("seed", "?"), run, result))
        if video_episodes is not None:
            for path in record_run_videos(run, checkpoint, video_episodes, deterministic, seed):
                console.print(f"video → {path}")
    print_results(results, f"evaluation of '{checkpoint}' checkpoints, {actions} actions")


def _paths(patterns: list[str]) -> list[Path]:
    """The paths that glob patterns name (a pattern that matches nothing: itself, so that the
    error names it)."""
    import glob

    return [Path(p) for pattern in patterns for p in (sorted(glob.glob(pattern)) or [pattern])]


def plot_runs(patterns: list[str], metric: Metric, out: Path, panels: str, label: str | None,
              curve: Source, levels: Levels, paper: bool) -> None:
    """Learning curves of the runs the patterns name, with ``levels`` over those of any
    ``levels.yaml`` in a folder given (and the paper's curves with ``paper``); writes the figure
    and its summary table beside ``out``."""
    from difo_cli.analysis import levels as reference
    from difo_cli.analysis.comparison import group_runs, read_entries
    from difo_cli.analysis.curves import collect_curves, paper_of, summary_table, superseded_seeds
    from difo_cli.analysis.plots import plot_learning_curves
    from difo_cli.runfiles.files import atomic_write_bytes

    paths = _paths(patterns)
    runs = _unique_runs(paths)
    from_files, files = reference.beside([p for p in paths if p.is_dir()])
    if label is None and panels == "task":  # a curve per recipe as it ran, as the report's rows
        entries = read_entries(list(runs.values()))
        groups, superseded = group_runs(entries)
        for entry in [e for e in entries if e.left_out] + superseded:
            console.print(f"left out: {entry.run.path} ({entry.status}: {entry.left_out})",
                          highlight=False, markup=False, soft_wrap=True)
        if not groups:
            raise DifoError("none of the runs can be drawn (each is left out above); plot finished, "
                            "stopped or running runs")
        curves = []
        for group in groups:
            try:
                found = collect_curves(group.runs, metric, panels, None, curve, from_files.then(levels))
            except RunError as err:
                console.print(f"left out: {group.label} of {group.task} ({err})", highlight=False,
                              markup=False, soft_wrap=True)
                continue
            curves += [dataclasses.replace(c, label=group.label) for c in found]
        if not curves:
            raise DifoError("none of the runs has a point to draw yet; plot later")
    else:
        for run, kept in superseded_seeds(list(runs.values()), panels, label):
            console.print(f"left out: {run.path} (seed {run.meta().get('seed', 0)} ran again: "
                          f"{kept.path.name} counts)", highlight=False, markup=False, soft_wrap=True)
        curves = collect_curves(list(runs.values()), metric, panels, label, curve, from_files.then(levels))
    titles = plot_learning_curves(curves, out, "" if panels == "task" else f"{panels} = ", paper)
    markdown, table_csv = summary_table(curves)
    atomic_write_bytes(out.with_suffix(".md"), markdown.encode())
    atomic_write_bytes(out.with_suffix(".csv"), table_csv.encode())
    console.print(markdown, highlight=False, markup=False, soft_wrap=True)
    console.print("curves from " + ("the training episodes (metrics.jsonl: the last 100 stochastic "
                  "training episodes, the paper's curves)" if curve == "train" else
                  "eval.csv (deterministic evaluation episodes on a separate env)")
                  + "; best = oracle: the maximum over time of the ground-truth metric",
                  highlight=False, markup=False, soft_wrap=True)
    for c in curves:
        if c.fallback:
            console.print(f"note: {c.panel} / {c.label} has no training episodes (BC trains on "
                          "batches): drawn from eval.csv, marked in the legend and table",
                          highlight=False, markup=False, soft_wrap=True)
    for path in files:
        console.print(f"levels from {path}", highlight=False, markup=False, soft_wrap=True)
    for c in curves if paper else []:
        match = paper_of(c)
        console.print(f"{c.panel} / {c.label}: " + (f"the paper's curve from {match.curve.source}"
                      if match.curve else match.note), highlight=False, markup=False, soft_wrap=True)
    console.print(f"{len(runs)} runs, panels: {', '.join(titles)} → {out}.png, .pdf, .md, .csv")


def _unique_runs(paths: list[Path]) -> dict[Path, RunFiles]:
    """The runs under ``paths``, each once: one named twice (two patterns, or a run and its
    folder) is said, not counted twice."""
    runs: dict[Path, RunFiles] = {}
    for path in paths:
        for run in find_runs(path):
            where = run.path.resolve()
            if where in runs:
                console.print(f"note: {run.path} is given twice; it counts once", highlight=False,
                              markup=False, soft_wrap=True)
            runs[where] = run
    return runs


def copy_run_results(patterns: list[str], to: Path) -> None:
    """Copy the small files of every run the patterns name under ``to`` (``docs/results``), each
    run's copy replacing its earlier one; checked whole before the first is copied."""
    from difo_cli.analysis.comparison import TASK_NAME
    from difo_cli.runfiles.layout import RESULT_FILES
    from difo_cli.runfiles.rundir import copy_results

    found = list(_unique_runs(_paths(patterns)).values())
    for run in found:
        recipe = run.recipe_data()
        for key in ("task", "name"):
            if not (isinstance(recipe.get(key), str) and TASK_NAME.fullmatch(recipe[key])):
                raise DifoError(f"{run.path / 'recipe.yaml'}: '{key}' is not a name a folder can take; "
                                "restore the run's recipe")
        if run.path.resolve().is_relative_to(to.resolve()):
            raise DifoError(f"{run.path}: is under --to {to} already; give the runs where they trained")
        run.meta()
    listing = table("run", "status", "progress", "copied to")
    for run in found:
        target = copy_results(run, to)
        listing.add_row(run.path.name, run.status(), f"{run.progress():,}", str(target))
    print_table(listing)
    console.print(f"{len(found)} runs: {', '.join(RESULT_FILES)} (no checkpoints) → {to}", highlight=False)


def report_runs(patterns: list[str], out: Path, command: str) -> None:
    """The reproduction report of the runs the patterns name, written to the folder ``out``;
    prints the index's verdicts."""
    from difo_cli.analysis.report import INDEX, build_report, check_folder, write_report

    check_folder(out)  # refused before any run is read
    files, rows, notes = build_report(_paths(patterns), out, command)
    write_report(out, files)
    for note in notes:
        console.print(f"note: {note}", highlight=False, markup=False, soft_wrap=True)
    for row in rows:
        verdict = row.outcome + (f" ({row.note})" if row.note and row.outcome != "no paper curve" else "")
        console.print(f"{row.task} / {row.curve.label}: {verdict}", highlight=False, markup=False,
                      soft_wrap=True)
    tasks = sorted({row.task for row in rows})
    console.print(f"{len(rows)} rows, {len(tasks)} tasks → {out / INDEX}, a page and a figure per task, "
                  f"{out / 'report.csv'}", highlight=False, markup=False, soft_wrap=True)
