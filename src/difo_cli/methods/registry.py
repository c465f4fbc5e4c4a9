"""Method name → its Config model and how to build its trainer; recipes validate ``method``
against this. A discriminator method is its own file plus one line here: the shared
adversarial trainer runs it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field

from difo_cli.data import ObsSpace
from difo_cli.engine.adversarial import AdversarialTrainer
from difo_cli.engine.context import TrainContext, Trainer
from difo_cli.methods import (
    airlfo,
    bc,
    bco,
    depo,
    difo,
    difo_na,
    difo_uncond,
    gaifo,
    iq_learn,
    ot,
    true_reward,
    waifo,
)
from difo_cli.rewards.nets import Discriminator
from difo_cli.rewards.normalizers import Normalizer, make_normalizer
from difo_cli.rl.agents import AgentClasses

MethodConfig = Annotated[
    difo.DifoConfig | difo_na.DifoNaConfig | difo_uncond.DifoUncondConfig | gaifo.GaifoConfig
    | waifo.WaifoConfig | airlfo.AirlfoConfig | bco.BCOConfig | bc.BCConfig
    | true_reward.TrueRewardConfig | depo.DePOConfig | iq_learn.IQLearnConfig
    | ot.OTConfig,
    Field(discriminator="name"),
]


@dataclass(frozen=True)
class MethodInfo:
    """A method: its config, and either a discriminator (trained by the shared adversarial loop)
    or a trainer of its own. Capabilities the analysis commands ask for: ``samples_next_states``
    (a model of s' given s that ``difo generate`` can sample), ``sampled_reward`` (a reward that
    averages sampled noise, whose spread ``difo reward-stability`` measures). A method whose
    policy is not SB3's (DePO's) says, in ``checkpoint_classes(config, rl, obs)``, what its
    checkpointed ``policy.pt`` loads into."""

    name: str
    config_cls: type[Any]
    description: str
    discriminator_cls: Callable[[Any, ObsSpace, Normalizer], Discriminator] | None = None
    trainer_cls: Callable[[Any, TrainContext], Trainer] | None = None
    uses_expert_actions: bool = False
    samples_next_states: bool = False
    sampled_reward: bool = False
    checkpoint_classes: Callable[[Any, Any, ObsSpace], AgentClasses] | None = None
    vector_only: str | None = None  # why difo's version cannot take pixel observations

    def trainer(self, config: Any, ctx: TrainContext) -> Trainer:
        """The method's trainer on ``ctx``; a discriminator's normaliser is fitted to the demos."""
        if self.trainer_cls is not None:
            return self.trainer_cls(config, ctx)
        obs = ctx.task.obs_space
        normalizer = make_normalizer(obs, ctx.demos.obs_pairs(), config.state_normalizer)
        return AdversarialTrainer(config, ctx, self.build(config, obs, normalizer))

    def build(self, config: Any, obs: ObsSpace, normalizer: Normalizer) -> Discriminator:
        """The method's discriminator for observations ``obs``, normalised by ``normalizer``."""
        if self.discriminator_cls is None:
            raise ValueError(f"{self.name} has no discriminator")
        if len(obs.shape) not in (1, 3):
            raise ValueError(f"{self.name}'s networks take vectors or (C, H, W) images, got {obs.shape}")
        return self.discriminator_cls(config, obs, normalizer)


METHODS: dict[str, MethodInfo] = {
    "difo": MethodInfo(
        "difo", difo.DifoConfig,
        "conditional diffusion discriminator, reward softplus(λσ(L_A − L_E)) (NeurIPS 2024)",
        difo.DifoDiscriminator, samples_next_states=True, sampled_reward=True,
    ),
    "difo-na": MethodInfo(
        "difo-na", difo_na.DifoNaConfig,
        "DIFO ablation: diffusion pre-trained on expert data only, frozen, reward −L_E, no agent data",
        difo_na.DifoNaReward, sampled_reward=True,
    ),
    "difo-uncond": MethodInfo(
        "difo-uncond", difo_uncond.DifoUncondConfig,
        "DIFO ablation: diffusion over the joint (s, s'), label-conditioned only, BCE only",
        difo_uncond.DifoUncondDiscriminator,
    ),
    "gaifo": MethodInfo(
        "gaifo", gaifo.GaifoConfig,
        "MLP discriminator on (s, s'), BCE, reward softplus(logit) (Torabi et al. 2018)",
        gaifo.GaifoDiscriminator,
    ),
    "waifo": MethodInfo(
        "waifo", waifo.WaifoConfig,
        "Wasserstein critic on (s, s') with the smoothed-OT L2 regulariser, reward f (Xiao et al. 2019)",
        waifo.WaifoCritic,
    ),
    "airlfo": MethodInfo(
        "airlfo", airlfo.AirlfoConfig,
        "shaped reward g(s) + γh(s') − h(s) as the logit, BCE, reward f (Fu et al. 2018, state-only)",
        airlfo.AirlfoDiscriminator,
    ),
    "bco": MethodInfo(
        "bco", bco.BCOConfig,
        "inverse dynamics from the agent's own data labels expert (s, s'), then BC (Torabi et al. 2018)",
        trainer_cls=bco.BCOTrainer,
    ),
    "bc": MethodInfo(
        "bc", bc.BCConfig,
        "PRIVILEGED: behavioural cloning on the expert's actions (not LfO; an upper-bound baseline)",
        trainer_cls=bc.BCTrainer, uses_expert_actions=True,
    ),
    "true-reward": MethodInfo(
        "true-reward", true_reward.TrueRewardConfig,
        "PRIVILEGED: the RL backend on the env's true reward (not imitation; what RL itself reaches)",
        trainer_cls=true_reward.TrueRewardTrainer,
    ),
    "depo": MethodInfo(
        "depo", depo.DePOConfig,
        "GAIfO reward; SAC planner h(s'|s) composed with an inverse dynamics model (Liu et al. 2022)",
        trainer_cls=depo.DePOTrainer, checkpoint_classes=depo.checkpoint_classes,
        vector_only="its planner h(s'|s) is a Gaussian over state vectors; on pixels it would have to "
                    "generate next frames, which difo's DePO does not (the paper ran DePO on pixels)",
    ),
    "iq-learn": MethodInfo(
        "iq-learn", iq_learn.IQLearnConfig,
        "inverse soft-Q on SAC's critic, χ² objective; expert states with replay actions (Garg et al. 2021)",
        trainer_cls=iq_learn.IQLearnTrainer, checkpoint_classes=iq_learn.checkpoint_classes,
    ),
    "ot": MethodInfo(
        "ot", ot.OTConfig,
        "entropic OT of each episode's (s, s') to the closest expert trajectory, r = −100·cost "
        "(Papagiannis & Li 2022)",
        trainer_cls=ot.OTTrainer,
        vector_only="the authors embed frames with a pretrained DINOv2 from torch hub, a download "
                    "difo does not make (the paper ran OT on pixels)",
    ),
}
