"""IQ-Learn: Inverse soft-Q Learning for Imitation (Garg et al., 2021), state-only.

IQ-Learn learns no reward net: SAC's own critic Q is trained with the inverse soft-Q objective,
and the reward is implicit in it, r = Q(s, a) − γ(1 − d)·V̄(s'). SAC's actor then maximises
the same Q. Per gradient step, ``batch_size`` expert rows (s_E, s'_E, d_E) from the demos and
as many agent rows (s_A, a_A, s'_A, d_A) from the replay buffer (the buffer's reward column is
never read), with α the fixed entropy coefficient, γ from the ``rl`` block, and

    V(s)   = Q(s, ã) − α log π(ã | s),         ã ~ π(·|s)   (one sample, the actor's step's)
    V̄(s')  = Q̄(s', ã') − α log π(ã' | s'),     ã' ~ π(·|s') (target critic Q̄, no gradient)
    y      = γ (1 − d) V̄(s')
    r_E    = Q(s_E, a_A,i) − y_E                 (the expert's implied reward; a_A,i the action of
                                                 agent row i, for expert row i; ``agent_actions``)
        or = V(s_E) − y_E                        (``expert_q: soft_value``)
    r_A    = Q(s_A, a_A) − y_A                   (the agent's implied reward)

the critic minimises (φ = identity, the authors' "value" form over expert + agent rows, and the
χ² regulariser on all rows, weight 1/(4·chi2_alpha), chi2_alpha = α unless set: the authors'
weight 1/(4·ent_coef), which IQ-Learn's own code also takes from its entropy coefficient)

    L_Q = − mean_E[r_E]  +  mean_{E ∪ A}[V(s) − y]  +  1/(4·chi2_alpha) · mean_{E ∪ A}[r²]

(r is r_E on expert rows, r_A on agent rows); the actor minimises SAC's loss at the fixed α on
the states of both batches (the original IQ-Learn's online update uses both),

    L_π = mean_{s ∈ E ∪ A}[α log π(ã | s) − Q(s, ã)],

with its own learning rate, after the critic's step; then Q̄ ← τ·Q + (1 − τ)·Q̄ (SAC's polyak).

**State-only form (which, and why).** The paper's expert term is Q(s_E, a_E) − γV(s'_E), which
needs the expert's action. Two action-free forms are implemented; neither reads an expert action:

- ``agent_actions`` (default): the original code's ``only_expert_states`` mode, which the DIFO
  authors' baseline used (official notes §3.8): expert row i takes agent row i's replay action.
  Since agent rows are uniform replay draws, Q(s_E, a_A) is a one-sample estimate of
  E_{a~μ}[Q(s_E, a)], μ the replay buffer's action marginal: a soft value of s_E under a fixed,
  broad behaviour distribution, so r_E is again a function of the observed pair (s_E, s'_E).
- ``soft_value``: Q(s_E, a_E) replaced by V(s_E) under the *current* policy, r_E = V(s_E) −
  γ(1 − d)V̄(s'_E), the implied state-only reward. It reinforces itself: the expert term raises
  Q(s_E, ã) at the policy's own sampled action, which the actor then follows, so the policy
  narrows on expert states. Measured (PointMaze U-maze recipe, 40k env steps, seeds 0 and 1,
  10-episode evaluations at 40k): policy entropy 1.3 → −0.8 and −0.3 (``agent_actions``: 1.1 and
  1.1), eval success 0.1 and 0.0 (``agent_actions``: 0.7 and 0.8), eval return 114 and 122
  (139 and 156). So the authors' pairing is the default; ``soft_value`` is kept for comparison.

What the state-only objective learns (worth knowing when reading its curves): (1) in the
``soft_value`` form r_E and the expert half of the value term are the same quantity (in the
default form nearly so, Q(s_E, a_A) against Q(s_E, ã)), so the first-order signal raises V on
expert states and lowers it on agent states (a state-occupancy contrast); s' enters through the
target V̄ and the χ² term, which ties r_E's Q to γV̄(s'_E) and Q(s_A, a_A) to γV̄(s'_A), so the
actor's Q(s, a) comes to prefer actions whose next states have a high V (expert-like ones). It is
the target network's semi-gradient that carries this signal: with exact gradients and on-policy
occupancies both V terms would telescope to (1 − γ)·E[V(s₀)] and cancel. (2) The per-transition
state-only reward V(s) − γV̄(s') is potential shaping of V and orders transitions badly (a step
toward higher V scores *lower*); the objective's pair r_E > 0 > r_A (χ² optimum ±2·chi2_alpha:
±0.02 at the authors' 0.01, ±1 at IQ-Learn's offline default 0.5) and V itself are what rank
expert above agent (``tests/test_iq_learn.py``), and
``iq/reward_agent`` (r_A) is ``train/learned_reward_mean``. (3) Where expert and agent *states*
share one distribution and every step ends its episode (the Sine toy: s ~ U[0, 1], one step),
r_E carries no information about s' at all: no state-only IQ-Learn (either form) can learn Sine;
its smoke recipe only exercises the machinery.

Other departures and choices:
- The env's reward never reaches the learner: the agent's envs are wrapped in
  :class:`ZeroRewardVecEnv` (outside SB3's VecMonitor, which keeps logging the true training
  returns), and :meth:`IQLearnSAC.train` never reads the buffer's rewards either.
- Learning rates: SB3 gives the actor and critic one schedule; here the critic's optimiser runs
  at ``critic_lr`` and the actor's at ``actor_lr`` (set at every ``train`` call, after SB3's
  schedule would have). The agent is built with the method's ``critic_lr``, ``ent_coef`` and
  ``batch_size`` in place of the ``rl`` block's ``lr``, ``ent_coef`` and ``batch_size``.
- One critic (the authors'), ``n_critics=1``; SAC's input normalisation (``RunningObsNorm``,
  updated by the critic's and actor's training batches, expert states included), as the
  authors' policy's RunningNorm; no separate expert-range normaliser (there is no reward net).
- Float32 throughout (``precision: bf16`` applies to discriminators; IQ-Learn has none).
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal, Protocol, cast

import numpy as np
import torch
from pydantic import Field
from stable_baselines3 import SAC
from stable_baselines3.common.utils import polyak_update, update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.engine.adversarial import ExpertSampler, accumulate, as_floats
from difo_cli.engine.context import TrainContext
from difo_cli.engine.online import OnlineTrainer
from difo_cli.engine.recording import Recorder
from difo_cli.engine.resume import replay_state, restore_replay
from difo_cli.engine.reward_sources import RewardSource
from difo_cli.engine.settings import MethodSettings
from difo_cli.rewards.nets import Stats, TransitionBatch
from difo_cli.rl.agents import AgentClasses, SACConfig, make_vec_env
from difo_cli.rl.backends import build_agent, sac


class IQLearnConfig(MethodSettings):
    """The paper's IQ-Learn row (appendix table, the same on every task) and IQ-Learn's χ²
    weight. ``batch_size`` is expert rows per step (as many agent rows); ``critic_lr``,
    ``ent_coef`` and ``batch_size`` replace the ``rl`` block's ``lr``, ``ent_coef`` and
    ``batch_size`` when the agent is built."""

    rl_algos: ClassVar[tuple[str, ...]] = ("sac",)

    name: Literal["iq-learn"] = "iq-learn"
    batch_size: Annotated[int, Field(gt=0)] = Field(
        default=256, description="Expert rows per critic step (as many agent rows)."
    )
    actor_lr: Annotated[float, Field(gt=0)] = 3e-5
    critic_lr: Annotated[float, Field(gt=0)] = 3e-4
    ent_coef: Annotated[float, Field(gt=0)] = Field(
        default=0.01, description="Fixed SAC entropy coefficient α (not learnt)."
    )
    chi2_alpha: Annotated[float, Field(gt=0)] | None = Field(
        default=None, description="The χ² regulariser's weight is 1/(4·chi2_alpha); unset, the "
        "entropy coefficient (the authors': 1/(4·0.01) = 25, implied rewards at ±2·alpha = ±0.02)."
    )
    expert_q: Literal["agent_actions", "soft_value"] = Field(
        default="agent_actions", description="The expert's Q(s_E, a_E) in the objective: Q(s_E, a_A) "
        "with the agent row's replay action (the authors'), or the soft value V(s_E) under the policy."
    )

    def rl_conflict(self, rl: Any) -> str | None:
        for own, key in (("critic_lr", "lr"), ("ent_coef", "ent_coef"), ("batch_size", "batch_size")):
            mine, theirs = getattr(self, own), getattr(rl, key, None)
            if theirs is not None and theirs != mine:
                return (f"key 'rl.{key}' is {theirs!r}, but iq-learn builds its SAC with method.{own} "
                        f"({mine!r}) in its place; set rl.{key}: {mine!r}, or change method.{own}")
        return None


def iq_critic_loss(q_expert: torch.Tensor, v_expert: torch.Tensor, y_expert: torch.Tensor,
                   q_agent: torch.Tensor, v_agent: torch.Tensor, y_agent: torch.Tensor,
                   chi2_weight: float) -> tuple[torch.Tensor, Stats]:
    """The inverse soft-Q critic loss on (B_E,) expert and (B_A,) agent rows: ``q`` the Q the
    implied reward uses (V(s_E) itself in the state-only form), ``v`` the soft value V(s),
    ``y`` = γ(1 − d)V̄(s') (no gradient); ``chi2_weight`` = 1/(4·chi2_alpha)."""
    r_expert, r_agent = q_expert - y_expert, q_agent - y_agent
    expert_term = -r_expert.mean()
    value_term = torch.cat([v_expert - y_expert, v_agent - y_agent]).mean()
    chi2_term = chi2_weight * torch.cat([r_expert, r_agent]).pow(2).mean()
    loss = expert_term + value_term + chi2_term
    with torch.no_grad():
        stats = {
            "iq/critic_loss": loss.detach(), "iq/expert_term": expert_term.detach(),
            "iq/value_term": value_term.detach(), "iq/chi2_term": chi2_term.detach(),
            "iq/reward_expert": r_expert.mean(), "iq/reward_agent": r_agent.mean(),
            "iq/reward_agent_state_only": (v_agent - y_agent).mean(),
            "iq/v_expert": v_expert.mean(), "iq/v_agent": v_agent.mean(),
        }
    return loss, stats


class ExpertBatches(Protocol):
    def sample(self) -> TransitionBatch: ...


class IQLearnSAC(SAC):
    """SB3's SAC with IQ-Learn's critic objective in place of the soft Bellman regression.

    Built by :func:`~difo_cli.rl.agents.build_agent` (through ``AgentClasses``); call
    :meth:`configure` before learning to attach the expert batches and set the two learning
    rates. Statistics are summed on the device and read once per metrics row (:meth:`pop_stats`).
    """

    expert: ExpertBatches | None = None
    actor_lr: float = 3e-5
    critic_lr: float = 3e-4
    chi2_weight: float = 0.5
    expert_q: str = "agent_actions"

    def configure(self, config: IQLearnConfig, expert: ExpertBatches) -> None:
        if self.critic.n_critics != 1:
            raise ValueError("IQ-Learn trains one critic (policy_kwargs n_critics=1)")
        if self.ent_coef_optimizer is not None:
            raise ValueError("IQ-Learn uses a fixed entropy coefficient, not ent_coef 'auto'")
        self.expert = expert
        self.actor_lr, self.critic_lr = config.actor_lr, config.critic_lr
        self.chi2_weight = 1.0 / (4.0 * (config.chi2_alpha or config.ent_coef))
        self.expert_q = config.expert_q
        self._set_learning_rates()
        self.stat_sums: Stats = {}
        self.stat_steps = 0
        self.last_reward_mean: torch.Tensor = torch.tensor(float("nan"))

    def _set_learning_rates(self) -> None:
        update_learning_rate(self.actor.optimizer, self.actor_lr)
        update_learning_rate(self.critic.optimizer, self.critic_lr)

    def pop_stats(self) -> dict[str, float]:
        """Means of the step statistics since the last call (one device read)."""
        row = as_floats(self.stat_sums, self.stat_steps) if self.stat_steps else {}
        self.stat_sums, self.stat_steps = {}, 0
        return row

    @torch.no_grad()
    def soft_value(self, obs: torch.Tensor, target: bool = False) -> torch.Tensor:
        """(B,) V(s) = Q(s, ã) − α log π(ã|s), one ã ~ π(·|s); with the target critic if asked."""
        actions, log_prob = self.actor.action_log_prob(obs)
        critic = self.critic_target if target else self.critic
        return critic(obs, actions)[0].reshape(-1) - self.ent_coef_tensor * log_prob

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        if self.expert is None:
            raise RuntimeError("IQLearnSAC.configure was not called: no expert batches")
        self.policy.set_training_mode(True)
        self._set_learning_rates()  # in place of SB3's one shared schedule
        alpha = self.ent_coef_tensor
        for gradient_step in range(gradient_steps):
            replay = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            stats = self.step(self.expert.sample(), replay.observations, replay.actions,
                              replay.next_observations, replay.dones.reshape(-1), alpha)
            accumulate(self.stat_sums, stats)
            self.stat_steps += 1
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", float(alpha))
        self.logger.record("train/actor_learning_rate", self.actor_lr)
        self.logger.record("train/critic_learning_rate", self.critic_lr)

    def step(self, expert: TransitionBatch, obs: torch.Tensor, actions: torch.Tensor,
             next_obs: torch.Tensor, dones: torch.Tensor, alpha: torch.Tensor) -> Stats:
        """One critic step, then one actor step, on an expert batch and agent rows (s, a, s',
        termination); no reward is taken."""
        n_e, n_a = len(expert.obs), len(obs)
        e_done = torch.zeros(n_e, device=obs.device) if expert.terminals is None else expert.terminals
        states = torch.cat([expert.obs.to(obs.dtype), obs])
        next_states = torch.cat([expert.next_obs.to(obs.dtype), next_obs])
        done = torch.cat([e_done.to(obs.dtype), dones.to(obs.dtype)])

        actions_pi, log_prob = self.actor.action_log_prob(states)  # with gradient, for the actor
        with torch.no_grad():
            next_a, next_log_prob = self.actor.action_log_prob(next_states)
            next_v = self.critic_target(next_states, next_a)[0].reshape(-1) - alpha * next_log_prob
            y = (1 - done) * self.gamma * next_v

        # One critic pass: V's rows (s, ã) for all states, then Q(s_A, a_A), then (authors' form)
        # Q(s_E, a_A) with the agent row's action.
        q_obs, q_act = [states, obs], [actions_pi.detach(), actions]
        if self.expert_q == "agent_actions":
            paired = actions[torch.arange(n_e, device=obs.device) % n_a]
            q_obs.append(states[:n_e])
            q_act.append(paired)
        q = self.critic(torch.cat(q_obs), torch.cat(q_act))[0].reshape(-1)
        v = q[: n_e + n_a] - alpha * log_prob.detach()
        q_agent = q[n_e + n_a : n_e + 2 * n_a]
        q_expert = v[:n_e] if self.expert_q == "soft_value" else q[n_e + 2 * n_a :]
        critic_loss, stats = iq_critic_loss(q_expert, v[:n_e], y[:n_e], q_agent, v[n_e:], y[n_e:],
                                            self.chi2_weight)
        self.critic.optimizer.zero_grad()
        critic_loss.backward()
        self.critic.optimizer.step()

        q_pi = self.critic(states, actions_pi)[0].reshape(-1)
        actor_loss = (alpha * log_prob - q_pi).mean()
        self.actor.optimizer.zero_grad()
        actor_loss.backward()
        self.actor.optimizer.step()

        self.last_reward_mean = stats["iq/reward_agent"]
        return {**stats, "iq/actor_loss": actor_loss.detach(), "iq/entropy": -log_prob.detach().mean()}


class ZeroRewardVecEnv(VecEnvWrapper):
    """The agent's envs with every reward replaced by 0: the true reward is not even stored in
    the replay buffer. Wrap *outside* SB3's VecMonitor, which still logs the true returns."""

    def reset(self) -> VecEnvObs:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        return obs, np.zeros_like(rewards), dones, infos


def agent_classes() -> AgentClasses:
    """What IQ-Learn swaps into SB3's SAC: its update, and one critic. A checkpoint's
    ``policy.pt`` loads only into a policy built with these ``policy_kwargs``."""
    return AgentClasses(sac_class=IQLearnSAC, policy_kwargs={"n_critics": 1})


def checkpoint_classes(config: IQLearnConfig, rl: SACConfig, obs: ObsSpace) -> AgentClasses:
    """The agent classes a checkpointed ``policy.pt`` loads into (``difo eval``): one critic."""
    return agent_classes()


class IQLearnSource(RewardSource):
    """IQ-Learn's agent on zero-reward envs; its reward is implicit in its critic. Owns the
    replay buffer's part of a resume point."""

    def __init__(self, venv: VecEnv, rl: SACConfig, config: IQLearnConfig, expert: ExpertBatches,
                 seed: int, device: str) -> None:
        self.venv = ZeroRewardVecEnv(venv)
        rl = rl.model_copy(update={"lr": config.critic_lr, "ent_coef": config.ent_coef,
                                   "batch_size": config.batch_size})
        agent = cast(IQLearnSAC, build_agent(rl, self.venv, seed, device, classes=agent_classes()))
        agent.configure(config, expert)
        self.agent = self.sac = agent

    def learned_reward_stats(self) -> tuple[float, float]:
        return float(self.sac.last_reward_mean), float("nan")

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if self.sac.replay_buffer is None:
            raise RuntimeError("SAC has no replay buffer")
        return replay_state(self.sac.replay_buffer)

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        if self.sac.replay_buffer is None:
            raise RuntimeError("SAC has no replay buffer")
        restore_replay(self.sac.replay_buffer, arrays, state)


class IQLearnTrainer(OnlineTrainer):
    """SB3's loop with IQ-Learn's SAC: all of the method's work is in the agent's update, so a
    round adds nothing; the expert sampler and the step statistics go into resume points."""

    def __init__(self, config: IQLearnConfig, ctx: TrainContext) -> None:
        rl = sac(ctx.rl, "iq-learn")
        self.config = config
        self.expert = ExpertSampler(ctx.demos, config.batch_size, ctx.seed, ctx.device)
        recorder = Recorder(ctx)
        ours = {"lr": config.critic_lr, "ent_coef": config.ent_coef, "batch_size": config.batch_size}
        replaced = {k: (getattr(rl, k), v) for k, v in ours.items() if getattr(rl, k) != v}
        if replaced and ctx.sink is not None:
            ctx.sink.log("iq-learn replaces " + ", ".join(f"rl.{k} {old} by {new}"
                                                         for k, (old, new) in replaced.items()))
        source = IQLearnSource(make_vec_env(ctx.task, rl.n_envs, ctx.seed), rl, config,
                               self.expert, ctx.seed, ctx.device)
        super().__init__(ctx, recorder, source)
        self.sac: IQLearnSAC = source.sac

    def extra_metrics(self) -> dict[str, Any]:
        return self.sac.pop_stats()

    def extra_modules(self) -> dict[str, nn.Module]:
        return {}  # the critic is part of the policy's state dict

    def extra_state(self) -> dict[str, Any]:
        return {"expert": self.expert.state(), "iq_sums": dict(self.sac.stat_sums),
                "iq_steps": self.sac.stat_steps, "iq_last_reward": self.sac.last_reward_mean}

    def restore_extra(self, tensors: dict[str, Any]) -> None:
        self.expert.restore(tensors["expert"])
        self.sac.stat_sums = dict(tensors["iq_sums"])
        self.sac.stat_steps = int(tensors["iq_steps"])
        self.sac.last_reward_mean = tensors["iq_last_reward"]
