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
from typing import TYPE_CHECKING, Annotated, ClassVar, Literal

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field
from stable_baselines3.common.policies import ActorCriticPolicy

from difo_cli.methods.recording import ProgressFn, Recorder
from difo_cli.rl.agents import build_agent, make_vec_env
from difo_cli.rl.evaluation import EvalResult

if TYPE_CHECKING:  # run-time imports would cycle: recipes → method registry → this module
    from difo_cli.data import DemoSet
    from difo_cli.envs.registry import TaskSpec
    from difo_cli.recipes import Recipe
    from difo_cli.runs import RunDir


class BCConfig(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")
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
    def __init__(
        self, recipe: Recipe, task: TaskSpec, demos: DemoSet, seed: int, device: str,
        run: RunDir | None = None, progress: ProgressFn | None = None,
    ) -> None:
        if not isinstance(recipe.method, BCConfig) or recipe.budget.batches is None:
            raise ValueError("BCTrainer needs a bc recipe with budget.batches")
        if not demos.has_actions:
            raise ValueError("bc needs demos with actions")
        self.config, self.total_batches = recipe.method, recipe.budget.batches
        self.venv = make_vec_env(task, 1, seed)
        self.agent = build_agent(recipe.rl, self.venv, seed, device)
        obs = np.concatenate([t.obs[:-1] for t in demos.trajectories])
        acts = np.concatenate([t.acts for t in demos.trajectories if t.acts is not None])
        self.obs = torch.as_tensor(obs, device=device)  # pixels stay uint8
        self.acts = torch.as_tensor(acts.reshape(len(acts), -1), dtype=torch.float32, device=device)
        self.generator = torch.Generator().manual_seed(seed)
        self.fitter = BCFitter(self.agent.policy, self.config.lr, self.config.ent_weight,  # type: ignore[arg-type]
                               self.config.l2_weight)
        self.recorder = Recorder(recipe, task, seed, run, progress, self.total_batches, unit="batches")

    def learn(self, resume_from: RunDir | None = None) -> EvalResult:
        """Fit in chunks up to the next log, evaluation or resume point; evaluate at the end too."""
        rec, done = self.recorder, 0
        sums: dict[str, float] = defaultdict(float)
        since_log = 0
        if resume_from is not None:
            tensors, _, state = rec.load_resume_point(resume_from)
            self.agent.policy.load_state_dict(tensors["policy"])
            self.fitter.optimizer.load_state_dict(tensors["optimizer"])
            self.generator.set_state(tensors["generator"])
            sums.update(tensors["sums"])
            done, since_log = int(state["step"]), int(state["since_log"])
        result: EvalResult | None = None
        while done < self.total_batches:
            chunk = min(rec.next_log, rec.next_eval, rec.next_checkpoint, self.total_batches) - done
            for k, v in self.fitter.fit(self.obs, self.acts, chunk, self.config.batch_size,
                                        self.generator).items():
                sums[k] += v * chunk
            done, since_log = done + chunk, since_log + chunk
            if rec.log_due(done) or done == self.total_batches:
                rec.write_metrics(done, {k: v / since_log for k, v in sums.items()})
                sums.clear()
                since_log = 0
            if rec.eval_due(done) or done == self.total_batches:
                result = rec.evaluate(self.agent, done, {"policy": self.agent.policy})
            if rec.checkpoint_due(done) and done < self.total_batches:
                tensors = {"policy": self.agent.policy.state_dict(),
                           "optimizer": self.fitter.optimizer.state_dict(),
                           "generator": self.generator.get_state(), "sums": dict(sums)}
                rec.save_resume_point(done, tensors, {}, {"since_log": since_log})
            rec.report(done, float("nan"), float("nan"))
        if result is None:
            raise RuntimeError("budget.batches must be positive")
        return result

    def close(self) -> None:
        self.venv.close()
        self.recorder.close()
