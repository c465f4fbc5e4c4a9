"""A run directory read as plain data: ``recipe.yaml`` as a mapping (not a validated Recipe),
``meta.json``, ``metrics.jsonl`` and ``eval.csv``. It imports no training code, so a run whose
recipe predates a renamed or removed field still reads (and plots), and reading is quick.

Writing run directories, checkpoints and resuming stay with :class:`difo_cli.runfiles.rundir.RunDir`."""

from __future__ import annotations

import csv
import io
import json
import os
import socket
from pathlib import Path
from typing import Any

import yaml

from difo_cli.errors import RunError, clip

# The files of a run directory (``<runs>/<recipe>/<run>/``), written by
# :class:`difo_cli.runfiles.rundir.RunDir` and read here.
RECIPE = "recipe.yaml"  # the resolved recipe, one seed
META = "meta.json"  # seed, status, versions, git revision, host, precision, resumes and extensions
METRICS = "metrics.jsonl"  # one JSON row per log interval
EVAL = "eval.csv"  # one row per evaluation
LOG = "log.txt"  # what happened, one timestamped line each
CHECKPOINTS = "checkpoints"  # <name>/<module>.pt: last, best, at-<NN>pct, resume, resume-previous
RESULT_FILES = (RECIPE, META, METRICS, EVAL, LOG)  # the small files a results-only copy keeps
APPENDED = (METRICS, EVAL, LOG)  # written a line at a time: a copy takes their whole lines

EVAL_COLUMNS = ("return_mean", "return_std", "success_rate", "length_mean", "wall_s")
PROGRESS_COLUMNS = ("env_steps", "batches")  # what a run counts: env steps, or BC's batches
TIMING_COLUMNS = frozenset({"wall_s", "train/steps_per_s"})  # all two runs of one seed may differ in


def untimed(rows: list[dict[str, Any]]) -> list[str]:
    """Logged rows without their :data:`TIMING_COLUMNS`, as JSON text (NaN equal to NaN): what two
    runs of one seed agree on row by row."""
    return [json.dumps({k: v for k, v in r.items() if k not in TIMING_COLUMNS}, sort_keys=True) for r in rows]


def damaged(path: Path, what: str) -> RunError:
    """The error for a run file that exists but cannot be what difo wrote."""
    return RunError(f"{path}: damaged or not a difo file ({clip(what, 120)}); restore it from a backup "
                    "or remove the run directory and train it again")


