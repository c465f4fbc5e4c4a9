"""The ``difo`` command line: thin commands over the library. Only this module prints."""

from __future__ import annotations

import math
import os
import shlex
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import numpy as np
import typer
from rich.console import Console
from rich.live import Live
from rich.progress import BarColumn, TaskID, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.progress import Progress as ProgressBar
from rich.table import Table

from difo_cli.errors import DifoError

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

app = typer.Typer(help="Imitation learning from observation: collect demos, train DIFO, evaluate.",
                  no_args_is_help=True, add_completion=False)
console = Console()
err_console = Console(stderr=True)

DatasetsOpt = Annotated[Path, typer.Option("--datasets", envvar="DIFO_DATASETS",
                                           help="Root of the demo datasets (Minari root).")]
RunsOpt = Annotated[Path, typer.Option("--runs", envvar="DIFO_RUNS", help="Root of run directories.")]
LauncherOpt = Annotated[str, typer.Option(
    help="local (a process per run on this machine) or ray (Ray tasks on a cluster).")]
AddressOpt = Annotated[str | None, typer.Option(
    help="Ray cluster address for --launcher ray (default: RAY_ADDRESS or a local Ray).")]


@contextmanager
def _user_errors() -> Iterator[None]:
    """Render a DifoError as one line and exit 2; anything else is a bug and keeps its traceback."""
    try:
        yield
    except DifoError as err:
        err_console.print(f"[bold red]error:[/] {err}", soft_wrap=True, highlight=False)
        raise typer.Exit(2) from None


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


@app.command()
def tasks() -> None:
    """List the tasks, their envs, horizons and paper demo counts."""
    from difo_cli.envs.registry import TASKS

    table = Table("task", "env id", "state", "horizon", "metric", "demos", "description")
    for t in TASKS.values():
        table.add_row(t.name, t.env_id, t.obs_label, str(t.horizon), t.metric, str(t.n_demos),
                      t.description)
    console.print(table)


@app.command()
def methods() -> None:
    """List the methods a recipe's ``method.name`` can choose."""
    from difo_cli.methods.registry import METHODS

    table = Table("method", "reads expert actions", "description")
    for m in METHODS.values():
        table.add_row(m.name, "yes (privileged)" if m.uses_expert_actions else "no", m.description)
    console.print(table)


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
        from difo_cli.experiment import collect_demos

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
        from difo_cli.experiment import train_task_expert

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
        from difo_cli.experiment import ensure_demos

        if resume is not None:
            if recipe_path is not None or seeds is not None or seed is not None or set_:
                raise DifoError("--resume RUN_DIR continues that run as it was recorded; give no "
                                "RECIPE, --seed(s) or --set with it")
            _resume(resume, datasets, _command(ctx))
            return
        if recipe_path is None:
            raise DifoError("give a RECIPE to train, or --resume RUN_DIR")
        if seeds is not None and seed is not None:
            raise DifoError("give either --seeds N or --seed S, not both")
        if jobs is not None and jobs < 1:
            raise DifoError(f"--jobs {jobs}: give at least 1")
        recipe = recipes.load(recipe_path, set_ or [])
        seed_list = (list(range(start_seed, start_seed + seeds)) if seeds is not None
                     else [seed] if seed is not None else recipe.seeds)
        if collect_missing:
            ensure_demos(recipe, datasets, _command(ctx))
        _check_launcher(launcher, address)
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


def _resume(run_dir: Path, datasets: Path, command: str) -> None:
    from difo_cli.experiment import resume
    from difo_cli.runs import RunDir

    run = RunDir.open(run_dir)
    with _training_bar(f"resume seed {run.meta().get('seed')}", run.recipe().budget.total) as show:
        result = resume(run, datasets, command, show)
    _print_results([(run.meta().get("seed", "?"), run, result)], "final evaluation")


def _train_in_process(recipe: Recipe, seed_list: list[int], runs: Path, datasets: Path, command: str) -> None:
    from difo_cli.experiment import train as train_one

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
        table = Table("job", "state", "progress", "speed", "last eval", "run")
        for label, row in zip(self.labels, self.rows, strict=True):
            table.add_row(label, row["state"], row["steps"], row["speed"], row["eval"], row["run"])
        return table


