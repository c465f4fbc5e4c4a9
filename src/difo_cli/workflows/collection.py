"""Expert demonstrations: collect a task's demos, train its RL expert."""

from __future__ import annotations

from pathlib import Path

from difo_cli import data
from difo_cli.data import DemoSet
from difo_cli.envs.collect import (
    TRAINED_EXPERTS,
    CollectResult,
    ExpertProgressFn,
    collect,
    ensure_expert_policy,
)
from difo_cli.envs.registry import TASKS, TaskSpec, get_task, make_env
from difo_cli.errors import DataError
from difo_cli.recipes import Recipe
from difo_cli.workflows.inputs import check_demos_task, task_of


def demos_task(task_name: str) -> TaskSpec:
    """The task whose demos ``task_name`` learns from (``antmaze-noisy``: antmaze's)."""
    return get_task(get_task(task_name).demos_task)


def collect_demos(
    task_name: str, episodes: int | None, seed: int, force: bool, datasets_root: Path, command: str,
    on_expert_progress: ExpertProgressFn | None = None,
) -> tuple[CollectResult, Path]:
    """Collect a task's demos into its default dataset location under ``datasets_root``; a task
    that learns from another's demos (``antmaze-noisy``) collects that task's."""
    task = demos_task(task_name)
    path = datasets_root / task.dataset_id
    if path.exists() and not force:
        raise DataError(f"{path} already exists; pass --force to overwrite it")
    n = episodes if episodes is not None else task.n_demos
    if n <= 0:
        raise DataError(f"--episodes {n}: give a positive number of demos")
    result = collect(task, n, seed, command, datasets_root, on_expert_progress)
    if path.suffix == ".npz":
        data.save_npz(result.demos, path, force=force)
    else:
        env = make_env(task)
        data.save_minari(result.demos, path, task.dataset_id, env.observation_space,
                         env.action_space, force=force, env_spec=env.spec)
        env.close()
    return result, path


def existing_demos(task_name: str, datasets_root: Path) -> tuple[DemoSet, Path] | None:
    """The task's default demo set when it is there, read and checked whole (a damaged one is a
    DataError naming it); None when it is not."""
    task = demos_task(task_name)
    path = datasets_root / task.dataset_id
    if not path.exists():
        return None
    demos = data.load_demos(task.dataset_id, datasets_root, task.flatten, hint=task.collect_command)
    check_demos_task(demos, task.dataset_id, task)
    return demos, path


def train_task_expert(task_name: str, datasets_root: Path,
                      on_progress: ExpertProgressFn | None = None) -> Path:
    """Train (or finish training) a task's RL expert policy under ``datasets_root``."""
    task = demos_task(task_name)
    if task.expert not in TRAINED_EXPERTS:
        learned = ", ".join(t.name for t in TASKS.values() if t.expert in TRAINED_EXPERTS and not t.demos_of)
        raise DataError(f"task '{task.name}' has a scripted expert, nothing to train; "
                        f"tasks with RL experts: {learned}")
    return ensure_expert_policy(task, datasets_root, on_progress)


def ensure_demos(recipe: Recipe, datasets_root: Path, command: str) -> None:
    """Collect the recipe's demos when they are missing and are the task's default set."""
    task = task_of(recipe)
    if data.resolve(recipe.demos.dataset, datasets_root).exists():
        return
    if recipe.demos.dataset != task.dataset_id:
        raise DataError(f"demos '{recipe.demos.dataset}' not found and --collect only makes the "
                        f"task's default set '{task.dataset_id}'; fix demos.dataset")
    collect_demos(task.name, None, 0, False, datasets_root, command)
