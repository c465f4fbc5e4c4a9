"""The SB3 loop every online method shares: the agent collects a rollout, difo's round runs
at its end (through a callback), and the agent updates, until the schedule's total. A subclass
gives the reward source and adds its own work to the round (the adversarial methods: the
discriminator's steps), its metrics, checkpointed modules and resume state.

A rollout's start is the safe point for a stop. A PPO round (a rollout of thousands of env
steps, the discriminator's steps, then epochs of updates) lasts from 40 s to minutes, so a PPO
run holds a copy of the resume point at each rollout's start and writes it when asked to stop
before the next one: at once during the rollout, which changes none of what it holds, or when
the grace time runs out during the update. SAC's rounds are a few env steps long: its next
safe point always comes in time."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from torch import nn

from difo_cli.engine.context import ResumePoint, TrainContext
from difo_cli.engine.recording import RESUME_STREAM, Recorder, mean_or_nan
from difo_cli.engine.resume import agent_state, restore_agent
from difo_cli.engine.reward_sources import RewardSource
from difo_cli.rl.agents import derived_seed
from difo_cli.rl.backends import backend_of
from difo_cli.rl.evaluation import EvalResult
from difo_cli.runfiles import stopping


class OnlineTrainer:
    """Owns the recorder and the reward source (which owns the SB3 agent and its envs)."""

    def __init__(self, ctx: TrainContext, recorder: Recorder, source: RewardSource) -> None:
        self.ctx, self.seed, self.total_steps = ctx, ctx.seed, ctx.schedule.total
        self.recorder, self.source = recorder, source
        self.agent, self.venv = source.agent, source.venv
        self.resumed = False
        self.holds_resume_point = backend_of(self.agent).long_rounds

    def before_learning(self) -> None:
        """Called once, before the first round of a run that is not resumed."""

    def round(self) -> None:
        """The method's own work at the end of a rollout (nothing for the env's reward)."""

    def extra_metrics(self) -> dict[str, Any]:
        return {}

    def extra_modules(self) -> dict[str, nn.Module]:
        return {}

    def extra_state(self) -> dict[str, Any]:
        """The method's tensors in a resume point, beside the agent's."""
        return {}

    def restore_extra(self, tensors: dict[str, Any]) -> None: ...

    def end_of_rollout(self) -> None:
        """A round: the method's work, what the schedule says is due, then the reward source's
        preparation for the agent's update."""
        self.round()
        self.recorder.after_round(self.agent.num_timesteps, self, checkpoint=False)
        self.source.after_round()

    # ----------------------------------------------------------------- what the recorder reads

    def checkpoint_modules(self) -> dict[str, nn.Module]:
        return {"policy": self.agent.policy, **self.extra_modules()}

    def train_stats(self) -> tuple[float, float]:
        ret = mean_or_nan(ep["r"] for ep in self.agent.ep_info_buffer)  # type: ignore[union-attr]
        return mean_or_nan(self.agent.ep_success_buffer or []), ret

    def metrics_row(self) -> dict[str, Any]:
        success, ret = self.train_stats()
        sb3 = self.agent.logger.name_to_value
        reward_mean, first_steps_share = self.source.learned_reward_stats()
        return {
            "train/success_rate": success, "train/return_mean": ret,
            "train/episodes": len(self.agent.ep_info_buffer or []),
            "train/learned_reward_mean": reward_mean,
            "train/learned_reward_first_steps_share": first_steps_share,
            **{f"{self.ctx.rl.algo}/{k.split('/')[-1]}": float(v) for k, v in sb3.items()
               if k.startswith("train/")},
            **self.extra_metrics(),
        }

    def resume_point(self) -> ResumePoint:
        """Taken at the start of a rollout, when the previous round (its agent update too) is
        complete."""
        return ResumePoint(self.resume_tensors(), *self.source.state())

    def resume_tensors(self) -> dict[str, Any]:
        return {"agent": agent_state(self.agent), **self.extra_state()}

    def at_rollout_start(self) -> None:
        """The safe point: a resume point if one is due (or a stop was asked for), then, for PPO,
        this point held in memory until the next."""
        steps = self.agent.num_timesteps
        self.recorder.checkpoint_if_due(steps, self)
        if self.holds_resume_point:
            self.recorder.hold(steps, self.resume_tensors(), self.source.state)

    def restore(self) -> None:
        """Continue from the sink's resume point."""
        tensors, arrays, state = self.recorder.load_resume_point()
        restore_agent(self.agent, tensors["agent"])
        self.restore_extra(tensors)
        self.source.restore(arrays, state)
        steps = int(state["step"])
        self.venv.seed(derived_seed(self.seed, RESUME_STREAM, steps))  # fresh episodes, reproducibly
        self.resumed = True

    def learn(self, resume: bool = False) -> EvalResult:
        """Train for the schedule's total (the rest of it, from a resume point); evaluate every
        ``eval_every`` steps and at the end."""
        if resume:
            self.restore()
        else:
            self.before_learning()
        remaining = self.total_steps - self.agent.num_timesteps
        if remaining > 0:
            try:
                self.agent.learn(total_timesteps=remaining, callback=_RoundCallback(self), log_interval=None,  # type: ignore[arg-type]
                                 reset_num_timesteps=not self.resumed)
            except stopping.LateStop:
                if self.recorder.held is None:
                    raise
                self.recorder.stop_at_held()
        return self.recorder.finish(self.agent.num_timesteps, self)

    def close(self) -> None:
        self.venv.close()
        self.recorder.close()


class _RoundCallback(BaseCallback):
    """SB3's hooks into the trainer: the safe point at the start of a rollout (the previous
    round is then complete), a stop at the held point during the rollout, and the round at its
    end."""

    def __init__(self, trainer: OnlineTrainer) -> None:
        super().__init__()
        self.trainer = trainer

    def _on_step(self) -> bool:
        if stopping.requested() is not None and self.trainer.recorder.held is not None:
            self.trainer.recorder.stop_at_held()
        return True

    def _on_rollout_start(self) -> None:
        self.trainer.at_rollout_start()

    def _on_rollout_end(self) -> None:
        self.trainer.end_of_rollout()
