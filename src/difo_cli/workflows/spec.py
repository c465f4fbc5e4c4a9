"""A recipe resolved once into everything a run of it needs (as CleanRL derives its values from
``args`` in one place): the task with its action noise, the demos checked against it, the
device and precision, the schedule. Every fit check of method × backend × observation kind ×
demo kind is made here or in the recipe's own validation, so a refusal comes before anything
is written; the commands, the launchers' workers and ``resume`` each resolve a recipe once and
pass the spec down."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch

from difo_cli.data import DemoSet
from difo_cli.engine.context import Precision, ProgressFn, RunSink, Schedule, TrainContext
from difo_cli.envs.registry import TaskSpec
from difo_cli.errors import RunError
from difo_cli.recipes import Recipe
from difo_cli.workflows.inputs import DemoCache, load_task_demos
from difo_cli.workflows.process import resolve_device


@dataclass(frozen=True)
class RunSpec:
    """A validated recipe and what it resolves to on this machine."""

    recipe: Recipe
    task: TaskSpec
    demos: DemoSet
    device: str
    precision: Precision

    @property
    def schedule(self) -> Schedule:
        r = self.recipe
        return Schedule(r.budget.total, r.budget.unit, r.log_every, r.eval.every, r.eval.episodes,
                        r.eval.deterministic, r.checkpoint.every, tuple(r.checkpoint.at_fractions))

    def context(self, seed: int, sink: RunSink | None = None,
                progress: ProgressFn | None = None) -> TrainContext:
        """What the method's trainer is given for one seed: never the recipe itself."""
        return TrainContext(self.task, self.demos, self.recipe.rl, seed, self.device, self.schedule,
                            self.precision, self.recipe.compile, sink, progress)


def resolve(recipe: Recipe, datasets_root: Path, device: str | None = None,
            precision: Precision | None = None, demo_cache: DemoCache | None = None) -> RunSpec:
    """The recipe's spec; ``device`` and ``precision`` as given (a resumed run keeps what it
    trained with), else as the recipe asks on this machine; demo sets from ``demo_cache`` when
    several recipes are resolved together. A RunError or DataError says what does not fit."""
    device = device or resolve_device(recipe.device)
    if recipe.precision == "bf16" and device == "cuda" and not torch.cuda.is_bf16_supported():
        raise RunError("recipe key 'precision' is 'bf16' but this CUDA device has no bf16; use fp32")
    task, demos = load_task_demos(recipe, datasets_root, demo_cache)
    return RunSpec(recipe, task, demos, device,
                   precision or resolve_precision(recipe.precision, device, task))


def fast_bf16(device: str) -> bool:
    """bf16 matmuls run fast here: a CPU with AMX, or a CUDA device of compute capability 8+."""
    if device == "cuda":
        return torch.cuda.is_bf16_supported() and torch.cuda.get_device_capability()[0] >= 8
    amx = getattr(torch.cpu, "_is_amx_tile_supported", None)
    return bool(amx and amx())


def resolve_precision(precision: str, device: str, task: TaskSpec) -> Precision:
    """``auto``: bf16 for vector tasks where bf16 is fast (the MLP U-Net's passes ran 3× faster on
    this project's AMX CPU, and learning was unchanged: docs/benchmarks.md, issue 14); fp32 for
    pixels (the 2D U-Net's small convolutions gained nothing) and elsewhere."""
    if precision == "auto":
        return "bf16" if fast_bf16(device) and not task.pixels else "fp32"
    return "bf16" if precision == "bf16" else "fp32"
