"""DePO: Decoupled Policy Optimization (Liu et al. 2022, "Plan Your Target and Learn Your
Skills: Transferable State-Only Imitation Learning via Decoupled Policy Optimization").

The policy is decoupled into a **state planner** h(ŝ'|s) and an **inverse dynamics model**
I(a|s, ŝ'), composed as π(a|s) = ∫ h(ŝ'|s) I(a|s, ŝ') dŝ', and trained against GAIfO's
discriminator (``methods/gaifo.py``, reused, not copied). With z = N(s) the frozen expert-range
map of the discriminators (``base.StateNormalizer``):

- planner: ẑ' = z + μ_h(s) + σ_h(s)·ε, ε ~ N(0, 1) (reparameterised). It predicts the *change*
  s' − s in N's coordinates (a residual, so an untrained planner proposes "stay about here",
  and the target stays well scaled whatever a feature's offset); μ_h, σ_h are an MLP of
  ``rl.net_arch`` on the policy's features of s (``RunningObsNorm`` when ``rl.normalize_obs``,
  as every SAC actor here), log σ_h clamped to SB3's [−20, 2].
- inverse dynamics: a = tanh(μ_I(z, ẑ') + σ_I(z, ẑ')·ε), an SB3-style squashed Gaussian, an MLP
  of ``idm_hidden`` (default ``rl.net_arch``) on [z, ẑ'] — both in N's coordinates, so the IDM's
  inputs never drift with running statistics and s and s' share one map.

Objectives, each round (a rollout of ``n_envs × train_freq`` transitions; ``B`` a batch):

1. discriminator (GAIfO, ``n_disc_updates_per_round`` steps of ``batch_size`` expert + as many
   agent rows from the whole replay): L_D = BCE(f(s_E, s'_E), 1) + BCE(f(s, s'), 0); the agent's
   reward r(s, s') = softplus(f(s, s')), relabelled from the current discriminator whenever SAC
   samples (the env's reward is never read).
2. inverse dynamics, ``n_idm_updates_per_round`` steps (1) of ``idm_batch_size`` (256) uniform
   (s, a, s') from the agent's own replay buffer, Adam ``idm_lr`` (3e-4), maximum likelihood:
   L_I = −(1/B) Σ log I(a | N(s), N(s')), with SB3's squashed-Gaussian density
   log I = log 𝒩(atanh a; μ_I, σ_I²) − Σ_j log(1 − a_j² + 1e-6); ``a`` the buffer's action in
   SB3's [−1, 1] scale.
3. SAC (``gradient_steps`` updates), whose actor step minimises
   L_π = E_s[α · log I(a | z, ẑ') − min_k Q_k(s, a)] + λ_h · (1/(B_h·D)) Σ ‖ẑ'_mean(s_E) − N(s'_E)‖²
   with ẑ' ~ h(·|s), a ~ I(·|z, ẑ'), both reparameterised (s from SAC's replay batch), λ_h =
   ``planner_weight`` (0.1), and ẑ'_mean(s_E) = N(s_E) + μ_h(s_E) the planner's mean
   prediction on ``planner_batch_size`` (B_h) expert pairs of dimension D. Only the planner
   moves: the actor optimiser holds the planner's parameters and not the IDM's, so the policy
   gradient passes *through* the IDM (DePO's decoupled policy gradient) without changing it.
   The critic and α are SAC's, unchanged (α auto, target entropy −dim A).

Approximations and departures:

Three declared departures from the authors' DePO baseline (reviewed against their code, issue 29;
each changes what is optimised, none reads an expert action):

- **SAC's log π is the inverse model's**, log I(a | s, ŝ') of the sampled action given the
  sampled plan; the authors' is the planner's, log h(ŝ' | s). log π(a|s) itself is intractable
  (an integral over ŝ'); SAC's temperature is tuned to a target entropy of −dim A, which is an
  entropy over actions, so the action's density is the one it is about (the planner's is over
  the D state dimensions). The planner's σ_h is moved by Q's gradient through the sampled plan
  only, not by an entropy bonus of its own.
- **The inverse model is fitted by likelihood** (the squashed-Gaussian NLL above), the authors'
  by the MSE of its deterministic output tanh(μ_I): the likelihood also fits σ_I, which the
  sampled training actions then use; under MSE σ_I is never fitted.
- **Rollouts sample a plan**, ŝ' ~ h(·|s), then a ~ I(·|s, ŝ'); the authors feed the planner's
  mean to the inverse model. Sampling both keeps the composed policy's exploration π = ∫ h·I
  (and matches the actor loss's samples); the deterministic policy (evaluation) uses the mean
  plan, as theirs.

Other choices:

- The supervised term is summed into every SAC actor step: a step pre-hook on the actor's
  optimiser adds ∇(λ_h·MSE) to the gradient SAC's actor loss left, before the Adam step — the
  same update as adding it to the actor loss, without a copy of SB3's ``SAC.train``. Its
  forward pass reads the expert states with the policy's ``RunningObsNorm`` frozen, so the
  running statistics follow the agent's replay batches only, as in every other SAC method.
  The MSE is on the planner's mean (a prediction), not on a sample.
- The authors' "CDePG" term has λ_c = 0 (disabled) in their runs: it is left out.
- The DePO paper's transfer experiments (reusing a planner with a new IDM) are out of scope;
  this is the LfO training the DIFO paper compares against. Vector observations only: a
  planner on pixels would have to generate next frames.
- The IDM is trained before SAC's update in the same round (so SAC differentiates through the
  IDM that this round's data just refined); its parameters still receive gradients from SAC's
  actor loss (they are simply never applied: its own optimiser zeroes them first).
- The checkpointed ``policy.pt`` holds planner, IDM and the normaliser's map. SB3's default
  policy cannot load it; ``difo eval`` rebuilds DePO's through the registry's
  ``checkpoint_classes`` (:func:`checkpoint_classes`: an unset normaliser that the state dict
  fills in).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from typing import Annotated, Any, ClassVar, Literal

import torch
from gymnasium import spaces
from pydantic import Field
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.engine.adversarial import AdversarialTrainer, ExpertSampler, accumulate, as_floats
from difo_cli.engine.context import TrainContext
from difo_cli.engine.reward_sources import ReplayRelabelling
from difo_cli.engine.settings import AdversarialConfig
from difo_cli.methods.gaifo import GaifoConfig, GaifoDiscriminator
from difo_cli.rewards.nets import Stats, mlp
from difo_cli.rewards.normalizers import StateNormalizer, make_normalizer
from difo_cli.rl.agents import AgentClasses, SACConfig, derived_seed
from difo_cli.rl.backends import sac
from difo_cli.rl.relabel import uniform_indices

PLANNER_STREAM = 17  # derived_seed(seed, PLANNER_STREAM): the planner's expert batches
IDM_STREAM = 18  # derived_seed(seed, IDM_STREAM): the IDM's replay rows


class DePOConfig(AdversarialConfig):
    rl_algos: ClassVar[tuple[str, ...]] = ("sac",)

    name: Literal["depo"] = "depo"
    hidden: list[Annotated[int, Field(gt=0)]] = Field(
        default=[128] * 5, min_length=1, description="The GAIfO discriminator's hidden layers."
    )
    planner_weight: Annotated[float, Field(ge=0)] = Field(
        default=0.1, description="λ_h: weight of the planner's MSE on expert (s, s') in the actor loss."
    )
    planner_batch_size: Annotated[int, Field(gt=0)] = Field(
        default=256, description="Expert pairs in each actor step's planner MSE."
    )
    idm_lr: Annotated[float, Field(gt=0)] = 3e-4
    idm_batch_size: Annotated[int, Field(gt=0)] = 256
    n_idm_updates_per_round: Annotated[int, Field(ge=0)] = 1
    idm_hidden: list[Annotated[int, Field(gt=0)]] | None = Field(
        default=None, description="The inverse dynamics model's hidden layers (default: rl.net_arch)."
    )
    state_normalizer: Literal["expert-range"] = Field(
        default="expert-range", description="Only the frozen expert-range map: the planner and the "
        "inverse dynamics model work in it, and a widening map would move the policy's inputs."
    )

    def gaifo(self) -> GaifoConfig:
        """The discriminator's settings, as GAIfO takes them."""
        return GaifoConfig(hidden=list(self.hidden), disc_lr=self.disc_lr, batch_size=self.batch_size,
                           n_disc_updates_per_round=self.n_disc_updates_per_round,
                           max_grad_norm=self.max_grad_norm)


