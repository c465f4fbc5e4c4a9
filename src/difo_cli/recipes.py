"""Recipes: one validated, frozen object that says everything a run needs.

A recipe is plain YAML (read with ``yaml.safe_load``); ``--set a.b=c`` overrides are applied
to the raw mapping and validated exactly like the file, so a typo fails the same way in both.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from difo_cli.errors import RecipeError
from difo_cli.methods.registry import MethodConfig
from difo_cli.rl.agents import RLConfig

FORMAT_VERSION: Literal[1] = 1


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class DemosConfig(_Frozen):
    """Where the expert demonstrations come from."""

    dataset: str = Field(description="Minari dataset id (under the datasets root) or a path.")
    n_trajectories: Annotated[int, Field(gt=0)] | None = Field(
        default=None, description="Use the first N trajectories (all when unset)."
    )


class BudgetConfig(_Frozen):
    """How long to train: env steps for every method that interacts, gradient batches for BC."""

    env_steps: Annotated[int, Field(gt=0)] | None = None
    batches: Annotated[int, Field(gt=0)] | None = None

    @property
    def unit(self) -> str:
        """What the budget counts, as metrics.jsonl and eval.csv name it."""
        return "env_steps" if self.env_steps is not None else "batches"

    @property
    def total(self) -> int:
        """The one budget that is set (``validate`` guarantees exactly one)."""
        value = self.env_steps if self.env_steps is not None else self.batches
        if value is None:
            raise ValueError("a budget needs env_steps or batches")
        return value


class EvalConfig(_Frozen):
    every: Annotated[int, Field(gt=0)] = 10_000
    episodes: Annotated[int, Field(gt=0)] = 20
    deterministic: bool = True


class CheckpointConfig(_Frozen):
    every: Annotated[int, Field(gt=0)] = Field(
        default=100_000, description="Write a resume point (checkpoints/resume/) every this many "
        "env steps (BC: batches); `difo train --resume RUN` continues from the last one."
    )
    at_fractions: list[Annotated[float, Field(gt=0, lt=1)]] = Field(
        default=[0.2, 0.4, 0.6, 0.8], description="Also keep the checkpoint of the first "
        "evaluation at or after these fractions of the budget, as checkpoints/at-<NN>pct (the "
        "appendix's reward stability over training)."
    )


class Recipe(_Frozen):
    format_version: Literal[1] = FORMAT_VERSION
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    task: str
    demos: DemosConfig
    method: MethodConfig
    rl: RLConfig
    budget: BudgetConfig
    eval: EvalConfig = EvalConfig()
    checkpoint: CheckpointConfig = CheckpointConfig()
    log_every: Annotated[int, Field(gt=0)] = 2_000
    seeds: list[int] = [0]
    device: Literal["auto", "cpu", "cuda"] = "auto"
    action_noise: Annotated[float, Field(ge=0)] | None = Field(
        default=None, description="σ of Gaussian noise the env adds to every action (default: the "
        "task's own, 0 except antmaze-noisy's 0.5)."
    )
    torch_threads: Annotated[int, Field(gt=0)] | None = Field(
        default=None, description="torch intra-op threads (default: torch's choice, all cores)."
    )

    @field_validator("seeds")
    @classmethod
    def _seeds_not_empty(cls, v: list[int]) -> list[int]:
        if not v:
            raise ValueError("give at least one seed")
        return v


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``a.b=value`` into a key path and a YAML-typed value."""
    if "=" not in text:
        raise RecipeError(f"--set {text!r}: expected key=value, e.g. --set method.bce_weight=0.01")
    key, raw = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise RecipeError(f"--set {text!r}: empty key segment; write e.g. method.bce_weight=0.01")
    return parts, yaml.safe_load(raw) if raw.strip() else ""


