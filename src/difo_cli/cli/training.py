"""What ``difo train`` and ``difo sweep`` orchestrate: load and check the recipes, then train
in this process (one job) or on a launcher (several), and report the final evaluations.

SIGTERM and Ctrl-C stop training with a resume point (:mod:`difo_cli.runfiles.stopping`); the command
then prints one line per stopped run saying how to continue it, and exits 128 + the signal."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.live import Live

from difo_cli.cli.progress import SeedBoard, duration, training_bar
from difo_cli.cli.render import console, print_problem, print_results, print_table, table

if TYPE_CHECKING:
    from difo_cli.launching.jobs import SeedJob, SeedOutcome
    from difo_cli.launching.sweeps import CommittedRun, SweepPoint
    from difo_cli.recipes import Recipe
    from difo_cli.runfiles.rundir import RunDir
    from difo_cli.workflows.spec import RunSpec


@dataclass(frozen=True)
class Where:
    """Where runs go and how they are launched, as the command line gave it."""

    runs: Path
    datasets: Path
    command: str
    launcher: str = "local"
    address: str | None = None
    jobs: int | None = None


def check_before_launch(recipe_list: Sequence[Recipe], datasets: Path) -> list[RunSpec]:
    """Each recipe resolved (its device, task and demos, and their fit), here first, so that bad
    input fails with one line before any log or run is written; the recipes share one load of
    each demo set."""
    from difo_cli.workflows.inputs import DemoCache
    from difo_cli.workflows.spec import resolve

    cache = DemoCache()
    return [resolve(recipe, datasets, demo_cache=cache) for recipe in recipe_list]


def resume_run(run_dir: Path, datasets: Path, command: str, budget: tuple[str, int] | None = None) -> None:
    """Continue a stopped run here (or extend a finished one to ``budget``), behind a progress bar."""
    from difo_cli.runfiles.rundir import RunDir
    from difo_cli.runfiles.stopping import stop_on_signals
    from difo_cli.workflows.training import resume

    run = RunDir.open(run_dir)
    total = budget[1] if budget is not None else run.recipe().budget.total
    with stop_on_signals(), training_bar(f"resume seed {run.meta().get('seed')}", total) as show:
        result = resume(run, datasets, command, show,
                        on_notice=lambda line: print_problem("note", line, colour="yellow"), budget=budget)
    print_results([(run.meta().get("seed", "?"), run, result)], "final evaluation")


def train_recipe(recipe_path: Path, sets: list[str], seeds: int | None, start_seed: int,
                 seed: int | None, collect_missing: bool, where: Where) -> None:
    """Train the recipe for its seeds (``--seeds``/``--seed``, else the recipe's): in this
    process when one job runs at a time, else on the launcher."""
    from difo_cli import recipes
    from difo_cli.launching import jobs
    from difo_cli.workflows.collection import ensure_demos

    recipe = recipes.load(recipe_path, sets)
    seed_list = (list(range(start_seed, start_seed + seeds)) if seeds is not None
                 else [seed] if seed is not None else recipe.seeds)
    if collect_missing:
        ensure_demos(recipe, where.datasets, where.command)
    (spec,) = check_before_launch([recipe], where.datasets)  # before any progress bar, log or run
    workers = min(where.jobs or jobs.default_jobs(len(seed_list)), len(seed_list))
    say_plan(recipe, len(seed_list), workers, where.runs)
    if workers == 1 and where.launcher == "local":
        _train_in_process(spec, seed_list, where)
        return
    for s in seed_list:
        _note_other_writers(where.runs / recipe.name, s)
    threads = jobs.threads_per_job(workers)
    seed_jobs = [jobs.SeedJob(recipe, s, where.runs.resolve(), where.datasets.resolve(), where.command,
                                threads) for s in seed_list]
    console.print(f"{len(seed_list)} seeds on {where.launcher}" + (
        f", {workers} at a time, {threads} torch thread(s) each" if where.launcher == "local" else "")
        + f"; logs in {where.runs / recipe.name / 'logs'}")
    _print_outcomes(_run_jobs(seed_jobs, [f"seed {s}" for s in seed_list], workers, where))


LONG_S = 600  # a plan longer than this (or of unknown length and a large budget) says how to shorten it
LARGE_BUDGET = 100_000


COMMITTED_RESULTS = Path("docs/results")  # a clone's committed run files, when run from its root


def say_plan(recipe: Recipe, n_seeds: int, workers: int, runs_root: Path) -> None:
    """What is about to run: the steps per seed, and the time they take at the rate an earlier
    run of the same task and method went here (under the runs root), else at the rate a
    committed run of them went on its machine (``docs/results``), with how to shorten it."""
    from difo_cli.runfiles.layout import rate_here_or_committed

    unit = recipe.budget.unit.replace("_", " ")
    total = recipe.budget.total
    console.print(f"plan: {n_seeds} seed{'s' * (n_seeds > 1)} × {total:,} {unit} of {recipe.name}"
                  + (f", {workers} at a time" if n_seeds > 1 else ""), highlight=False, markup=False,
                  soft_wrap=True)
    what = f"{recipe.task} {recipe.method.name} run"
    timed = rate_here_or_committed(runs_root, COMMITTED_RESULTS, recipe.task, recipe.method.name)
    went = "on its own machine" if timed is not None and timed[2] else "here"
    if timed is not None:
        rate, path, _ = timed
        seconds = total / rate
        rounds = -(-n_seeds // workers)
        console.print(f"at the {rate:,.0f} {unit}/s an earlier {'committed ' * (went != 'here')}{what} "
                      f"went {went} ({path}): ~{duration(seconds)} a seed"
                      + (f", ~{duration(seconds * rounds)} for all {n_seeds}" if n_seeds > 1 else "")
                      + ("; machines differ 2-3×, the progress shows this one's" if went != "here" else ""),
                      highlight=False, markup=False, soft_wrap=True)
    else:
        console.print(f"no earlier {what} under {runs_root} to time it by; "
                      "the progress shows each seed's speed and time left once it runs", highlight=False,
                      markup=False, soft_wrap=True)
    if (timed is not None and total / timed[0] > LONG_S) or (timed is None and total >= LARGE_BUDGET):
        console.print(f"to shorten it: --set budget.{recipe.budget.unit}=N (e.g. {max(total // 10, 1)})",
                      highlight=False, markup=False, soft_wrap=True)


def _note_other_writers(folder: Path, seed: int, but: Path | None = None) -> None:
    """Say so when another process is training the same recipe and seed: each run has its own
    directory, but it may be the same command started twice."""
    from difo_cli.runfiles.rundir import RunDir

    for other, holder in RunDir.being_written(folder, seed, but):
        print_problem("note", f"seed {seed} of {folder.name} is being trained already, by {holder}, in "
                      f"{other.path}; this one writes its own run directory", colour="yellow")


def _noting_other_writers(seed: int) -> Callable[[RunDir], None]:
    """What ``train`` calls once the run exists: two runs started at once both see each other."""

    def note(run: RunDir) -> None:
        _note_other_writers(run.path.parent, seed, run.path)

    return note


def _train_in_process(spec: RunSpec, seed_list: list[int], where: Where) -> None:
    from difo_cli.runfiles.stopping import at_safe_point, requested, stop_on_signals
    from difo_cli.workflows.training import train as train_one

    results = []
    with stop_on_signals():
        for s in seed_list:
            if requested() is not None:  # between two seeds: the next does not start
                stop = at_safe_point(None)
                stop.message = f"before seed {s} started (those before it finished); train it with --seed {s}"
                raise stop
            with training_bar(f"seed {s}", spec.recipe.budget.total) as show:
                run, result = train_one(spec, s, where.runs, where.command, show,
                                        on_run_created=_noting_other_writers(s))
            console.print(f"seed {s}: {run.path}")
            results.append((s, run, result))
    print_results(results, "final evaluation")


def _run_jobs(seed_jobs: list[SeedJob], labels: list[str], workers: int, where: Where
              ) -> list[SeedOutcome]:
    """Run jobs on the local process pool or Ray, behind one live table (a line per evaluation
    when the output is not a terminal)."""
    from difo_cli.launching import jobs

    board = SeedBoard(labels)
    with Live(board.table(), console=console, auto_refresh=False,
              redirect_stdout=False) if console.is_terminal else nullcontext() as live:

        def on_report(index: int, report: object) -> None:
            line = board.update(index, report)
            if live is not None:
                live.update(board.table(), refresh=True)
            elif line:
                console.print(line, highlight=False)

        if where.launcher == "ray":
            return jobs.run_ray(seed_jobs, where.address, on_report)
        return jobs.run_local(seed_jobs, workers, on_report)


def _print_outcomes(outcomes: Sequence[SeedOutcome], labels: Sequence[str] | None = None) -> None:
    """The final-evaluation table, then one line per failed job with its log and one per stopped
    job saying how to continue it; exit 128 + the signal when the launcher was stopped by one,
    else 1 if any failed or stopped."""
    from difo_cli.runfiles.rundir import RunDir

    names = list(labels) if labels is not None else [str(o.seed) for o in outcomes]
    done = [(name, RunDir(o.run_path), o.result) for name, o in zip(names, outcomes, strict=True)
            if o.error is None and o.stopped is None and o.run_path is not None and o.result is not None]
    if done:
        print_results(done, "final evaluation")
    failed = [(name, o) for name, o in zip(names, outcomes, strict=True) if o.error is not None]
    for name, o in failed:
        print_problem(f"seed {name} failed" if labels is None else f"{name} failed",
                      f"{o.error} (log: {o.log_path})")
    stopped = [(name, o) for name, o in zip(names, outcomes, strict=True) if o.stopped is not None]
    for name, o in stopped:
        print_problem(f"seed {name} stopped" if labels is None else f"{name} stopped", o.stopped or "",
                      colour="yellow")
    signals = [o.signum for _, o in stopped if o.signum]
    if signals:
        raise typer.Exit(128 + signals[0])
    if failed or stopped:
        raise typer.Exit(1)


def run_sweep(spec_path: Path, sets: list[str], dry_run: bool, where: Where,
              restore_from: Path | None = None) -> None:
    """Plan the sweep, print the plan, and (unless ``dry_run``) run what is not finished, after
    putting back the copies of record ``restore_from`` holds of finished runs."""
    from difo_cli.launching.sweeps import (
        check_not_swept,
        committed_runs,
        grid_points,
        hold,
        load_spec,
        plan,
        restore,
    )

    spec = load_spec(spec_path)
    grid = grid_points(spec, spec_path, tuple(sets))  # every recipe resolved once
    if not dry_run:
        check_not_swept(where.runs, [p.recipe.name for p in grid])
    points = plan(spec, spec_path, where.runs, tuple(sets), running_ok=dry_run, grid=grid)
    copies = committed_runs(grid, where.runs, restore_from) if restore_from is not None else []
    restored = {(c.name, c.seed) for c in copies if c.why is None}
    todo = [pt for pt in points if pt.action not in ("skip", "running")]
    if dry_run:  # a dry run may plan a sweep whose demos are still to be collected, or that runs
        _print_plan(spec.name, points, todo)
        return
    check_before_launch([pt.recipe for pt in todo if (pt.recipe.name, pt.seed) not in restored],
                        where.datasets)
    with hold(where.runs, [pt.recipe.name for pt in points]):  # a second sweep of them is refused
        if restore_from is not None:
            found = committed_runs(grid, where.runs, restore_from)
            restore(found)
            _print_restored(found, restore_from)
        points = plan(spec, spec_path, where.runs, tuple(sets), grid=grid)  # now that no other sweep runs
        todo = [pt for pt in points if pt.action != "skip"]
        _print_plan(spec.name, points, todo)
        if todo:
            _sweep(points, todo, where)


def _print_restored(found: Sequence[CommittedRun], committed: Path) -> None:
    listing = table("run", "seed", "status", "progress", "copy of record", wrap=("copy of record",),
                    title=f"from {committed}")
    for item in found:
        listing.add_row(item.name, str(item.seed), item.copy.status(),
                        f"{item.copy.progress():,}", f"restored to {item.target}" if item.why is None
                        else f"trained again: {item.why} ({item.copy.path})")
    print_table(listing)


def print_sweep_status(spec_path: Path, sets: list[str], where: Where) -> None:
    """Where the sweep's runs stand, and what the next ``difo sweep`` of it would do; reads
    the runs only (a sweep may be training them)."""
    from difo_cli.launching import jobs
    from difo_cli.launching.sweeps import load_spec, plan, status

    spec = load_spec(spec_path)
    points = plan(spec, spec_path, where.runs, tuple(sets), running_ok=True)
    rows = status(points, where.runs, COMMITTED_RESULTS)
    listing = table("run", "seed", "status", "progress", "steps/s", "ETA", "next sweep",
                    wrap=("next sweep",), title=f"sweep {spec.name}")
    for row in rows:
        pt = row.point
        listing.add_row(pt.recipe.name, str(pt.seed), row.state,
                        f"{row.progress:,} of {pt.recipe.budget.total:,}",
                        "–" if row.rate is None else f"{row.rate:,.0f}",
                        (duration(row.eta_s) + "*" * row.timed_elsewhere) if row.remaining else "–",
                        _next_action(pt))
    print_table(listing)
    states = ("finished", "running", "stopped", "failed", "pending")
    counts = {s: sum(r.state == s for r in rows) for s in states}
    todo = [r for r in rows if r.remaining]
    known = [r.eta_s for r in todo if r.eta_s is not None]
    at_once = where.jobs or jobs.default_jobs(max(1, len(todo)))
    hours = (f": ~{duration(sum(known))} of runs at their measured rates, "
             f"~{duration(sum(known) / at_once)} at {at_once} at a time") if known else ""
    console.print(", ".join(f"{n} {s}" for s, n in counts.items() if n) + f" of {len(rows)} points; "
                  f"{sum(r.remaining for r in todo):,} steps to go in {len(todo)} of them" + hours
                  + (f" ({len(todo) - len(known)} without a rate yet)" if len(known) < len(todo) else ""),
                  highlight=False, soft_wrap=True)
    if elsewhere := sum(r.timed_elsewhere for r in rows):
        console.print(f"* {elsewhere} timed by the newest committed run of their task and method in "
                      f"{COMMITTED_RESULTS}, on its own machine (machines differ 2-3×)", highlight=False,
                      soft_wrap=True)


def _next_action(pt: SweepPoint) -> str:
    """What the next ``difo sweep`` of the spec does with this point."""
    to = f" to {pt.recipe.budget.total:,}" if pt.budget is not None or pt.action == "extend" else ""
    if pt.again is not None:
        return (f"train again from the start to {pt.recipe.budget.total:,}: the finished run "
                f"({pt.again.name}) has no resume point to extend it from")
    return {"skip": "skip (at or past its budget)", "running": "wait: a sweep is training it",
            "train": "train a new run", "resume": f"resume{to} from its resume point",
            "extend": f"extend{to}" + (f" once line {pt.after + 1} has finished" if pt.after is not None
                                        else "")}[pt.action]


def _print_plan(name: str, points: Sequence[SweepPoint], todo: Sequence[SweepPoint]) -> None:
    listing = table("run", "seed", "overrides", "action", wrap=("overrides",), title=f"sweep {name}")
    for pt in points:  # the words of `difo sweep --status`'s "next sweep", with the run it continues
        listing.add_row(pt.recipe.name, str(pt.seed), " ".join(pt.overrides) or "–",
                        _next_action(pt) + (f" ({pt.run})" if pt.run else ""))
    print_table(listing)
    extended = sum(pt.action == "extend" for pt in todo)
    running = sum(pt.action == "running" for pt in points)
    console.print(f"{len(points)} runs: {len(todo)} to run "
                  f"({sum(pt.action == 'resume' for pt in todo)} resumed"
                  + (f", {extended} extended" if extended else "") + "), "
                  + (f"{running} being trained by another sweep, " if running else "")
                  + f"{len(points) - len(todo) - running} finished already")


def _sweep(points: Sequence[SweepPoint], todo: Sequence[SweepPoint], where: Where) -> None:
    """Run the sweep's points that are not finished, on the launcher."""
    from difo_cli.launching import jobs

    workers = min(where.jobs or jobs.default_jobs(len(todo)), len(todo))
    threads = jobs.threads_per_job(workers)
    job_of = {id(pt): n for n, pt in enumerate(todo)}
    seed_jobs = [jobs.SeedJob(pt.recipe, pt.seed, where.runs.resolve(), where.datasets.resolve(),
                                where.command, threads, pt.run and pt.run.resolve(), pt.budget,
                                None if pt.after is None else job_of[id(points[pt.after])])
                 for pt in todo]
    labels = [f"{pt.recipe.name} s{pt.seed}" for pt in todo]
    try:
        _print_outcomes(_run_jobs(seed_jobs, labels, workers, where), labels)
    except typer.Exit as stop:
        if stop.exit_code > 128:
            console.print(f"continue the sweep: {where.command} (finished runs are skipped, stopped "
                          "ones resume)", highlight=False, soft_wrap=True)
        raise
    names = sorted({pt.recipe.name for pt in points})
    console.print("plot it: difo plot " + " ".join(str(where.runs / n) for n in names))
