"""What every trainer records the same way, and when: metrics rows, evaluations, best/last
checkpoints, resume points and progress reports on one schedule, so the adversarial loop, BCO
and BC write identical run directories and none of them carries its own copy of the schedule."""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, NoReturn, Protocol

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from difo_cli.engine.context import Progress, ResumePoint, TrainContext
from difo_cli.engine.resume import restore_rng, rng_state
from difo_cli.rl.agents import Agent, derived_seed, make_vec_env
from difo_cli.rl.evaluation import EvalResult, evaluate
from difo_cli.runfiles import stopping

EVAL_STREAM = 1  # derived_seed(seed, EVAL_STREAM) seeds the evaluation envs
RESUME_STREAM = 2  # derived_seed(seed, RESUME_STREAM, steps) reseeds envs on resume


class Recorded(Protocol):
    """What a trainer shows the recorder: the agent to evaluate, the modules a checkpoint holds,
    its metrics since the last row, its resume point, and its training-episode statistics."""

    @property
    def agent(self) -> Agent: ...

    def checkpoint_modules(self) -> dict[str, nn.Module]: ...

    def metrics_row(self) -> dict[str, Any]: ...

    def resume_point(self) -> ResumePoint: ...

    def train_stats(self) -> tuple[float, float]: ...


SourceState = Callable[[], tuple[dict[str, np.ndarray], dict[str, Any]]]


@dataclass
class HeldPoint:
    """A safe point's resume point kept in memory (see :meth:`Recorder.hold`): copies of its
    tensors, RNGs and schedule, and where to read the arrays from when it is written."""

    steps: int
    tensors: dict[str, Any]
    recorder: dict[str, Any]
    source_state: SourceState


def mean_or_nan(values: Iterable[float]) -> float:
    values = list(values)
    return float(np.mean(values)) if values else float("nan")


