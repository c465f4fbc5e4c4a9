"""The one adversarial loop every discriminator-based method runs on.

Each round (official notes §2.1): the agent collects a rollout, the discriminator takes
``n_disc_updates_per_round`` steps on ``batch_size`` expert + as many agent transitions, then
the agent updates. With SAC a rollout is ``n_envs × train_freq`` transitions; with PPO it is
``n_envs × n_steps``. Where the agent's rewards and the discriminator's agent rows come from is
the run's :class:`~difo_cli.engine.reward_sources.RewardSource`, chosen once. The loop is SB3's
own ``learn`` (:class:`~difo_cli.engine.online.OnlineTrainer`), and the shared
:class:`~difo_cli.engine.recording.Recorder` decides what is logged, evaluated and saved when.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from difo_cli.data import DemoSet
from difo_cli.engine.context import TrainContext
from difo_cli.engine.online import OnlineTrainer
from difo_cli.engine.recording import Recorder
from difo_cli.engine.reward_sources import reward_source
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.rewards.nets import Discriminator, FrozenReward, Stats, TransitionBatch
from difo_cli.rl.agents import AgentClasses, make_vec_env


def accumulate(sums: Stats, stats: Stats) -> None:
    """Add ``stats`` into ``sums`` on the device (no host synchronisation), in fp32."""
    for k, v in stats.items():
        sums[k] = sums[k] + v.float() if k in sums else v.float()


def as_floats(sums: Stats, n: int) -> dict[str, float]:
    """The means of accumulated stats, read from the device once."""
    return {k: float(v) / n for k, v in sums.items()}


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


class AdversarialTrainer(OnlineTrainer):
    """Adds the discriminator, its optimiser and the expert sampler to the shared SB3 loop; the
    reward source (chosen by the model and the backend) feeds the discriminator's rewards to the
    agent. A method whose agent is its own SAC variant or policy (DePO) passes ``classes``."""

    def __init__(self, config: AdversarialConfig, ctx: TrainContext, discriminator: Discriminator,
                 classes: AgentClasses | None = None) -> None:
        self.config = config
        self.device_type = torch.device(ctx.device).type
        self.discriminator = discriminator.to(ctx.device)
        if ctx.compile:
            for network in self.discriminator.children():
                network.compile(dynamic=False)  # one graph per batch shape; a round has few
        self.disc_optimizer = torch.optim.Adam(
            self.discriminator.parameters(), lr=self.config.disc_lr, fused=True
        )
        self.expert = ExpertSampler(ctx.demos, self.config.batch_size, ctx.seed, ctx.device)
        recorder = Recorder(ctx)
        source = reward_source(discriminator, make_vec_env(ctx.task, ctx.rl.n_envs, ctx.seed), ctx.rl,
                               self.reward, ctx.seed, ctx.device, classes)
        super().__init__(ctx, recorder, source)
        self.disc_sums: Stats = {}  # the discriminator's stats since the last metrics row
        self.disc_rounds = 0

    def precision(self) -> torch.autocast:
        """bf16 autocast for the discriminator's passes when the run asks for it (matmuls in
        bf16, parameters, optimiser state and reductions in fp32)."""
        return torch.autocast(self.device_type, torch.bfloat16, enabled=self.ctx.precision == "bf16")

    def reward(self, obs: torch.Tensor, next_obs: torch.Tensor, terminals: torch.Tensor) -> torch.Tensor:
        self.discriminator.eval()
        with torch.no_grad(), self.precision():
            r = self.discriminator.reward(obs, next_obs, terminals)
        self.discriminator.train()
        return r.float()

    def _step(self, loss: torch.Tensor) -> None:
        self.disc_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(self.discriminator.parameters(), self.config.max_grad_norm)
        self.disc_optimizer.step()

    def pretrain(self, model: FrozenReward) -> None:
        """``n_pretrain_steps`` steps on expert rows alone, then freeze."""
        sums: Stats = {}
        log_every = self.ctx.schedule.log_every
        for step in range(1, model.n_pretrain_steps + 1):
            with self.precision():
                loss, stats = model.expert_loss(self.expert.sample())
            self._step(loss)
            accumulate(sums, stats)
            if step % log_every == 0 or step == model.n_pretrain_steps:
                n = step % log_every or log_every
                self.recorder.write_metrics(0, {"pretrain/steps": step, **as_floats(sums, n)})
                self.recorder.report(0, float("nan"), float("nan"))
                sums.clear()
        self.discriminator.requires_grad_(False)
        self.recorder.last_log_step = -1

    def train_discriminator(self) -> Stats:
        """``n_disc_updates_per_round`` steps; returns the mean of each stat (on the device)."""
        transitions = self.source.agent_transitions
        if transitions is None:
            raise RuntimeError("a frozen reward is not trained on agent data")
        sums: Stats = {}
        n = self.config.n_disc_updates_per_round
        for _ in range(n):
            expert = self.expert.sample()
            agent = TransitionBatch(*transitions.sample_obs_pairs(self.config.batch_size))
            with self.precision():
                loss, stats = self.discriminator.loss(expert, agent)
            self._step(loss)
            accumulate(sums, stats)
        return {k: v / n for k, v in sums.items()}

    def before_learning(self) -> None:
        self.source.before_learning(self)  # DIFO-NA's frozen reward pre-trains here

    def round(self) -> None:
        """The discriminator's steps, when it learns from agent data and has some."""
        transitions = self.source.agent_transitions
        if transitions is not None and transitions.size() > 0 and self.config.n_disc_updates_per_round > 0:
            accumulate(self.disc_sums, self.train_discriminator())
            self.disc_rounds += 1

    def extra_metrics(self) -> dict[str, Any]:
        row = as_floats(self.disc_sums, self.disc_rounds)
        self.disc_sums.clear()
        self.disc_rounds = 0
        return row

    def extra_modules(self) -> dict[str, nn.Module]:
        return {"discriminator": self.discriminator}

    def extra_state(self) -> dict[str, Any]:
        return {"discriminator": self.discriminator.state_dict(),
                "disc_optimizer": self.disc_optimizer.state_dict(), "expert": self.expert.state(),
                "disc_sums": dict(self.disc_sums), "disc_rounds": self.disc_rounds}

    def restore_extra(self, tensors: dict[str, Any]) -> None:
        self.discriminator.load_state_dict(tensors["discriminator"])
        self.disc_optimizer.load_state_dict(tensors["disc_optimizer"])
        self.expert.restore(tensors["expert"])
        self.disc_sums.update(tensors["disc_sums"])
        self.disc_rounds = tensors["disc_rounds"]
