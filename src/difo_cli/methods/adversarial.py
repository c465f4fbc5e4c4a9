"""The one adversarial loop every discriminator-based method runs on.

Each round (official notes §2.1): the agent collects a rollout, the discriminator takes
``n_disc_updates_per_round`` steps on ``batch_size`` expert + as many agent transitions, then
the agent updates. With SAC a rollout is ``n_envs × train_freq`` transitions, agent transitions
come uniformly from the whole replay history, and rewards are recomputed by the *current*
discriminator whenever SAC samples a batch. With PPO a rollout is ``n_envs × n_steps``
transitions whose rewards are fixed at collection time, and agent transitions come from the
last ``disc_buffer_size`` steps. The loop is SB3's own ``learn``; difo hooks in through a
callback at the end of each rollout.

A :class:`FrozenReward` (DIFO-NA) is pre-trained on expert rows before RL and never updated
after: its reward is applied at collection time for both backends (it cannot go stale), with
SB3's ``VecNormalize`` return scaling when the method asks for it (official notes §3.6).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from difo_cli.data import DemoSet
from difo_cli.envs.registry import TaskSpec
from difo_cli.methods.base import AdversarialConfig, Discriminator, FrozenReward, Stats, TransitionBatch
from difo_cli.methods.recording import RESUME_STREAM, ProgressFn, Recorder, mean_or_nan
from difo_cli.methods.resume import agent_state, replay_arrays, restore_agent, restore_replay
from difo_cli.recipes import Recipe
from difo_cli.rl.agents import SACConfig, SupervisedPolicyConfig, build_agent, derived_seed, make_vec_env
from difo_cli.rl.evaluation import EvalResult
from difo_cli.rl.relabel import RelabelingReplayBuffer
from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv, TransitionHistory
from difo_cli.runs import RunDir


def accumulate(sums: Stats, stats: Stats) -> None:
    """Add ``stats`` into ``sums`` on the device (no host synchronisation), in fp32."""
    for k, v in stats.items():
        sums[k] = sums[k] + v.float() if k in sums else v.float()


def as_floats(sums: Stats, n: int) -> dict[str, float]:
    """The means of accumulated stats, read from the device once."""
    return {k: float(v) / n for k, v in sums.items()}


class AgentTransitions(Protocol):
    """Where the discriminator's agent rows come from (SAC's replay buffer or PPO's history)."""

    def size(self) -> int: ...

    def sample_obs_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]: ...


class ExpertSampler:
    """Endless shuffled, drop-last minibatches of expert (s, s', terminal), on ``device``."""

    def state(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state(), "order": self._order, "pos": self._pos}

    def restore(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])
        self._order, self._pos = state["order"], state["pos"]

    def __init__(self, demos: DemoSet, batch_size: int, seed: int, device: str) -> None:
        pairs = demos.obs_pairs()
        self.obs = torch.as_tensor(pairs.obs, device=device)
        self.next_obs = torch.as_tensor(pairs.next_obs, device=device)
        self.terminals = torch.as_tensor(pairs.dones, dtype=torch.float32, device=device)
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
        return TransitionBatch(self.obs[idx], self.next_obs[idx], self.terminals[idx])


