"""Train one seed of a recipe into a run directory, or continue a stopped one."""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable
from pathlib import Path

import torch

from difo_cli import recipes
from difo_cli.engine.context import ProgressFn, RunSink, Trainer
from difo_cli.errors import RunError, WriteError
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import Recipe
from difo_cli.rl.evaluation import EvalResult
from difo_cli.runfiles.layout import RECIPE
from difo_cli.runfiles.rundir import RunDir
from difo_cli.runfiles.stopping import RunStopped
from difo_cli.versions import git_revision
from difo_cli.workflows.process import seed_everything
from difo_cli.workflows.spec import RunSpec, resolve

Budget = tuple[str, int]  # ("env_steps" or "batches", the total)


def make_trainer(spec: RunSpec, seed: int, sink: RunSink | None = None,
                 progress: ProgressFn | None = None) -> Trainer:
    """The spec's method's trainer for ``seed``, given only what it needs of the recipe and the run."""
    recipe = spec.recipe
    return METHODS[recipe.method.name].trainer(recipe.method, spec.context(seed, sink, progress))


def apply_process_settings(spec: RunSpec) -> None:
    """What a training process sets before it builds anything."""
    if spec.recipe.torch_threads:
        torch.set_num_threads(spec.recipe.torch_threads)
    # Weights that L2 decay or tiny gradients push below 1e-38 become subnormal, and CPU matmuls
    # on them run several times slower (BCO's policy slowed 2× within 20 iterations); flush them.
    torch.set_flush_denormal(True)


def _record_failure(run: RunDir, err: BaseException) -> None:
    """Record in the run how it ended (``stopped`` on a signal, else ``failed``), as far as the
    disk allows: the error itself is what the caller raises. A stop or a write error gets the
    line to print, with what to do next."""
    resume = f"`difo train --resume {run.path}`"
    if isinstance(err, RunStopped):
        if err.step is not None:
            err.message = (f"{run.path} by {err.signal_name} at step {err.step:,}, resume point written "
                           f"there; continue with {resume}")
        else:
            err.message = (f"{run.path} by {err.signal_name} ({err.why}), no new resume point; "
                           + (f"continue from the last one with {resume}" if run.has_resume_point()
                              else "it had none yet: train it again"))
        run.log_quietly(err.message)
    else:
        run.log_quietly(f"failed: {type(err).__name__}: {err}")
    try:
        run.finish("stopped" if isinstance(err, RunStopped) else "failed")
    except (WriteError, RunStopped):
        run.unlock()


def _run_trainer(run: RunDir, learn: Callable[[], EvalResult], trainer: Trainer) -> EvalResult:
    """Train; the run directory records the outcome, failures and stops too. A file that
    cannot be written (a full disk) is a WriteError that says how to continue."""
    try:
        try:
            result = learn()
        finally:
            trainer.close()
        run.finish("finished")
    except WriteError as err:
        _record_failure(run, err)
        raise WriteError(f"{err}; make room, then `difo train --resume {run.path}`") from None
    except BaseException as err:
        _record_failure(run, err)
        raise
    return result


def train(
    spec: RunSpec, seed: int, runs_root: Path, command: str, progress: ProgressFn | None = None,
    on_run_created: Callable[[RunDir], None] | None = None,
) -> tuple[RunDir, EvalResult]:
    """Train ``spec`` with ``seed`` into a new run directory."""
    apply_process_settings(spec)
    recipe, demos = spec.recipe, spec.demos
    run = RunDir.create(runs_root, recipe, seed, command, spec.device)
    if on_run_created is not None:
        on_run_created(run)
    run.update_meta(precision=spec.precision, torch_threads=torch.get_num_threads(),
                    demos={"dataset": recipe.demos.dataset, "n_trajectories": len(demos.trajectories),
                           "n_transitions": demos.n_transitions, "metadata": demos.metadata})
    try:
        seed_everything(seed)
        trainer = make_trainer(spec, seed, run, progress)
    except BaseException as err:
        _record_failure(run, err)
        raise
    return run, _run_trainer(run, trainer.learn, trainer)


