"""Rebuild a run's policy from a checkpoint: evaluate it, or film it."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.vec_env import VecEnv

from difo_cli.errors import RunError, clip
from difo_cli.methods.registry import METHODS
from difo_cli.rl.agents import Agent, make_vec_env
from difo_cli.rl.backends import build_agent, for_evaluation
from difo_cli.rl.evaluation import EvalResult, evaluate
from difo_cli.runfiles.rundir import RunDir, load_tensors
from difo_cli.workflows.inputs import task_of
from difo_cli.workflows.process import resolve_device


def load_policy(run: RunDir, checkpoint: str, n_envs: int = 1, seed: int = 0) -> Agent:
    """The run's agent with ``checkpoints/<checkpoint>/policy.pt``, on fresh seeded envs
    (``agent.get_env()``; close it when done)."""
    recipe = run.recipe()
    weights = run.checkpoint_file(checkpoint, "policy.pt")
    device = resolve_device(recipe.device)
    venv = make_vec_env(task_of(recipe), n_envs, seed)
    rl = for_evaluation(recipe.rl)  # e.g. no replay buffer for a policy only evaluated
    state = load_tensors(weights, device)
    if not isinstance(state, dict):
        raise RunError(f"{weights}: not a policy state dict; restore it or train the run again")
    if rl.normalize_obs and not any(k.endswith("running_mean") for k in state):
        rl = rl.model_copy(update={"normalize_obs": False})  # a run from before policies normalised
    method = METHODS[recipe.method.name]
    classes = (None if method.checkpoint_classes is None
               else method.checkpoint_classes(recipe.method, rl, task_of(recipe).obs_space))
    agent = build_agent(rl, venv, seed, device, classes=classes)
    try:
        agent.policy.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError) as err:
        venv.close()
        raise RunError(f"{weights}: does not fit the policy that {run.path / 'recipe.yaml'} builds "
                       f"({clip(str(err).splitlines()[0], 160)}); was the recipe edited?") from None
    return agent


def agent_envs(agent: Agent) -> VecEnv:
    """The envs ``load_policy`` built the agent on (the caller closes them)."""
    venv = agent.get_env()
    if venv is None:
        raise RuntimeError("load_policy returned an agent without envs")
    return venv


def record_run_videos(run: RunDir, checkpoint: str, n_episodes: int, deterministic: bool,
                      seed: int) -> list[Path]:
    """mp4s of the checkpoint's policy in ``<run>/videos/<checkpoint>-ep<i>.mp4``."""
    from difo_cli.rl.video import record_videos

    agent = load_policy(run, checkpoint, 1, seed)
    venv = agent_envs(agent)
    try:
        return record_videos(agent, task_of(run.recipe()), run.path / "videos", checkpoint, n_episodes,
                             deterministic, seed)
    finally:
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
    venv = agent_envs(agent)
    try:
        return evaluate(agent, venv, episodes, deterministic)
    finally:
        venv.close()
