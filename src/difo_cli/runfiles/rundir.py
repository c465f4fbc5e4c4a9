"""Run directories: the contract between training, evaluation and plotting.

``runs/<recipe>/<task>__<method>__s<seed>__<YYYYmmdd-HHMMSS>/`` holds ``recipe.yaml``
(resolved, single seed), ``meta.json``, ``metrics.jsonl``, ``eval.csv``, ``log.txt`` and
``checkpoints/{last,best}/``. Every file is written atomically or appended a whole line at a
time, so a kill or a full disk leaves every file finished before intact; the process writing a
run holds its ``.lock`` (``fcntl.flock``), so two processes never write one run.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import shutil
import socket
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch

from difo_cli import __version__, recipes
from difo_cli.errors import RunError, WriteError, clip
from difo_cli.recipes import Recipe
from difo_cli.runfiles.files import (
    append_line,
    atomic_dir,
    atomic_write_bytes,
    held_by,
    lock_holder,
    try_lock,
    write_error,
    write_file,
)
from difo_cli.runfiles.layout import (
    APPENDED,
    CHECKPOINTS,
    EVAL,
    EVAL_COLUMNS,
    LOG,
    META,
    METRICS,
    PROGRESS_COLUMNS,
    RECIPE,
    RESULT_FILES,
    RunFiles,
    complete_lines,
    find_runs,
    read_json,
)
from difo_cli.runfiles.layout import damaged as _damaged
from difo_cli.versions import git_revision, package_versions


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def load_tensors(path: Path, map_location: str = "cpu") -> Any:
    """``torch.load(weights_only=True)``: tensors and plain containers only, never a pickled
    object; a file that is anything else (damaged, truncated, a pickle with a payload) is a
    RunError naming it."""
    import warnings

    try:
        data = path.read_bytes()  # read first: torch's reader calls a truncated file an OSError too
    except OSError as err:
        raise RunError(f"{path}: cannot read it ({err.strerror})") from None
    try:
        with warnings.catch_warnings():  # torch warns about the pickle protocol of foreign files
            warnings.simplefilter("ignore")
            return torch.load(io.BytesIO(data), map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises UnpicklingError, RuntimeError, EOFError, OSError ... here
        raise _damaged(path, f"not a plain tensor checkpoint: {type(err).__name__}: "
                             f"{str(err).splitlines()[0] if str(err) else ''}") from None


# What a run's copy of record keeps: its plain files, never checkpoints, buffers or events.


def copy_results(run: RunFiles, to: Path) -> Path:
    """The run's :data:`RESULT_FILES` copied to ``<to>/<task>/<recipe name>/<run>/``, replacing
    an earlier copy of the same run whole (one directory swap). A run still training is copied
    as far as its whole lines go."""
    recipe = run.recipe_data()
    target = to / str(recipe.get("task")) / str(recipe.get("name")) / run.path.name
    copy_run_files(run, target)
    return target


def copy_run_files(run: RunFiles, target: Path) -> None:
    """The run's :data:`RESULT_FILES` (whole lines of the appended ones) as the folder
    ``target``, written whole or not at all."""

    def write(tmp: Path) -> None:
        tmp.mkdir(parents=True)
        for name in RESULT_FILES:
            source = run.path / name
            if source.is_file():
                data = complete_lines(source) if name in APPENDED else (
                    source.read_bytes())
                write_file(tmp / name, data)

    atomic_dir(target, write)


class RunDir(RunFiles):
    """One training run of one seed: its plain files (:class:`RunFiles`), the validated
    recipe, and everything that writes to it."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self._events: Any = None  # the TensorBoard writer, opened by the first metric
        self._purge_step: int | None = None  # on resume: drop events logged after the resume point
        self._lock: int | None = None  # the descriptor of .lock while this process writes the run
        self._resume_from: Path | None = None  # the resume point chosen by check_resume_point
        self._parsed: Recipe | None = None  # recipe.yaml validated, once

    def _tensorboard(self, step: int, scalars: dict[str, Any]) -> None:
        """The same numbers as TensorBoard events under ``tb/`` (``tensorboard --logdir runs``)."""
        try:
            if self._events is None:
                from torch.utils.tensorboard import SummaryWriter

                self._events = SummaryWriter(str(self.path / "tb"), flush_secs=10,
                                             purge_step=self._purge_step)
            for key, value in scalars.items():
                if isinstance(value, int | float) and not isinstance(value, bool):
                    self._events.add_scalar(key, value, step)
        except OSError as err:  # the writer's thread failed (a full disk); it says so here
            raise write_error(self.path / "tb", err) from None

    @classmethod
    def create(cls, root: Path, recipe: Recipe, seed: int, command: str, device: str) -> RunDir:
        run = cls(cls._new_dir(root / recipe.name, f"{recipe.task}__{recipe.method.name}__s{seed}__"
                                               f"{time.strftime('%Y%m%d-%H%M%S')}"))
        run.lock()
        single = recipe.model_copy(update={"seeds": [seed]})
        atomic_write_text(run.path / RECIPE, recipes.dump(single))
        run.write_meta({
            "difo_version": __version__, "git_revision": git_revision(), "command": command,
            "seed": seed, "device": device, "versions": package_versions(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "finished": None, "status": "running",
            "host": socket.gethostname(), "pid": os.getpid(),
        })
        return run

    @staticmethod
    def _new_dir(folder: Path, name: str) -> Path:
        """``folder/name``, or ``name-2``, ``name-3``, … when taken: ``mkdir`` either creates a
        directory or fails, so two runs started in the same second never share one."""
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise write_error(folder, err) from None
        for n in range(1, 1000):
            path = folder / (name if n == 1 else f"{name}-{n}")
            try:
                path.mkdir()
                return path
            except FileExistsError:
                continue
            except OSError as err:
                raise write_error(path, err) from None
        raise RunError(f"{folder / name}: 999 runs started in the same second; remove some")

    # ----------------------------------------------------------------- one writer

    LOCK = ".lock"

    def lock(self) -> None:
        """Hold the run's lock while this process writes it (released when the process ends,
        however it ends); a run another process is writing is a RunError naming that process.
        What was read of the run before is read again (another process may have extended it)."""
        if self._lock is not None:
            return
        holder = f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%dT%H:%M:%S%z')}"
        fd = try_lock(self.path / self.LOCK, holder)
        if fd is None:
            raise RunError(f"{self.path} is being written by {lock_holder(self.path / self.LOCK)}; "
                           "wait for it to end, or stop it (then `difo train --resume` continues it)")
        self._lock = fd
        self._recipe, self._parsed = None, None

    def unlock(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def writer(self) -> str | None:
        """Who is writing this run now (as its lock names them), or None when nobody is."""
        return held_by(self.path / self.LOCK)

    @classmethod
    def being_written(cls, folder: Path, seed: int, but: Path | None = None) -> list[tuple[RunDir, str]]:
        """The runs of ``seed`` in ``folder`` (a recipe's) that a process is writing now (other
        than the run ``but``), each with who writes it."""
        found = []
        for meta in sorted(folder.glob(f"*/{META}")) if folder.is_dir() else []:
            run = cls(meta.parent)
            if run.path == but:
                continue
            try:
                if run.seed() != seed:
                    continue
            except RunError:
                continue
            holder = run.writer()
            if holder is not None:
                found.append((run, holder))
        return found

    @classmethod
    def open(cls, path: Path) -> RunDir:
        if not (path / RECIPE).is_file() or not (path / META).is_file():
            raise RunError(f"{path} is not a run directory (no recipe.yaml/meta.json); "
                           "pass a directory made by `difo train`, e.g. runs/<recipe>/<run>")
        return cls(path)

    @staticmethod
    def find(path: Path) -> list[RunDir]:
        """``path`` itself if it is a run, else every run below it (e.g. all seeds)."""
        return [RunDir(run.path) for run in find_runs(path)]

    def recipe(self) -> Recipe:
        """``recipe.yaml`` validated (once: a run's recipe changes only by :meth:`write_recipe`)."""
        if self._parsed is None:
            self._parsed = recipes.load(self.path / RECIPE)
        return self._parsed

    def write_recipe(self, recipe: Recipe) -> None:
        """The run's recipe replaced (a finished run extended to a larger budget), seed kept."""
        single = recipe.model_copy(update={"seeds": [self.seed()]})
        atomic_write_text(self.path / RECIPE, recipes.dump(single))
        self._recipe, self._parsed = None, None

    def seed(self) -> int:
        seed = self.meta().get("seed")
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise _damaged(self.path / META, "no integer 'seed'")
        return seed

    def write_meta(self, meta: dict[str, Any]) -> None:
        atomic_write_text(self.path / META, json.dumps(meta, indent=2) + "\n")

    def update_meta(self, **changes: Any) -> None:
        self.write_meta({**self.meta(), **changes})

    def finish(self, status: str) -> None:
        """Record how the run ended and let it go (its events flushed, its lock released).
        Whatever fails here (a full disk) is raised after the lock is released."""
        try:
            if self._events is not None:
                events, self._events = self._events, None
                try:
                    events.close()
                except OSError as err:
                    raise write_error(self.path / "tb", err) from None
            self.update_meta(status=status, finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        finally:
            self.unlock()

    def append_metrics(self, row: dict[str, Any]) -> None:
        append_line(self.path / METRICS, json.dumps(row) + "\n")
        step = next(row[k] for k in PROGRESS_COLUMNS if k in row)
        self._tensorboard(int(step), {k: v for k, v in row.items() if k not in PROGRESS_COLUMNS})

    def append_eval(self, row: dict[str, Any]) -> None:
        path = self.path / EVAL
        new = not path.exists() or path.stat().st_size == 0
        text = io.StringIO(newline="")
        columns = [k for k in PROGRESS_COLUMNS if k in row][:1] + list(EVAL_COLUMNS)
        writer = csv.DictWriter(text, fieldnames=columns)
        if new:
            writer.writeheader()
        writer.writerow({k: row[k] for k in columns})
        append_line(path, text.getvalue())  # the header with the first row: a file is never only a header
        self._tensorboard(int(row[columns[0]]), {f"eval/{k}": row[k] for k in EVAL_COLUMNS})

    def log(self, message: str) -> None:
        append_line(self.path / LOG, f"{time.strftime('%H:%M:%S')} {message}\n")

    def log_quietly(self, message: str) -> None:
        """:meth:`log`, where failing to would hide a more important error (a full disk)."""
        with contextlib.suppress(WriteError):
            self.log(message)

    def checkpoint_dir(self, name: str) -> Path:
        return self.path / CHECKPOINTS / name

    def save_checkpoint(self, name: str, state_dicts: dict[str, dict[str, Any]],
                        trainer_state: dict[str, Any]) -> None:
        """``checkpoints/<name>/<key>.pt`` for each state dict, and ``trainer_state.json``,
        swapped in as one directory: never a policy of one evaluation beside another's model."""
        blobs = {}
        for key, state_dict in state_dicts.items():
            buf = io.BytesIO()
            torch.save(state_dict, buf)
            blobs[f"{key}.pt"] = buf.getvalue()
        blobs["trainer_state.json"] = (json.dumps(trainer_state, indent=2) + "\n").encode()

        def write(tmp: Path) -> None:
            tmp.mkdir(parents=True)
            for filename, blob in blobs.items():
                write_file(tmp / filename, blob)

        atomic_dir(self.checkpoint_dir(name), write)

    def checkpoint_file(self, name: str, filename: str) -> Path:
        """An existing file of checkpoint ``name`` (best, last, at-<NN>pct), or a RunError saying
        why not and which there are."""
        path = self.checkpoint_dir(name) / filename
        if not path.is_file() and not (self.path / CHECKPOINTS).exists() and self.evals():
            host = self.meta().get("host")
            raise RunError(f"{self.path}: a results-only copy (its {', '.join(RESULT_FILES[:4])}, as "
                           "`difo copy-results` and docs/results keep them): no weights to evaluate; "
                           f"evaluate the run where it trained{f' (on {host})' if host else ''}, or read "
                           f"the evaluations it recorded: `difo plot {self.path} --curve eval` or "
                           f"`difo report {self.path}`")
        if not path.is_file():
            found = sorted(p.parent.name for p in (self.path / CHECKPOINTS).glob(f"*/{filename}")
                           if p.parent.name != self.RESUME)
            have = (f"it has: {', '.join(found)}" if found
                    else "the run may have stopped before its first evaluation")
            raise RunError(f"{self.path}: no checkpoint '{name}' ({path} missing); {have}")
        return path

    # ----------------------------------------------------------------- resume points

    RESUME = "resume"
    PREVIOUS = "resume-previous"  # the resume point before the newest, kept whole beside it
    DAMAGED = "resume-damaged"  # a newest resume point found damaged, set aside by a resume

    def save_resume_point(self, step: int, tensors: dict[str, Any], arrays: dict[str, np.ndarray],
                          state: dict[str, Any]) -> None:
        """``checkpoints/resume/``: everything a killed run needs to continue from ``step``,
        with copies of the best/last checkpoints as they were then, swapped in as one directory;
        the one it replaces stays as ``checkpoints/resume-previous/``. So a kill or a full disk
        mid-write leaves the previous resume point whole, and a newest one damaged later (a bad
        disk, a truncating copy) still leaves one to resume from."""

        def write(tmp: Path) -> None:
            tmp.mkdir(parents=True)
            buf = io.BytesIO()
            torch.save(tensors, buf)
            write_file(tmp / "state.pt", buf.getvalue())
            write_file(tmp / "arrays.npz", lambda f: np.savez(f, allow_pickle=False, **arrays))
            for name in ("best", "last"):
                if self.checkpoint_dir(name).is_dir():
                    shutil.copytree(self.checkpoint_dir(name), tmp / name)
            write_file(tmp / "state.json", (json.dumps({"step": step, **state}, indent=1) + "\n").encode())

        atomic_dir(self.checkpoint_dir(self.RESUME), write, previous=self.checkpoint_dir(self.PREVIOUS))

    def has_resume_point(self) -> bool:
        return any(self.checkpoint_dir(n).is_dir() for n in (self.RESUME, self.PREVIOUS))

    def require_resume_point(self) -> None:
        if not self.has_resume_point():
            raise RunError(f"{self.path}: no resume point (checkpoints/resume/); the run stopped "
                           "before its first one (recipe key checkpoint.every); train it again")

    def check_resume_point(self) -> str | None:
        """Choose the resume point to continue from, writing nothing: the newest whose every
        file reads (tensors loaded with ``weights_only``, the arrays' zip checked entry by entry,
        the best/last copies), else the one before it. Returns what was wrong with the newest
        when it falls back (None when the newest is fine); a RunError when none is usable."""
        self.require_resume_point()
        problems: list[tuple[Path, str]] = []
        for name in (self.RESUME, self.PREVIOUS):
            where = self.checkpoint_dir(name)
            if not where.is_dir():
                if name == self.RESUME:
                    problems.append((where, "missing (the run was stopped while it was swapped in)"))
                continue
            found = _resume_point_problem(where)
            if isinstance(found, tuple):
                problems.append(found)
                continue
            self._resume_from = where
            if not problems:
                return None
            bad, what = problems[0]
            return (f"{bad}: {clip(what, 160)}; resuming from the resume point before it "
                    f"({where}, at step {found:,})")
        if len(problems) == 1:
            raise _damaged(*problems[0])
        raise RunError(f"{self.path}: no usable resume point: "
                       + "; ".join(f"{bad}: {clip(what, 100)}" for bad, what in problems)
                       + "; train it again (or restore checkpoints/ from a backup)")

    def resume_point_step(self) -> int:
        """The step of the resume point :meth:`check_resume_point` chose."""
        if self._resume_from is None:
            self.check_resume_point()
        assert self._resume_from is not None
        return int(read_json(self._resume_from / "state.json")["step"])

    def load_resume_point(self) -> tuple[dict[str, Any], dict[str, np.ndarray], dict[str, Any]]:
        if self._resume_from is None:
            self.check_resume_point()
        assert self._resume_from is not None
        if self._resume_from.name == self.PREVIOUS:
            self._set_aside_the_damaged_newest()
        where = self.checkpoint_dir(self.RESUME)
        tensors = load_tensors(where / "state.pt")
        try:
            with np.load(where / "arrays.npz", allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as err:  # BadZipFile, ValueError (pickled objects), EOFError, zlib.error
            raise _damaged(where / "arrays.npz", f"{type(err).__name__}: {err}") from None
        state = read_json(where / "state.json")
        if not isinstance(state, dict) or not isinstance(state.get("step"), int):
            raise _damaged(where / "state.json", "no integer 'step'")
        return tensors, arrays, state

    def _set_aside_the_damaged_newest(self) -> None:
        """The usable previous resume point becomes the newest (the damaged one is kept as
        ``resume-damaged/`` to look at), so that the next resume point keeps it as previous."""
        newest, previous = self.checkpoint_dir(self.RESUME), self.checkpoint_dir(self.PREVIOUS)
        damaged = self.checkpoint_dir(self.DAMAGED)
        try:
            if newest.exists():
                if damaged.exists():
                    shutil.rmtree(damaged)
                os.replace(newest, damaged)
            os.replace(previous, newest)
        except OSError as err:
            raise write_error(newest, err) from None
        self._resume_from = newest

    def rewind(self, step: int, unit: str) -> None:
        """Forget what was recorded after ``step``: metrics and eval rows, TensorBoard events,
        and best/last checkpoints newer than the resume point (restored from its copies); and
        the temporary files a killed write left."""
        for leftover in [*self.path.glob(".tmp-*"), *(self.path / CHECKPOINTS).glob(".tmp-*")]:
            if leftover.is_dir():
                shutil.rmtree(leftover, ignore_errors=True)
            else:
                leftover.unlink(missing_ok=True)
        rows = [r for r in self.metrics() if r.get(unit, 0) <= step]
        atomic_write_text(self.path / METRICS, "".join(json.dumps(r) + "\n" for r in rows))
        eval_path = self.path / EVAL
        if eval_path.exists():
            lines = eval_path.read_text().splitlines(keepends=True)
            kept = lines[:1] + [ln for ln in lines[1:] if float(ln.split(",", 1)[0]) <= step]
            atomic_write_text(eval_path, "".join(kept))
        saved = self.checkpoint_dir(self.RESUME)
        for name in ("best", "last"):
            if (saved / name).is_dir():
                atomic_dir(self.checkpoint_dir(name), partial(shutil.copytree, saved / name))
            elif self.checkpoint_dir(name).is_dir():
                shutil.rmtree(self.checkpoint_dir(name))
        self._purge_step = step + 1


def _resume_point_problem(where: Path) -> int | tuple[Path, str]:
    """A resume point's step when every file of it reads and is what a resume point holds,
    else (the file, what is wrong)."""
    import zipfile

    try:
        state = json.loads((where / "state.json").read_bytes().decode("utf-8"))
    except FileNotFoundError:
        return where / "state.json", "missing: not a resume point"
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        return where / "state.json", f"not JSON: {err}"
    if not isinstance(state, dict) or not isinstance(state.get("step"), int):
        return where / "state.json", "no integer 'step'"
    tensors: dict[Path, Any] = {}
    for path in [where / "state.pt", *sorted(where.glob("best/*.pt")), *sorted(where.glob("last/*.pt"))]:
        try:
            tensors[path] = load_tensors(path)
        except RunError as err:
            return path, str(err).split(": ", 1)[-1].split("; restore it from", 1)[0]
    for path in [*where.glob("best/*.json"), *where.glob("last/*.json")]:
        try:
            json.loads(path.read_bytes().decode("utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            return path, f"not JSON: {err}"
    try:
        with zipfile.ZipFile(where / "arrays.npz") as z:
            bad = z.testzip()
    except (OSError, zipfile.BadZipFile, EOFError) as err:
        return where / "arrays.npz", f"{type(err).__name__}: {err}"
    if bad is not None:
        return where / "arrays.npz", f"entry {bad} fails its checksum"
    if "recorder" not in state:
        return where / "state.json", "not a resume point's state (no 'recorder')"
    if not (isinstance(tensors[where / "state.pt"], dict) and "rng" in tensors[where / "state.pt"]):
        return where / "state.pt", "not a resume point's tensors (no 'rng')"
    return int(state["step"])
