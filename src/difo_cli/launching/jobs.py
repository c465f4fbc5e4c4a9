"""Run many training jobs at once, each in its own process and run directory: on this
machine (``spawn``ed processes, at most ``workers`` at a time) or as Ray tasks on a cluster.

A job failing, or its process dying, never stops the others: its outcome says what went wrong
and where its log is. Every job writes its output to ``<runs>/<recipe>/logs/s<seed>-<stamp>.log``
and reports progress through a queue, so the caller can draw one live table for all of them.

On this machine a worker stops like ``difo train`` does on SIGTERM or Ctrl-C (a resume point
at its next safe point, :mod:`difo_cli.runfiles.stopping`), and so do all of them when the launcher
gets one: it starts no more jobs and asks the running ones to stop, then waits for them; a second
signal to the launcher kills them at once.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any

from difo_cli.engine.context import Progress
from difo_cli.errors import DifoError, clip
from difo_cli.recipes import Recipe
from difo_cli.rl.evaluation import EvalResult
from difo_cli.runfiles import stopping


@dataclass(frozen=True)
class SeedJob:
    """One seed to train or continue. It carries its recipe, not a resolved spec: the worker
    resolves its own once (its device, its copy of the demos), on whichever machine runs it."""

    recipe: Recipe
    seed: int
    runs_root: Path
    datasets_root: Path
    command: str
    torch_threads: int
    resume: Path | None = None  # continue this stopped (or, with ``budget``, finished) run
    budget: tuple[str, int] | None = None  # the larger budget it goes on to (unit, total)
    after: int | None = None  # the job whose run this one extends, once that one has finished

    def new_log_path(self) -> Path:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        return self.runs_root / self.recipe.name / "logs" / f"s{self.seed}-{stamp}.log"


@dataclass(frozen=True)
class SeedOutcome:
    seed: int
    log_path: Path
    run_path: Path | None = None
    result: EvalResult | None = None
    error: str | None = None
    stopped: str | None = None  # the line saying where it stopped on a signal, and how to go on
    signum: int | None = None  # the signal that stopped it


# Called with (job index, report) for each report a worker sends while its job runs: a Progress,
# or its run directory once created. (Its SeedOutcome, sent last, is returned instead.)
OnReport = Callable[[int, Progress | Path], None]


def default_jobs(n_seeds: int) -> int:
    """One seed per core, at most one per seed."""
    return max(1, min(n_seeds, os.cpu_count() or 1))


def threads_per_job(jobs: int) -> int:
    return max(1, (os.cpu_count() or 1) // jobs)


def run_seed(index: int, job: SeedJob, log_path: Path, reports: Any) -> SeedOutcome:
    """Train job ``index`` (in a worker): all output to ``log_path``, progress to ``reports``."""
    log_path.parent.mkdir(parents=True, exist_ok=True)
    saved_fds = os.dup(1), os.dup(2)  # a Ray worker goes on to other tasks after this one
    with open(log_path, "a", buffering=1) as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            return _train_logged(index, job, log_path, reports, log)
        finally:
            os.dup2(saved_fds[0], 1)
            os.dup2(saved_fds[1], 2)
            os.close(saved_fds[0])
            os.close(saved_fds[1])


def _train_logged(index: int, job: SeedJob, log_path: Path, reports: Any, log: IO[str]) -> SeedOutcome:
    import torch

    from difo_cli.runfiles.rundir import RunDir
    from difo_cli.workflows.spec import resolve
    from difo_cli.workflows.training import resume, train

    torch.set_num_threads(job.recipe.torch_threads or job.torch_threads)
    last_put: list[Any] = [0.0, -1]  # when, and the step of the evaluation it carried

    def report(p: Progress) -> None:
        """At most two reports a second, but every new evaluation and the last step."""
        now = time.monotonic()
        if now - last_put[0] >= 0.5 or p.steps >= p.total_steps or p.eval_steps != last_put[1]:
            last_put[:] = [now, p.eval_steps]
            reports.put((index, p))

    created: list[Path] = []

    def on_run_created(run: RunDir) -> None:
        created.append(run.path)
        reports.put((index, run.path))

    try:
        if job.resume is not None:
            run = RunDir(job.resume)
            on_run_created(run)
            result = resume(run, job.datasets_root, job.command, report,
                            on_notice=lambda line: print(f"note: {line}", file=log), budget=job.budget)
        else:
            spec = resolve(job.recipe, job.datasets_root)  # once, in the process that trains it
            run, result = train(spec, job.seed, job.runs_root, job.command, report,
                                on_run_created=on_run_created)
    except stopping.RunStopped as stop:
        print(stop.message, file=log)
        return SeedOutcome(job.seed, log_path, created[-1] if created else None, stopped=stop.message,
                           signum=stop.signum)
    except Exception as err:
        traceback.print_exc(file=log)
        return SeedOutcome(job.seed, log_path, error=f"{type(err).__name__}: {err}")
    print(f"seed {job.seed}: {run.path}", file=log)
    return SeedOutcome(job.seed, log_path, run.path, result)


def _worker(index: int, job: SeedJob, log_path: Path, reports: Any, stop_flag: Any) -> None:
    """A job in its own process: stops on its own signals, or when the launcher sets
    ``stop_flag`` (to the signal it got)."""
    with stopping.stop_on_signals():
        stopping.watch(stop_flag)
        try:
            outcome = run_seed(index, job, log_path, reports)
        except stopping.RunStopped as stop:  # before its run directory existed
            outcome = SeedOutcome(job.seed, log_path, stopped=f"by {stop.signal_name} before it started "
                                  "training; start it again", signum=stop.signum)
        reports.put((index, outcome))


def run_local(jobs: Sequence[SeedJob], workers: int, on_report: OnReport) -> list[SeedOutcome]:
    """Run ``jobs``, at most ``workers`` at a time, each in its own process; outcomes in the
    order of ``jobs``, reports keyed by job index. A process that dies without reporting
    (killed, out of memory) is a failed job, and the others carry on. On SIGTERM or Ctrl-C the
    jobs not started yet stay so (their outcome says it) and the running ones stop (see the
    module); a stopped job's outcome has ``stopped``."""
    pool = _Pool(jobs, workers, on_report)
    with stopping.stop_on_signals(grace_s=None):
        try:
            pool.run()
        except stopping.RunStopped as stop:  # a second signal: the workers go at once
            pool.kill(stop.signum)
    return pool.outcomes()


