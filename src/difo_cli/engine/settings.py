"""What every method's config is, and the settings every adversarial method shares."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field

from difo_cli.rewards.normalizers import StateNormalizerKind


class MethodSettings(BaseModel):
    """What every method's config is: frozen, refusing unknown keys, and saying what its budget
    counts and which ``rl.algo`` it trains with (the recipe checks both)."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    budget_unit: ClassVar[str] = "env_steps"
    rl_algos: ClassVar[tuple[str, ...]] = ("sac", "ppo")

    def rl_conflict(self, rl: Any) -> str | None:
        """The ``rl`` key this method replaces with one of its own and the recipe sets to another
        value (it would be ignored), with the fix; None when there is none."""
        return None

    def sized_by_budget(self, total: int, n_envs: int) -> str | None:
        """The key whose effect a run's budget ``total`` fixed when the run started (so the run
        cannot be extended to another budget), with why; None when there is none."""
        return None


class AdversarialConfig(MethodSettings):
    """Settings every adversarial method shares (official notes §2.1–2.2)."""

    disc_lr: Annotated[float, Field(gt=0)] = 1e-4
    batch_size: Annotated[int, Field(gt=0)] = Field(
        default=64, description="Expert rows per discriminator step (as many agent rows)."
    )
    n_disc_updates_per_round: Annotated[int, Field(ge=0)] = 8
    max_grad_norm: Annotated[float, Field(gt=0)] | None = Field(
        default=None, description="Clip the discriminator's gradient norm (none by default)."
    )
    state_normalizer: StateNormalizerKind = Field(
        default="expert-range", description="Vector states' map into the networks: the frozen "
        "expert range (``StateNormalizer``), or the authors' MinMaxNorm, which widens from [0, 1] "
        "with every discriminator batch (``WideningMinMaxNormalizer``)."
    )


def state_normalizer_of(config: object) -> StateNormalizerKind:
    """A method config's vector-state map; methods without a discriminator use the default."""
    return config.state_normalizer if isinstance(config, AdversarialConfig) else "expert-range"