def apply_overrides(raw: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of ``raw`` with each ``key=value`` applied (nested mappings created)."""
    out = yaml.safe_load(yaml.safe_dump(raw))
    for text in overrides:
        parts, value = parse_override(text)
        node = out
        for p in parts[:-1]:
            child = node.get(p)
            if not isinstance(child, dict):
                child = {}
                node[p] = child
            node = child
        node[parts[-1]] = value
    return out


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models a field annotation may hold (through Annotated and unions)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in get_args(annotation) for m in _models_in(arg)]


def _tag(model: type[BaseModel]) -> str | None:
    for key in ("name", "algo"):
        field = model.model_fields.get(key)
        if field is not None and isinstance(field.default, str):
            return field.default
    return None


def _walk(loc: tuple[Any, ...]) -> tuple[str, type[BaseModel] | None]:
    """Dotted key for an error location (union tags dropped) and the model of its last key."""
    model: type[BaseModel] | None = Recipe
    shown: list[str] = []
    candidates: list[type[BaseModel]] = []
    for i, part in enumerate(loc):
        part = str(part)
        tagged = [m for m in candidates if _tag(m) == part]
        if tagged:
            model, candidates = tagged[0], []
            continue
        shown.append(part)
        field = model.model_fields.get(part) if model is not None else None
        if i == len(loc) - 1:
            break
        found = _models_in(field.annotation) if field is not None else []
        model, candidates = (found[0] if len(found) == 1 else None), found
    return ".".join(shown), model


def _describe(err: ValidationError, source: str) -> str:
    """One line for the first validation error, with a 'did you mean' for unknown keys."""
    e = err.errors()[0]
    key, model = _walk(tuple(e["loc"]))
    if e["type"] == "extra_forbidden":
        last = key.rsplit(".", 1)[-1]
        close = difflib.get_close_matches(last, list(model.model_fields), n=1) if model else []
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        return f"{source}: unknown key '{key}'{hint}; remove it or fix its spelling"
    if e["type"] == "missing":
        return f"{source}: missing key '{key}'; add it (see recipes/ for complete examples)"
    if e["type"] in ("union_tag_invalid", "union_tag_not_found"):
        ctx = e.get("ctx", {})
        tag_key = str(ctx.get("discriminator", "name")).strip("'")
        return (f"{source}: key '{key}.{tag_key}': {ctx.get('tag', 'missing')!r} is not one of "
                f"{ctx.get('expected_tags', '?')}; run `difo methods` for the choices")
    return f"{source}: key '{key}': {e['msg']} (got {e.get('input')!r})"


def _check_method_fits(recipe: Recipe, source: str) -> None:
    """The budget unit and RL block the recipe's method trains with."""
    method = recipe.method
    unit, other = method.budget_unit, "batches" if method.budget_unit == "env_steps" else "env_steps"
    if getattr(recipe.budget, unit) is None:
        example = "budget: {batches: 100000}" if unit == "batches" else "budget: {env_steps: 1000000}"
        raise RecipeError(f"{source}: key 'budget.{unit}': method {method.name} counts its budget in "
                          f"{unit.replace('_', ' ')}; set it, e.g. {example}")
    if getattr(recipe.budget, other) is not None:
        raise RecipeError(f"{source}: key 'budget.{other}': method {method.name} counts its budget in "
                          f"{unit.replace('_', ' ')}; remove budget.{other}")
    if recipe.rl.algo not in method.rl_algos:
        raise RecipeError(f"{source}: key 'rl.algo': method {method.name} trains with "
                          f"{' or '.join(method.rl_algos)}, not {recipe.rl.algo}; set rl.algo: "
                          f"{method.rl_algos[0]}")


def validate(raw: Any, source: str) -> Recipe:
    if not isinstance(raw, dict):
        raise RecipeError(f"{source}: a recipe must be a YAML mapping of keys to values")
    try:
        recipe = Recipe.model_validate(raw)
    except ValidationError as err:
        raise RecipeError(_describe(err, source)) from None
    _check_method_fits(recipe, source)
    return recipe


def load(path: str | Path, overrides: list[str] | None = None) -> Recipe:
    """Read, override and validate a recipe file."""
    path = Path(path)
    if not path.is_file():
        raise RecipeError(f"{path}: recipe file not found; list the shipped ones with `ls recipes`")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise RecipeError(f"{path}:{where}: not valid YAML ({getattr(err, 'problem', err)})") from None
    if overrides:
        if not isinstance(raw, dict):
            raise RecipeError(f"{path}: a recipe must be a YAML mapping of keys to values")
        raw = apply_overrides(raw, overrides)
        return validate(raw, f"{path} (with --set {' '.join(overrides)})")
    return validate(raw, str(path))


def dump(recipe: Recipe) -> str:
    """The resolved recipe as YAML that :func:`load` reads back to an equal object."""
    return yaml.safe_dump(recipe.model_dump(mode="json"), sort_keys=False)