def complete_lines(path: Path) -> bytes:
    """The file's whole lines: a last line without its newline is one a running (or killed)
    run is still writing, so it is left out rather than read as damage (issue 32)."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise RunError(f"{path}: cannot read it ({err.strerror})") from None
    return data if data.endswith(b"\n") else data[:data.rfind(b"\n") + 1]


def read_json(path: Path) -> Any:
    """A JSON file of a run directory, or a RunError that names it as damaged."""
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except OSError as err:
        raise RunError(f"{path}: cannot read it ({err.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise damaged(path, f"not JSON: {err}") from None


class RunFiles:
    """The files of one run of one seed, read on demand."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._recipe: dict[str, Any] | None = None

    def recipe_data(self) -> dict[str, Any]:
        """``recipe.yaml`` as written, keys the current code does not know included; read once
        (a run writes it when it is created, and again only when it is extended to a larger
        budget; do not change what it returns)."""
        if self._recipe is None:
            self._recipe = self._read_recipe()
        return self._recipe

    def _read_recipe(self) -> dict[str, Any]:
        path = self.path / RECIPE
        try:
            recipe = yaml.safe_load(path.read_bytes().decode("utf-8"))
        except OSError as err:
            raise RunError(f"{path}: cannot read it ({err.strerror})") from None
        except (UnicodeDecodeError, yaml.YAMLError) as err:
            raise damaged(path, f"not YAML: {err}") from None
        if not isinstance(recipe, dict):
            raise damaged(path, "not a YAML mapping")
        return recipe

    def meta(self) -> dict[str, Any]:
        meta = read_json(self.path / META)
        if not isinstance(meta, dict) or not isinstance(meta.get("status"), str):
            raise damaged(self.path / META, "not a JSON object with a 'status'")
        return meta

    def status(self) -> str:
        """``meta.json``'s status, except that a run marked running whose process is gone (on
        this host) is ``stopped``: killed, or its machine went down."""
        meta = self.meta()
        status = str(meta["status"])
        pid = meta.get("pid")
        if status == "running" and meta.get("host") == socket.gethostname() and isinstance(pid, int):
            stat = Path(f"/proc/{pid}/stat")
            try:
                os.kill(pid, 0)
                if stat.exists() and stat.read_text().rsplit(")", 1)[-1].split()[0] == "Z":
                    return "stopped"  # killed, not yet reaped by its parent
            except ProcessLookupError:
                return "stopped"
            except (PermissionError, OSError):
                pass
        return status

    def metrics(self) -> list[dict[str, Any]]:
        path = self.path / METRICS
        if not path.exists():
            return []
        rows = []
        try:
            lines = complete_lines(path).decode("utf-8").splitlines()
        except UnicodeDecodeError as err:
            raise damaged(path, f"not UTF-8: {err}") from None
        for i, line in enumerate(lines):
            try:
                row = json.loads(line)
            except json.JSONDecodeError as err:
                raise damaged(path, f"line {i + 1} is not JSON: {err}") from None
            if not isinstance(row, dict):
                raise damaged(path, f"line {i + 1} is not a JSON object")
            rows.append(row)
        return rows

    def evals(self) -> list[dict[str, float]]:
        path = self.path / EVAL
        if not path.exists():
            return []
        try:
            text = io.StringIO(complete_lines(path).decode("utf-8"), newline="")
            rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(text)]
        except (UnicodeDecodeError, ValueError, TypeError, csv.Error) as err:
            raise damaged(path, f"{type(err).__name__}: {err}") from None
        unit = [c for c in PROGRESS_COLUMNS if rows and c in rows[0]]
        if rows and (not unit or not all(c in rows[0] for c in ("return_mean", "success_rate"))):
            raise damaged(path, f"its columns are not {PROGRESS_COLUMNS[0]}, {', '.join(EVAL_COLUMNS)}")
        return rows

    def progress(self) -> int:
        """The last step (env steps or batches) the run recorded in metrics.jsonl or eval.csv;
        0 before its first row."""
        unit = self.unit()
        return int(max((row.get(unit, 0) for row in [*self.metrics(), *self.evals()]), default=0))

    def recent_rate(self, rows: int = 10) -> float | None:
        """Steps per second over the run's last ``rows`` metrics rows (wall_s carries over a
        resume, so a stop does not count); None before it has two."""
        unit = self.unit()
        found = [r for r in self.metrics() if isinstance(r.get("wall_s"), int | float) and unit in r]
        if len(found) < 2:
            return None
        first, last = found[-min(len(found), rows + 1)], found[-1]
        seconds = last["wall_s"] - first["wall_s"]
        return (last[unit] - first[unit]) / seconds if seconds > 0 else None

    def unit(self) -> str:
        """What the run counts (``env_steps`` or ``batches``): the recipe's rule (env steps when
        ``budget.env_steps`` is set, else batches), or, for a recipe without a budget, the
        column its eval.csv/metrics.jsonl count."""
        budget = self.recipe_data().get("budget")
        if isinstance(budget, dict):
            for unit in PROGRESS_COLUMNS:
                if budget.get(unit) is not None:
                    return unit
        for row in self.evals()[:1] + self.metrics()[:1]:
            for unit in PROGRESS_COLUMNS:
                if unit in row:
                    return unit
        raise RunError(f"{self.path / 'recipe.yaml'}: no budget.env_steps or budget.batches, and "
                       "eval.csv/metrics.jsonl count neither; restore the recipe's budget")


def find_runs(path: Path) -> list[RunFiles]:
    """``path`` itself if it is a run, else every run below it (e.g. all seeds)."""
    if (path / RECIPE).is_file():
        if not (path / META).is_file():
            raise RunError(f"{path} is not a run directory (no recipe.yaml/meta.json); "
                           "pass a directory made by `difo train`, e.g. runs/<recipe>/<run>")
        return [RunFiles(path)]
    found = sorted(p.parent for p in path.glob(f"**/{RECIPE}") if (p.parent / META).is_file())
    if not found:
        raise RunError(f"{path}: no run directories found; pass a run made by `difo train` "
                       "or a folder that contains runs")
    return [RunFiles(p) for p in found]


def latest_rate(root: Path, task: str, method: str) -> tuple[float, Path] | None:
    """The recent steps per second of the newest run under ``root`` (by start time) of ``task``
    and ``method`` that has one, and its path: what a new run of them is timed by."""
    if not root.is_dir() or not any(root.rglob(META)):
        return None
    for run in sorted(find_runs(root), key=lambda r: str(r.meta().get("started", "")), reverse=True):
        data = run.recipe_data()
        named = data.get("method")
        if data.get("task") == task and isinstance(named, dict) and named.get("name") == method:
            rate = run.recent_rate()
            if rate:
                return rate, run.path
    return None


def rate_here_or_committed(runs_root: Path, committed: Path | None, task: str, method: str
                           ) -> tuple[float, Path, bool] | None:
    """What a new run of ``task`` and ``method`` is timed by: the newest such run under the runs
    root, else under ``committed`` (a clone's ``docs/results``); the flag says the rate is a
    committed run's, measured on its own machine."""
    timed = latest_rate(runs_root, task, method)
    if timed is None and committed is not None and committed.resolve() != runs_root.resolve():
        found = latest_rate(committed, task, method)
        return None if found is None else (*found, True)
    return None if timed is None else (*timed, False)
