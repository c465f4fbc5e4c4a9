"""The one adversarial loop every discriminator-based method runs on.

Each round (official notes §2.1): the agent collects a rollout, the discriminator takes
``n_disc_updates_per_round`` steps on ``batch_size`` expert + as many agent transitions, then
the agent updates. With SAC a rollout is ``n_envs × train_freq`` transitions, agent transitions
come uniformly from the whole replay history, and rewards are recomputed by the *current*
discriminator whenever SAC samples a batch. With PPO a rollout is ``n_envs × n_steps``
transitions whose rewards are fixed at collection time, and agent transitions come from the
last ``disc_buffer_size`` steps. The loop is SB3's own ``learn``; difo hooks in through a
callback at the end of each rollout.
"""

from __future__ import annotations

import json
import math
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from difo_cli.data import DemoSet
from difo_cli.envs.registry import TaskSpec
from difo_cli.methods.base import Discriminator, TransitionBatch
from difo_cli.recipes import Recipe
from difo_cli.rl.agents import SACConfig, build_agent, make_vec_env
from difo_cli.rl.evaluation import EvalResult, evaluate
from difo_cli.rl.relabel import RelabelingReplayBuffer
from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv
from difo_cli.runs import RunDir, atomic_torch_save, atomic_write_text

EVAL_SEED_OFFSET = 1_000_003


class Progress(NamedTuple):
    env_steps: int
    total_steps: int
    steps_per_s: float
    train_success_rate: float
    train_return_mean: float
    last_eval: EvalResult | None


ProgressFn = Callable[[Progress], None]


class AgentTransitions(Protocol):
    """Where the discriminator's agent rows come from (SAC's replay buffer or PPO's history)."""

    def size(self) -> int: ...

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor]: ...


class ExpertSampler:
    """Endless shuffled, drop-last minibatches of expert (s, s') pairs, on ``device``."""

    def __init__(self, demos: DemoSet, batch_size: int, seed: int, device: str) -> None:
        pairs = demos.obs_pairs()
        self.obs = torch.as_tensor(pairs.obs, device=device)
        self.next_obs = torch.as_tensor(pairs.next_obs, device=device)
        self.batch_size = batch_size
        self.generator = torch.Generator().manual_seed(seed)
        self._order = torch.empty(0, dtype=torch.long)
        self._pos = 0

    def sample(self) -> TransitionBatch:
        n = len(self.obs)
        if self.batch_size > n:
            idx = torch.randint(0, n, (self.batch_size,), generator=self.generator)
        else:
            if self._pos + self.batch_size > len(self._order):
                self._order, self._pos = torch.randperm(n, generator=self.generator), 0
            idx = self._order[self._pos : self._pos + self.batch_size]
            self._pos += self.batch_size
        idx = idx.to(self.obs.device)
        return TransitionBatch(self.obs[idx], self.next_obs[idx])


class AdversarialTrainer:
    """Owns the SB3 agent, the discriminator and its optimiser, and the expert sampler."""

    def __init__(
        self, recipe: Recipe, task: TaskSpec, demos: DemoSet, discriminator: Discriminator,
        seed: int, device: str, run: RunDir | None = None, progress: ProgressFn | None = None,
    ) -> None:
        self.recipe, self.task, self.run, self.progress = recipe, task, run, progress
        self.config = recipe.method
        self.eval_venv = make_vec_env(task, min(recipe.eval.episodes, 10), seed + EVAL_SEED_OFFSET)
        self.venv: VecEnv = make_vec_env(task, recipe.rl.n_envs, seed)
        self.agent_transitions: AgentTransitions
        if isinstance(recipe.rl, SACConfig):
            self.agent = build_agent(recipe.rl, self.venv, seed, device, RelabelingReplayBuffer)
            buffer: RelabelingReplayBuffer = self.agent.replay_buffer  # type: ignore[union-attr,assignment]
            buffer.reward_fn = self.reward
            self.agent_transitions = buffer
        else:
            self.venv = LearnedRewardVecEnv(self.venv, self.reward, recipe.rl.disc_buffer_size, device)
            self.agent = build_agent(recipe.rl, self.venv, seed, device)
            self.agent_transitions = self.venv.history
        self.discriminator = discriminator.to(device)
        self.disc_optimizer = torch.optim.Adam(
            self.discriminator.parameters(), lr=self.config.disc_lr, fused=True
        )
        self.expert = ExpertSampler(demos, self.config.batch_size, seed, device)
        self.best_metric = -math.inf
        self.last_eval: EvalResult | None = None

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        self.discriminator.eval()
        with torch.no_grad():
            r = self.discriminator.reward(obs, next_obs)
        self.discriminator.train()
        return r

    def learned_reward_mean(self) -> float:
        """Mean learned reward of the last SAC batch or PPO step."""
        source = self.agent.replay_buffer if isinstance(self.agent, SAC) else self.venv
        return float(getattr(source, "last_reward_mean", float("nan")))

    def train_discriminator(self) -> dict[str, float]:
        """``n_disc_updates_per_round`` steps; returns the mean of each stat."""
        sums: dict[str, float] = defaultdict(float)
        n = self.config.n_disc_updates_per_round
        for _ in range(n):
            expert = self.expert.sample()
            agent = TransitionBatch(*self.agent_transitions.sample_obs_pairs(self.config.batch_size))
            loss, stats = self.discriminator.loss(expert, agent)
            self.disc_optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if self.config.max_grad_norm is not None:
                torch.nn.utils.clip_grad_norm_(self.discriminator.parameters(), self.config.max_grad_norm)
            self.disc_optimizer.step()
            for k, v in stats.items():
                sums[k] += v
        return {k: v / n for k, v in sums.items()}

    def evaluate(self) -> EvalResult:
        return evaluate(self.agent, self.eval_venv, self.recipe.eval.episodes,
                        self.recipe.eval.deterministic)

    def save_checkpoint(self, name: str, env_steps: int) -> None:
        if self.run is None:
            return
        where = self.run.checkpoint_dir(name)
        atomic_torch_save(self.agent.policy.state_dict(), where / "policy.pt")
        atomic_torch_save(self.discriminator.state_dict(), where / "discriminator.pt")
        state = {"env_steps": env_steps, "eval": self.last_eval._asdict() if self.last_eval else None}
        atomic_write_text(where / "trainer_state.json", json.dumps(state, indent=2) + "\n")

    def learn(self) -> EvalResult:
        """Train for the recipe's budget; evaluate every ``eval.every`` steps and at the end."""
        callback = _RoundCallback(self)
        self.agent.learn(total_timesteps=self.recipe.budget.env_steps, callback=callback,
                         log_interval=None)  # type: ignore[arg-type]
        if callback.last_log_step != self.agent.num_timesteps:
            callback.write_metrics()
        if self.last_eval is None or callback.last_eval_step != self.agent.num_timesteps:
            return callback.run_eval()
        return self.last_eval

    def close(self) -> None:
        self.venv.close()
        self.eval_venv.close()