def _check_launcher(launcher: str, address: str | None) -> None:
    if launcher not in ("local", "ray"):
        raise DifoError(f"--launcher {launcher!r}: choose local or ray")
    if address is not None and launcher != "ray":
        raise DifoError("--address is the Ray cluster's; add --launcher ray")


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
        err_console.print(f"[bold red]{what} failed:[/] {o.error} (log: {o.log_path})",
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
        spec = load_spec(spec_path)
        points = plan(spec, spec_path, runs, tuple(set_ or []))
        table = Table("run", "seed", "overrides", "action", title=f"sweep {spec.name}")
        for pt in points:
            table.add_row(pt.recipe.name, str(pt.seed), " ".join(pt.overrides) or "–",
                          pt.action + (f" ({pt.run})" if pt.run else ""))
        console.print(table)
        todo = [pt for pt in points if pt.action != "skip"]
        console.print(f"{len(points)} runs: {len(todo)} to run "
                      f"({sum(pt.action == 'resume' for pt in todo)} resumed), "
                      f"{len(points) - len(todo)} finished already")
        if dry_run or not todo:
            return
        if jobs is not None and jobs < 1:
            raise DifoError(f"--jobs {jobs}: give at least 1")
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
    table = Table("seed", "return", "success", "episodes", "run", title=title)
    for s, run, r in results:
        table.add_row(str(s), f"{r.return_mean:.3f} ± {r.return_std:.3f}",
                      "–" if math.isnan(r.success_rate) else f"{r.success_rate:.1%}",
                      str(r.n_episodes), str(run.path))
    if len(results) > 1:
        table.add_section()
        table.add_row("mean ± std", _fmt([r.return_mean for *_, r in results]),
                      _fmt([r.success_rate for *_, r in results], percent=True), "", f"{len(results)} seeds")
    console.print(table)


@app.command(name="runs")
def runs_(
    root: Annotated[Path, typer.Argument(help="A folder of runs (default: the runs root).")] = Path("runs"),
) -> None:
    """List runs: status, progress, last evaluation and the command that made each."""
    with _user_errors():
        from difo_cli.runs import RunDir

        table = Table("run", "status", "progress", "last eval", "started", "command")
        for run in RunDir.find(root):
            meta, recipe, evals = run.meta(), run.recipe(), run.evals()
            rows = run.metrics()
            unit = recipe.budget.unit
            done = max([int(r.get(unit, 0)) for r in rows[-1:]] + [int(e[unit]) for e in evals[-1:]] + [0])
            last = ""
            if evals:
                e = evals[-1]
                metric = (f"success {e['success_rate']:.1%}" if not math.isnan(e["success_rate"])
                          else f"return {e['return_mean']:.3f}")
                last = f"{metric} @ {int(e[unit]):,}"
            table.add_row(str(run.path.relative_to(root) if run.path.is_relative_to(root) else run.path),
                          run.status(), f"{done:,}/{recipe.budget.total:,}", last,
                          str(meta.get("started", "")), str(meta.get("command", "")))
        console.print(table)


@app.command(name="eval")
def eval_(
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
        from difo_cli.experiment import evaluate_run, record_run_videos
        from difo_cli.runs import RunDir

        if checkpoint not in ("best", "last"):
            raise DifoError(f"--checkpoint {checkpoint!r}: choose 'last' or 'best'")
        if video and video_episodes < 1:
            raise DifoError(f"--video-episodes {video_episodes}: give at least 1")
        chosen = (" (oracle: selected by ground-truth evaluation during training)"
                  if checkpoint == "best" else " (end of training)")
        console.print(f"checkpoint '{checkpoint}'{chosen}; "
                      f"{'deterministic' if deterministic else 'stochastic'} actions; "
                      f"{episodes} episodes per run, env seed {seed}", highlight=False, soft_wrap=True)
        results = []
        for run in RunDir.find(run_dir):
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
        from difo_cli.experiment import generate_from_run
        from difo_cli.plots import plot_generated
        from difo_cli.runs import RunDir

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
            raise DifoError(f"--metric {metric!r}: choose success, return or auto")
        if curve not in ("train", "eval"):
            raise DifoError(f"--curve {curve!r}: choose train (training episodes) or eval (eval.csv)")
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
        from difo_cli.experiment import reward_landscape
        from difo_cli.plots import plot_reward as draw
        from difo_cli.runs import RunDir

        files = [reward_landscape(RunDir.open(p), checkpoint, datasets, grid, samples, seed,
                                  denoising_steps) for p in run_dirs]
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
        from difo_cli.experiment import reward_stability as measure
        from difo_cli.runs import RunDir

        rows = measure(RunDir.open(run_dir), checkpoint, datasets, samples or [1, 2, 5, 10],
                       repeats, transitions, seed)
        table = Table("n", "std / mean, paired noise", "std / mean, independent noise",
                      title=f"reward over {repeats} computations, mean over {transitions} transitions")
        for n, paired, independent in rows:
            table.add_row(str(n), f"{paired:.4f}", f"{independent:.4f}")
        console.print(table)


if __name__ == "__main__":
    app()
