"""Method name → its Config model and builder; recipes validate ``method`` against this."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import Field

from difo_cli.methods import airlfo, bc, bco, difo, difo_na, difo_uncond, gaifo, waifo
from difo_cli.methods.base import Discriminator, Normalizer, ObsSpace

MethodConfig = Annotated[
    difo.DifoConfig | difo_na.DifoNaConfig | difo_uncond.DifoUncondConfig | gaifo.GaifoConfig
    | waifo.WaifoConfig | airlfo.AirlfoConfig | bco.BCOConfig | bc.BCConfig,
    Field(discriminator="name"),
]


@dataclass(frozen=True)
class MethodInfo:
    name: str
    config_cls: type[Any]
    description: str
    discriminator_cls: Callable[[Any, ObsSpace, Normalizer], Discriminator] | None
    trainer: Literal["adversarial", "bco", "bc"] = "adversarial"
    uses_expert_actions: bool = False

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
        difo.DifoDiscriminator,
    ),
    "difo-na": MethodInfo(
        "difo-na", difo_na.DifoNaConfig,
        "DIFO ablation: diffusion pre-trained on expert data only, frozen, reward −L_E, no agent data",
        difo_na.DifoNaReward,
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
        None, trainer="bco",
    ),
    "bc": MethodInfo(
        "bc", bc.BCConfig,
        "PRIVILEGED: behavioural cloning on the expert's actions (not LfO; an upper-bound baseline)",
        None, trainer="bc", uses_expert_actions=True,
    ),
}
