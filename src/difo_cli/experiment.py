"""Train one seed of a recipe into a run directory; evaluate a run from its checkpoint."""

from __future__ import annotations

import os
import re
import socket
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Protocol

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm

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
from difo_cli.errors import DataError, RunError, clip
from difo_cli.files import atomic_save_npz
from difo_cli.methods.adversarial import AdversarialTrainer
from difo_cli.methods.base import Discriminator, make_normalizer
from difo_cli.methods.bc import BCTrainer
from difo_cli.methods.bco import BCOTrainer
from difo_cli.methods.recording import ProgressFn
from difo_cli.methods.registry import METHODS
from difo_cli.recipes import Recipe
from difo_cli.rl.agents import SACConfig, build_agent, make_vec_env
from difo_cli.rl.evaluation import EvalResult, evaluate
from difo_cli.runs import RunDir, load_tensors, resolve_device, seed_everything


def task_of(recipe: Recipe) -> TaskSpec:
    """The recipe's task, with its ``action_noise`` when the recipe sets one."""
    task = get_task(recipe.task)
    return task if recipe.action_noise is None else replace(task, action_noise=recipe.action_noise)


def load_task_demos(recipe: Recipe, datasets_root: Path) -> tuple[TaskSpec, DemoSet]:
    """The recipe's task and demos, checked against each other; state-only unless the
    method is one that may read expert actions."""
    task = task_of(recipe)
    demos = data.load_demos(recipe.demos.dataset, datasets_root, task.flatten,
                            hint=task.collect_command)
    if not recipe.demos.allow_other_task:
        check_demos_task(demos, recipe.demos.dataset, task)
    demos = demos.take(recipe.demos.n_trajectories)
    if not METHODS[recipe.method.name].uses_expert_actions:
        demos = demos.without_actions()
    elif not demos.has_actions:
        raise DataError(f"{recipe.demos.dataset}: {recipe.method.name} reads the expert's actions and "
                        "these demos have none; give it demos with actions (difo collect records them)")
    return task, demos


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


def load_policy(run: RunDir, checkpoint: str, n_envs: int = 1, seed: int = 0) -> BaseAlgorithm:
    """The run's agent with ``checkpoints/<checkpoint>/policy.pt``, on fresh seeded envs
    (``agent.get_env()``; close it when done)."""
    recipe = run.recipe()
    weights = run.checkpoint_file(checkpoint, "policy.pt")
    device = resolve_device(recipe.device)
    venv = make_vec_env(task_of(recipe), n_envs, seed)
    rl = recipe.rl  # evaluation never fills SAC's replay buffer: do not allocate it
    rl = rl.model_copy(update={"buffer_size": 1}) if isinstance(rl, SACConfig) else rl
    state = load_tensors(weights, device)
    if not isinstance(state, dict):
        raise RunError(f"{weights}: not a policy state dict; restore it or train the run again")
    if rl.normalize_obs and not any(k.endswith("running_mean") for k in state):
        rl = rl.model_copy(update={"normalize_obs": False})  # a run from before policies normalised
    agent = build_agent(rl, venv, seed, device)
    try:
        agent.policy.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError) as err:
        venv.close()
        raise RunError(f"{weights}: does not fit the policy that {run.path / 'recipe.yaml'} builds "
                       f"({clip(str(err).splitlines()[0], 160)}); was the recipe edited?") from None
    return agent


def record_run_videos(run: RunDir, checkpoint: str, n_episodes: int, deterministic: bool,
                      seed: int) -> list[Path]:
    """mp4s of the checkpoint's policy in ``<run>/videos/<checkpoint>-ep<i>.mp4``."""
    from difo_cli.rl.video import record_videos

    agent = load_policy(run, checkpoint, 1, seed)
    venv = agent.get_env()
    try:
        return record_videos(agent, task_of(run.recipe()), run.path / "videos", checkpoint, n_episodes,
                             deterministic, seed)
    finally:
        if venv is not None:
            venv.close()


def evaluate_run(
    run: RunDir, episodes: int, checkpoint: str, deterministic: bool, seed: int
) -> EvalResult:
    """Rebuild the run's policy from a checkpoint and evaluate it on ``episodes`` episodes.

    ``checkpoint`` ``last`` is the end of training; ``best`` was chosen during training by the
    ground-truth evaluation metric (an oracle's choice). ``deterministic=False`` samples actions
    from the policy as training episodes do (the paper's curves); the agent is built with
    ``seed``, so stochastic evaluations repeat too."""
    agent = load_policy(run, checkpoint, min(episodes, 10), seed)
    venv = agent.get_env()
    if venv is None:
        raise RuntimeError("load_policy returned an agent without envs")
    try:
        return evaluate(agent, venv, episodes, deterministic)
    finally:
        venv.close()