class _Pool:
    """The launcher's side of :func:`run_local`: the worker processes, their reports and
    outcomes, and the stop the launcher passes on to them."""

    def __init__(self, jobs: Sequence[SeedJob], workers: int, on_report: OnReport) -> None:
        self.jobs, self.workers, self.on_report = jobs, workers, on_report
        self.ctx = mp.get_context("spawn")
        self.reports = self.ctx.Queue()
        self.stop_flag = self.ctx.Value("i", 0)  # the signal the launcher got, for the workers
        self.pending = list(enumerate(jobs))
        self.running: dict[int, tuple[Any, Path]] = {}
        self.run_paths: dict[int, Path] = {}
        self.done: dict[int, SeedOutcome] = {}

    def run(self) -> None:
        found_dead: set[int] = set()  # dead at one check; failed if still unreported at the next
        while self.running or (self.pending and not self.stop_flag.value):
            asked = stopping.requested()
            if asked is not None and not self.stop_flag.value:
                self.stop_flag.value = asked  # every worker stops at its next safe point
            while len(self.running) < self.workers and not self.stop_flag.value:
                ready = next((n for n, (_, job) in enumerate(self.pending)
                              if job.after is None or job.after in self.done), None)
                if ready is None:
                    break
                index, job = self.pending.pop(ready)
                chained = self.chained(index, job)
                if chained is not None:
                    self.start(index, chained)
            try:
                index, report = self.reports.get(timeout=0.25)
            except queue.Empty:
                for index, (proc, log_path) in list(self.running.items()):
                    if proc.is_alive():
                        continue
                    if index in found_dead:
                        proc.join()
                        self.done[index] = SeedOutcome(
                            self.jobs[index].seed, log_path, self.run_paths.get(index),
                            error=f"worker died (exit code {proc.exitcode})")
                        del self.running[index]
                    found_dead.add(index)
                continue
            if isinstance(report, SeedOutcome):
                self.done[index] = report
                proc, _ = self.running.pop(index)
                proc.join()
            else:
                if isinstance(report, Path):
                    self.run_paths[index] = report
                self.on_report(index, report)

    def chained(self, index: int, job: SeedJob) -> SeedJob | None:
        """The job, given the run it extends once that job is done; None when that run did not
        finish (its outcome then says so)."""
        outcome = chain_outcome(job, self.done)
        if outcome is not None:
            self.done[index] = outcome
            return None
        return job if job.after is None else replace(job, resume=self.done[job.after].run_path)

    def start(self, index: int, job: SeedJob) -> None:
        log_path = job.new_log_path()
        proc = self.ctx.Process(target=_worker, args=(index, job, log_path, self.reports, self.stop_flag),
                                daemon=False)
        # Ctrl-C reaches the whole process group: a worker still starting up would die of it with
        # a traceback. It starts with SIGINT ignored, until its own handler takes over.
        saved = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            proc.start()
        finally:
            signal.signal(signal.SIGINT, saved)
        self.running[index] = (proc, log_path)

    def kill(self, signum: int) -> None:
        for index, (proc, log_path) in self.running.items():
            proc.kill()
            proc.join()
            run = self.run_paths.get(index)
            self.done[index] = SeedOutcome(self.jobs[index].seed, log_path, run, signum=signum, stopped=(
                f"{run or 'before its run directory existed'}: killed at once by a second "
                f"{signal.Signals(signum).name}; "
                + (f"continue from its last resume point with `difo train --resume {run}`" if run
                   else "start it again")))
        self.running.clear()

    def outcomes(self) -> list[SeedOutcome]:
        """In the order of the jobs. A job stopped by a signal of its own (the launcher got
        none) carries no ``signum``: the launcher ran to its end."""
        for index, job in self.pending:
            self.done[index] = SeedOutcome(job.seed, job.runs_root / job.recipe.name / "logs",
                                           stopped="not started: the launcher was stopped",
                                           signum=int(self.stop_flag.value) or None)
        outcomes = [self.done[i] for i in range(len(self.jobs))]
        if self.stop_flag.value:
            return outcomes
        return [replace(o, signum=None) for o in outcomes]


