"""``difo report``: the reproduction report, computed from run files. Per task a markdown page
with the learning curves beside the paper's (:mod:`.plots`), a table at the budget each recipe
reached with the paper's band at the same steps and the verdict (:mod:`.comparison`), the
reference levels, the recipes' declared departures from the paper's settings, and where each
run ran; an index with one line per task; and ``report.csv`` with every row as numbers.

Everything is computed before anything is written, and the folder is swapped in whole
(:func:`difo_cli.runfiles.files.atomic_dir`), so a refused or failed report leaves the old one. Only a
new folder or one this module wrote is replaced (its index starts with :data:`MARKER`), and no
date is written, so the same runs give the same files."""

from __future__ import annotations

import csv
import io
import os
import re
from collections import defaultdict
from collections.abc import Iterable
from datetime import datetime
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from difo_cli.analysis import claims, paper
from difo_cli.analysis import levels as reference
from difo_cli.analysis.claims import Aggregate
from difo_cli.analysis.comparison import (
    ADDED_KEYS,
    QUALIFIER_RULES,
    RULE,
    TASK_NAME,
    Entry,
    Row,
    compare,
    extended_from,
    group_runs,
    read_entries,
    recipe_files,
    short_labels,
)
from difo_cli.analysis.curves import EXPERT
from difo_cli.analysis.plots import aggregates_figure, figure_bytes, learning_curves_figure
from difo_cli.analysis.stats import mean_interval, seed_std
from difo_cli.analysis.text import number, steps_text
from difo_cli.errors import DifoError
from difo_cli.runfiles.files import atomic_dir
from difo_cli.runfiles.layout import RunFiles, find_runs

MARKER = "<!-- written by `difo report` from run files: regenerate it rather than edit it -->"
INDEX = "index.md"
CSV_FILE = "report.csv"
AGGREGATE_FIGURE = "aggregate.png"
CSV_COLUMNS = ("task", "curve", "method", "demos", "seeds", "unit", "metric", "reached", "window_start",
               "k", "ours_mean", "ours_std", "ours_low", "ours_high", "final_mean", "paper", "paper_mean",
               "paper_low", "paper_high", "verdict", "qualifiers", "note", "recipe_keys")


