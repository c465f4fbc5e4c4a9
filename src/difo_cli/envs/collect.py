"""Run a task's expert and keep its successful episodes as a demo set."""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from difo_cli.data import DemoSet, Trajectory
from difo_cli.envs import sine
from difo_cli.envs.experts.door import DoorExpert
from difo_cli.envs.experts.fetchpush import FetchPushExpert
from difo_cli.envs.experts.microwave import MicrowaveExpert
from difo_cli.envs.experts.pointmaze import PointMazeExpert
from difo_cli.envs.registry import TaskSpec, make_env
from difo_cli.versions import package_versions

MIN_MEASURED_EPISODES = 50
EXPERTS = {"pointmaze": PointMazeExpert, "fetchpush": FetchPushExpert, "microwave": MicrowaveExpert,
           "door": DoorExpert}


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


def collect(spec: TaskSpec, n_episodes: int, seed: int, command: str) -> CollectResult:
    """Collect ``n_episodes`` demos; success is measured over at least 50 expert episodes."""
    if spec.expert == "sine":
        return _collect_sine(spec, n_episodes, seed, command)
    return _collect_rollouts(spec, n_episodes, seed, command)


def _collect_sine(spec: TaskSpec, n: int, seed: int, command: str) -> CollectResult:
    s, s_next = sine.generate_expert_pairs(n, np.random.default_rng(seed))
    trajs = tuple(
        Trajectory(obs=np.stack([a, b]), acts=(b - a)[None], terminal=True)
        for a, b in zip(s, s_next, strict=True)
    )
    meta = _metadata(spec, seed, command, measured_success=None, n_attempted=n, n_dropped=0,
                     generator="f(s) + N(0, 0.05^2), f = minmax(sin(6πs) + 4s)")
    return CollectResult(DemoSet(trajs, meta), n, n)


def _collect_rollouts(spec: TaskSpec, n_keep: int, seed: int, command: str) -> CollectResult:
    env = make_env(spec)
    rng = np.random.default_rng(seed)
    expert = EXPERTS[spec.expert](env, rng)
    kept: list[Trajectory] = []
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
            done, success = term or trunc, bool(info.get("is_success", False))
        attempted += 1
        successes += success
        if success and len(kept) < n_keep:
            kept.append(Trajectory(np.stack(obs_list), np.stack(acts), np.asarray(rews),
                                   terminal=bool(term), success=True))
    env.close()
    if not kept:
        raise RuntimeError(f"the {spec.expert} expert succeeded in none of {attempted} episodes")
    meta = _metadata(spec, seed, command, measured_success=successes / attempted,
                     n_attempted=attempted, n_dropped=attempted - successes)
    return CollectResult(DemoSet(tuple(kept), meta), attempted, successes)
