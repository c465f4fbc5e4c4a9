"""BC: behavioural cloning from the expert's *actions* (Pomerleau 1991) — privileged.

The only method that reads expert actions, so it is not learning from observation; the paper
uses it as an upper-bound baseline. A Gaussian policy π (SB3's ``ActorCriticPolicy``) minimises

    L(π) = E_expert[−log π(a | s)] − w_ent · H[π(· | s)] + w_l2 · ½ Σ_θ θ²

on minibatches of expert (s, a) pairs (as ``imitation``'s BC, official notes §3.5), with θ the
parameters of π (imitation's L2 covers the unused value head too, which changes nothing for π). The budget
is ``budget.batches`` gradient batches, and ``eval.every`` counts batches too. The same loss
serves BCO, on actions its inverse model inferred.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import torch
from pydantic import Field
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

from difo_cli.engine.context import ResumePoint, TrainContext
from difo_cli.engine.recording import Recorder
from difo_cli.engine.settings import MethodSettings
from difo_cli.rl.agents import make_vec_env
from difo_cli.rl.backends import build_agent, supervised
from difo_cli.rl.evaluation import EvalResult


class BCConfig(MethodSettings):
    budget_unit: ClassVar[str] = "batches"
    rl_algos: ClassVar[tuple[str, ...]] = ("supervised",)

    name: Literal["bc"] = "bc"
    lr: Annotated[float, Field(gt=0)] = 3e-4
    batch_size: Annotated[int, Field(gt=0)] = 128
    ent_weight: Annotated[float, Field(ge=0)] = 1e-3
    l2_weight: Annotated[float, Field(ge=0)] = 1e-4


def actor_parameters(policy: ActorCriticPolicy) -> list[torch.nn.Parameter]:
    """The parameters that shape π(a | s): all but the value head, which BC never trains."""
    return [p for name, p in policy.named_parameters()
            if not name.startswith(("value_net.", "mlp_extractor.value_net."))]


def bc_loss(
    policy: ActorCriticPolicy, obs: torch.Tensor, acts: torch.Tensor, ent_weight: float, l2_weight: float
) -> tuple[torch.Tensor, dict[str, float]]:
    """The BC objective above on (B, *S) states and (B, A) actions, and its parts."""
    dist = policy.get_distribution(obs)  # the actor only: the value head plays no part in BC
    neglogp = -dist.log_prob(acts).mean()
    entropy = dist.entropy()
    ent = entropy.mean() if entropy is not None else torch.zeros(())
    l2 = 0.5 * torch.stack([p.pow(2).sum() for p in actor_parameters(policy)]).sum()
    loss = neglogp - ent_weight * ent + l2_weight * l2
    return loss, {"bc/loss": loss.item(), "bc/neglogp": neglogp.item(), "bc/entropy": ent.item(),
                  "bc/l2_norm": (2 * l2.item()) ** 0.5}


class BCFitter:
    """Adam on a policy with :func:`bc_loss`; keeps its optimiser across calls (BCO refits)."""

    def __init__(self, policy: ActorCriticPolicy, lr: float, ent_weight: float, l2_weight: float) -> None:
        self.policy, self.ent_weight, self.l2_weight = policy, ent_weight, l2_weight
        self.optimizer = torch.optim.Adam(actor_parameters(policy), lr=lr, fused=True)

    def fit(self, obs: torch.Tensor, acts: torch.Tensor, n_batches: int, batch_size: int,
            generator: torch.Generator) -> dict[str, float]:
        """``n_batches`` steps on uniform minibatches of (obs, acts); the mean of each stat."""
        sums: dict[str, float] = defaultdict(float)
        self.policy.set_training_mode(True)
        for _ in range(n_batches):
            idx = torch.randint(0, len(obs), (batch_size,), generator=generator).to(obs.device)
            loss, stats = bc_loss(self.policy, obs[idx], acts[idx], self.ent_weight, self.l2_weight)
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            for k, v in stats.items():
                sums[k] += v
        self.policy.set_training_mode(False)
        return {k: v / max(n_batches, 1) for k, v in sums.items()}


class BCTrainer:
    """Fits in chunks up to the next log, evaluation or resume point; the budget counts batches."""

    def __init__(self, config: BCConfig, ctx: TrainContext) -> None:
        if not ctx.demos.has_actions:
            raise ValueError("bc needs demos with actions")
        self.config, self.total_batches = config, ctx.schedule.total
        rl = supervised(ctx.rl, "bc")
        self.venv = make_vec_env(ctx.task, rl.n_envs, ctx.seed)  # gives the policy its spaces
        self.agent = build_agent(rl, self.venv, ctx.seed, ctx.device)
        trajectories = ctx.demos.trajectories
        obs = np.concatenate([t.obs[:-1] for t in trajectories])
        acts = np.concatenate([t.acts for t in trajectories if t.acts is not None])
        self.obs = torch.as_tensor(obs, device=ctx.device)  # pixels stay uint8
        self.acts = torch.as_tensor(acts.reshape(len(acts), -1), dtype=torch.float32, device=ctx.device)
        self.generator = torch.Generator().manual_seed(ctx.seed)
        self.fitter = BCFitter(self.agent.policy, self.config.lr, self.config.ent_weight,
                               self.config.l2_weight)
        self.recorder = Recorder(ctx)
        self.sums: dict[str, float] = defaultdict(float)  # batch-weighted stats since the last row
        self.since_log = 0

    def checkpoint_modules(self) -> dict[str, nn.Module]:
        return {"policy": self.agent.policy}

    def train_stats(self) -> tuple[float, float]:
        return float("nan"), float("nan")  # no training episodes

    def metrics_row(self) -> dict[str, Any]:
        row = {k: v / self.since_log for k, v in self.sums.items()}
        self.sums.clear()
        self.since_log = 0
        return row

    def resume_point(self) -> ResumePoint:
        tensors = {"policy": self.agent.policy.state_dict(), "optimizer": self.fitter.optimizer.state_dict(),
                   "generator": self.generator.get_state(), "sums": dict(self.sums)}
        return ResumePoint(tensors, {}, {"since_log": self.since_log})

    def restore(self) -> int:
        """Continue from the sink's resume point; returns the batches done."""
        tensors, _, state = self.recorder.load_resume_point()
        self.agent.policy.load_state_dict(tensors["policy"])
        self.fitter.optimizer.load_state_dict(tensors["optimizer"])
        self.generator.set_state(tensors["generator"])
        self.sums.update(tensors["sums"])
        self.since_log = int(state["since_log"])
        return int(state["step"])

    def learn(self, resume: bool = False) -> EvalResult:
        rec = self.recorder
        done = self.restore() if resume else 0
        while done < self.total_batches:
            chunk = min(rec.next_log, rec.next_eval, rec.next_checkpoint, self.total_batches) - done
            for k, v in self.fitter.fit(self.obs, self.acts, chunk, self.config.batch_size,
                                        self.generator).items():
                self.sums[k] += v * chunk
            done, self.since_log = done + chunk, self.since_log + chunk
            rec.after_round(done, self, done=done == self.total_batches)
        if rec.last_eval is None:
            raise RuntimeError("budget.batches must be positive")
        return rec.last_eval

    def close(self) -> None:
        self.venv.close()
        self.recorder.close()