def _cell(text: object) -> str:
    """Text for a markdown table cell: a ``|`` would end the cell, a newline the row."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _table(header: Iterable[str], rows: Iterable[Iterable[object]]) -> list[str]:
    header = list(header)
    return ([f"| {' | '.join(header)} |", "|---" * len(header) + "|"]
            + [f"| {' | '.join(_cell(c) for c in row)} |" for row in rows])


def _link(path: Path, out: Path, text: str | None = None) -> str:
    return f"[{_cell(text or path)}]({Path(os.path.relpath(path, out)).as_posix()})"


def _reached(row: Row) -> str:
    return steps_text(row.reached) + (f" {row.curve.unit}" if row.curve.unit != "env_steps" else "")


def _seeds(runs: list[RunFiles]) -> str:
    seeds = ", ".join(f"s{run.meta().get('seed', '?')}" for run in runs)
    return f"{len(runs)} ({seeds})"


def _verdict(row: Row) -> str:
    if row.band is None:
        return row.outcome
    return f"**{row.outcome}**" + (f" ({'; '.join(row.qualifiers)})" if row.qualifiers else "")


def _ours(row: Row) -> str:
    pct, mean = row.percent, float(np.mean(row.ours))
    value = number(mean, pct)
    if len(row.ours) > 1:
        interval = mean_interval(row.ours)
        assert interval is not None
        value += (f" ± {number(float(seed_std(row.ours)), pct, mean)} "
                  f"[{number(interval[0], pct, mean)}, {number(interval[1], pct, mean)}]")
    return (f"{value} (k = {len(row.window)}, {steps_text(row.window[0])}–{steps_text(row.reached)})"
            if len(row.window) > 1 else f"{value} (k = 1, at {steps_text(row.reached)})")


def _paper(row: Row) -> str:
    if row.band is None:
        return "–"
    b, pct = row.band, row.percent
    found = row.match.curve
    where = f" ({found.source}{', flat line' if found.flat else ''})" if found else ""
    return f"{number(b.mean, pct)} [{number(b.low, pct, b.mean)}, {number(b.high, pct, b.mean)}]{where}"


def _wall(meta: dict[str, Any]) -> str:
    try:
        start, end = (datetime.strptime(str(meta[k]), "%Y-%m-%dT%H:%M:%S%z") for k in ("started", "finished"))
    except (KeyError, ValueError):
        return "–"
    minutes = round((end - start).total_seconds() / 60)
    return f"{minutes // 60} h {minutes % 60:02d} min" if minutes >= 60 else f"{minutes} min"


def _provenance(entry: Entry, label: str, out: Path) -> list[str]:
    """One run's row: where and how it ran (commit, CPU, precision and threads as the run
    resolved them, wall time, command)."""
    if entry.status == "damaged":
        return [_link(entry.run.path, out, entry.run.path.name), "?", "–", "?", f"damaged: {entry.left_out}",
                "", "", "", "", "", ""]
    meta, recipe = entry.run.meta(), entry.run.recipe_data()
    versions: dict[str, Any] = meta["versions"] if isinstance(meta.get("versions"), dict) else {}
    cpu = " ".join(str(versions[k]) for k in ("cpu_vendor", "cpu") if versions.get(k)) or "not recorded"
    precision = meta.get("precision") or (
        f"{recipe.get('precision')} (the recipe's)" if recipe.get("precision") not in (None, "auto")
        else "not recorded")
    threads = meta.get("torch_threads") or (
        f"{recipe.get('torch_threads')} (the recipe's)" if recipe.get("torch_threads") else "not recorded")
    status = entry.status + (f": left out, {entry.left_out}" if entry.left_out else "")
    return [_link(entry.run.path, out, entry.run.path.name), str(recipe.get("name", "?")), label or "–",
            str(meta.get("seed", "?")), status,
            str(meta.get("git_revision") or "–")[:12], cpu, str(precision), str(threads), _wall(meta),
            f"`{meta.get('command', '')}`"]


def _departures(rows: list[Row]) -> list[list[str]]:
    """The declared departures that apply to the rows' recipe files (or applied to them before
    they changed: ``earlier_recipes``), with the rows they touch; a departure a run's own
    recipe.yaml does not hold (a run from before or after the recipe changed) is not its
    departure."""
    found = []
    files = [{f for run in row.runs for f in recipe_files(run)} for row in rows]
    for entry in paper.departures():
        patterns = [*entry["recipes"], *entry["earlier_recipes"]]
        labels = [row.curve.label for row, names in zip(rows, files, strict=True)
                  if any(_glob(f, pattern) for f in names for pattern in patterns)
                  and any(_holds(run.recipe_data(), entry["key"], entry["recipe"]) for run in row.runs)]
        if labels:
            theirs = (f"`{entry['paper']}`" if "paper" in entry
                      else f"silent (authors' code: `{entry['authors']}`)")
            found.append([f"`{entry['key']}`", theirs, f"`{entry['recipe']}`", ", ".join(labels),
                          entry["reason"]])
    return found


def _holds(recipe: dict[str, Any], key: str, value: Any) -> bool:
    """Whether the recipe sets ``key`` (a plain dotted path) to ``value``, a key an older run did
    not record counting at the value it keeps (``ADDED_KEYS``); True where the key is one of the
    transcription's computed forms (``len(…)``, ``a|b``, ``task.*``), which a recipe file alone
    cannot answer."""
    if not re.fullmatch(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*", key) or key.startswith("task."):
        return True
    node: Any = recipe
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return key in ADDED_KEYS and bool(ADDED_KEYS[key] == value)
        node = node[part]
    return bool(node == value)


def _glob(path: str, pattern: str) -> bool:
    """Shell-style match where ``*`` stays inside one path segment (as the departures mean it)."""
    p, g = path.split("/"), pattern.split("/")
    return len(p) == len(g) and all(fnmatchcase(a, b) for a, b in zip(p, g, strict=True))


def _levels(rows: list[Row], files: list[Path], out: Path) -> list[list[str]]:
    values: dict[str, dict[float, list[str]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        for name, value in row.curve.levels.items():
            values[name][value].append(row.curve.label)
    found = []
    for name, by_value in values.items():
        pct = rows[0].percent
        shown = "; ".join(number(v, pct) + (f" ({', '.join(labels)})" if len(by_value) > 1 else "")
                          for v, labels in by_value.items())
        source = ("the demos' measured level (meta.json)" if name == EXPERT else
                  ", ".join(_link(f, out) for f in files) or "--level")
        found.append([f"{name} (the demos')" if name == EXPERT else name, shown, source])
    for row in rows[:1]:
        line = paper.find(row.task, "expert", row.curve.demos).curve
        if line is not None:
            found.append(["expert (the paper's line)", number(float(line.mean[0]), row.percent), line.source])
    return found


def _page(task: str, rows: list[Row], entries: list[tuple[Entry, str]], files: list[Path], out: Path,
          command: str) -> str:
    lines = [MARKER, f"# {task}: our runs against the paper", "",
             f"[All tasks]({INDEX}) · made by `{command}`", ""]
    if rows:
        lines += [f"![{task}: our training curves and the paper's]({task}.png)", "",
                  *_table(("recipe", "seeds", "budget reached",
                           "ours: mean ± std [95% interval] over seeds (k points averaged)",
                           "paper: mean [band] at the same steps", "verdict"),
                          ([r.curve.label, _seeds(r.runs), _reached(r), _ours(r), _paper(r), _verdict(r)]
                           for r in rows)), ""]
        keys = [[r.curve.label, r.full_label] for r in rows if r.full_label]
        if keys:
            lines += ["Rows named by a letter, with what their recipes set:", "",
                      *_table(("row", "recipe as it ran (the keys in which this task's rows differ)"), keys),
                      ""]
        notes = [f"- {r.curve.label}: {r.note}" for r in rows if r.note]
        lines += [*notes, *([""] if notes else []), RULE, "", QUALIFIER_RULES, ""]
        lines += ["## Reference levels", "", *_table(("level", "value", "from"), _levels(rows, files, out)),
                  ""]
        departures = _departures(rows)
        lines += ["## Declared departures from the paper's settings", "",
                  "The shipped recipes these runs come from (the recipe file each command names, and "
                  "`recipes/<task>/<method>.yaml`) declare these in "
                  "`src/difo_cli/analysis/paper/departures.yaml`, which "
                  "`tests/test_paper_hyperparameters.py` holds true; a run's own `--set` overrides are in "
                  "its command below.", ""]
        lines += [*_table(("key", "paper", "recipe", "rows", "reason"), departures), ""] if departures else [
            "None.", ""]
    else:
        lines += ["No finished run with a training-episode value yet.", ""]
    lines += ["## Runs", "", *_table(("run", "recipe", "row", "seed", "status", "commit", "CPU", "precision",
                                       "torch threads", "wall time", "command"),
                                      (_provenance(e, label, out) for e, label in entries)), ""]
    prov = paper.spec()["provenance"]
    lines += ["## The paper's curves", ""] + [f"- **{k.replace('_', ' ')}**: {v}" for k, v in prov.items()]
    return "\n".join(lines) + "\n"


def _csv(rows: list[Row]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in rows:
        b, found = r.band, r.match.curve
        band = [f"{v:.6g}" for v in (b.mean, b.low, b.high)] if b else ["", "", ""]
        interval = mean_interval(r.ours)
        writer.writerow([
            r.task, r.curve.label, r.curve.method or "", r.curve.demos or "", len(r.runs), r.curve.unit,
            r.curve.metric, int(r.reached), int(r.window[0]), len(r.window), f"{np.mean(r.ours):.6g}",
            f"{seed_std(r.ours):.6g}", *([f"{v:.6g}" for v in interval] if interval else ["", ""]),
            f"{np.mean(r.curve.values[:, -1]):.6g}", found.source if found else "",
            *band, r.outcome, "; ".join(r.qualifiers), r.note, r.full_label or r.curve.label])
    return buf.getvalue()


def _interval(value: float, interval: tuple[float, float] | None, percent: bool) -> str:
    shown = number(value, percent)
    return shown + (f" [{number(interval[0], percent)}, {number(interval[1], percent)}]" if interval else "")


def _claims(rows: list[Row]) -> tuple[list[str], list[Aggregate]]:
    """The index's DIFO-against-baselines table and the aggregates it rests on."""
    found = claims.pairs(rows)
    if not found:
        return ["No task has a DIFO row and a baseline row at the same budget yet.", ""], []
    table = _table(("task", "budget", "DIFO row", "baseline row", "seeds", "ours: DIFO − baseline [95%]",
                    "paper: DIFO − baseline"), (
        [p.difo.task, steps_text(p.difo.reached), p.difo.curve.label, p.baseline.curve.label,
         f"{len(p.difo.ours)} / {len(p.baseline.ours)}", _interval(p.ours, p.interval, p.difo.percent),
         "–" if p.paper is None else number(p.paper, p.difo.percent)] for p in found))
    summary = claims.aggregates(found)
    lines = [*table, ""]
    if summary:
        lines += [f"![DIFO against each baseline across tasks]({AGGREGATE_FIGURE})", "",
                  *_table(("baseline", "tasks @ budget", "DIFO IQM [95%]", "baseline IQM [95%]",
                           "P(DIFO > baseline) [95%]"), (
                      [a.baseline, ", ".join(a.tasks), *(f"{v:.2f} [{lo:.2f}, {hi:.2f}]" for v, lo, hi in
                                                          (a.difo_iqm, a.baseline_iqm, a.improvement))]
                      for a in summary)), ""]
    else:
        lines += ["No pair has random and expert levels for both rows: no aggregate yet.", ""]
    return [*lines, claims.RULES, ""], summary


