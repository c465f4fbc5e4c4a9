"""What a trainer is given, and what it promises: the narrow interface between the methods and
the workflow that runs them. A trainer never sees a recipe or a run directory; it gets the task,
the demos, its RL settings, a :class:`Schedule` and a :class:`RunSink` (which ``RunDir``
implements), so methods import nothing above them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple, Protocol

import numpy as np

from difo_cli.data import DemoSet
from difo_cli.envs.registry import TaskSpec
from difo_cli.rl.agents import RLConfig
from difo_cli.rl.evaluation import EvalResult


@dataclass(frozen=True)
class Schedule:
    """When to log, evaluate and keep checkpoints, counted in ``unit`` (env steps or BC's
    batches) up to ``total``."""

    total: int
    unit: str
    log_every: int
    eval_every: int
    eval_episodes: int
    eval_deterministic: bool
    checkpoint_every: int
    checkpoint_fractions: tuple[float, ...]


class ResumePoint(NamedTuple):
    """A resume point's three parts: tensors (``weights_only`` loadable), NumPy arrays
    (``allow_pickle=False``), and JSON state (with its ``step``)."""

    tensors: dict[str, Any]
    arrays: dict[str, np.ndarray]
    state: dict[str, Any]


class RunSink(Protocol):
    """Where a trainer's records go (``runs.RunDir``)."""

    def append_metrics(self, row: dict[str, Any]) -> None: ...

    def append_eval(self, row: dict[str, Any]) -> None: ...

    def save_checkpoint(self, name: str, state_dicts: dict[str, dict[str, Any]],
                        trainer_state: dict[str, Any]) -> None: ...

    def save_resume_point(self, step: int, tensors: dict[str, Any], arrays: dict[str, np.ndarray],
                          state: dict[str, Any]) -> None: ...

    def load_resume_point(self) -> tuple[dict[str, Any], dict[str, np.ndarray], dict[str, Any]]: ...

    def rewind(self, step: int, unit: str) -> None: ...

    def log(self, message: str) -> None: ...


class Progress(NamedTuple):
    """One progress report; ``unit`` is what ``steps`` counts (env steps, or BC's batches), and
    ``eval_steps`` where ``last_eval`` was taken: an evaluation is new when that moves (equality
    of results cannot tell, NaN success on return tasks never equals itself)."""

    steps: int
    total_steps: int
    steps_per_s: float
    train_success_rate: float
    train_return_mean: float
    last_eval: EvalResult | None
    unit: str = "env steps"
    eval_steps: int = -1


ProgressFn = Callable[[Progress], None]
Precision = Literal["fp32", "bf16"]


@dataclass(frozen=True)
class TrainContext:
    """Everything a trainer needs besides its method's config. ``sink`` None trains without
    writing anything (benchmarks); ``progress`` is called after every round."""

    task: TaskSpec
    demos: DemoSet
    rl: RLConfig
    seed: int
    device: str
    schedule: Schedule
    precision: Precision = "fp32"
    compile: bool = False
    sink: RunSink | None = None
    progress: ProgressFn | None = None


class Trainer(Protocol):
    def learn(self, resume: bool = False) -> EvalResult:
        """Train to the schedule's total (with ``resume``: the rest of it, from the sink's
        resume point); the final evaluation."""
        ...

    def close(self) -> None: ...