def collect_demos(
    task_name: str, episodes: int | None, seed: int, force: bool, datasets_root: Path, command: str,
    on_expert_progress: ExpertProgressFn | None = None,
) -> tuple[CollectResult, Path]:
    """Collect a task's demos into its default dataset location under ``datasets_root``; a task
    that learns from another's demos (``antmaze-noisy``) collects that task's."""
    task = get_task(get_task(task_name).demos_task)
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


def train_task_expert(task_name: str, datasets_root: Path,
                      on_progress: ExpertProgressFn | None = None) -> Path:
    """Train (or finish training) a task's RL expert policy under ``datasets_root``."""
    task = get_task(get_task(task_name).demos_task)
    if task.expert not in TRAINED_EXPERTS:
        learned = ", ".join(t.name for t in TASKS.values() if t.expert in TRAINED_EXPERTS and not t.demos_of)
        raise DataError(f"task '{task.name}' has a scripted expert, nothing to train; "
                        f"tasks with RL experts: {learned}")
    return ensure_expert_policy(task, datasets_root, on_progress)


def ensure_demos(recipe: Recipe, datasets_root: Path, command: str) -> None:
    """Collect the recipe's demos when they are missing and are the task's default set."""
    task = get_task(recipe.task)
    if data.resolve(recipe.demos.dataset, datasets_root).exists():
        return
    if recipe.demos.dataset != task.dataset_id:
        raise DataError(f"demos '{recipe.demos.dataset}' not found and --collect only makes the "
                        f"task's default set '{task.dataset_id}'; fix demos.dataset")
    collect_demos(task.name, None, 0, False, datasets_root, command)


def generate_from_run(
    run: RunDir, checkpoint: str, datasets_root: Path, n_trajectories: int, length: int | None,
    n_steps: int | None, seed: int,
) -> Path:
    """Sample from a DIFO run's diffusion model; writes ``generated/<checkpoint>.npz``."""
    from difo_cli import generation
    from difo_cli.methods.difo import DifoDiscriminator

    recipe = run.recipe()
    method = recipe.method.name
    if method != "difo":
        raise RunError(f"{run.path}: method '{method}' has no conditional model of "
                       "s' given s; `difo generate` needs a DIFO run")
    if get_task(recipe.task).pixels:
        raise RunError(f"{run.path}: `difo generate` samples vector states; task '{recipe.task}' "
                       "has pixel observations")
    task, demos, model = load_discriminator(run, checkpoint, datasets_root)
    if not isinstance(model, DifoDiscriminator):
        raise TypeError("the difo method must build a DifoDiscriminator")
    device = str(next(model.parameters()).device)
    seed_everything(seed)
    out = run.path / "generated" / f"{checkpoint}.npz"
    if task.obs_dim == 1:
        pairs = demos.obs_pairs()
        s = pairs.obs[: min(len(pairs.obs), 2000)]
        atomic_save_npz(out, {"expert_s": pairs.obs, "expert_next": pairs.next_obs, "pairs_s": s,
                              "pairs_next": generation.one_step_pairs(model, s, n_steps, device)})
    else:
        expert, generated = generation.rollouts(model, demos, n_trajectories, length or task.horizon,
                                                n_steps, device)
        atomic_save_npz(out, {"expert": expert, "generated": generated,
                              "walls": generation.maze_walls(task)})
    return out



def load_discriminator(
    run: RunDir, checkpoint: str, datasets_root: Path, overrides: dict[str, object] | None = None
) -> tuple[TaskSpec, DemoSet, Discriminator]:
    """A run's task, state-only demos and trained discriminator (eval mode, on its device).

    ``overrides`` change method settings that do not touch the weights (e.g. reward samples).
    """
    recipe = run.recipe()
    if METHODS[recipe.method.name].discriminator_cls is None:
        raise RunError(f"{run.path}: method {recipe.method.name} learns no reward or discriminator; "
                       "give a run of a discriminator method (difo, gaifo, …)")
    weights = run.checkpoint_file(checkpoint, "discriminator.pt")
    task, demos = load_task_demos(recipe, datasets_root)
    config = recipe.method.model_copy(update=overrides or {})
    device = resolve_device(recipe.device)
    model = METHODS[recipe.method.name].build(config, task.obs_space, make_normalizer(task.obs_space, None))
    state = load_tensors(weights, device)
    try:
        model.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError, AttributeError) as err:
        raise RunError(f"{weights}: does not fit the model that {run.path / 'recipe.yaml'} builds "
                       f"({clip(str(err).splitlines()[0], 160)}); was the recipe edited?") from None
    return task, demos, model.to(device).eval()