class Recorder:
    """Writes a trainer's records to its sink (nothing when there is none), reports progress,
    and runs the schedule (:meth:`after_round`, :meth:`checkpoint_if_due`, :meth:`finish`).

    Evaluation runs on its own envs, seeded apart from the training envs; after each one the
    ``last`` checkpoint is written and, when the task's metric improved, ``best``.
    """

    def __init__(self, ctx: TrainContext) -> None:
        self.schedule, self.task, self.sink, self.progress = ctx.schedule, ctx.task, ctx.sink, ctx.progress
        self.total_steps = self.schedule.total
        self.column = self.schedule.unit  # env_steps or batches, in metrics.jsonl and eval.csv
        self.unit = self.column.replace("_", " ")
        self.eval_venv: VecEnv = make_vec_env(ctx.task, min(self.schedule.eval_episodes, 10),
                                               derived_seed(ctx.seed, EVAL_STREAM))
        self.start = time.perf_counter()
        self.best_metric = -math.inf
        self.last_eval: EvalResult | None = None
        self.last_eval_step = -1
        self.last_log_step = -1
        self.next_log = self.schedule.log_every
        self.next_eval = self.schedule.eval_every
        self.next_checkpoint = self.schedule.checkpoint_every
        self.fractions_kept: list[float] = []
        self.last_resume_step = -1
        self.held: HeldPoint | None = None

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def steps_per_s(self, steps: int) -> float:
        return steps / max(self.elapsed(), 1e-9)

    # ----------------------------------------------------------------- the schedule

    def after_round(self, steps: int, trainer: Recorded, done: bool = False,
                    checkpoint: bool = True) -> None:
        """What is due after a round that ended at ``steps``: a metrics row, an evaluation, a
        resume point (unless ``checkpoint`` is False because the trainer saves its own at a
        safer moment), then a progress report. ``done`` (the budget is reached) forces the row,
        the evaluation and the resume point."""
        if steps >= self.next_log or done:
            self.write_metrics(steps, trainer.metrics_row())
        if steps >= self.next_eval or done:
            self.evaluate(trainer, steps)
        if done:
            self.save_last_resume_point(steps, trainer)
        elif checkpoint:
            self.checkpoint_if_due(steps, trainer)
        self.report(steps, *trainer.train_stats())

    def checkpoint_if_due(self, steps: int, trainer: Recorded) -> None:
        """At a safe point (a resume point taken here is complete): one when the schedule says,
        or when the process was asked to stop (see :mod:`difo_cli.runfiles.stopping`), then the stop."""
        if steps >= self.next_checkpoint:
            while self.next_checkpoint <= steps:
                self.next_checkpoint += self.schedule.checkpoint_every
            self.save_resume_point(steps, trainer.resume_point())
        if stopping.requested() is not None:
            self.stop(steps, trainer)

    def stop(self, steps: int, trainer: Recorded) -> None:
        """Stop at this safe point: a resume point here (off the schedule, which it leaves as it
        was, so the resumed run keeps the same schedule), then :class:`stopping.RunStopped`.
        Before the first step there is nothing to keep."""
        if steps > 0 and self.sink is not None and self.last_resume_step != steps:
            self.save_resume_point(steps, trainer.resume_point())
        raise self._stopped_at(steps)

    def _stopped_at(self, steps: int) -> stopping.RunStopped:
        """The stop at this safe point, at its step if a resume point is on disk there."""
        return stopping.at_safe_point(steps if self.last_resume_step == steps else None)

    def finish(self, steps: int, trainer: Recorded) -> EvalResult:
        """The last metrics row, evaluation and resume point, unless written already."""
        if self.last_log_step != steps:
            self.write_metrics(steps, trainer.metrics_row())
        result = (self.evaluate(trainer, steps) if self.last_eval is None or self.last_eval_step != steps
                  else self.last_eval)
        self.save_last_resume_point(steps, trainer)
        return result

    def save_last_resume_point(self, steps: int, trainer: Recorded) -> None:
        """The resume point at the budget, after the last evaluation, so that the finished run
        can be extended to a larger budget from exactly where it ended."""
        if self.sink is not None and self.last_resume_step != steps:
            self.save_resume_point(steps, trainer.resume_point())

    # ----------------------------------------------------------------- resume points

    def state(self) -> dict[str, Any]:
        """The schedule and the best metric so far, for a resume point."""
        return {"elapsed": self.elapsed(), "best_metric": self.best_metric,
                "last_eval": None if self.last_eval is None else list(self.last_eval),
                "last_eval_step": self.last_eval_step, "last_log_step": self.last_log_step,
                "next_log": self.next_log, "next_eval": self.next_eval,
                "next_checkpoint": self.next_checkpoint, "fractions_kept": self.fractions_kept}

    def save_resume_point(self, steps: int, point: ResumePoint) -> None:
        """A trainer's resume point, with the global RNGs and this recorder's schedule added."""
        self._write_resume_point(steps, {**point.tensors, "rng": rng_state()}, point.arrays,
                                 {"recorder": self.state(), **point.state})

    def _write_resume_point(self, steps: int, tensors: dict[str, Any], arrays: dict[str, np.ndarray],
                            state: dict[str, Any]) -> None:
        if self.sink is None:
            return
        self.sink.save_resume_point(steps, tensors, arrays, state)
        self.last_resume_step = steps
        self.sink.log(f"resume point at {steps} {self.unit}")

    def hold(self, steps: int, tensors: dict[str, Any], source_state: SourceState) -> None:
        """Keep this safe point's resume point in memory, to write if the run must stop before
        its next safe point (:meth:`write_held`). The tensors, RNGs and schedule are copied, as
        training changes them in place after the rollout; the arrays (the agent's transitions)
        are read from ``source_state`` when written: they are then the newer transitions of the
        same policy, as complete a history for a resumed run as the held ones."""
        if self.sink is not None:
            self.held = HeldPoint(steps, {**copy.deepcopy(tensors), "rng": rng_state()},
                                  copy.deepcopy(self.state()), source_state)

    def write_held(self) -> None:
        """Write the held resume point, unless there is none, one is on disk at its step, or it
        is the first step's (nothing to keep)."""
        held = self.held
        if held is None or held.steps == 0 or self.last_resume_step == held.steps:
            return
        arrays, state = held.source_state()
        self._write_resume_point(held.steps, held.tensors, arrays, {"recorder": held.recorder, **state})

    def stop_at_held(self) -> NoReturn:
        """Stop at the held safe point, as :meth:`stop` would have there: its resume point
        written (if not on disk already), then :class:`stopping.RunStopped`."""
        if self.held is None:
            raise RuntimeError("no resume point is held")
        self.write_held()
        raise self._stopped_at(self.held.steps)

    def load_resume_point(self) -> ResumePoint:
        """Restore the schedule and the global RNGs from the sink's resume point and forget what
        was recorded after it; the trainer restores its own parts from what is returned."""
        if self.sink is None:
            raise RuntimeError("resuming needs a run to resume from")
        tensors, arrays, state = self.sink.load_resume_point()
        self.restore(state["recorder"])
        self.sink.rewind(int(state["step"]), self.column)
        restore_rng(tensors["rng"])
        return ResumePoint(tensors, arrays, state)

    def restore(self, state: dict[str, Any]) -> None:
        self.start = time.perf_counter() - state["elapsed"]
        self.best_metric = state["best_metric"]
        self.last_eval = None if state["last_eval"] is None else EvalResult(*state["last_eval"])
        self.last_eval_step, self.last_log_step = state["last_eval_step"], state["last_log_step"]
        self.next_log, self.next_eval = state["next_log"], state["next_eval"]
        self.next_checkpoint = state["next_checkpoint"]
        self.fractions_kept = list(state["fractions_kept"])

    # ----------------------------------------------------------------- records

    def write_metrics(self, steps: int, row: dict[str, Any]) -> None:
        """Append ``row`` under ``steps`` (with wall time) and schedule the next log."""
        self.last_log_step = steps
        while self.next_log <= steps:
            self.next_log += self.schedule.log_every
        if self.sink is not None:
            self.sink.append_metrics({self.column: steps, "wall_s": self.elapsed(),
                                      "train/steps_per_s": self.steps_per_s(steps), **row})

    def evaluate(self, trainer: Recorded, steps: int) -> EvalResult:
        """Evaluate the trainer's agent, record it, checkpoint its modules (``<name>.pt``)."""
        s = self.schedule
        result = evaluate(trainer.agent, self.eval_venv, s.eval_episodes, s.eval_deterministic)
        self.last_eval, self.last_eval_step = result, steps
        while self.next_eval <= steps:
            self.next_eval += s.eval_every
        if self.sink is None:
            return result
        self.write_held()  # it copies the best and last checkpoints as they were at its step
        self.sink.append_eval({**result._asdict(), self.column: steps, "wall_s": self.elapsed()})
        trainer_state = {self.column: steps, "eval": result._asdict()}
        state_dicts = {name: module.state_dict() for name, module in trainer.checkpoint_modules().items()}
        self.sink.save_checkpoint("last", state_dicts, trainer_state)
        metric = result.success_rate if self.task.metric == "success" else result.return_mean
        if metric > self.best_metric:
            self.best_metric = metric
            self.sink.save_checkpoint("best", state_dicts, trainer_state)
        for fraction in s.checkpoint_fractions:
            if steps >= fraction * self.total_steps and fraction not in self.fractions_kept:
                self.fractions_kept.append(fraction)
                self.sink.save_checkpoint(f"at-{round(fraction * 100)}pct", state_dicts, trainer_state)
        self.sink.log(f"eval at {steps} {self.unit}: return {result.return_mean:.3f} "
                      f"success {result.success_rate:.3f}")
        return result

    def report(self, steps: int, train_success_rate: float, train_return_mean: float) -> None:
        if self.progress is not None:
            self.progress(Progress(steps, self.total_steps, self.steps_per_s(steps), train_success_rate,
                                   train_return_mean, self.last_eval, self.unit, self.last_eval_step))

    def close(self) -> None:
        self.eval_venv.close()
