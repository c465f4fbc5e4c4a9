"""Recipes: one validated, frozen object that says everything a run needs.

A recipe is plain YAML (read with ``yaml.safe_load``); ``--set a.b=c`` overrides are applied
to the raw mapping and validated exactly like the file, so a typo fails the same way in both.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from difo_cli.errors import RecipeError
from difo_cli.methods.registry import MethodConfig
from difo_cli.rl.agents import RLConfig

FORMAT_VERSION = 1


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class DemosConfig(_Frozen):
    """Where the expert demonstrations come from."""

    dataset: str = Field(description="Minari dataset id (under the datasets root) or a path.")
    n_trajectories: Annotated[int, Field(gt=0)] | None = Field(
        default=None, description="Use the first N trajectories (all when unset)."
    )


class BudgetConfig(_Frozen):
    env_steps: Annotated[int, Field(gt=0)]


class EvalConfig(_Frozen):
    every: Annotated[int, Field(gt=0)] = 10_000
    episodes: Annotated[int, Field(gt=0)] = 20
    deterministic: bool = True


class Recipe(_Frozen):
    format_version: Literal[1] = FORMAT_VERSION
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    task: str
    demos: DemosConfig
    method: MethodConfig
    rl: RLConfig
    budget: BudgetConfig
    eval: EvalConfig = EvalConfig()
    log_every: Annotated[int, Field(gt=0)] = 2_000
    seeds: list[int] = [0]
    device: Literal["auto", "cpu", "cuda"] = "auto"
    torch_threads: Annotated[int, Field(gt=0)] | None = Field(
        default=1, description="torch intra-op threads; 1 is fastest for small nets on CPU."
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


def _describe(err: ValidationError, source: str) -> str:
    """One line for the first validation error, with a 'did you mean' for unknown keys."""
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"] if not str(p).startswith("function-"))
    if e["type"] == "extra_forbidden":
        hint = _did_you_mean(err.title, e["loc"])
        return f"{source}: unknown key '{loc}'{hint}; remove it or fix its spelling"
    if e["type"] == "missing":
        return f"{source}: missing key '{loc}'; add it (see recipes/ for complete examples)"
    if e["type"] == "union_tag_invalid":
        return f"{source}: key '{loc}': {e['msg']}; run `difo methods` for the choices"
    return f"{source}: key '{loc}': {e['msg']} (got {e.get('input')!r})"


def _did_you_mean(_title: str, loc: tuple[Any, ...]) -> str:
    model: type[BaseModel] | None = Recipe
    for part in loc[:-1]:
        if model is None:
            break
        field = model.model_fields.get(str(part))
        ann = getattr(field, "annotation", None) if field else None
        model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    if model is None:
        return ""
    close = difflib.get_close_matches(str(loc[-1]), list(model.model_fields), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def validate(raw: Any, source: str) -> Recipe:
    if not isinstance(raw, dict):
        raise RecipeError(f"{source}: a recipe must be a YAML mapping of keys to values")
    try:
        return Recipe.model_validate(raw)
    except ValidationError as err:
        raise RecipeError(_describe(err, source)) from None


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