def _index(pages: dict[str, list[Row]], unread: list[Entry], out: Path, command: str,
           claims_lines: list[str], notes: list[str]) -> str:
    lines = [MARKER, "# Reproduction report: our runs against the paper's curves", "",
             f"Made by `{command}` from the run files alone (`recipe.yaml`, `meta.json`, `metrics.jsonl`, "
             f"`eval.csv`). Each task's page has the figure, the table, the levels, the departures and the "
             f"runs; [{CSV_FILE}]({CSV_FILE}) has every row as numbers (success as a fraction).", ""]
    body = []
    for task, rows in pages.items():
        verdicts = " · ".join(f"{r.curve.label} {_verdict(r)}" for r in rows) or "no finished runs"
        reached = ", ".join(dict.fromkeys(_reached(r) for r in rows)) or "–"
        seeds = " · ".join(f"{r.curve.label} {len(r.runs)}" for r in rows) or "–"
        body.append([f"[{task}]({task}.md)", verdicts, reached, seeds])
    lines += [*_table(("task", "verdict (per recipe)", "budget reached", "seeds"), body), "", RULE, "",
              QUALIFIER_RULES, "", "## DIFO against the baselines, at the same budget", "", *claims_lines]
    if notes:
        lines += ["## Notes on the inputs", "", *(f"- {_cell(n)}" for n in notes), ""]
    if unread:
        lines += ["## Runs that could not be read", "",
                  *(f"- {_link(e.run.path, out, e.run.path.name)}: {e.left_out}" for e in unread), ""]
    return "\n".join(lines) + "\n"