class AdversarialTrainer:
    """Owns the SB3 agent, the discriminator and its optimiser, and the expert sampler."""

    def __init__(
        self, recipe: Recipe, task: TaskSpec, demos: DemoSet, discriminator: Discriminator,
        seed: int, device: str, run: RunDir | None = None, progress: ProgressFn | None = None,
    ) -> None:
        config, rl = recipe.method, recipe.rl
        if (recipe.budget.env_steps is None or isinstance(rl, SupervisedPolicyConfig)
                or not isinstance(config, AdversarialConfig)):
            raise ValueError("adversarial training needs an adversarial method, budget.env_steps "
                             "and rl.algo sac or ppo")
        self.recipe, self.task, self.total_steps = recipe, task, recipe.budget.env_steps
        self.seed, self.device_type = seed, torch.device(device).type
        self.resumed = False
        self.config: AdversarialConfig = config
        self.discriminator = discriminator.to(device)
        self.disc_optimizer = torch.optim.Adam(
            self.discriminator.parameters(), lr=self.config.disc_lr, fused=True
        )
        self.expert = ExpertSampler(demos, self.config.batch_size, seed, device)
        self.recorder = Recorder(recipe, task, seed, run, progress, self.total_steps)
        venv: VecEnv = make_vec_env(task, recipe.rl.n_envs, seed)
        self.agent_transitions: AgentTransitions | None = None
        self.reward_source: Any
        if isinstance(discriminator, FrozenReward):
            venv = self.reward_source = LearnedRewardVecEnv(venv, self.reward, 1, device)
            if discriminator.normalize_reward:
                venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=rl.gamma)
            self.agent = build_agent(recipe.rl, venv, seed, device)
        elif isinstance(rl, SACConfig):
            self.agent = build_agent(rl, venv, seed, device, RelabelingReplayBuffer)
            buffer: RelabelingReplayBuffer = self.agent.replay_buffer  # type: ignore[union-attr,assignment]
            buffer.reward_fn = self.reward
            self.agent_transitions = self.reward_source = buffer
        else:
            venv = self.reward_source = LearnedRewardVecEnv(venv, self.reward, rl.disc_buffer_size,
                                                            device)
            self.agent = build_agent(recipe.rl, venv, seed, device)
            self.agent_transitions = venv.history
        self.venv = venv

    def precision(self) -> torch.autocast:
        """bf16 autocast for the discriminator's passes when the recipe asks for it (matmuls in
        bf16, parameters, optimiser state and reductions in fp32)."""
        return torch.autocast(self.device_type, torch.bfloat16, enabled=self.recipe.precision == "bf16")

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor, terminals: torch.Tensor) -> torch.Tensor:
        self.discriminator.eval()
        with torch.no_grad(), self.precision():
            r = self.discriminator.reward(obs, next_obs, terminals)
        self.discriminator.train()
        return r.float()

    def learned_reward_mean(self) -> float:
        """Mean learned reward (before any normalisation) of the last SAC batch or env step."""
        return float(getattr(self.reward_source, "last_reward_mean", float("nan")))

    def _step(self, loss: torch.Tensor) -> None:
        self.disc_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(self.discriminator.parameters(), self.config.max_grad_norm)
        self.disc_optimizer.step()

    def pretrain(self, model: FrozenReward) -> None:
        """``n_pretrain_steps`` steps on expert rows alone, then freeze."""
        sums: Stats = {}
        for step in range(1, model.n_pretrain_steps + 1):
            with self.precision():
                loss, stats = model.expert_loss(self.expert.sample())
            self._step(loss)
            accumulate(sums, stats)
            if step % self.recipe.log_every == 0 or step == model.n_pretrain_steps:
                n = step % self.recipe.log_every or self.recipe.log_every
                self.recorder.write_metrics(0, {"pretrain/steps": step, **as_floats(sums, n)})
                self.recorder.report(0, float("nan"), float("nan"))
                sums.clear()
        self.discriminator.requires_grad_(False)
        self.recorder.last_log_step = -1

    def train_discriminator(self) -> Stats:
        """``n_disc_updates_per_round`` steps; returns the mean of each stat (on the device)."""
        if self.agent_transitions is None:
            raise RuntimeError("a frozen reward is not trained on agent data")
        sums: Stats = {}
        n = self.config.n_disc_updates_per_round
        for _ in range(n):
            expert = self.expert.sample()
            agent = TransitionBatch(*self.agent_transitions.sample_obs_pairs(self.config.batch_size))
            with self.precision():
                loss, stats = self.discriminator.loss(expert, agent)
            self._step(loss)
            accumulate(sums, stats)
        return {k: v / n for k, v in sums.items()}

    def evaluate(self, steps: int) -> EvalResult:
        return self.recorder.evaluate(self.agent, steps, {"policy": self.agent.policy,
                                                          "discriminator": self.discriminator})

    def save_resume_point(self, callback: _RoundCallback) -> None:
        """Called at the start of a rollout, when the previous round (its agent update too) is
        complete."""
        steps = self.agent.num_timesteps
        tensors = {"agent": agent_state(self.agent), "discriminator": self.discriminator.state_dict(),
                   "disc_optimizer": self.disc_optimizer.state_dict(), "expert": self.expert.state(),
                   "disc_sums": dict(callback.disc_sums), "disc_rounds": callback.disc_rounds}
        arrays: dict[str, np.ndarray] = {}
        state: dict[str, Any] = {}
        if isinstance(self.agent_transitions, RelabelingReplayBuffer):
            arrays, state["replay"] = replay_arrays(self.agent_transitions)
        elif isinstance(self.agent_transitions, TransitionHistory):
            h = self.agent_transitions
            arrays = {"history/obs": h.obs, "history/next_obs": h.next_obs,
                      "history/terminals": h.terminals}
            state["history"] = {"pos": h.pos, "full": h.full}
        if isinstance(self.venv, VecNormalize):
            rms = self.venv.ret_rms
            arrays |= {"ret_rms/mean": np.asarray(rms.mean), "ret_rms/var": np.asarray(rms.var),
                       "ret_rms/count": np.asarray(rms.count)}
        self.recorder.save_resume_point(steps, tensors, arrays, state)

    def restore(self, run: RunDir) -> tuple[Stats, int]:
        """Continue from the run's resume point; returns the round callback's partial sums."""
        tensors, arrays, state = self.recorder.load_resume_point(run)
        restore_agent(self.agent, tensors["agent"])
        self.discriminator.load_state_dict(tensors["discriminator"])
        self.disc_optimizer.load_state_dict(tensors["disc_optimizer"])
        self.expert.restore(tensors["expert"])
        if "replay" in state and isinstance(self.agent_transitions, RelabelingReplayBuffer):
            restore_replay(self.agent_transitions, arrays, state["replay"])
        if "history" in state and isinstance(self.agent_transitions, TransitionHistory):
            h = self.agent_transitions
            h.obs[:], h.next_obs[:] = arrays["history/obs"], arrays["history/next_obs"]
            h.terminals[:] = arrays["history/terminals"]
            h.pos, h.full = state["history"]["pos"], state["history"]["full"]
        if isinstance(self.venv, VecNormalize):
            rms = self.venv.ret_rms
            rms.mean, rms.var = arrays["ret_rms/mean"], arrays["ret_rms/var"]
            rms.count = float(arrays["ret_rms/count"])
        if isinstance(self.discriminator, FrozenReward):
            self.discriminator.requires_grad_(False)
        steps = int(state["step"])
        self.venv.seed(derived_seed(self.seed, RESUME_STREAM, steps))  # fresh episodes, reproducibly
        self.resumed = True
        return tensors["disc_sums"], tensors["disc_rounds"]

    def learn(self, resume_from: RunDir | None = None) -> EvalResult:
        """Train for the recipe's budget (the rest of it, from a resume point); evaluate every
        ``eval.every`` steps and at the end."""
        callback = _RoundCallback(self)
        if resume_from is not None:
            sums, callback.disc_rounds = self.restore(resume_from)
            callback.disc_sums.update(sums)
        elif isinstance(self.discriminator, FrozenReward):
            self.pretrain(self.discriminator)
        remaining = self.total_steps - self.agent.num_timesteps
        if remaining > 0:
            self.agent.learn(total_timesteps=remaining, callback=callback, log_interval=None,  # type: ignore[arg-type]
                             reset_num_timesteps=not self.resumed)
        steps = self.agent.num_timesteps
        if self.recorder.last_log_step != steps:
            callback.write_metrics()
        if self.recorder.last_eval is None or self.recorder.last_eval_step != steps:
            return self.evaluate(steps)
        return self.recorder.last_eval

    def close(self) -> None:
        self.venv.close()
        self.recorder.close()


