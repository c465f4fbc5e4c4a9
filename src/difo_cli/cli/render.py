"""What the commands print: the consoles, tables whose identifiers never truncate, JSON for
scripts, and the result tables of training and evaluation."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from difo_cli.analysis.text import mean_std, metric_text

if TYPE_CHECKING:
    from difo_cli.data import DemoSet
    from difo_cli.envs.collect import CollectResult
    from difo_cli.rl.evaluation import EvalResult
    from difo_cli.runfiles.rundir import RunDir

console = Console()
err_console = Console(stderr=True)


def table(*columns: str, wrap: Sequence[str] = (), title: str | None = None) -> Table:
    """A table whose columns never truncate: identifiers and paths stay whole (``no_wrap``),
    the columns named in ``wrap`` (descriptions, commands) wrap, folding long words."""
    from rich.table import Column

    return _PlainTable(*[Column(c, no_wrap=c not in wrap, overflow="fold") for c in columns], title=title)


class _PlainTable(Table):
    """Cells are plain text: a path or command with ``[...]`` in it is printed as it is, not
    read as rich markup."""

    def add_row(self, *renderables: object, **kwargs: object) -> None:  # type: ignore[override]
        super().add_row(*[escape(r) if isinstance(r, str) else r for r in renderables],  # type: ignore[arg-type]
                        **kwargs)  # type: ignore[arg-type]


def print_table(table: Table) -> None:
    """Print ``table`` at least as wide as its whole identifiers need: in a pipe or a narrow
    terminal the lines get longer instead of cut (a terminal soft-wraps them)."""
    from rich.cells import cell_len
    from rich.measure import Measurement

    for column in table.columns:
        if column.no_wrap:
            cells = [cell_len(c) for c in column.cells if isinstance(c, str)] + [cell_len(str(column.header))]
            column.min_width = max(cells)
    need = Measurement.get(console, console.options.update_width(100_000), table).minimum
    saved = console._width  # the terminal's (or None: detect it); widened for this table only
    console.width = max(console.width, need)
    try:
        console.print(table, crop=False)
    finally:
        console._width = saved


def print_json(rows: list[dict[str, object]]) -> None:
    import json

    console.print_json(json.dumps(rows)) if console.is_terminal else print(json.dumps(rows, indent=1))


def print_rows(columns: Sequence[str], rows: Sequence[Sequence[str]], as_json: bool = False,
               wrap: Sequence[str] = ()) -> None:
    """A listing as a table, or as JSON objects keyed by the column names."""
    if as_json:
        print_json([dict(zip(columns, r, strict=True)) for r in rows])
        return
    listing = table(*columns, wrap=wrap)
    for r in rows:
        listing.add_row(*r)
    print_table(listing)


def print_problem(label: str, message: str, colour: str = "red") -> None:
    """One line on stderr: ``label:`` in colour, then ``message`` as plain text."""
    err_console.print(f"[bold {colour}]{escape(label)}:[/] {escape(message)}", soft_wrap=True,
                      highlight=False)


def print_results(results: Sequence[tuple[object, RunDir, EvalResult]], title: str) -> None:
    """Return and success per seed (and their mean ± std over seeds), with each run's path;
    ``results`` holds (seed, run directory, evaluation) triples."""
    listing = table("seed", "return", "success", "episodes", "run", title=title)
    for s, run, r in results:
        listing.add_row(str(s), f"{r.return_mean:.3f} ± {r.return_std:.3f}",
                        "–" if math.isnan(r.success_rate) else metric_text(r.success_rate, True),
                        str(r.n_episodes), str(run.path))
    if len(results) > 1:
        listing.add_section()
        listing.add_row("mean ± std", mean_std([r.return_mean for *_, r in results], False),
                        mean_std([r.success_rate for *_, r in results], True), "", f"{len(results)} seeds")
    print_table(listing)


def print_existing_demos(demos: DemoSet, path: Path, task: str) -> None:
    """What a task's shipped (or earlier) demo set holds, and how it was made: ``difo collect``
    finds it there instead of collecting again."""
    meta = demos.metadata
    console.print(f"{path} is there already, checked whole: {len(demos.trajectories)} demos "
                  f"({demos.n_transitions:,} transitions) of {meta.get('task', task)} "
                  f"({meta.get('env_id', '?')}), {'with' if demos.has_actions else 'without'} actions",
                  highlight=False, markup=False, soft_wrap=True)
    episodes = f"over {meta.get('n_attempted', '?')} episodes"
    if meta.get("measured_success") is not None:
        measured = f"expert success {meta['measured_success']:.1%} {episodes}"
    elif meta.get("measured_return") is not None:
        measured = (f"expert return {meta['measured_return']:.1f} ± "
                    f"{meta.get('measured_return_std', 0):.1f} {episodes}")
    else:
        measured = "no measured expert level recorded"
    console.print(f"made by `{meta.get('command', '?')}` (seed {meta.get('seed', '?')}) on "
                  f"{meta.get('created', '?')}: {measured}", highlight=False, markup=False, soft_wrap=True)
    console.print(f"to collect again: difo collect {task} --force (replaces it), or --datasets DIR for "
                  "another copy", highlight=False, markup=False, soft_wrap=True)


def print_collected(result: CollectResult, path: Path) -> None:
    """What ``difo collect`` kept, and the expert's measured success or return."""
    meta = result.demos.metadata
    rate = meta.get("measured_success")
    console.print(f"kept {len(result.demos.trajectories)} demos "
                  f"({result.demos.n_transitions} transitions) → {path}")
    if rate is not None:
        console.print(f"expert success {rate:.1%} over {result.n_attempted} episodes; "
                      f"dropped {result.n_attempted - len(result.demos.trajectories)} "
                      f"({result.n_attempted - result.n_successful} failed)")
    elif "measured_return" in meta:
        kept = (f"; {result.n_successful} reached the kept minimum {meta['min_return']:g}"
                if "min_return" in meta else "")
        console.print(f"expert return {meta['measured_return']:.1f} ± {meta['measured_return_std']:.1f} "
                      f"over {result.n_attempted} episodes{kept}")
