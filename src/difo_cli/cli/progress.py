"""Progress while something trains: a rich bar per run, the live table of parallel jobs, and
one line per evaluation (or per 100k expert steps) when the output is not a terminal."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from rich.progress import BarColumn, TaskID, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.progress import Progress as ProgressBar
from rich.table import Table

from difo_cli.analysis.text import success_or_return
from difo_cli.cli.render import console, table

if TYPE_CHECKING:
    from difo_cli.engine.recording import Progress
    from difo_cli.envs.experts.trained import TrainingProgress


def duration(seconds: float | None) -> str:
    """``3 h 05 min``, ``12 min``; ``?`` when unknown."""
    if seconds is None:
        return "?"
    minutes = round(seconds / 60)
    return f"{minutes // 60} h {minutes % 60:02d} min" if minutes >= 60 else f"{minutes} min"


def expert_training_printer() -> Callable[[TrainingProgress], None]:
    """One line per 100k steps of an RL expert's training (it runs for tens of minutes)."""
    shown = [-1]

    def show(p: TrainingProgress) -> None:
        if p.steps // 100_000 > shown[0]:
            shown[0] = p.steps // 100_000
            console.print(f"expert training {p.steps:>10,}/{p.total_steps:,} steps  "
                          f"{p.steps_per_s:5.0f} steps/s  episode return {p.episode_return:8.1f}",
                          highlight=False)

    return show


def _progress_printer(bar: ProgressBar, task_id: TaskID) -> Callable[[Progress], None]:
    """Render the trainer's progress reports on a rich bar; when the output is not a terminal
    (a log file), print one line per evaluation instead."""
    last_logged = [-1]  # the step of the evaluation last printed

    def update(p: Progress) -> None:
        info = f"{p.steps_per_s:6.0f} {p.unit.split()[-1]}/s"
        if not (math.isnan(p.train_success_rate) and math.isnan(p.train_return_mean)):
            info += "  train " + success_or_return(p.train_success_rate, p.train_return_mean, padded=True)
        if p.last_eval is not None:
            info += "  eval " + success_or_return(p.last_eval.success_rate, p.last_eval.return_mean,
                                                  padded=True)
        bar.update(task_id, completed=p.steps, info=info)
        if not console.is_terminal and p.last_eval is not None and p.eval_steps != last_logged[0]:
            last_logged[0] = p.eval_steps
            console.print(f"{p.steps:>10,} {p.unit}  {info.strip()}", highlight=False)

    return update


@contextmanager
def training_bar(label: str, total: int) -> Iterator[Callable[[Progress], None]]:
    """One run's progress bar; yields the progress callback that drives it."""
    columns = [TextColumn(label), BarColumn(), TextColumn("{task.completed:>9,.0f}/{task.total:,.0f}"),
               TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[info]}")]
    with ProgressBar(*columns, console=console, transient=False) as bar:
        yield _progress_printer(bar, bar.add_task("train", total=total, info=""))


class SeedBoard:
    """The live table of parallel jobs: state, progress, speed, last evaluation, run dir."""

    def __init__(self, labels: list[str]) -> None:
        self.labels = labels
        self.rows = [{"state": "queued", "steps": "", "speed": "", "left": "", "eval": "", "run": ""}
                     for _ in labels]
        self.eval_steps: dict[int, int] = {}  # per job, the step of its evaluation last logged

    def update(self, index: int, report: object) -> str | None:
        """Record a report; returns a log line when an evaluation is new (for non-terminals)."""
        from difo_cli.engine.recording import Progress

        row = self.rows[index]
        if isinstance(report, Path):
            row.update(state="running", run=str(report))
            return None
        if not isinstance(report, Progress):
            return None
        left = (report.total_steps - report.steps) / report.steps_per_s if report.steps_per_s > 0 else None
        row.update(state="running", steps=f"{report.steps:,}/{report.total_steps:,}",
                   speed=f"{report.steps_per_s:.0f} {report.unit.split()[-1]}/s",
                   left="" if left is None else duration(left))
        e = report.last_eval
        if e is None:
            return None
        row["eval"] = success_or_return(e.success_rate, e.return_mean)
        if self.eval_steps.get(index) == report.eval_steps:
            return None
        self.eval_steps[index] = report.eval_steps
        return (f"{self.labels[index]} {report.steps:>10,} {report.unit}  eval {row['eval']}  "
                f"left {row['left']}")

    def table(self) -> Table:
        board = table("job", "state", "progress", "speed", "time left", "last eval", "run")
        for label, row in zip(self.labels, self.rows, strict=True):
            board.add_row(label, *(row[k] for k in ("state", "steps", "speed", "left", "eval", "run")))
        return board