def check_reward_run(run: RunDir, checkpoint: str, datasets_root: Path) -> None:
    """What ``reward_landscape`` needs of a run, checked without computing anything: a 1-D task,
    a method with a learned reward, the checkpoint, and demos that load."""
    recipe = run.recipe()
    task = get_task(recipe.task)
    if task.obs_dim != 1:
        raise RunError(f"{run.path}: plot-reward draws 1-D tasks (like sine); task "
                       f"'{task.name}' has {task.obs_label} observations")
    if METHODS[recipe.method.name].discriminator_cls is None:
        raise RunError(f"{run.path}: method {recipe.method.name} learns no reward or discriminator; "
                       "give a run of a discriminator method (difo, gaifo, …)")
    load_tensors(run.checkpoint_file(checkpoint, "discriminator.pt"))
    load_task_demos(recipe, datasets_root)


def reward_landscape(
    run: RunDir, checkpoint: str, datasets_root: Path, grid: int, samples: int, seed: int,
    n_steps: int | None = None,
) -> Path:
    """The reward r(s, s') of a 1-D run on a grid over the state space (Fig. 6c–d), plus the
    expert pairs and, for DIFO, generated pairs; writes ``reward/<checkpoint>.npz``."""
    from difo_cli import generation
    from difo_cli.methods.difo import DifoDiscriminator

    task, demos, model = load_discriminator(run, checkpoint, datasets_root)
    if task.obs_dim != 1:
        raise RunError(f"{run.path}: plot-reward draws 1-D tasks (like sine); task "
                       f"'{task.name}' has {task.obs_label} observations")
    device = str(next(model.parameters()).device)
    seed_everything(seed)
    pairs = demos.obs_pairs()
    lo = float(min(pairs.obs.min(), pairs.next_obs.min()))
    hi = float(max(pairs.obs.max(), pairs.next_obs.max()))
    axis = np.linspace(lo, hi, grid, dtype=np.float32)
    s, s_next = np.meshgrid(axis, axis)  # rows: s', columns: s
    flat_s = torch.as_tensor(s.reshape(-1, 1), device=device)
    flat_next = torch.as_tensor(s_next.reshape(-1, 1), device=device)
    with torch.no_grad():
        reward = torch.stack([model.reward(flat_s, flat_next) for _ in range(samples)]).mean(0)
    arrays = {"axis": axis, "reward": reward.cpu().numpy().reshape(grid, grid),
              "expert_s": pairs.obs, "expert_next": pairs.next_obs,
              "title": np.array(f"{run.recipe().method.name}: {run.path.name}")}
    if isinstance(model, DifoDiscriminator) and run.recipe().method.name == "difo":
        some = pairs.obs[: min(len(pairs.obs), 2000)]
        arrays |= {"pairs_s": some, "pairs_next": generation.one_step_pairs(model, some, n_steps, device)}
    out = run.path / "reward" / f"{checkpoint}.npz"
    atomic_save_npz(out, arrays)
    return out


def reward_stability(
    run: RunDir, checkpoint: str, datasets_root: Path, sample_counts: list[int], repeats: int,
    n_transitions: int, seed: int,
) -> list[tuple[int, float, float]]:
    """Appendix table: std/mean of the reward over ``repeats`` computations, averaged over
    ``n_transitions`` expert transitions, per number of denoising samples n; returns rows
    (n, ratio with paired noise, ratio with independent noise)."""
    method = run.recipe().method
    if not hasattr(method, "n_reward_samples"):
        raise RunError(f"{run.path}: method '{method.name}' computes its reward without sampled "
                       "noise; reward-stability needs a DIFO run")
    rows = []
    for n in sample_counts:
        ratios = []
        for paired in (True, False):
            _, demos, model = load_discriminator(
                run, checkpoint, datasets_root, {"n_reward_samples": n, "paired_noise": paired})
            device = next(model.parameters()).device
            pairs = demos.obs_pairs()
            idx = np.arange(n_transitions) % len(pairs.obs)
            obs = torch.as_tensor(pairs.obs[idx], device=device)
            nxt = torch.as_tensor(pairs.next_obs[idx], device=device)
            seed_everything(seed)
            with torch.no_grad():
                r = torch.stack([model.reward(obs, nxt) for _ in range(repeats)])
            ratios.append(float((r.std(dim=0) / r.mean(dim=0)).mean()))
        rows.append((n, ratios[0], ratios[1]))
    return rows