def _check_resumable(run: RunDir, budget: Budget | None) -> Recipe:
    """The recipe the run continues with: its own, or at the larger ``budget`` (a finished run
    extended); a RunError when there is nothing to continue."""
    recipe, status = run.recipe(), run.status()
    if status == "running":
        raise RunError(f"{run.path} is still running; --resume continues a stopped or failed run")
    if budget is None:
        if status == "finished":
            raise RunError(f"{run.path} has finished; --resume continues a stopped or failed run, or "
                           f"extends a finished one with --set budget.{recipe.budget.unit}=N")
        return recipe
    unit, total = budget
    if unit != recipe.budget.unit:
        raise RunError(f"{run.path}: it counts {recipe.budget.unit.replace('_', ' ')}, not "
                       f"{unit.replace('_', ' ')}; extend it with --set budget.{recipe.budget.unit}=N")
    reached = max(run.progress(), recipe.budget.total if status == "finished" else 0)
    if total <= reached:
        raise RunError(f"{run.path}: budget.{unit}={total:,} is not past the {reached:,} the run "
                       "reached; give a larger one")
    return recipes.with_budget(recipe, total, str(run.path / RECIPE))


def resume(run: RunDir, datasets_root: Path, command: str, progress: ProgressFn | None = None,
           on_notice: Callable[[str], None] | None = None, budget: Budget | None = None) -> EvalResult:
    """Continue a stopped (killed) or failed run from its last usable resume point, in place;
    with ``budget`` (its unit and total), also a finished one, to that larger budget (its
    recipe.yaml then says it, and meta.json's ``extended`` lists each extension). ``on_notice``
    hears when the resume point is not the newest (damaged) or not at the run's last step, and
    why."""
    recipe = _check_resumable(run, budget)
    notice = run.check_resume_point()  # everything checked before anything is written
    meta, seed = run.meta(), run.seed()
    recorded = meta.get("precision")  # what the run trained with, whatever this device would pick
    spec = resolve(recipe, datasets_root, precision=recorded if recorded in ("fp32", "bf16") else None)
    apply_process_settings(spec)
    run.lock()  # from here on this process writes the run, and no other
    trainer: Trainer | None = None
    try:
        if _check_resumable(run, budget) != recipe:  # another process extended it before we held the lock
            raise RunError(f"{run.path} changed while this resume started; run the command again")
        meta = run.meta()
        point, reached = run.resume_point_step(), run.progress()
        if point < reached:
            notice = "; ".join(filter(None, [notice, (
                f"the resume point is at {point:,} {recipe.budget.unit.replace('_', ' ')} of the "
                f"{reached:,} the run reached: the rows after it are trained again")]))
        trainer = make_trainer(spec, seed, run, progress)
        if notice is not None:
            run.log(notice)
            if on_notice is not None:
                on_notice(notice)
        now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        changes: dict[str, object] = {}
        if budget is not None:
            old, unit = run.recipe().budget.total, recipe.budget.unit.replace("_", " ")
            run.write_recipe(recipe)
            run.log(f"extended from {old:,} to {recipe.budget.total:,} {unit}")
            changes["extended"] = [*meta.get("extended", []), {
                "from": old, "to": recipe.budget.total, "resume_point": point, "command": command, "at": now}]
        resumed = {"command": command, "git_revision": git_revision(), "at": now}
        run.update_meta(status="running", finished=None, host=socket.gethostname(), pid=os.getpid(),
                        resumed=[*meta.get("resumed", []), resumed], **changes)
    except BaseException:
        if trainer is not None:
            trainer.close()
        run.unlock()
        raise
    return _run_trainer(run, lambda: trainer.learn(resume=True), trainer)