def chain_outcome(job: SeedJob, done: dict[int, SeedOutcome]) -> SeedOutcome | None:
    """For a job that extends another job's run: its outcome when that run did not finish (it
    does not start then), else None."""
    if job.after is None:
        return None
    before = done[job.after]
    if before.error is None and before.stopped is None and before.run_path is not None:
        return None
    why = "failed" if before.error is not None else "stopped"
    return SeedOutcome(job.seed, before.log_path, before.run_path, error=(
        f"not started: the run it extends {why} ({before.run_path or 'before its run directory existed'}); "
        "run the sweep again once that one is mended"))


def run_ray(jobs: Sequence[SeedJob], address: str | None, on_report: OnReport) -> list[SeedOutcome]:
    """Submit ``jobs`` as Ray tasks to the cluster at ``address`` (``None``: Ray's own lookup,
    ``RAY_ADDRESS`` or a local instance). Each task asks for the recipe's torch threads as CPUs
    and a GPU when the recipe says ``device: cuda``; run directories and logs are written where
    the paths point, so on several machines ``--runs`` and ``--datasets`` must be a shared
    filesystem. A job that extends another job's run is submitted once that one is done.
    Outcomes come back in the order of ``jobs``."""
    import ray
    from ray.util.queue import Empty, Queue

    try:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError, TimeoutError) as err:
        raise DifoError(f"--address {address or '(RAY_ADDRESS or a local Ray)'}: cannot start or reach "
                        f"Ray ({clip(str(err).splitlines()[0] if str(err) else type(err).__name__, 160)}); "
                        "check the address and that the cluster is up") from None
    reports = Queue()
    remote = ray.remote(run_seed)
    done: dict[int, SeedOutcome] = {}
    waiting = list(enumerate(jobs))
    while waiting:  # in waves: a job that extends another job's run goes once that one is done
        wave = [(i, job) for i, job in waiting if job.after is None or job.after in done]
        waiting = [(i, job) for i, job in waiting if not (job.after is None or job.after in done)]
        submitted = []
        for index, job in wave:
            outcome = chain_outcome(job, done)
            if outcome is not None:
                done[index] = outcome
                continue
            if job.after is not None:
                job = replace(job, resume=done[job.after].run_path)
            cpus = job.recipe.torch_threads or job.torch_threads
            gpus = 1 if job.recipe.device == "cuda" else 0
            log_path = job.new_log_path()
            submitted.append((index, job, log_path, remote.options(
                num_cpus=cpus, num_gpus=gpus, max_retries=0).remote(index, job, log_path, reports)))
        pending = [ref for *_, ref in submitted]
        while pending:
            _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.25)
            try:
                while True:
                    index, report = reports.get_nowait()
                    on_report(index, report)
            except Empty:
                pass
        for index, job, log_path, ref in submitted:
            try:
                done[index] = ray.get(ref)
            except Exception as err:  # the task's worker died, or Ray lost it
                done[index] = SeedOutcome(job.seed, log_path, error=f"Ray task failed: {type(err).__name__}")
    return [done[i] for i in range(len(jobs))]
