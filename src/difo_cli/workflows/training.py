"""Train one seed of a recipe into a run directory, or continue a stopped one."""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

import torch

from difo_cli.data import DemoSet
from difo_cli.envs.registry import TaskSpec
from difo_cli.errors import RunError
from difo_cli.methods.adversarial import AdversarialTrainer
from difo_cli.methods.base import make_normalizer
from difo_cli.methods.bc import BCTrainer
from difo_cli.methods.bco import BCOTrainer
from difo_cli.methods.recording import ProgressFn
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import Recipe
from difo_cli.rl.evaluation import EvalResult
from difo_cli.runs import RunDir, resolve_device, seed_everything
from difo_cli.workflows.inputs import load_task_demos


class Trainer(Protocol):
    def learn(self, resume_from: RunDir | None = None) -> EvalResult: ...

    def close(self) -> None: ...


def make_trainer(
    recipe: Recipe, task: TaskSpec, demos: DemoSet, seed: int, device: str, run: RunDir | None,
    progress: ProgressFn | None,
) -> Trainer:
    """The method's trainer: the shared adversarial loop, or BCO's or BC's own."""
    method = METHODS[recipe.method.name]
    if method.trainer == "bc":
        return BCTrainer(recipe, task, demos, seed, device, run, progress)
    if method.trainer == "bco":
        return BCOTrainer(recipe, task, demos, seed, device, run, progress)
    obs = task.obs_space
    discriminator = method.build(recipe.method, obs, make_normalizer(obs, demos.obs_pairs()))
    return AdversarialTrainer(recipe, task, demos, discriminator, seed, device, run, progress)


def _prepare(recipe: Recipe) -> str:
    """Per-process settings of a training run; returns its device."""
    device = resolve_device(recipe.device)
    if recipe.precision == "bf16" and device == "cuda" and not torch.cuda.is_bf16_supported():
        raise RunError("recipe key 'precision' is 'bf16' but this CUDA device has no bf16; use fp32")
    if recipe.torch_threads:
        torch.set_num_threads(recipe.torch_threads)
    # Weights that L2 decay or tiny gradients push below 1e-38 become subnormal, and CPU matmuls
    # on them run several times slower (BCO's policy slowed 2× within 20 iterations); flush them.
    torch.set_flush_denormal(True)
    return device


def _run_trainer(run: RunDir, learn: Callable[[], EvalResult], trainer: Trainer) -> EvalResult:
    """Train; the run directory records the outcome, failures too."""
    try:
        result = learn()
    except BaseException as err:
        run.log(f"failed: {type(err).__name__}: {err}")
        run.finish("failed")
        raise
    finally:
        trainer.close()
    run.finish("finished")
    return result


def train(
    recipe: Recipe, seed: int, runs_root: Path, datasets_root: Path, command: str,
    progress: ProgressFn | None = None, on_run_created: Callable[[RunDir], None] | None = None,
) -> tuple[RunDir, EvalResult]:
    """Train ``recipe`` with ``seed`` into a new run directory."""
    device = _prepare(recipe)
    task, demos = load_task_demos(recipe, datasets_root)
    run = RunDir.create(runs_root, recipe, seed, command, device)
    if on_run_created is not None:
        on_run_created(run)
    run.update_meta(demos={"dataset": recipe.demos.dataset, "n_trajectories": len(demos.trajectories),
                           "n_transitions": demos.n_transitions, "metadata": demos.metadata})
    try:
        seed_everything(seed)
        trainer = make_trainer(recipe, task, demos, seed, device, run, progress)
    except BaseException as err:
        run.log(f"failed: {type(err).__name__}: {err}")
        run.finish("failed")
        raise
    return run, _run_trainer(run, trainer.learn, trainer)


def resume(run: RunDir, datasets_root: Path, command: str,
           progress: ProgressFn | None = None) -> EvalResult:
    """Continue a stopped (killed) or failed run from its last resume point, in place."""
    status = run.status()
    if status in ("running", "finished"):
        why = "is still running" if status == "running" else "has finished"
        raise RunError(f"{run.path} {why}; --resume continues a stopped or failed run")
    run.check_resume_point()
    recipe, meta, seed = run.recipe(), run.meta(), run.seed()
    device = _prepare(recipe)
    task, demos = load_task_demos(recipe, datasets_root)
    trainer = make_trainer(recipe, task, demos, seed, device, run, progress)
    run.update_meta(status="running", finished=None, host=socket.gethostname(), pid=os.getpid(),
                    resumed=[*meta.get("resumed", []), {"command": command,
                                                        "at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}])
    return _run_trainer(run, lambda: trainer.learn(resume_from=run), trainer)