def _mean(values: Any) -> float:
    values = list(values)
    return float(np.mean(values)) if values else float("nan")


class _RoundCallback(BaseCallback):
    """Discriminator steps after each rollout; metrics, evaluation and progress on schedule."""

    def __init__(self, trainer: AdversarialTrainer) -> None:
        super().__init__()
        self.trainer = trainer
        self.start = time.perf_counter()
        self.next_log = trainer.recipe.log_every
        self.next_eval = trainer.recipe.eval.every
        self.last_eval_step = -1
        self.last_log_step = -1
        self.disc_sums: dict[str, float] = defaultdict(float)
        self.disc_rounds = 0

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        t = self.trainer
        if t.agent_transitions.size() > 0 and t.config.n_disc_updates_per_round > 0:
            for k, v in t.train_discriminator().items():
                self.disc_sums[k] += v
            self.disc_rounds += 1
        steps = self.num_timesteps
        if steps >= self.next_log:
            self.write_metrics()
            while self.next_log <= steps:
                self.next_log += t.recipe.log_every
        if steps >= self.next_eval:
            self.run_eval()
            while self.next_eval <= steps:
                self.next_eval += t.recipe.eval.every
        if t.progress is not None:
            t.progress(Progress(steps, t.recipe.budget.env_steps, self._fps(), *self._train_stats(),
                                t.last_eval))

    def _fps(self) -> float:
        return self.num_timesteps / max(time.perf_counter() - self.start, 1e-9)

    def _train_stats(self) -> tuple[float, float]:
        agent = self.trainer.agent
        success = _mean(agent.ep_success_buffer)
        ret = _mean(ep["r"] for ep in agent.ep_info_buffer)  # type: ignore[union-attr]
        return success, ret

    def write_metrics(self) -> None:
        t = self.trainer
        success, ret = self._train_stats()
        sb3 = t.agent.logger.name_to_value
        row: dict[str, Any] = {
            "env_steps": self.num_timesteps, "wall_s": time.perf_counter() - self.start,
            "train/steps_per_s": self._fps(), "train/success_rate": success,
            "train/return_mean": ret, "train/episodes": len(t.agent.ep_info_buffer or []),
            "train/learned_reward_mean": t.learned_reward_mean(),
            **{f"{t.recipe.rl.algo}/{k.split('/')[-1]}": float(v) for k, v in sb3.items()
               if k.startswith("train/")},
            **{k: v / self.disc_rounds for k, v in self.disc_sums.items()},
        }
        self.disc_sums.clear()
        self.disc_rounds = 0
        self.last_log_step = self.num_timesteps
        if t.run is not None:
            t.run.append_metrics(row)

    def run_eval(self) -> EvalResult:
        t = self.trainer
        result = t.evaluate()
        t.last_eval = result
        self.last_eval_step = self.num_timesteps
        if t.run is None:
            return result
        t.run.append_eval({**result._asdict(), "env_steps": self.num_timesteps,
                           "wall_s": time.perf_counter() - self.start})
        t.save_checkpoint("last", self.num_timesteps)
        metric = result.success_rate if t.task.metric == "success" else result.return_mean
        if metric > t.best_metric:
            t.best_metric = metric
            t.save_checkpoint("best", self.num_timesteps)
        t.run.log(f"eval at {self.num_timesteps}: return {result.return_mean:.3f} "
                  f"success {result.success_rate:.3f}")
        return result
