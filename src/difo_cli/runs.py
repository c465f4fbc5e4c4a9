"""Run directories: the contract between training, evaluation and plotting.

``runs/<recipe>/<task>__<method>__s<seed>__<YYYYmmdd-HHMMSS>/`` holds ``recipe.yaml``
(resolved, single seed), ``meta.json``, ``metrics.jsonl``, ``eval.csv``, ``log.txt`` and
``checkpoints/{last,best}/``. Every file is written atomically or appended line by line.
"""

from __future__ import annotations

import csv
import io
import json
import os
import random
import shutil
import socket
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch

from difo_cli import __version__, recipes
from difo_cli.errors import RunError
from difo_cli.files import atomic_dir, atomic_write_bytes
from difo_cli.recipes import Recipe
from difo_cli.rundata import EVAL_COLUMNS, PROGRESS_COLUMNS, RunFiles, find_runs, read_json
from difo_cli.rundata import damaged as _damaged
from difo_cli.versions import git_revision, package_versions


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_torch_save(obj: Any, path: Path) -> None:
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())


def load_tensors(path: Path, map_location: str = "cpu") -> Any:
    """``torch.load(weights_only=True)``: tensors and plain containers only, never a pickled
    object; a file that is anything else (damaged, truncated, a pickle with a payload) is a
    RunError naming it."""
    import warnings

    try:
        with warnings.catch_warnings():  # torch warns about the pickle protocol of foreign files
            warnings.simplefilter("ignore")
            return torch.load(path, map_location=map_location, weights_only=True)
    except OSError as err:
        raise RunError(f"{path}: cannot read it ({err.strerror})") from None
    except Exception as err:  # torch raises UnpicklingError, RuntimeError, EOFError, ... here
        raise _damaged(path, f"not a plain tensor checkpoint: {type(err).__name__}: "
                             f"{str(err).splitlines()[0] if str(err) else ''}") from None


def resolve_device(device: str) -> str:
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise RunError("recipe key 'device' is 'cuda' but no CUDA device is visible; use 'auto'")
    return device


