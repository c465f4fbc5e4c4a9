"""Method name → its Config model and builder; recipes validate ``method`` against this."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field

from difo_cli.methods import airlfo, difo, difo_uncond, gaifo, waifo
from difo_cli.methods.base import Discriminator, StateNormalizer

MethodConfig = Annotated[
    difo.DifoConfig | difo_uncond.DifoUncondConfig | gaifo.GaifoConfig | waifo.WaifoConfig
    | airlfo.AirlfoConfig,
    Field(discriminator="name"),
]


@dataclass(frozen=True)
class MethodInfo:
    name: str
    config_cls: type[Any]
    description: str
    build: Callable[[Any, tuple[int, ...], StateNormalizer], Discriminator]
    uses_expert_actions: bool = False


METHODS: dict[str, MethodInfo] = {
    "difo": MethodInfo(
        "difo", difo.DifoConfig,
        "conditional diffusion discriminator, reward softplus(λσ(L_A − L_E)) (NeurIPS 2024)",
        difo.build,
    ),
    "difo-uncond": MethodInfo(
        "difo-uncond", difo_uncond.DifoUncondConfig,
        "DIFO ablation: diffusion over the joint (s, s'), label-conditioned only, BCE only",
        difo_uncond.build,
    ),
    "gaifo": MethodInfo(
        "gaifo", gaifo.GaifoConfig,
        "MLP discriminator on (s, s'), BCE, reward softplus(logit) (Torabi et al. 2018)",
        gaifo.build,
    ),
    "waifo": MethodInfo(
        "waifo", waifo.WaifoConfig,
        "Wasserstein critic on (s, s') with the smoothed-OT L2 regulariser, reward f (Xiao et al. 2019)",
        waifo.build,
    ),
    "airlfo": MethodInfo(
        "airlfo", airlfo.AirlfoConfig,
        "shaped reward g(s) + γh(s') − h(s) as the logit, BCE, reward f (Fu et al. 2018, state-only)",
        airlfo.build,
    ),
}