class _RoundCallback(BaseCallback):
    """Discriminator steps after each rollout; metrics, evaluation and progress on schedule."""

    def __init__(self, trainer: AdversarialTrainer) -> None:
        super().__init__()
        self.trainer = trainer
        self.disc_sums: Stats = {}
        self.disc_rounds = 0

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.trainer.recorder.checkpoint_due(self.num_timesteps):
            self.trainer.save_resume_point(self)

    def _on_rollout_end(self) -> None:
        t, rec = self.trainer, self.trainer.recorder
        source = t.agent_transitions
        if source is not None and source.size() > 0 and t.config.n_disc_updates_per_round > 0:
            accumulate(self.disc_sums, t.train_discriminator())
            self.disc_rounds += 1
        steps = self.num_timesteps
        if rec.log_due(steps):
            self.write_metrics()
        if rec.eval_due(steps):
            t.evaluate(steps)
        rec.report(steps, *self._train_stats())
        agent = t.agent
        if isinstance(source, RelabelingReplayBuffer) and isinstance(agent, SAC) \
                and steps > agent.learning_starts:
            # SB3 trains next (same condition, same counts): its batches, relabelled by the
            # discriminator that the round's updates just left, in one call.
            source.prepare_round(agent.gradient_steps, agent.batch_size)

    def _train_stats(self) -> tuple[float, float]:
        agent = self.trainer.agent
        ret = mean_or_nan(ep["r"] for ep in agent.ep_info_buffer)  # type: ignore[union-attr]
        return mean_or_nan(agent.ep_success_buffer or []), ret

    def write_metrics(self) -> None:
        t = self.trainer
        success, ret = self._train_stats()
        sb3 = t.agent.logger.name_to_value
        row: dict[str, Any] = {
            "train/success_rate": success, "train/return_mean": ret,
            "train/episodes": len(t.agent.ep_info_buffer or []),
            "train/learned_reward_mean": t.learned_reward_mean(),
            **{f"{t.recipe.rl.algo}/{k.split('/')[-1]}": float(v) for k, v in sb3.items()
               if k.startswith("train/")},
            **as_floats(self.disc_sums, self.disc_rounds),
        }
        self.disc_sums.clear()
        self.disc_rounds = 0
        t.recorder.write_metrics(self.num_timesteps, row)
