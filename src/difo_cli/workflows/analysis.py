"""What a trained discriminator says: generated states, reward landscapes, reward noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from difo_cli.data import DemoSet
from difo_cli.engine.settings import state_normalizer_of
from difo_cli.envs.registry import TaskSpec
from difo_cli.errors import RunError, clip
from difo_cli.methods.registry import METHODS
from difo_cli.rewards.nets import Discriminator, NextStateSampler
from difo_cli.rewards.normalizers import make_normalizer
from difo_cli.runfiles.files import atomic_save_npz
from difo_cli.runfiles.rundir import RunDir, load_tensors
from difo_cli.workflows.inputs import load_task_demos, task_of
from difo_cli.workflows.process import seed_everything
from difo_cli.workflows.spec import resolve


def generate_from_run(
    run: RunDir, checkpoint: str, datasets_root: Path, n_trajectories: int, length: int | None,
    n_steps: int | None, seed: int,
) -> Path:
    """Sample from a DIFO run's diffusion model; writes ``generated/<checkpoint>.npz``."""
    from difo_cli.workflows import generation

    recipe = run.recipe()
    method = recipe.method.name
    if not METHODS[method].samples_next_states:
        raise RunError(f"{run.path}: method '{method}' has no conditional model of "
                       "s' given s; `difo generate` needs a DIFO run")
    if task_of(recipe).pixels:
        raise RunError(f"{run.path}: `difo generate` samples vector states; task '{recipe.task}' "
                       "has pixel observations")
    task, demos, model = load_discriminator(run, checkpoint, datasets_root)
    if not isinstance(model, NextStateSampler):
        raise TypeError(f"{method} is registered as sampling next states but its model cannot")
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
    spec = resolve(recipe, datasets_root)
    task, demos, device = spec.task, spec.demos, spec.device
    config = recipe.method.model_copy(update=overrides or {})
    normalizer = make_normalizer(task.obs_space, None, state_normalizer_of(config))
    model = METHODS[recipe.method.name].build(config, task.obs_space, normalizer)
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
    task = task_of(recipe)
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
    from difo_cli.workflows import generation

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
    if METHODS[run.recipe().method.name].samples_next_states and isinstance(model, NextStateSampler):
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
    if not METHODS[method.name].sampled_reward:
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