def seed_everything(seed: int) -> None:
    """The one seeding call of a run: Python, NumPy and torch global RNGs."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


class RunDir(RunFiles):
    """One training run of one seed: its plain files (:class:`RunFiles`), the validated
    recipe, and everything that writes to it."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self._events: Any = None  # the TensorBoard writer, opened by the first metric
        self._purge_step: int | None = None  # on resume: drop events logged after the resume point

    def _tensorboard(self, step: int, scalars: dict[str, Any]) -> None:
        """The same numbers as TensorBoard events under ``tb/`` (``tensorboard --logdir runs``)."""
        if self._events is None:
            from torch.utils.tensorboard import SummaryWriter

            self._events = SummaryWriter(str(self.path / "tb"), flush_secs=10, purge_step=self._purge_step)
        for key, value in scalars.items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                self._events.add_scalar(key, value, step)

    @classmethod
    def create(cls, root: Path, recipe: Recipe, seed: int, command: str, device: str) -> RunDir:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = root / recipe.name / f"{recipe.task}__{recipe.method.name}__s{seed}__{stamp}"
        if path.exists():
            raise RunError(f"{path} already exists; wait a second or remove it")
        path.mkdir(parents=True)
        run = cls(path)
        single = recipe.model_copy(update={"seeds": [seed]})
        atomic_write_text(path / "recipe.yaml", recipes.dump(single))
        run.write_meta({
            "difo_version": __version__, "git_revision": git_revision(), "command": command,
            "seed": seed, "device": device, "versions": package_versions(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "finished": None, "status": "running",
            "host": socket.gethostname(), "pid": os.getpid(),
        })
        return run

    @classmethod
    def open(cls, path: Path) -> RunDir:
        if not (path / "recipe.yaml").is_file() or not (path / "meta.json").is_file():
            raise RunError(f"{path} is not a run directory (no recipe.yaml/meta.json); "
                           "pass a directory made by `difo train`, e.g. runs/<recipe>/<run>")
        return cls(path)

    @staticmethod
    def find(path: Path) -> list[RunDir]:
        """``path`` itself if it is a run, else every run below it (e.g. all seeds)."""
        return [RunDir(run.path) for run in find_runs(path)]

    def recipe(self) -> Recipe:
        return recipes.load(self.path / "recipe.yaml")

    def seed(self) -> int:
        seed = self.meta().get("seed")
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise _damaged(self.path / "meta.json", "no integer 'seed'")
        return seed

    def write_meta(self, meta: dict[str, Any]) -> None:
        atomic_write_text(self.path / "meta.json", json.dumps(meta, indent=2) + "\n")

    def update_meta(self, **changes: Any) -> None:
        self.write_meta({**self.meta(), **changes})

    def finish(self, status: str) -> None:
        if self._events is not None:
            self._events.close()
            self._events = None
        self.update_meta(status=status, finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))

    def append_metrics(self, row: dict[str, Any]) -> None:
        with open(self.path / "metrics.jsonl", "a") as f:
            f.write(json.dumps(row) + "\n")
        step = next(row[k] for k in PROGRESS_COLUMNS if k in row)
        self._tensorboard(int(step), {k: v for k, v in row.items() if k not in PROGRESS_COLUMNS})

    def append_eval(self, row: dict[str, Any]) -> None:
        path = self.path / "eval.csv"
        new = not path.exists()
        with open(path, "a", newline="") as f:
            columns = [k for k in PROGRESS_COLUMNS if k in row][:1] + list(EVAL_COLUMNS)
            writer = csv.DictWriter(f, fieldnames=columns)
            if new:
                writer.writeheader()
            writer.writerow({k: row[k] for k in columns})
        self._tensorboard(int(row[columns[0]]), {f"eval/{k}": row[k] for k in EVAL_COLUMNS})

    def log(self, message: str) -> None:
        with open(self.path / "log.txt", "a") as f:
            f.write(f"{time.strftime('%H:%M:%S')} {message}\n")

    def checkpoint_dir(self, name: str) -> Path:
        return self.path / "checkpoints" / name

    def save_checkpoint(self, name: str, state_dicts: dict[str, dict[str, Any]],
                        trainer_state: dict[str, Any]) -> None:
        """``checkpoints/<name>/<key>.pt`` for each state dict, and ``trainer_state.json``."""
        where = self.checkpoint_dir(name)
        for key, state_dict in state_dicts.items():
            atomic_torch_save(state_dict, where / f"{key}.pt")
        atomic_write_text(where / "trainer_state.json", json.dumps(trainer_state, indent=2) + "\n")

    def checkpoint_file(self, name: str, filename: str) -> Path:
        """An existing file of checkpoint ``name`` (best, last, at-<NN>pct), or a RunError saying
        why not and which there are."""
        path = self.checkpoint_dir(name) / filename
        if not path.is_file():
            found = sorted(p.parent.name for p in (self.path / "checkpoints").glob(f"*/{filename}")
                           if p.parent.name != self.RESUME)
            have = (f"it has: {', '.join(found)}" if found
                    else "the run may have stopped before its first evaluation")
            raise RunError(f"{self.path}: no checkpoint '{name}' ({path} missing); {have}")
        return path

    # ----------------------------------------------------------------- resume points

    RESUME = "resume"

    def save_resume_point(self, step: int, tensors: dict[str, Any], arrays: dict[str, np.ndarray],
                          state: dict[str, Any]) -> None:
        """``checkpoints/resume/``: everything a killed run needs to continue from ``step``,
        with copies of the best/last checkpoints as they were then, swapped in as one directory
        so a kill mid-write leaves the previous resume point whole."""

        def write(tmp: Path) -> None:
            tmp.mkdir(parents=True)
            buf = io.BytesIO()
            torch.save(tensors, buf)
            (tmp / "state.pt").write_bytes(buf.getvalue())
            with open(tmp / "arrays.npz", "wb") as f:
                np.savez(f, allow_pickle=False, **arrays)
            for name in ("best", "last"):
                if self.checkpoint_dir(name).is_dir():
                    shutil.copytree(self.checkpoint_dir(name), tmp / name)
            (tmp / "state.json").write_text(json.dumps({"step": step, **state}, indent=1) + "\n")

        atomic_dir(self.checkpoint_dir(self.RESUME), write)

    def has_resume_point(self) -> bool:
        return (self.checkpoint_dir(self.RESUME) / "state.json").is_file()

    def require_resume_point(self) -> None:
        if not self.has_resume_point():
            raise RunError(f"{self.path}: no resume point (checkpoints/resume/); the run stopped "
                           "before its first one (recipe key checkpoint.every); train it again")

    def check_resume_point(self) -> None:
        """Every file of the resume point readable (tensors loaded with ``weights_only``, the
        arrays' zip checked entry by entry), before a resume writes anything."""
        import zipfile

        self.require_resume_point()
        where = self.checkpoint_dir(self.RESUME)
        state = read_json(where / "state.json")
        if not isinstance(state, dict) or not isinstance(state.get("step"), int):
            raise _damaged(where / "state.json", "no integer 'step'")
        load_tensors(where / "state.pt")
        try:
            with zipfile.ZipFile(where / "arrays.npz") as z:
                bad = z.testzip()
        except (OSError, zipfile.BadZipFile, EOFError) as err:
            raise _damaged(where / "arrays.npz", f"{type(err).__name__}: {err}") from None
        if bad is not None:
            raise _damaged(where / "arrays.npz", f"entry {bad} fails its checksum")

    def load_resume_point(self) -> tuple[dict[str, Any], dict[str, np.ndarray], dict[str, Any]]:
        self.require_resume_point()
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

    def rewind(self, step: int, unit: str) -> None:
        """Forget what was recorded after ``step``: metrics and eval rows, TensorBoard events,
        and best/last checkpoints newer than the resume point (restored from its copies)."""
        rows = [r for r in self.metrics() if r.get(unit, 0) <= step]
        atomic_write_text(self.path / "metrics.jsonl", "".join(json.dumps(r) + "\n" for r in rows))
        eval_path = self.path / "eval.csv"
        if eval_path.exists():
            lines = eval_path.read_text().splitlines(keepends=True)
            kept = [lines[0]] + [ln for ln in lines[1:] if float(ln.split(",", 1)[0]) <= step]
            atomic_write_text(eval_path, "".join(kept))
        saved = self.checkpoint_dir(self.RESUME)
        for name in ("best", "last"):
            if (saved / name).is_dir():
                atomic_dir(self.checkpoint_dir(name), partial(shutil.copytree, saved / name))
            elif self.checkpoint_dir(name).is_dir():
                shutil.rmtree(self.checkpoint_dir(name))
        self._purge_step = step + 1
