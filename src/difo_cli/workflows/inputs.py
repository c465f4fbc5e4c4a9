"""Which task and demos a recipe trains on, checked against each other."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from difo_cli import data
from difo_cli.data import DemoSet
from difo_cli.engine.settings import state_normalizer_of
from difo_cli.envs.registry import TaskSpec, get_task
from difo_cli.errors import DataError, RecipeError, clip
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import Recipe


def task_of(recipe: Recipe) -> TaskSpec:
    """The recipe's task, with its ``action_noise`` when the recipe sets one."""
    task = get_task(recipe.task)
    return task if recipe.action_noise is None else replace(task, action_noise=recipe.action_noise)


class DemoCache:
    """Demo sets read once for the recipes of one launch: a sweep's recipes that name the same
    set for the same task share its load, and each then takes its own trajectories and checks."""

    def __init__(self) -> None:
        self._sets: dict[tuple[str, Path, str], DemoSet] = {}

    def load(self, ref: str, datasets_root: Path, task: TaskSpec) -> DemoSet:
        key = (ref, datasets_root.resolve(), task.name)
        if key not in self._sets:
            self._sets[key] = data.load_demos(ref, datasets_root, task.flatten, hint=task.collect_command)
        return self._sets[key]


def load_task_demos(recipe: Recipe, datasets_root: Path,
                    cache: DemoCache | None = None) -> tuple[TaskSpec, DemoSet]:
    """The recipe's task and demos, checked against each other; state-only unless the
    method is one that may read expert actions."""
    task = task_of(recipe)
    check_method_fits_task(recipe, task)
    demos = (cache or DemoCache()).load(recipe.demos.dataset, datasets_root, task)
    if not recipe.demos.allow_other_task:
        check_demos_task(demos, recipe.demos.dataset, task)
    demos = demos.take(recipe.demos.n_trajectories)
    if not METHODS[recipe.method.name].uses_expert_actions:
        demos = demos.without_actions()
    elif not demos.has_actions:
        raise DataError(f"{recipe.demos.dataset}: {recipe.method.name} reads the expert's actions and "
                        "these demos have none; give it demos with actions (difo collect records them)")
    return task, demos


def check_method_fits_task(recipe: Recipe, task: TaskSpec) -> None:
    """Methods and method settings that only vector states take (recipes cannot see the task
    registry), refused before anything is written."""
    why = METHODS[recipe.method.name].vector_only
    if task.pixels and why is not None:
        raise RecipeError(f"recipe {recipe.name}: method {recipe.method.name} takes vector states, and "
                          f"task {task.name} has pixel observations: {why}; choose a vector task or "
                          "another method")
    kind = state_normalizer_of(recipe.method)
    if task.pixels and kind != "expert-range":
        raise RecipeError(f"recipe {recipe.name}: key 'method.state_normalizer': "
                          f"{kind!r} maps vector states, and task {task.name} "
                          "has pixel observations (always mapped from [0, 255] to [-1, 1]); remove the key")


def env_family(env_id: str) -> str:
    """``PointMaze_MediumDense-v3`` → ``PointMaze_Medium``: the env without its version and its
    dense/sparse reward variant, so that D4RL's sparse datasets of the same maze match."""
    return re.sub(r"(Dense|Sparse)?(-v\d+)?$", "", env_id)


def check_demos_task(demos: DemoSet, ref: str, task: TaskSpec) -> None:
    """Refuse demos whose metadata says they were recorded for another task: difo's own
    ``task``/``env_id``, or a Minari dataset's env spec (any version or reward variant of the
    task's env is the same family and loads)."""
    own = {task.name, task.demos_task}
    env_id = get_task(task.demos_task).env_id
    recorded_task, recorded_env = demos.metadata.get("task"), demos.metadata.get("env_id")
    found = None
    if isinstance(recorded_task, str) and recorded_task not in own:
        found = f"its metadata names task '{clip(recorded_task, 60)}'"
    elif isinstance(recorded_env, str) and env_family(recorded_env) != env_family(env_id):
        found = f"its metadata names env '{clip(recorded_env, 60)}'"
    elif demos.env_spec_id is not None and env_family(demos.env_spec_id) != env_family(env_id):
        found = f"its Minari env spec is '{clip(demos.env_spec_id, 60)}'"
    if found:
        raise DataError(f"demos '{ref}': {found}, but task '{task.name}' runs {env_id}; point "
                        f"demos.dataset at {task.name} demos (`{task.collect_command}`), or set "
                        "demos.allow_other_task: true to train on them anyway")