class InverseDynamics(nn.Module):
    """I(a | z, z'): a squashed Gaussian's pre-squash mean and clamped log std from [z, z']."""

    def __init__(self, obs_dim: int, action_dim: int, hidden: list[int]) -> None:
        super().__init__()
        self.net = mlp(2 * obs_dim, hidden, 2 * action_dim)

    def forward(self, z: torch.Tensor, z_next: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.net(torch.cat([z, z_next], dim=1)).chunk(2, dim=1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)


class DePOActor(Actor):
    """SB3's SAC actor with its Gaussian head moved from actions to plans: ``latent_pi`` (SB3's
    trunk) with ``plan_mean`` and ``plan_log_std`` is the planner (over ẑ' − z, ``obs_dim`` wide;
    SB3's action heads are removed), ``idm`` the inverse model, ``state_normalizer`` the frozen
    map N. ``idm_dist`` is the IDM's squashed Gaussian."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Box, net_arch: list[int],
                 features_extractor: nn.Module, features_dim: int, state_normalizer: StateNormalizer,
                 idm_net_arch: list[int], activation_fn: type[nn.Module] = nn.ReLU, use_sde: bool = False,
                 **kwargs: Any) -> None:
        if use_sde:
            raise ValueError("DePO's planner and inverse model are plain Gaussians; use_sde is not supported")
        super().__init__(observation_space, action_space, net_arch, features_extractor, features_dim,
                         activation_fn=activation_fn, use_sde=False, **kwargs)
        obs_dim = int(state_normalizer.center.numel())
        last = net_arch[-1] if net_arch else features_dim
        del self.mu, self.log_std  # SB3's action heads: the actions come from the IDM
        self.plan_mean = nn.Linear(last, obs_dim)
        self.plan_log_std = nn.Linear(last, obs_dim)
        self.idm_dist = SquashedDiagGaussianDistribution(get_action_dim(action_space))
        self.state_normalizer = copy.deepcopy(state_normalizer)
        self.idm_net_arch = list(idm_net_arch)
        self.idm = InverseDynamics(obs_dim, get_action_dim(action_space), self.idm_net_arch)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(state_normalizer=self.state_normalizer, idm_net_arch=self.idm_net_arch)
        return data

    def planner_parameters(self) -> Iterator[nn.Parameter]:
        """What the actor optimiser moves: everything but the inverse model."""
        idm = {id(p) for p in self.idm.parameters()}
        return (p for p in self.parameters() if id(p) not in idm)

    def normalized(self, obs: torch.Tensor) -> torch.Tensor:
        return self.state_normalizer(obs.float().flatten(1))

    def plan(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The planner's mean ẑ' (= z + μ_h) and clamped log std, in N's coordinates."""
        latent = self.latent_pi(self.extract_features(obs, self.features_extractor))
        log_std = self.plan_log_std(latent).clamp(LOG_STD_MIN, LOG_STD_MAX)
        return self.normalized(obs) + self.plan_mean(latent), log_std

    def sample_plan(self, obs: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        mean, log_std = self.plan(obs)
        return mean if deterministic else mean + log_std.exp() * torch.randn_like(mean)

    def get_action_dist_params(self, obs: Any) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """The IDM's (mean, log std) given s and a *sampled* plan."""
        return self._idm_params(obs, deterministic=False)

    def _idm_params(self, obs: torch.Tensor, deterministic: bool) -> tuple[torch.Tensor, torch.Tensor,
                                                                           dict[str, torch.Tensor]]:
        plan = self.sample_plan(obs, deterministic)
        mean, log_std = self.idm(self.normalized(obs), plan)
        return mean, log_std, {}

    def forward(self, obs: Any, deterministic: bool = False) -> torch.Tensor:
        """Deterministic: tanh(μ_I(z, planner mean)); otherwise a sampled plan, then a sampled action."""
        mean, log_std, _ = self._idm_params(obs, deterministic)
        return self.idm_dist.actions_from_params(mean, log_std, deterministic=deterministic)

    def action_log_prob(self, obs: Any) -> tuple[torch.Tensor, torch.Tensor]:
        """A sampled action and log I(a | s, ŝ') for the sampled plan ŝ' (SAC's log π, see the
        module docstring)."""
        mean, log_std, _ = self._idm_params(obs, deterministic=False)
        return self.idm_dist.log_prob_from_params(mean, log_std)


class DePOPolicy(SACPolicy):
    """SAC's policy with :class:`DePOActor`; the actor optimiser covers the planner only.

    Extra keyword arguments (through ``AgentClasses.policy_kwargs``): ``state_normalizer`` (the
    frozen map N, copied into the actor) and ``idm_net_arch``."""

    actor: DePOActor

    def __init__(self, *args: Any, state_normalizer: StateNormalizer, idm_net_arch: list[int],
                 **kwargs: Any) -> None:
        # A plain tuple: nn.Module refuses module attributes before its __init__, and SACPolicy's
        # __init__ builds the actor.
        self._depo_args = (state_normalizer, list(idm_net_arch))
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        self.actor.optimizer = self.optimizer_class(
            self.actor.planner_parameters(), lr=lr_schedule(1), **self.optimizer_kwargs  # type: ignore[call-arg]
        )

    def make_actor(self, features_extractor: Any = None) -> DePOActor:
        kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        normalizer, idm_net_arch = self._depo_args
        return DePOActor(**kwargs, state_normalizer=normalizer, idm_net_arch=idm_net_arch).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        normalizer, idm_net_arch = self._depo_args
        data.update(state_normalizer=normalizer, idm_net_arch=idm_net_arch)
        return data


def agent_classes(config: DePOConfig, rl: SACConfig, normalizer: StateNormalizer) -> AgentClasses:
    """What ``build_agent`` needs to build DePO's agent. To load a checkpointed ``policy.pt``,
    pass an unset ``StateNormalizer(obs_shape)``: the state dict carries the map."""
    idm_net_arch = list(config.idm_hidden or rl.net_arch)
    return AgentClasses(policy_class=DePOPolicy,
                        policy_kwargs={"state_normalizer": normalizer, "idm_net_arch": idm_net_arch})


def checkpoint_classes(config: DePOConfig, rl: SACConfig, obs: ObsSpace) -> AgentClasses:
    """The agent classes a checkpointed ``policy.pt`` loads into (``difo eval``): an unset
    normaliser, which the state dict fills in."""
    return agent_classes(config, rl, StateNormalizer(obs.shape))


# ----------------------------------------------------------------------------- the two losses

def idm_loss(actor: DePOActor, obs: torch.Tensor, actions: torch.Tensor,
             next_obs: torch.Tensor) -> tuple[torch.Tensor, Stats]:
    """−mean log I(a | N(s), N(s')) under SB3's squashed Gaussian; ``actions`` in [−1, 1]."""
    mean, log_std = actor.idm(actor.normalized(obs), actor.normalized(next_obs))
    dist = SquashedDiagGaussianDistribution(actions.shape[1]).proba_distribution(mean, log_std)
    nll = -dist.log_prob(actions).mean()
    with torch.no_grad():
        stats = {"depo/idm_nll": nll.detach(),
                 "depo/idm_action_mse": (torch.tanh(mean) - actions).pow(2).mean(),
                 "depo/idm_std": log_std.exp().mean()}
    return nll, stats


def planner_loss(actor: DePOActor, obs: torch.Tensor, next_obs: torch.Tensor) -> tuple[torch.Tensor, Stats]:
    """MSE of the planner's mean prediction against N(s') over rows and features (unweighted),
    with the policy's running observation statistics frozen (expert states must not enter them)."""
    extractor = actor.features_extractor
    was_training = extractor.training
    extractor.train(False)
    try:
        mean, log_std = actor.plan(obs)
    finally:
        extractor.train(was_training)
    mse = (mean - actor.normalized(next_obs)).pow(2).mean()
    with torch.no_grad():
        stats = {"depo/planner_mse": mse.detach(), "depo/planner_std": log_std.exp().mean()}
    return mse, stats


# ----------------------------------------------------------------------------- the trainer

class DePOTrainer(AdversarialTrainer):
    """GAIfO's discriminator loop with DePO's agent: each round the discriminator's steps, then
    the IDM's, then SAC's update (whose actor steps carry the planner's supervised term)."""

    def __init__(self, config: DePOConfig, ctx: TrainContext) -> None:
        obs = ctx.task.obs_space  # vector states: MethodInfo.vector_only is checked before a run starts
        rl = sac(ctx.rl, "depo")
        normalizer = make_normalizer(obs, ctx.demos.obs_pairs())
        if not isinstance(normalizer, StateNormalizer):
            raise TypeError("depo plans in the expert-range state map")
        discriminator = GaifoDiscriminator(config.gaifo(), obs, normalizer)
        super().__init__(config, ctx, discriminator, agent_classes(config, rl, normalizer))
        self.config: DePOConfig = config
        if not isinstance(self.source, ReplayRelabelling) or not isinstance(self.agent.policy, DePOPolicy):
            raise TypeError("depo needs SAC with replay relabelling and its own policy")
        self.buffer = self.source.buffer
        self.actor: DePOActor = self.agent.policy.actor
        self.idm_optimizer = torch.optim.Adam(self.actor.idm.parameters(), lr=config.idm_lr, fused=True)
        self.idm_generator = torch.Generator().manual_seed(derived_seed(ctx.seed, IDM_STREAM))
        self.planner_expert = ExpertSampler(ctx.demos, config.planner_batch_size,
                                            derived_seed(ctx.seed, PLANNER_STREAM), ctx.device)
        self.actor.optimizer.register_step_pre_hook(self._add_planner_supervision)
        self.idm_sums: Stats = {}
        self.planner_sums: Stats = {}
        self.idm_rounds = self.planner_steps = 0

    def _add_planner_supervision(self, optimizer: torch.optim.Optimizer, args: Any, kwargs: Any) -> None:
        """Before each actor step: add ∇ λ_h·MSE to the gradient SAC's actor loss left."""
        if self.config.planner_weight == 0:
            return
        expert = self.planner_expert.sample()
        mse, stats = planner_loss(self.actor, expert.obs, expert.next_obs)
        (self.config.planner_weight * mse).backward()
        accumulate(self.planner_sums, stats)
        self.planner_steps += 1

    def sample_agent_actions(self, n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Uniform (s, a, s') rows of the agent's replay buffer, from this trainer's generator."""
        b = self.buffer
        rows, envs = uniform_indices(
            b, n, lambda high, k: torch.randint(high, (k,), generator=self.idm_generator).numpy())
        return (b.to_torch(b.observations[rows, envs]), b.to_torch(b.actions[rows, envs]),
                b.to_torch(b.next_observations[rows, envs]))

    def train_idm(self) -> Stats:
        """``n_idm_updates_per_round`` maximum-likelihood steps on the agent's own transitions."""
        sums: Stats = {}
        n = self.config.n_idm_updates_per_round
        for _ in range(n):
            obs, actions, next_obs = self.sample_agent_actions(self.config.idm_batch_size)
            loss, stats = idm_loss(self.actor, obs, actions, next_obs)
            self.idm_optimizer.zero_grad(set_to_none=True)  # also drops what SAC's actor loss left
            loss.backward()
            self.idm_optimizer.step()
            accumulate(sums, stats)
        return {k: v / n for k, v in sums.items()}

    def round(self) -> None:
        super().round()
        if self.buffer.size() > 0 and self.config.n_idm_updates_per_round > 0:
            accumulate(self.idm_sums, self.train_idm())
            self.idm_rounds += 1

    def extra_metrics(self) -> dict[str, Any]:
        row = {**super().extra_metrics(), **as_floats(self.idm_sums, self.idm_rounds),
               **as_floats(self.planner_sums, self.planner_steps)}
        self.idm_sums.clear()
        self.planner_sums.clear()
        self.idm_rounds = self.planner_steps = 0
        return row

    def extra_state(self) -> dict[str, Any]:
        return {**super().extra_state(), "idm_optimizer": self.idm_optimizer.state_dict(),
                "idm_generator": self.idm_generator.get_state(),
                "planner_expert": self.planner_expert.state(),
                "idm_sums": dict(self.idm_sums), "planner_sums": dict(self.planner_sums),
                "idm_rounds": self.idm_rounds, "planner_steps": self.planner_steps}

    def restore_extra(self, tensors: dict[str, Any]) -> None:
        super().restore_extra(tensors)
        self.idm_optimizer.load_state_dict(tensors["idm_optimizer"])
        self.idm_generator.set_state(tensors["idm_generator"])
        self.planner_expert.restore(tensors["planner_expert"])
        self.idm_sums.update(tensors["idm_sums"])
        self.planner_sums.update(tensors["planner_sums"])
        self.idm_rounds, self.planner_steps = tensors["idm_rounds"], tensors["planner_steps"]
