"""The ``difo`` command line: thin commands over the library. Only this module prints."""

from __future__ import annotations

import math
import os
import shlex
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import numpy as np
import typer
import typer.core
from rich.console import Console
from rich.live import Live
from rich.markup import escape
from rich.progress import BarColumn, TaskID, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.progress import Progress as ProgressBar
from rich.table import Table

from difo_cli.errors import DifoError, clip, shorten

# MuJoCo tasks render headless (videos, pixel tasks) unless the user chose another backend.
os.environ.setdefault("MUJOCO_GL", "egl")

if TYPE_CHECKING:
    from difo_cli import launch
    from difo_cli.envs.experts.trained import TrainingProgress
    from difo_cli.launch import SeedOutcome
    from difo_cli.methods.recording import Progress
    from difo_cli.recipes import Recipe
    from difo_cli.rl.evaluation import EvalResult
    from difo_cli.runs import RunDir

def _click_exceptions() -> Any:
    """The click exception classes Typer raises: its vendored copy (Typer ≥ 0.20) or click."""
    import importlib

    try:
        return importlib.import_module("typer._click.exceptions")
    except ImportError:
        return importlib.import_module("click.exceptions")


class _OneLineUsageErrors(typer.core.TyperGroup):
    """Typer's group, except that a usage error (an unknown option, a value of the wrong type)
    is one line like every other refusal, instead of a usage block and a boxed panel."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        import sys

        if not kwargs.get("standalone_mode", True) or len(args) > 3:
            return super().main(*args, **kwargs)
        exc = _click_exceptions()
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except exc.NoArgsIsHelpError as e:
            e.show()
            sys.exit(e.exit_code)
        except exc.UsageError as e:
            where = f"; see `{e.ctx.command_path} --help`" if e.ctx is not None else ""
            err_console.print(f"[bold red]error:[/] {escape(e.format_message().rstrip('.'))}{where}",
                              soft_wrap=True, highlight=False)
            sys.exit(e.exit_code)
        except exc.ClickException as e:
            e.show()
            sys.exit(e.exit_code)
        except typer.Abort:
            err_console.print("Aborted!", highlight=False)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


app = typer.Typer(help="Imitation learning from observation: collect demos, train DIFO, evaluate.",
                  no_args_is_help=True, add_completion=False, cls=_OneLineUsageErrors)
console = Console()
err_console = Console(stderr=True)

DatasetsOpt = Annotated[Path, typer.Option("--datasets", envvar="DIFO_DATASETS",
                                           help="Root of the demo datasets (Minari root).")]
RunsOpt = Annotated[Path, typer.Option("--runs", envvar="DIFO_RUNS", help="Root of run directories.")]
LauncherOpt = Annotated[str, typer.Option(
    help="local (a process per run on this machine) or ray (Ray tasks on a cluster).")]
AddressOpt = Annotated[str | None, typer.Option(
    help="Ray cluster address for --launcher ray (default: RAY_ADDRESS or a local Ray).")]


MAX_SEED = 2**31 - 1  # NumPy's global seed must be below 2**32; room for per-env offsets


def crash_log_dir() -> Path:
    """Where an unexpected error's traceback goes (``DIFO_LOG_DIR``, default the temp folder),
    never the runs or datasets roots."""
    import tempfile

    return Path(os.environ.get("DIFO_LOG_DIR") or Path(tempfile.gettempdir()) / "difo-logs")


def _write_crash_log(err: BaseException) -> Path | None:
    import sys
    import time
    import traceback

    from difo_cli import __version__

    folder = crash_log_dir()
    path = folder / f"crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path.write_text(f"difo {__version__}\ncommand: {shlex.join(sys.argv)}\ncwd: {os.getcwd()}\n\n"
                        + "".join(traceback.format_exception(err)))
    except OSError:
        return None
    return path


@contextmanager
def _user_errors() -> Iterator[None]:
    """Render a DifoError (bad input) as one line and exit 2. Anything else is a bug: one line
    that says so, with the traceback in a log file whose path it prints, and exit 1."""
    exc = _click_exceptions()
    try:
        yield
    except DifoError as err:
        err_console.print(f"[bold red]error:[/] {escape(str(err))}", soft_wrap=True, highlight=False)
        raise typer.Exit(2) from None
    except (typer.Exit, typer.Abort, exc.ClickException):
        raise
    except Exception as err:
        log = _write_crash_log(err)
        where = f"traceback in {log}" if log else "the traceback could not be written"
        err_console.print("[bold red]internal error (a bug in difo, not your input):[/] "
                          + escape(f"{type(err).__name__}: "
                                   f"{clip(str(err).splitlines()[0] if str(err) else '', 200)}"
                                   f"; {where}; please report it with that file"),
                          soft_wrap=True, highlight=False)
        raise typer.Exit(1) from None


def _check_range(option: str, value: int | None, low: int, high: int | None = None,
                 what: str = "") -> None:
    """A numeric option inside [low, high], or a DifoError naming it and the range."""
    if value is None or (value >= low and (high is None or value <= high)):
        return
    allowed = f"at least {low}" if high is None else f"{low} to {high:,}"
    raise DifoError(f"{option} {value}: give {allowed}" + (f" ({what})" if what else ""))


def _check_seed(option: str, value: int | None) -> None:
    _check_range(option, value, 0, MAX_SEED, "seeds are non-negative integers")


def _check_checkpoint(checkpoint: str, at_fractions: bool = False) -> None:
    import re

    if checkpoint in ("last", "best") or (at_fractions and re.fullmatch(r"at-[0-9]{2}pct", checkpoint)):
        return
    choices = "last, best or at-<NN>pct (e.g. at-20pct)" if at_fractions else "'last' or 'best'"
    raise DifoError(f"--checkpoint {shorten(checkpoint)}: choose {choices}")


def _check_task(task: str) -> None:
    if len(task) > 100:
        raise DifoError(f"TASK {shorten(task)}: not a task name; run `difo tasks` for the list")


def _check_out(option: str, path: Path) -> None:
    """An output path whose folder can be made: no file where a folder has to be."""
    if path.is_dir():
        raise DifoError(f"{option} {path}: is a folder; give a file name (or stem) inside it")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise DifoError(f"{option} {path}: {parent} is a file, not a folder; choose another path")
            break


def _check_root(option: str, path: Path) -> None:
    """``--runs``/``--datasets`` must be a folder (or not exist yet), not a file."""
    if path.exists() and not path.is_dir():
        raise DifoError(f"{option} {path}: is a file, not a folder; point it at a folder")


def _given(ctx: typer.Context, name: str) -> bool:
    """Whether the user gave the option ``name`` (not its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name in ("COMMANDLINE", "ENVIRONMENT")


def _command(ctx: typer.Context) -> str:
    """The command as the user gave it (rebuilt from the parsed parameters, so it is the same
    under a test runner), recorded in datasets and runs."""
    words = ["difo", ctx.info_name or ""]
    for param in ctx.command.params:
        value = ctx.params.get(param.name or "")
        source = ctx.get_parameter_source(param.name or "")
        if source is None or source.name != "COMMANDLINE":
            continue
        if param.param_type_name == "argument":
            words.append(str(value))
        elif isinstance(value, bool):
            words.append(param.opts[0] if value else (param.secondary_opts or [param.opts[0]])[0])
        else:
            for v in value if isinstance(value, list | tuple) else [value]:
                words += [param.opts[0], str(v)]
    return shlex.join(words)


def _table(*columns: str, wrap: Sequence[str] = (), title: str | None = None) -> Table:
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


def _print_table(table: Table) -> None:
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


def _print_json(rows: list[dict[str, object]]) -> None:
    import json

    console.print_json(json.dumps(rows)) if console.is_terminal else print(json.dumps(rows, indent=1))


JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON (one object per row) for scripts.")]


@app.command()
def tasks(as_json: JsonOpt = False) -> None:
    """List the tasks, their envs, horizons and paper demo counts."""
    with _user_errors():
        from difo_cli.envs.registry import TASKS

        columns = ("task", "env id", "state", "horizon", "metric", "demos", "description")
        rows = [(t.name, t.env_id, t.obs_label, str(t.horizon), t.metric, str(t.n_demos), t.description)
                for t in TASKS.values()]
        if as_json:
            _print_json([dict(zip(columns, r, strict=True)) for r in rows])
            return
        table = _table(*columns, wrap=("description",))
        for r in rows:
            table.add_row(*r)
        _print_table(table)


@app.command()
def methods(as_json: JsonOpt = False) -> None:
    """List the methods a recipe's ``method.name`` can choose."""
    with _user_errors():
        from difo_cli.methods.registry import METHODS

        if as_json:
            _print_json([{"method": m.name, "reads expert actions": m.uses_expert_actions,
                          "description": m.description} for m in METHODS.values()])
            return
        table = _table("method", "reads expert actions", "description", wrap=("description",))
        for m in METHODS.values():
            table.add_row(m.name, "yes (privileged)" if m.uses_expert_actions else "no", m.description)
        _print_table(table)


@app.command()
def collect(
    ctx: typer.Context,
    task: Annotated[str, typer.Argument(help="Task name (see `difo tasks`).")],
    episodes: Annotated[int | None, typer.Option(help="Demos to keep (default: the paper's).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the expert and its envs.")] = 0,
    force: Annotated[bool, typer.Option(help="Overwrite an existing dataset.")] = False,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Run the task's expert and save its successful episodes as a demo dataset."""
    with _user_errors():
        from difo_cli.workflows.collection import collect_demos

        _check_task(task)
        _check_range("--episodes", episodes, 1, what="the number of demos to keep")
        _check_seed("--seed", seed)
        _check_root("--datasets", datasets)

        result, path = collect_demos(task, episodes, seed, force, datasets, _command(ctx),
                                     _expert_training_printer())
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


def _expert_training_printer() -> Callable[[TrainingProgress], None]:
    """One line per 100k steps of an RL expert's training (it runs for tens of minutes)."""
    shown = [-1]

    def show(p: TrainingProgress) -> None:
        if p.steps // 100_000 > shown[0]:
            shown[0] = p.steps // 100_000
            console.print(f"expert training {p.steps:>10,}/{p.total_steps:,} steps  "
                          f"{p.steps_per_s:5.0f} steps/s  episode return {p.episode_return:8.1f}",
                          highlight=False)

    return show


@app.command(name="train-expert")
def train_expert(
    task: Annotated[str, typer.Argument(help="A task whose expert is an RL policy (walker, antmaze).")],
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Train the task's RL expert policy, resuming from its last checkpoint; `difo collect`
    runs this itself when the policy is missing."""
    with _user_errors():
        from difo_cli.workflows.collection import train_task_expert

        _check_task(task)
        _check_root("--datasets", datasets)
        folder = train_task_expert(task, datasets, _expert_training_printer())
        console.print(f"expert policy → {folder}")


def _progress_printer(bar: ProgressBar, task_id: TaskID) -> Callable[[Progress], None]:
    """Render the trainer's progress reports on a rich bar; when the output is not a terminal
    (a log file), print one line per evaluation instead."""
    last_logged: list[object] = [None]

    def update(p: Progress) -> None:
        info = f"{p.steps_per_s:6.0f} {p.unit.split()[-1]}/s"
        if not math.isnan(p.train_success_rate):
            info += f"  train success {p.train_success_rate:5.1%}"
        elif not math.isnan(p.train_return_mean):
            info += f"  train return {p.train_return_mean:8.3f}"
        if p.last_eval is not None:
            e = p.last_eval
            info += (f"  eval success {e.success_rate:5.1%}" if not math.isnan(e.success_rate)
                     else f"  eval return {e.return_mean:8.3f}")
        bar.update(task_id, completed=p.steps, info=info)
        if not console.is_terminal and p.last_eval is not None and p.last_eval is not last_logged[0]:
            last_logged[0] = p.last_eval
            console.print(f"{p.steps:>10,} {p.unit}  {info.strip()}", highlight=False)

    return update


@app.command()
def train(
    ctx: typer.Context,
    recipe_path: Annotated[Path | None, typer.Argument(metavar="RECIPE", help="Recipe YAML file.")] = None,
    resume: Annotated[Path | None, typer.Option(
        help="Continue this stopped run from its last resume point instead (no RECIPE).")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run N seeds: START..START+N-1.")] = None,
    start_seed: Annotated[int, typer.Option(help="First seed for --seeds.")] = 0,
    seed: Annotated[int | None, typer.Option(help="Run this one seed.")] = None,
    jobs: Annotated[int | None, typer.Option(
        help="Seeds trained at once, each in its own process (default: one per CPU core).")] = None,
    launcher: LauncherOpt = "local",
    address: AddressOpt = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="Override: key.path=value.")] = None,
    collect_missing: Annotated[bool, typer.Option(
        "--collect", help="Collect the task's demos first if they are missing.")] = False,
    runs: RunsOpt = Path("runs"),
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Train a recipe for one or more seeds; each seed gets its own run directory."""
    with _user_errors():
        from difo_cli import launch, recipes
        from difo_cli.workflows.collection import ensure_demos

        _check_root("--runs", runs)
        _check_root("--datasets", datasets)
        _check_range("--jobs", jobs, 1, what="seeds trained at once")
        _check_launcher(launcher, address)
        if resume is not None:
            if (recipe_path is not None or seeds is not None or seed is not None or set_
                    or _given(ctx, "start_seed") or collect_missing or launcher != "local"):
                raise DifoError("--resume RUN_DIR continues that run as it was recorded, here; give "
                                "no RECIPE, --seed(s), --start-seed, --set, --collect or --launcher with it")
            _resume(resume, datasets, _command(ctx))
            return
        if recipe_path is None:
            raise DifoError("give a RECIPE to train, or --resume RUN_DIR")
        if seeds is not None and seed is not None:
            raise DifoError("give either --seeds N or --seed S, not both")
        if seeds is None and _given(ctx, "start_seed"):
            raise DifoError("--start-seed S goes with --seeds N (seeds S..S+N-1); for one seed "
                            "give --seed S")
        _check_range("--seeds", seeds, 1, what="the number of seeds to run")
        _check_seed("--start-seed", start_seed)
        _check_seed("--seed", seed)
        if seeds is not None and start_seed + seeds - 1 > MAX_SEED:
            raise DifoError(f"--start-seed {start_seed} --seeds {seeds}: the last seed would pass "
                            f"{MAX_SEED:,}; start lower")
        recipe = recipes.load(recipe_path, set_ or [])
        seed_list = (list(range(start_seed, start_seed + seeds)) if seeds is not None
                     else [seed] if seed is not None else recipe.seeds)
        if collect_missing:
            ensure_demos(recipe, datasets, _command(ctx))
        _check_before_launch([recipe], datasets)  # before any progress bar, log or run directory
        workers = min(jobs or launch.default_jobs(len(seed_list)), len(seed_list))
        if workers == 1 and launcher == "local":
            _train_in_process(recipe, seed_list, runs, datasets, _command(ctx))
            return
        threads = launch.threads_per_job(workers)
        seed_jobs = [launch.SeedJob(recipe, s, runs.resolve(), datasets.resolve(), _command(ctx), threads)
                     for s in seed_list]
        console.print(f"{len(seed_list)} seeds on {launcher}" + (
            f", {workers} at a time, {threads} torch thread(s) each" if launcher == "local" else "")
            + f"; logs in {runs / recipe.name / 'logs'}")
        _print_outcomes(_run_jobs(seed_jobs, [f"seed {s}" for s in seed_list], workers, launcher, address))


@contextmanager
def _training_bar(label: str, total: int) -> Iterator[Callable[[Progress], None]]:
    """One run's progress bar; yields the progress callback that drives it."""
    columns = [TextColumn(label), BarColumn(), TextColumn("{task.completed:>9,.0f}/{task.total:,.0f}"),
               TimeElapsedColumn(), TimeRemainingColumn(), TextColumn("{task.fields[info]}")]
    with ProgressBar(*columns, console=console, transient=False) as bar:
        yield _progress_printer(bar, bar.add_task("train", total=total, info=""))


def _check_before_launch(recipe_list: Sequence[Recipe], datasets: Path) -> None:
    """What a worker process would refuse (the device, the demos and their fit with the task),
    checked here first, so that bad input fails with one line before any log or run is written."""
    from difo_cli.runs import resolve_device
    from difo_cli.workflows.inputs import load_task_demos

    seen = set()
    for recipe in recipe_list:
        key = (recipe.task, recipe.action_noise, recipe.demos, recipe.method.name, recipe.device)
        if key not in seen:
            seen.add(key)
            resolve_device(recipe.device)
            load_task_demos(recipe, datasets)


def _resume(run_dir: Path, datasets: Path, command: str) -> None:
    from difo_cli.runs import RunDir
    from difo_cli.workflows.training import resume

    run = RunDir.open(run_dir)
    with _training_bar(f"resume seed {run.meta().get('seed')}", run.recipe().budget.total) as show:
        result = resume(run, datasets, command, show)
    _print_results([(run.meta().get("seed", "?"), run, result)], "final evaluation")


def _train_in_process(recipe: Recipe, seed_list: list[int], runs: Path, datasets: Path, command: str) -> None:
    from difo_cli.workflows.training import train as train_one

    results = []
    for s in seed_list:
        with _training_bar(f"seed {s}", recipe.budget.total) as show:
            run, result = train_one(recipe, s, runs, datasets, command, show)
        console.print(f"seed {s}: {run.path}")
        results.append((s, run, result))
    _print_results(results, "final evaluation")


class _SeedBoard:
    """The live table of parallel jobs: state, progress, speed, last evaluation, run dir."""

    def __init__(self, labels: list[str]) -> None:
        self.labels = labels
        self.rows = [{"state": "queued", "steps": "", "speed": "", "eval": "", "run": ""} for _ in labels]
        self.last_eval: dict[int, object] = {}

    def update(self, index: int, report: object) -> str | None:
        """Record a report; returns a log line when an evaluation is new (for non-terminals)."""
        from difo_cli.methods.recording import Progress

        row = self.rows[index]
        if isinstance(report, Path):
            row.update(state="running", run=str(report))
            return None
        if not isinstance(report, Progress):
            return None
        row.update(state="running", steps=f"{report.steps:,}/{report.total_steps:,}",
                   speed=f"{report.steps_per_s:.0f} {report.unit.split()[-1]}/s")
        e = report.last_eval
        if e is None:
            return None
        row["eval"] = (f"success {e.success_rate:.1%}" if not math.isnan(e.success_rate)
                       else f"return {e.return_mean:.3f}")
        if self.last_eval.get(index) == e:
            return None
        self.last_eval[index] = e
        return f"{self.labels[index]} {report.steps:>10,} {report.unit}  eval {row['eval']}"

    def table(self) -> Table:
        table = _table("job", "state", "progress", "speed", "last eval", "run")
        for label, row in zip(self.labels, self.rows, strict=True):
            table.add_row(label, row["state"], row["steps"], row["speed"], row["eval"], row["run"])
        return table


def _check_launcher(launcher: str, address: str | None) -> None:
    if launcher not in ("local", "ray"):
        raise DifoError(f"--launcher {launcher!r}: choose local or ray")
    if address is not None and launcher != "ray":
        raise DifoError("--address is the Ray cluster's; add --launcher ray")
    if launcher == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise DifoError("--launcher ray: Ray is not installed; pip install -e \".[ray]\" "
                            "(or use --launcher local)")


def _run_jobs(jobs: list[launch.SeedJob], labels: list[str], workers: int, launcher: str,
              address: str | None) -> list[SeedOutcome]:
    """Run jobs on the local process pool or Ray, behind one live table (a line per evaluation
    when the output is not a terminal)."""
    from difo_cli import launch

    board = _SeedBoard(labels)
    with Live(board.table(), console=console, auto_refresh=False,
              redirect_stdout=False) if console.is_terminal else nullcontext() as live:

        def on_report(index: int, report: object) -> None:
            line = board.update(index, report)
            if live is not None:
                live.update(board.table(), refresh=True)
            elif line:
                console.print(line, highlight=False)

        if launcher == "ray":
            return launch.run_ray(jobs, address, on_report)
        return launch.run_local(jobs, workers, on_report)


def _print_outcomes(outcomes: Sequence[SeedOutcome], labels: Sequence[str] | None = None) -> None:
    """The final-evaluation table, then one line per failed job with its log; exit 1 if any failed."""
    from difo_cli.runs import RunDir

    names = list(labels) if labels is not None else [str(o.seed) for o in outcomes]
    done = [(name, RunDir(o.run_path), o.result) for name, o in zip(names, outcomes, strict=True)
            if o.error is None and o.run_path is not None and o.result is not None]
    if done:
        _print_results(done, "final evaluation")
    failed = [(name, o) for name, o in zip(names, outcomes, strict=True) if o.error is not None]
    for name, o in failed:
        what = f"seed {name}" if labels is None else name
        err_console.print(f"[bold red]{escape(what)} failed:[/] {escape(f'{o.error} (log: {o.log_path})')}",
                          soft_wrap=True, highlight=False)
    if failed:
        raise typer.Exit(1)


@app.command()
def sweep(
    ctx: typer.Context,
    spec_path: Annotated[Path, typer.Argument(metavar="SPEC", help="Sweep spec YAML (recipes/sweeps/).")],
    jobs: Annotated[int | None, typer.Option(help="Runs at once (default: one per CPU core).")] = None,
    launcher: LauncherOpt = "local",
    address: AddressOpt = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="Override for every run: key.path=value (e.g. a smaller budget).")] = None,
    dry_run: Annotated[bool, typer.Option(help="Print the plan and stop.")] = False,
    runs: RunsOpt = Path("runs"),
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Run a grid of recipes × overrides × seeds; finished runs are skipped and stopped ones
    resume, so running it again after a crash finishes the sweep."""
    with _user_errors():
        from difo_cli import launch
        from difo_cli.sweeps import load_spec, plan

        _check_launcher(launcher, address)
        _check_range("--jobs", jobs, 1, what="runs at once")
        _check_root("--runs", runs)
        _check_root("--datasets", datasets)
        spec = load_spec(spec_path)
        points = plan(spec, spec_path, runs, tuple(set_ or []))
        todo = [pt for pt in points if pt.action != "skip"]
        if not dry_run:  # a dry run may plan a sweep whose demos are still to be collected
            _check_before_launch([pt.recipe for pt in todo], datasets)
        table = _table("run", "seed", "overrides", "action", wrap=("overrides",), title=f"sweep {spec.name}")
        for pt in points:
            table.add_row(pt.recipe.name, str(pt.seed), " ".join(pt.overrides) or "–",
                          pt.action + (f" ({pt.run})" if pt.run else ""))
        _print_table(table)
        console.print(f"{len(points)} runs: {len(todo)} to run "
                      f"({sum(pt.action == 'resume' for pt in todo)} resumed), "
                      f"{len(points) - len(todo)} finished already")
        if dry_run or not todo:
            return
        workers = min(jobs or launch.default_jobs(len(todo)), len(todo))
        threads = launch.threads_per_job(workers)
        seed_jobs = [launch.SeedJob(pt.recipe, pt.seed, runs.resolve(), datasets.resolve(), _command(ctx),
                                    threads, pt.run and pt.run.resolve()) for pt in todo]
        labels = [f"{pt.recipe.name} s{pt.seed}" for pt in todo]
        _print_outcomes(_run_jobs(seed_jobs, labels, workers, launcher, address), labels)
        names = sorted({pt.recipe.name for pt in points})
        console.print("plot it: difo plot " + " ".join(str(runs / n) for n in names))


def _fmt(values: list[float], percent: bool = False) -> str:
    arr = np.asarray(values, dtype=float)
    if np.isnan(arr).all():
        return "–"
    mean, std = np.nanmean(arr), np.nanstd(arr)
    return f"{mean:.1%} ± {std:.1%}" if percent else f"{mean:.3f} ± {std:.3f}"


def _print_results(results: Sequence[tuple[object, RunDir, EvalResult]], title: str) -> None:
    table = _table("seed", "return", "success", "episodes", "run", title=title)
    for s, run, r in results:
        table.add_row(str(s), f"{r.return_mean:.3f} ± {r.return_std:.3f}",
                      "–" if math.isnan(r.success_rate) else f"{r.success_rate:.1%}",
                      str(r.n_episodes), str(run.path))
    if len(results) > 1:
        table.add_section()
        table.add_row("mean ± std", _fmt([r.return_mean for *_, r in results]),
                      _fmt([r.success_rate for *_, r in results], percent=True), "", f"{len(results)} seeds")
    _print_table(table)


@app.command(name="runs")
def runs_(
    root: Annotated[Path, typer.Argument(help="A folder of runs (default: the runs root).")] = Path("runs"),
) -> None:
    """List runs: status, progress, last evaluation and the command that made each."""
    with _user_errors():
        from difo_cli.runs import RunDir

        table = _table("run", "status", "progress", "last eval", "started", "command", wrap=("command",))
        damaged = []
        for run in RunDir.find(root):
            name = str(run.path.relative_to(root) if run.path.is_relative_to(root) else run.path)
            try:
                meta, recipe, evals = run.meta(), run.recipe(), run.evals()
                row = _run_row(run, meta, recipe, evals)
            except DifoError as err:
                damaged.append(str(err))
                table.add_row(name, "damaged", "", "", "", "see below")
                continue
            table.add_row(name, *row)
        _print_table(table)
        for message in damaged:
            err_console.print(f"[bold yellow]damaged run:[/] {escape(message)}", soft_wrap=True,
                              highlight=False)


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
        metric = (f"success {e['success_rate']:.1%}" if not math.isnan(e["success_rate"])
                  else f"return {e['return_mean']:.3f}")
        last = f"{metric} @ {int(e[unit]):,}"
    return (run.status(), f"{done:,}/{recipe.budget.total:,}", last,
            str(meta.get("started", "")), str(meta.get("command", "")))


@app.command(name="eval")
def eval_(
    ctx: typer.Context,
    run_dir: Annotated[Path, typer.Argument(help="A run directory, or a folder of runs (all seeds).")],
    episodes: Annotated[int, typer.Option(help="Episodes per run.")] = 50,
    checkpoint: Annotated[str, typer.Option(help=(
        "last (the policy at the end of training) or best (the checkpoint with the highest "
        "ground-truth evaluation during training: oracle-selected, not a learner's choice)."))] = "last",
    deterministic: Annotated[bool, typer.Option(
        "--deterministic/--stochastic",
        help="Deterministic (mean) actions, or actions sampled from the policy as in training.")] = True,
    seed: Annotated[int, typer.Option(help="Seed of the evaluation envs.")] = 12345,
    video: Annotated[bool, typer.Option(help="Also write mp4s to <run>/videos/ (MUJOCO_GL=egl).")] = False,
    video_episodes: Annotated[int, typer.Option(help="Episodes per run to record with --video.")] = 1,
) -> None:
    """Reload runs from a checkpoint (default: last) and report return and success."""
    with _user_errors():
        from difo_cli.runs import RunDir, load_tensors
        from difo_cli.workflows.evaluation import evaluate_run, record_run_videos

        _check_checkpoint(checkpoint)
        _check_range("--episodes", episodes, 1, what="evaluation episodes per run")
        _check_seed("--seed", seed)
        if video:
            _check_range("--video-episodes", video_episodes, 1, what="episodes to record per run")
        elif _given(ctx, "video_episodes"):
            raise DifoError("--video-episodes N goes with --video; add --video to record them")
        found = RunDir.find(run_dir)
        for run in found:  # every run readable before the first is evaluated (and videos written)
            run.meta()
            run.recipe()
            load_tensors(run.checkpoint_file(checkpoint, "policy.pt"))
        chosen = (" (oracle: selected by ground-truth evaluation during training)"
                  if checkpoint == "best" else " (end of training)")
        console.print(f"checkpoint '{checkpoint}'{chosen}; "
                      f"{'deterministic' if deterministic else 'stochastic'} actions; "
                      f"{episodes} episodes per run, env seed {seed}", highlight=False, soft_wrap=True)
        results = []
        for run in found:
            result = evaluate_run(run, episodes, checkpoint, deterministic, seed)
            results.append((run.meta().get("seed", "?"), run, result))
            if video:
                for path in record_run_videos(run, checkpoint, video_episodes, deterministic, seed):
                    console.print(f"video → {path}")
        _print_results(results, f"evaluation of '{checkpoint}' checkpoints, "
                                f"{'deterministic' if deterministic else 'stochastic'} actions")


@app.command()
def generate(
    run_dir: Annotated[Path, typer.Argument(help="A DIFO run directory.")],
    checkpoint: Annotated[str, typer.Option(
        help="last (end of training) or best (oracle: chosen by ground-truth evaluation).")] = "last",
    trajectories: Annotated[int, typer.Option(help="Trajectories to generate (vector tasks).")] = 4,
    length: Annotated[int | None, typer.Option(help="Steps per trajectory (default: horizon).")] = None,
    denoising_steps: Annotated[int | None, typer.Option(
        help="Strided DDPM with this many steps (default: all 1000).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the sampler.")] = 0,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Sample next states from a DIFO run's diffusion model; save arrays and a figure."""
    with _user_errors():
        from difo_cli.plots import plot_generated
        from difo_cli.runs import RunDir
        from difo_cli.workflows.analysis import generate_from_run

        _check_checkpoint(checkpoint)
        _check_range("--trajectories", trajectories, 1, what="trajectories to generate")
        _check_range("--length", length, 1, what="steps per trajectory")
        _check_range("--denoising-steps", denoising_steps, 1, what="DDPM steps, at most the model's 1000")
        _check_seed("--seed", seed)
        out = generate_from_run(RunDir.open(run_dir), checkpoint, datasets, trajectories, length,
                                denoising_steps, seed)
        png = out.with_suffix(".png")
        plot_generated(out, png)
        console.print(f"generated states → {out}\nfigure → {png}")


@app.command()
def plot(
    runs_or_globs: Annotated[list[str], typer.Argument(
        metavar="RUNS...", help="Run directories, folders of runs, or glob patterns.")],
    metric: Annotated[str, typer.Option(help="success, return, or auto (success where recorded).")] = "auto",
    out: Annotated[Path, typer.Option(help="Output stem: writes .png, .pdf, .md and .csv.")] = Path(
        "plots/curves"),
    panels: Annotated[str, typer.Option(
        help="Recipe key with one panel per value, e.g. demos.n_trajectories (Fig. 4).")] = "task",
    label: Annotated[str | None, typer.Option(
        help="Recipe key naming the curves, e.g. method.name (default: the recipe name).")] = None,
    curve: Annotated[str, typer.Option(
        help="train: the training episodes' success or return from metrics.jsonl (last 100 "
             "stochastic episodes; the paper's curves; BC, which has none, falls back to eval.csv "
             "and says so); eval: the deterministic evaluations in eval.csv.")] = "train",
) -> None:
    """Learning curves (Fig. 3/4 layout): one panel per task, mean ± std over seeds per recipe,
    the expert dashed; plus a table of final values (the headline) and oracle best values (max
    over time, chosen by the ground-truth metric)."""
    with _user_errors():
        import glob

        from difo_cli.curves import Metric, Source, collect_curves, summary_table
        from difo_cli.files import atomic_write_bytes
        from difo_cli.plots import plot_learning_curves
        from difo_cli.runs import RunDir

        if metric not in ("auto", "success", "return"):
            raise DifoError(f"--metric {shorten(metric)}: choose success, return or auto")
        if curve not in ("train", "eval"):
            raise DifoError(f"--curve {shorten(curve)}: choose train (training episodes) or eval (eval.csv)")
        _check_out("--out", out)
        paths = [Path(p) for pattern in runs_or_globs for p in (sorted(glob.glob(pattern)) or [pattern])]
        runs = {run.path.resolve(): run for p in paths for run in RunDir.find(p)}
        curves = collect_curves(list(runs.values()), cast("Metric", metric), panels, label,
                                cast("Source", curve))
        titles = plot_learning_curves(curves, out, "" if panels == "task" else f"{panels} = ")
        markdown, table_csv = summary_table(curves)
        atomic_write_bytes(out.with_suffix(".md"), markdown.encode())
        atomic_write_bytes(out.with_suffix(".csv"), table_csv.encode())
        console.print(markdown, highlight=False, markup=False, soft_wrap=True)
        console.print("curves from " + ("the training episodes (metrics.jsonl: the last 100 stochastic "
                      "training episodes, the paper's curves)" if curve == "train" else
                      "eval.csv (deterministic evaluation episodes on a separate env)")
                      + "; best = oracle: the maximum over time of the ground-truth metric",
                      highlight=False, soft_wrap=True)
        for c in curves:
            if c.fallback:
                console.print(f"note: {c.panel} / {c.label} has no training episodes (BC trains on "
                              "batches): drawn from eval.csv, marked in the legend and table",
                              highlight=False, soft_wrap=True)
        console.print(f"{len(runs)} runs, panels: {', '.join(titles)} → {out}.png, .pdf, .md, .csv")


@app.command(name="plot-reward")
def plot_reward(
    run_dirs: Annotated[list[Path], typer.Argument(help="Runs on a 1-D task (DIFO, GAIfO, ...).")],
    out: Annotated[Path, typer.Option(help="Figure to write.")] = Path("reward.png"),
    checkpoint: Annotated[str, typer.Option(
        help="last (end of training) or best (oracle: chosen by ground-truth evaluation).")] = "last",
    grid: Annotated[int, typer.Option(help="Grid points per axis.")] = 200,
    samples: Annotated[int, typer.Option(help="Reward draws averaged per grid point.")] = 8,
    seed: Annotated[int, typer.Option(help="Seed of the reward's noise draws.")] = 0,
    denoising_steps: Annotated[int | None, typer.Option(
        help="Strided DDPM steps for DIFO's generated pairs (default: all 1000).")] = None,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Fig. 6: expert pairs, generated pairs and each run's learned reward over (s, s')."""
    with _user_errors():
        from difo_cli.plots import plot_reward as draw
        from difo_cli.runs import RunDir
        from difo_cli.workflows.analysis import check_reward_run, reward_landscape

        _check_checkpoint(checkpoint)
        _check_range("--grid", grid, 2, what="grid points per axis")
        _check_range("--samples", samples, 1, what="reward draws per grid point")
        _check_seed("--seed", seed)
        _check_range("--denoising-steps", denoising_steps, 1, what="DDPM steps, at most the model's 1000")
        _check_out("--out", out)
        runs = [RunDir.open(p) for p in run_dirs]
        for run in runs:  # all of them fit before the first writes its reward/<checkpoint>.npz
            check_reward_run(run, checkpoint, datasets)
        files = [reward_landscape(run, checkpoint, datasets, grid, samples, seed, denoising_steps)
                 for run in runs]
        titles = draw(files, out)
        console.print(f"figure → {out} (panels: {'; '.join(titles)})")


@app.command(name="reward-stability")
def reward_stability(
    run_dir: Annotated[Path, typer.Argument(help="A DIFO run directory.")],
    samples: Annotated[list[int] | None, typer.Option(
        "--samples", help="Numbers of denoising samples n (repeat the option).")] = None,
    repeats: Annotated[int, typer.Option(help="Reward computations per transition.")] = 500,
    transitions: Annotated[int, typer.Option(help="Expert transitions averaged over.")] = 4096,
    checkpoint: Annotated[str, typer.Option(
        help="last, best (oracle: chosen by ground-truth evaluation), or at-20pct … at-80pct "
             "(checkpoint.at_fractions).")] = "last",
    seed: Annotated[int, typer.Option(help="Seed of the noise draws.")] = 0,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Appendix table: std/mean of the reward over repeated computations, for n = 1, 2, 5, 10."""
    with _user_errors():
        from difo_cli.runs import RunDir
        from difo_cli.workflows.analysis import reward_stability as measure

        _check_checkpoint(checkpoint, at_fractions=True)
        for n in samples or []:
            _check_range("--samples", n, 1, what="denoising samples per reward")
        _check_range("--repeats", repeats, 2, what="a standard deviation needs two computations")
        _check_range("--transitions", transitions, 1, what="expert transitions averaged over")
        _check_seed("--seed", seed)
        rows = measure(RunDir.open(run_dir), checkpoint, datasets, samples or [1, 2, 5, 10],
                       repeats, transitions, seed)
        table = _table("n", "std / mean, paired noise", "std / mean, independent noise",
                       title=f"reward over {repeats} computations, mean over {transitions} transitions")
        for n, paired, independent in rows:
            table.add_row(str(n), f"{paired:.4f}", f"{independent:.4f}")
        _print_table(table)


if __name__ == "__main__":
    app()
