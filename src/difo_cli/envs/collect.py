"""Run a task's expert and keep its successful episodes as a demo set."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from difo_cli.data import DemoSet, Trajectory
from difo_cli.envs import sine
from difo_cli.envs.experts.antmaze import ANTMAZE
from difo_cli.envs.experts.carracing import CarRacingExpert
from difo_cli.envs.experts.door import DoorExpert
from difo_cli.envs.experts.drawer import DrawerExpert
from difo_cli.envs.experts.fetchpush import FetchPushExpert
from difo_cli.envs.experts.microwave import MicrowaveExpert
from difo_cli.envs.experts.pointmaze import PointMazeExpert
from difo_cli.envs.experts.trained import (
    TrainedExpertSpec,
    TrainingProgress,
    is_trained,
    load_expert_policy,
    policy_dir,
    train_expert,
)
from difo_cli.envs.experts.walker import WALKER
from difo_cli.envs.registry import TaskSpec, make_env
from difo_cli.versions import package_versions

MIN_MEASURED_EPISODES = 50
EXPERTS = {"pointmaze": PointMazeExpert, "fetchpush": FetchPushExpert, "microwave": MicrowaveExpert,
           "door": DoorExpert, "drawer": DrawerExpert, "carracing": CarRacingExpert}
TRAINED_EXPERTS: dict[str, TrainedExpertSpec] = {"walker": WALKER, "antmaze": ANTMAZE}
ExpertProgressFn = Callable[[TrainingProgress], None]


class CollectResult(NamedTuple):
    demos: DemoSet
    n_attempted: int
    n_successful: int


def _metadata(spec: TaskSpec, seed: int, command: str, **extra: Any) -> dict[str, Any]:
    return {
        "task": spec.name, "env_id": spec.env_id, "expert": spec.expert, "seed": seed,
        "command": command, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "versions": package_versions(), **extra,
    }


def collect(
    spec: TaskSpec, n_episodes: int, seed: int, command: str, datasets_root: Path,
    on_expert_progress: ExpertProgressFn | None = None,
) -> CollectResult:
    """Collect ``n_episodes`` demos; success is measured over at least 50 expert episodes.

    A task whose expert is an RL policy trains it first (or resumes its training) when
    ``datasets_root`` does not hold the finished policy.
    """
    if spec.expert == "sine":
        return _collect_sine(spec, n_episodes, seed, command)
    # One observation at a time: extra torch threads only contend for the cores.
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _collect_rollouts(spec, n_episodes, seed, command, datasets_root, on_expert_progress)
    finally:
        torch.set_num_threads(threads)


def ensure_expert_policy(spec: TaskSpec, datasets_root: Path,
                         on_progress: ExpertProgressFn | None = None) -> Path:
    """Train, or finish training, the task's RL expert; returns its folder."""
    trained = TRAINED_EXPERTS[spec.expert]
    folder = policy_dir(datasets_root, spec.demos_task)
    if not is_trained(folder, trained.training):
        train_expert(trained.training, trained.make_env, folder, on_progress=on_progress)
    return folder


def _make_expert(spec: TaskSpec, env: Any, rng: np.random.Generator, datasets_root: Path,
                 on_progress: ExpertProgressFn | None) -> Any:
    if spec.expert not in TRAINED_EXPERTS:
        return EXPERTS[spec.expert](env, rng)
    trained = TRAINED_EXPERTS[spec.expert]
    folder = ensure_expert_policy(spec, datasets_root, on_progress)
    return trained.expert(env, rng, load_expert_policy(trained.training, trained.make_env, folder))


def _collect_sine(spec: TaskSpec, n: int, seed: int, command: str) -> CollectResult:
    s, s_next = sine.generate_expert_pairs(n, np.random.default_rng(seed))
    trajs = tuple(
        Trajectory(obs=np.stack([a, b]), acts=(b - a)[None], terminal=True)
        for a, b in zip(s, s_next, strict=True)
    )
    meta = _metadata(spec, seed, command, measured_success=None, n_attempted=n, n_dropped=0,
                     generator="f(s) + N(0, 0.05^2), f = minmax(sin(6πs) + 4s)")
    return CollectResult(DemoSet(trajs, meta), n, n)


def _collect_rollouts(
    spec: TaskSpec, n_keep: int, seed: int, command: str, datasets_root: Path,
    on_progress: ExpertProgressFn | None,
) -> CollectResult:
    """Keep the successful episodes (for a task measured by return, every episode, or those
    reaching its ``min_return``)."""
    env = make_env(spec)
    rng = np.random.default_rng(seed)
    expert = _make_expert(spec, env, rng, datasets_root, on_progress)
    by_return = spec.success is None
    kept: list[Trajectory] = []
    returns: list[float] = []
    attempted = successes = 0
    max_attempts = 3 * n_keep + MIN_MEASURED_EPISODES
    while (len(kept) < n_keep or attempted < MIN_MEASURED_EPISODES) and attempted < max_attempts:
        obs, _ = env.reset(seed=seed + attempted)
        expert.reset()
        obs_list, acts, rews = [obs], [], []
        done, success = False, False
        while not done:
            act = expert.act(obs)
            obs, rew, term, trunc, info = env.step(act)
            obs_list.append(obs)
            acts.append(act)
            rews.append(rew)
            done, success = term or trunc, by_return or bool(info.get("is_success", False))
        attempted += 1
        returns.append(float(np.sum(np.asarray(rews, float))))
        if by_return and spec.min_return is not None:
            success = returns[-1] >= spec.min_return
        successes += success
        if success and len(kept) < n_keep:
            kept.append(Trajectory(np.stack(obs_list), np.stack(acts), np.asarray(rews),
                                   terminal=bool(term), success=True))
    env.close()
    if not kept:
        raise RuntimeError(f"the {spec.expert} expert succeeded in none of {attempted} episodes")
    meta = _metadata(spec, seed, command,
                     measured_success=None if by_return else successes / attempted,
                     **({} if spec.min_return is None else {"min_return": spec.min_return,
                                                           "kept_rate": successes / attempted}),
                     measured_return=float(np.mean(returns)), measured_return_std=float(np.std(returns)),
                     n_attempted=attempted, n_dropped=attempted - successes)
    return CollectResult(DemoSet(tuple(kept), meta), attempted, successes)
