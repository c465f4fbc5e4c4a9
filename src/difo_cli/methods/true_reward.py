"""The RL backend on the env's own reward: PRIVILEGED, not imitation.

It reads no demonstrations and learns from the task's true reward with the recipe's SAC or PPO
settings, on the same harness (envs, seeds, schedule, evaluation) as the imitation methods. It
is the reference for what RL itself reaches at a budget: where the backend does not learn a
task from the true reward within the budget, no imitation method on that backend can be
expected to (issue 15).
"""

from __future__ import annotations

from typing import Literal

from difo_cli.engine.context import TrainContext
from difo_cli.engine.online import OnlineTrainer
from difo_cli.engine.recording import Recorder
from difo_cli.engine.reward_sources import EnvReward
from difo_cli.engine.settings import MethodSettings
from difo_cli.rl.agents import make_vec_env
from difo_cli.rl.backends import online


class TrueRewardConfig(MethodSettings):
    name: Literal["true-reward"] = "true-reward"


class TrueRewardTrainer(OnlineTrainer):
    def __init__(self, config: TrueRewardConfig, ctx: TrainContext) -> None:
        rl = online(ctx.rl, "true-reward")
        recorder = Recorder(ctx)
        super().__init__(ctx, recorder, EnvReward(make_vec_env(ctx.task, rl.n_envs, ctx.seed), rl,
                                                  ctx.seed, ctx.device))
