"""Run many training jobs at once, each in its own process and run directory: on this
machine (``spawn``ed processes, at most ``workers`` at a time) or as Ray tasks on a cluster.

A job failing, or its process dying, never stops the others: its outcome says what went wrong
and where its log is. Every job writes its output to ``<runs>/<recipe>/logs/s<seed>-<stamp>.log``
and reports progress through a queue, so the caller can draw one live table for all of them.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from difo_cli.errors import DifoError, clip
from difo_cli.methods.context import Progress
from difo_cli.recipes import Recipe
from difo_cli.rl.evaluation import EvalResult


@dataclass(frozen=True)
class SeedJob:
    recipe: Recipe
    seed: int
    runs_root: Path
    datasets_root: Path
    command: str
    torch_threads: int
    resume: Path | None = None  # continue this stopped run instead of starting a new one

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

    from difo_cli.runs import RunDir
    from difo_cli.workflows.training import resume, train

    torch.set_num_threads(job.recipe.torch_threads or job.torch_threads)
    last_put: list[Any] = [0.0, None]  # when, and with which evaluation

    def report(p: Progress) -> None:
        """At most two reports a second, but every new evaluation and the last step."""
        now = time.monotonic()
        if now - last_put[0] >= 0.5 or p.steps >= p.total_steps or p.last_eval is not last_put[1]:
            last_put[:] = [now, p.last_eval]
            reports.put((index, p))

    try:
        if job.resume is not None:
            run = RunDir(job.resume)
            reports.put((index, run.path))
            result = resume(run, job.datasets_root, job.command, report)
        else:
            run, result = train(job.recipe, job.seed, job.runs_root, job.datasets_root, job.command,
                                report, on_run_created=lambda run: reports.put((index, run.path)))
    except Exception as err:
        traceback.print_exc(file=log)
        return SeedOutcome(job.seed, log_path, error=f"{type(err).__name__}: {err}")
    print(f"seed {job.seed}: {run.path}", file=log)
    return SeedOutcome(job.seed, log_path, run.path, result)


def _worker(index: int, job: SeedJob, log_path: Path, reports: Any) -> None:
    reports.put((index, run_seed(index, job, log_path, reports)))


def run_local(jobs: Sequence[SeedJob], workers: int, on_report: OnReport) -> list[SeedOutcome]:
    """Run ``jobs``, at most ``workers`` at a time, each in its own process; outcomes in the
    order of ``jobs``, reports keyed by job index. A process that dies without reporting
    (killed, out of memory) is a failed job, and the others carry on."""
    ctx = mp.get_context("spawn")
    reports = ctx.Queue()
    pending = list(enumerate(jobs))
    running: dict[int, tuple[Any, Path]] = {}
    outcomes: dict[int, SeedOutcome] = {}
    found_dead: set[int] = set()  # dead at one check; failed if still unreported at the next
    while pending or running:
        while pending and len(running) < workers:
            index, job = pending.pop(0)
            log_path = job.new_log_path()
            proc = ctx.Process(target=_worker, args=(index, job, log_path, reports), daemon=False)
            proc.start()
            running[index] = (proc, log_path)
        try:
            index, report = reports.get(timeout=0.25)
        except queue.Empty:
            for index, (proc, log_path) in list(running.items()):
                if proc.is_alive():
                    continue
                if index in found_dead:
                    proc.join()
                    outcomes[index] = SeedOutcome(jobs[index].seed, log_path,
                                                  error=f"worker died (exit code {proc.exitcode})")
                    del running[index]
                found_dead.add(index)
            continue
        if isinstance(report, SeedOutcome):
            outcomes[index] = report
            proc, _ = running.pop(index)
            proc.join()
        else:
            on_report(index, report)
    return [outcomes[i] for i in range(len(jobs))]


def run_ray(jobs: Sequence[SeedJob], address: str | None, on_report: OnReport) -> list[SeedOutcome]:
    """Submit ``jobs`` as Ray tasks to the cluster at ``address`` (``None``: Ray's own lookup,
    ``RAY_ADDRESS`` or a local instance). Each task asks for the recipe's torch threads as CPUs
    and a GPU when the recipe says ``device: cuda``; run directories and logs are written where
    the paths point, so on several machines ``--runs`` and ``--datasets`` must be a shared
    filesystem. Outcomes come back in the order of ``jobs``."""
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
    refs, logs = [], []
    for index, job in enumerate(jobs):
        cpus = job.recipe.torch_threads or job.torch_threads
        gpus = 1 if job.recipe.device == "cuda" else 0
        logs.append(job.new_log_path())
        refs.append(remote.options(num_cpus=cpus, num_gpus=gpus, max_retries=0).remote(
            index, job, logs[-1], reports))
    pending = list(refs)
    while pending:
        _, pending = ray.wait(pending, num_returns=len(pending), timeout=0.25)
        try:
            while True:
                index, report = reports.get_nowait()
                on_report(index, report)
        except Empty:
            pass
    outcomes = []
    for job, ref, log_path in zip(jobs, refs, logs, strict=True):
        try:
            outcomes.append(ray.get(ref))
        except Exception as err:  # the task's worker died, or Ray lost it
            outcomes.append(SeedOutcome(job.seed, log_path, error=f"Ray task failed: {type(err).__name__}"))
    return outcomes