def build_report(paths: list[Path], out: Path, command: str
                 ) -> tuple[dict[str, bytes], list[Row], list[str]]:
    """Every file of the report (name → bytes) for the runs found under ``paths``, its rows, and
    what to say about its inputs (a run given twice, nothing compared); links in the pages are
    relative to ``out``."""
    found: dict[Path, RunFiles] = {}
    notes = []
    for path in paths:
        for run in find_runs(path):
            if run.path.resolve() in found:
                notes.append(f"{run.path} is given twice; it counts once")
            found[run.path.resolve()] = run
    entries = read_entries(list(found.values()))
    groups, superseded = group_runs(entries)
    left = [e for e in entries if e.left_out] + superseded
    roots = [p for p in paths if p.is_dir()]
    rows_of: dict[str, list[Row]] = defaultdict(list)
    files_of: dict[str, list[Path]] = defaultdict(list)
    listed: dict[str, list[tuple[Entry, str]]] = defaultdict(list)
    for group in groups:
        levels, files = reference.along(group.runs[0].path, roots)
        files_of[group.task] += [f for f in files if f not in files_of[group.task]]
        row = compare(group, levels)
        if row is None:
            left += [Entry(r, r.status(), "no training-episode value yet") for r in group.runs]
        else:
            rows_of[group.task] += [r for b in extended_from(group.runs)
                                    if (r := compare(group, levels, at=b)) is not None]
            rows_of[group.task].append(row)
            listed[group.task] += [(Entry(r, r.status()), row.curve.label) for r in group.runs]
    unread = []
    for entry in left:
        try:
            recipe = entry.run.recipe_data()
            task = str(recipe["task"])
        except (DifoError, KeyError):
            unread.append(entry)
            continue
        if not TASK_NAME.fullmatch(task):
            unread.append(entry)
            continue
        listed[task].append((entry, ""))
    tasks = sorted({*rows_of, *listed})
    out_files = {}
    for task in tasks:
        rows = rows_of[task] = short_labels(rows_of.get(task, []))
        short = {r.full_label: r.curve.label for r in rows if r.full_label}
        listed[task] = [(entry, short.get(label, label)) for entry, label in listed[task]]
        if rows:  # a row at a budget a run was extended from draws no curve of its own
            windows: dict[str, list[tuple[float, float]]] = {r.curve.panel: [] for r in rows}
            for r in rows:
                if r.band is not None and r.curve.unit == "env_steps":
                    windows[r.curve.panel].append((float(r.window[0]), r.reached))
            fig = learning_curves_figure([r.curve for r in rows if not r.before_extension], paper=True,
                                         windows=windows)
            out_files[f"{task}.png"] = figure_bytes(fig, "png")
            plt.close(fig)
        out_files[f"{task}.md"] = _page(task, rows, listed[task], files_of[task], out, command).encode()
    all_rows = [r for t in tasks for r in rows_of.get(t, [])]
    claims_lines, summary = _claims(all_rows)
    if summary:
        fig = aggregates_figure(summary)
        out_files[AGGREGATE_FIGURE] = figure_bytes(fig, "png")
        plt.close(fig)
    compared = sum(r.band is not None for r in all_rows)
    if not compared:
        notes.append(f"no row is compared with the paper ({len(all_rows)} rows; {len(left)} runs left out, "
                     "each with its reason on its task's page)")
    out_files[INDEX] = _index({t: rows_of.get(t, []) for t in tasks}, unread, out, command,
                              claims_lines, notes).encode()
    out_files[CSV_FILE] = _csv(all_rows).encode()
    return out_files, all_rows, notes


def check_folder(out: Path) -> None:
    """``out`` is a new folder (no file on its way) or a report this module wrote: anything else
    is not replaced."""
    for path in (out, *out.parents):
        if path.exists():
            if not path.is_dir():
                raise DifoError(f"--out {out}: {path} is a file, not a folder; choose another path")
            break
    if not out.exists():
        return
    index = out / INDEX
    try:
        ours = out.is_dir() and index.is_file() and index.read_text(encoding="utf-8").startswith(MARKER)
    except (OSError, UnicodeDecodeError):
        ours = False
    if not ours:
        raise DifoError(f"--out {out}: exists and is not a report written by `difo report` (no {INDEX} "
                        "starting with its marker), so it is not replaced; give a new folder")


def write_report(out: Path, files: dict[str, bytes]) -> None:
    """Swap the report folder in whole (the old report stays until the new one is complete)."""
    def write(tmp: Path) -> None:
        tmp.mkdir(parents=True)
        for name, data in files.items():
            (tmp / name).write_bytes(data)

    check_folder(out)
    atomic_dir(out, write)
