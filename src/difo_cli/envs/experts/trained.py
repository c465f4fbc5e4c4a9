"""Experts that are RL policies: SB3 PPO trained on a task's true reward, checkpointed so a
training that outlasts one session resumes where it stopped.

A policy lives in a folder beside the task's demos (``datasets/difo/<task>/expert-policy``):
``policy.zip`` (an SB3 PPO zip, loadable by other tools), ``obs_norm.npz`` (the observation
normaliser) and ``state.json`` (steps done, the training settings, the learning curve). Only
tensors and arrays are read back (``weights_only=True``, ``allow_pickle=False``); the PPO object
is rebuilt from the settings, never unpickled.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

from difo_cli.runfiles.files import atomic_save_npz, atomic_write_bytes

EnvFactory = Callable[[], gym.Env[Any, Any]]


@dataclass(frozen=True)
class PPOExpertTraining:
    """How a task's expert policy is trained (defaults: CleanRL's MuJoCo PPO)."""

    total_steps: int
    n_envs: int = 4
    n_steps: int = 512
    batch_size: int = 64
    n_epochs: int = 10
    lr: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (64, 64)
    log_std_init: float = 0.0
    checkpoint_every: int = 100_000


@dataclass(frozen=True)
class TrainingProgress:
    steps: int
    total_steps: int
    steps_per_s: float
    episode_return: float


@dataclass(frozen=True)
class TrainedExpertSpec:
    """A task's RL expert: how its policy is trained, on which env, and the controller that
    turns the task's observation into the policy's (``expert(env, rng, policy)``)."""

    training: PPOExpertTraining
    make_env: EnvFactory
    expert: Callable[..., Any]


class ExpertPolicy:
    """A trained policy as the expert uses it: normalise the observation, take the mean action."""

    def __init__(self, model: PPO, obs_mean: np.ndarray, obs_var: np.ndarray, clip_obs: float) -> None:
        self.model = model
        self.obs_mean, self.obs_std = obs_mean, np.sqrt(obs_var + 1e-8)
        self.clip_obs = clip_obs
        space = model.action_space
        self.low, self.high = space.low, space.high  # type: ignore[attr-defined]

    def act(self, policy_obs: np.ndarray) -> np.ndarray:
        """What ``predict(deterministic=True)`` returns, without its per-call checks and
        conversions (a third of a collection's time went there)."""
        norm = np.clip((policy_obs - self.obs_mean) / self.obs_std, -self.clip_obs, self.clip_obs)
        with torch.no_grad():
            mean = self.model.policy._predict(torch.as_tensor(norm, dtype=torch.float32)[None],
                                              deterministic=True)
        return np.clip(mean[0].numpy(), self.low, self.high).astype(np.float32)


def policy_dir(datasets_root: Path, task_name: str) -> Path:
    return datasets_root / "difo" / task_name / "expert-policy"


def _build(training: PPOExpertTraining, venv: Any, seed: int) -> PPO:
    model = PPO(
        "MlpPolicy", venv, learning_rate=lambda progress: training.lr * progress,
        n_steps=training.n_steps, batch_size=training.batch_size, n_epochs=training.n_epochs,
        gamma=training.gamma, gae_lambda=training.gae_lambda, clip_range=training.clip_range,
        ent_coef=training.ent_coef, max_grad_norm=training.max_grad_norm,
        policy_kwargs={"net_arch": list(training.net_arch), "log_std_init": training.log_std_init},
        seed=seed, device="cpu", verbose=0,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def _obs_rms(venv: VecNormalize) -> RunningMeanStd:
    rms = venv.obs_rms
    assert isinstance(rms, RunningMeanStd), "expert observations are flat boxes"
    return rms


def _read_tensors(zip_path: Path, member: str) -> Any:
    with zipfile.ZipFile(zip_path) as z:
        return torch.load(io.BytesIO(z.read(member)), weights_only=True, map_location="cpu")


def _read_state(folder: Path) -> dict[str, Any] | None:
    state_file = folder / "state.json"
    return json.loads(state_file.read_text()) if state_file.exists() else None


def is_trained(folder: Path, training: PPOExpertTraining) -> bool:
    state = _read_state(folder)
    return state is not None and state["steps"] >= training.total_steps


class _Checkpointer(BaseCallback):
    """Save the policy, normaliser and curve every ``checkpoint_every`` steps and at the end."""

    def __init__(self, folder: Path, training: PPOExpertTraining, venv: VecNormalize,
                 curve: list[list[float]], elapsed_before: float,
                 on_progress: Callable[[TrainingProgress], None] | None) -> None:
        super().__init__()
        self.folder, self.training, self.venv, self.curve = folder, training, venv, curve
        self.elapsed_before, self.on_progress = elapsed_before, on_progress
        self.started = time.perf_counter()
        self.steps_at_start = 0
        self.next_save = 0

    def _on_training_start(self) -> None:
        self.steps_at_start = self.num_timesteps
        every = self.training.checkpoint_every
        self.next_save = (self.num_timesteps // every + 1) * every

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        returns = [ep["r"] for ep in self.model.ep_info_buffer or ()]
        mean_return = float(np.mean(returns)) if returns else float("nan")
        if self.on_progress is not None:
            rate = (self.num_timesteps - self.steps_at_start) / (time.perf_counter() - self.started)
            self.on_progress(TrainingProgress(self.num_timesteps, self.training.total_steps, rate,
                                              mean_return))
        if self.num_timesteps >= self.next_save:
            self.curve.append([self.num_timesteps, mean_return])
            self.save()
            self.next_save += self.training.checkpoint_every

    def save(self) -> None:
        buf = io.BytesIO()
        self.model.save(buf)
        atomic_write_bytes(self.folder / "policy.zip", buf.getvalue())
        rms = _obs_rms(self.venv)
        atomic_save_npz(self.folder / "obs_norm.npz", {
            "mean": rms.mean, "var": rms.var, "count": np.asarray(rms.count),
            "clip_obs": np.asarray(self.venv.clip_obs), "ret_var": self.venv.ret_rms.var,
            "ret_count": np.asarray(self.venv.ret_rms.count),
        })
        state = {
            "steps": int(self.num_timesteps), "settings": asdict(self.training),
            "elapsed_s": round(self.elapsed_before + time.perf_counter() - self.started, 1),
            "curve": self.curve,
        }
        atomic_write_bytes(self.folder / "state.json", (json.dumps(state, indent=1) + "\n").encode())


def train_expert(
    training: PPOExpertTraining, make_env: EnvFactory, folder: Path, seed: int = 0,
    on_progress: Callable[[TrainingProgress], None] | None = None,
) -> dict[str, Any]:
    """Train (or resume training) the expert policy in ``folder``; returns its ``state.json``."""
    folder.mkdir(parents=True, exist_ok=True)
    state = _read_state(folder)
    venv = VecNormalize(VecMonitor(DummyVecEnv([make_env] * training.n_envs)), gamma=training.gamma)
    venv.seed(seed if state is None else seed + int(state["steps"]))
    model = _build(training, venv, seed)
    curve: list[list[float]] = []
    elapsed = 0.0
    if state is not None:
        model.policy.load_state_dict(_read_tensors(folder / "policy.zip", "policy.pth"))
        model.policy.optimizer.load_state_dict(_read_tensors(folder / "policy.zip", "policy.optimizer.pth"))
        with np.load(folder / "obs_norm.npz", allow_pickle=False) as norm:
            rms = _obs_rms(venv)
            rms.mean, rms.var, rms.count = norm["mean"], norm["var"], float(norm["count"])
            venv.ret_rms.var, venv.ret_rms.count = norm["ret_var"], float(norm["ret_count"])
        model.num_timesteps = int(state["steps"])
        curve, elapsed = state["curve"], float(state["elapsed_s"])
    checkpointer = _Checkpointer(folder, training, venv, curve, elapsed, on_progress)
    remaining = training.total_steps - model.num_timesteps
    if remaining > 0:
        model.learn(remaining, callback=checkpointer, reset_num_timesteps=False)
        checkpointer.save()
    venv.close()
    result = _read_state(folder)
    assert result is not None
    return result


def load_expert_policy(training: PPOExpertTraining, make_env: EnvFactory, folder: Path) -> ExpertPolicy:
    env = make_env()
    model = _build(training, DummyVecEnv([lambda: env]), seed=0)
    model.policy.load_state_dict(_read_tensors(folder / "policy.zip", "policy.pth"))
    model.policy.set_training_mode(False)
    with np.load(folder / "obs_norm.npz", allow_pickle=False) as norm:
        return ExpertPolicy(model, norm["mean"], norm["var"], float(norm["clip_obs"]))
