"""What every trainer records the same way: metrics rows, evaluations, best/last checkpoints
and progress reports, so the adversarial loop, BCO and BC write identical run directories."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from difo_cli.methods.resume import restore_rng, rng_state
from difo_cli.rl.agents import derived_seed, make_vec_env
from difo_cli.rl.evaluation import EvalResult, evaluate

if TYPE_CHECKING:  # run-time imports would cycle: recipes → method registry → trainers
    from difo_cli.envs.registry import TaskSpec
    from difo_cli.recipes import Recipe
    from difo_cli.runs import RunDir

EVAL_STREAM = 1  # derived_seed(seed, EVAL_STREAM) seeds the evaluation envs
RESUME_STREAM = 2  # derived_seed(seed, RESUME_STREAM, steps) reseeds envs on resume


class Progress(NamedTuple):
    """One progress report; ``unit`` is what ``steps`` counts (env steps, or BC's batches)."""

    steps: int
    total_steps: int
    steps_per_s: float
    train_success_rate: float
    train_return_mean: float
    last_eval: EvalResult | None
    unit: str = "env steps"


ProgressFn = Callable[[Progress], None]


def mean_or_nan(values: Iterable[float]) -> float:
    values = list(values)
    return float(np.mean(values)) if values else float("nan")


class Recorder:
    """Writes a trainer's run directory (nothing when ``run`` is None) and reports progress.

    Evaluation runs on its own envs, seeded apart from the training envs; after each one the
    ``last`` checkpoint is written and, when the task's metric improved, ``best``.
    """

    def __init__(self, recipe: Recipe, task: TaskSpec, seed: int, run: RunDir | None,
                 progress: ProgressFn | None, total_steps: int, unit: str = "env steps") -> None:
        self.recipe, self.task, self.run, self.progress = recipe, task, run, progress
        self.total_steps, self.unit = total_steps, unit
        self.column = unit.replace(" ", "_")  # env_steps or batches, in metrics.jsonl and eval.csv
        self.eval_venv: VecEnv = make_vec_env(task, min(recipe.eval.episodes, 10),
                                               derived_seed(seed, EVAL_STREAM))
        self.start = time.perf_counter()
        self.best_metric = -math.inf
        self.last_eval: EvalResult | None = None
        self.last_eval_step = -1
        self.last_log_step = -1
        self.next_log = recipe.log_every
        self.next_eval = recipe.eval.every
        self.next_checkpoint = recipe.checkpoint.every
        self.fractions_kept: list[float] = []

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def steps_per_s(self, steps: int) -> float:
        return steps / max(self.elapsed(), 1e-9)

    def log_due(self, steps: int) -> bool:
        return steps >= self.next_log

    def eval_due(self, steps: int) -> bool:
        return steps >= self.next_eval

    def checkpoint_due(self, steps: int) -> bool:
        """A resume point is due; the caller saves one and the next is scheduled."""
        if steps < self.next_checkpoint:
            return False
        while self.next_checkpoint <= steps:
            self.next_checkpoint += self.recipe.checkpoint.every
        return True

    def state(self) -> dict[str, Any]:
        """The schedule and the best metric so far, for a resume point."""
        return {"elapsed": self.elapsed(), "best_metric": self.best_metric,
                "last_eval": None if self.last_eval is None else list(self.last_eval),
                "last_eval_step": self.last_eval_step, "last_log_step": self.last_log_step,
                "next_log": self.next_log, "next_eval": self.next_eval,
                "next_checkpoint": self.next_checkpoint, "fractions_kept": self.fractions_kept}

    def save_resume_point(self, steps: int, tensors: dict[str, Any], arrays: dict[str, np.ndarray],
                          state: dict[str, Any]) -> None:
        """A trainer's resume point, with the global RNGs and this recorder's schedule added."""
        if self.run is None:
            return
        self.run.save_resume_point(steps, {**tensors, "rng": rng_state()}, arrays,
                                   {"recorder": self.state(), **state})
        self.run.log(f"resume point at {steps} {self.unit}")

    def load_resume_point(self, run: RunDir) -> tuple[dict[str, Any], dict[str, np.ndarray], dict[str, Any]]:
        """Restore the schedule and the global RNGs from ``run``'s resume point and forget what
        was recorded after it; the trainer restores its own parts from what is returned."""
        tensors, arrays, state = run.load_resume_point()
        self.restore(state["recorder"])
        run.rewind(int(state["step"]), self.column)
        restore_rng(tensors["rng"])
        return tensors, arrays, state

    def restore(self, state: dict[str, Any]) -> None:
        self.start = time.perf_counter() - state["elapsed"]
        self.best_metric = state["best_metric"]
        self.last_eval = None if state["last_eval"] is None else EvalResult(*state["last_eval"])
        self.last_eval_step, self.last_log_step = state["last_eval_step"], state["last_log_step"]
        self.next_log, self.next_eval = state["next_log"], state["next_eval"]
        self.next_checkpoint = state["next_checkpoint"]
        self.fractions_kept = list(state["fractions_kept"])

    def write_metrics(self, steps: int, row: dict[str, Any]) -> None:
        """Append ``row`` under ``steps`` (with wall time) and schedule the next log."""
        self.last_log_step = steps
        while self.next_log <= steps:
            self.next_log += self.recipe.log_every
        if self.run is not None:
            self.run.append_metrics({self.column: steps, "wall_s": self.elapsed(),
                                     "train/steps_per_s": self.steps_per_s(steps), **row})

    def evaluate(self, agent: BaseAlgorithm, steps: int, modules: dict[str, nn.Module],
                 state: dict[str, Any] | None = None) -> EvalResult:
        """Evaluate ``agent``, record it, checkpoint ``modules`` (each as ``<name>.pt``)."""
        result = evaluate(agent, self.eval_venv, self.recipe.eval.episodes, self.recipe.eval.deterministic)
        self.last_eval, self.last_eval_step = result, steps
        while self.next_eval <= steps:
            self.next_eval += self.recipe.eval.every
        if self.run is None:
            return result
        self.run.append_eval({**result._asdict(), self.column: steps, "wall_s": self.elapsed()})
        trainer_state = {self.column: steps, "eval": result._asdict(), **(state or {})}
        state_dicts = {name: module.state_dict() for name, module in modules.items()}
        self.run.save_checkpoint("last", state_dicts, trainer_state)
        metric = result.success_rate if self.task.metric == "success" else result.return_mean
        if metric > self.best_metric:
            self.best_metric = metric
            self.run.save_checkpoint("best", state_dicts, trainer_state)
        for fraction in self.recipe.checkpoint.at_fractions:
            if steps >= fraction * self.total_steps and fraction not in self.fractions_kept:
                self.fractions_kept.append(fraction)
                self.run.save_checkpoint(f"at-{round(fraction * 100)}pct", state_dicts, trainer_state)
        self.run.log(f"eval at {steps} {self.unit}: return {result.return_mean:.3f} "
                     f"success {result.success_rate:.3f}")
        return result

    def report(self, steps: int, train_success_rate: float, train_return_mean: float) -> None:
        if self.progress is not None:
            self.progress(Progress(steps, self.total_steps, self.steps_per_s(steps), train_success_rate,
                                   train_return_mean, self.last_eval, self.unit))

    def close(self) -> None:
        self.eval_venv.close()
