"""Recipes: one validated, frozen object that says everything a run needs.

A recipe is plain YAML, read with a strict subclass of PyYAML's ``SafeLoader`` (no tags,
duplicate keys refused as YAML 1.2 requires, aliases bounded so that a few bytes cannot expand
into a huge document); ``--set a.b=c`` overrides are applied to the raw mapping and validated
exactly like the file, so a typo fails the same way in both.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from difo_cli.errors import RecipeError, clip, shorten
from difo_cli.methods.registry import MethodConfig
from difo_cli.rl.agents import RLConfig

FORMAT_VERSION: Literal[1] = 1


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class DemosConfig(_Frozen):
    """Where the expert demonstrations come from."""

    dataset: str = Field(min_length=1, max_length=4096, pattern=r"^[^\x00]*$",
                         description="Minari dataset id (under the datasets root) or a path.")
    n_trajectories: Annotated[int, Field(gt=0)] | None = Field(
        default=None, description="Use the first N trajectories (all when unset)."
    )
    allow_other_task: bool = Field(
        default=False, description="Train on demos whose metadata names another task or env "
        "(difo's own `task`/`env_id`, or a Minari dataset's env spec); refused unless set."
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
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=200)
    task: str = Field(max_length=100)
    demos: DemosConfig
    method: MethodConfig
    rl: RLConfig
    budget: BudgetConfig
    eval: EvalConfig = EvalConfig()
    checkpoint: CheckpointConfig = CheckpointConfig()
    log_every: Annotated[int, Field(gt=0)] = 2_000
    seeds: list[Annotated[int, Field(ge=0, lt=2**32)]] = [0]
    device: Literal["auto", "cpu", "cuda"] = "auto"
    precision: Literal["auto", "fp32", "bf16"] = Field(
        default="auto", description="Numeric precision of the discriminator's passes (training and "
        "reward). auto: bf16 autocast for vector tasks on CPUs with AMX and CUDA devices of compute "
        "capability 8+ (~3× faster there, learning unchanged on PointMaze: issue 14), fp32 for pixel "
        "tasks and elsewhere; meta.json records the choice."
    )
    compile: bool = Field(
        default=False, description="torch.compile the discriminator's networks (inductor; needs a C "
        "compiler): fewer, fused kernels, at some seconds of compilation per batch shape; results "
        "match eager up to float rounding, not bit for bit."
    )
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
        raise RecipeError(f"--set {shorten(text)}: expected key=value, e.g. --set method.bce_weight=0.01")
    key, raw = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise RecipeError(f"--set {shorten(text)}: empty key segment; write e.g. method.bce_weight=0.01")
    return parts, parse_yaml(raw, f"--set {shorten(text)}") if raw.strip() else ""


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
        shown.append(part if len(part) <= 60 else f"{part[:45]}…")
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
        return (f"{source}: key '{key}.{tag_key}': {shorten(ctx.get('tag', 'missing'))} is not one "
                f"of {ctx.get('expected_tags', '?')}; run `difo methods` for the choices")
    return f"{source}: key '{key}': {e['msg']} (got {shorten(e.get('input'))})"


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
    conflict = method.rl_conflict(recipe.rl)
    if conflict is not None:
        raise RecipeError(f"{source}: {conflict}")


def validate(raw: Any, source: str) -> Recipe:
    if not isinstance(raw, dict):
        raise RecipeError(f"{source}: a recipe must be a YAML mapping of keys to values")
    try:
        recipe = Recipe.model_validate(raw)
    except ValidationError as err:
        raise RecipeError(_describe(err, source)) from None
    _check_method_fits(recipe, source)
    return recipe


MAX_YAML_BYTES = 1_000_000  # a recipe is a few kB
MAX_YAML_NODES = 20_000  # scalars, lists and mappings after aliases are expanded (a recipe: ~150)


class StrictLoader(yaml.SafeLoader):
    """``SafeLoader`` that refuses duplicate mapping keys and documents whose aliases expand
    to more than ``MAX_YAML_NODES`` nodes (a "billion laughs" bomb), checked on the composed
    node graph before anything is constructed."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        node = super().compose_node(parent, index)  # type: ignore[no-untyped-call]
        if isinstance(node, yaml.MappingNode):
            seen: set[tuple[str, str]] = set()
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = (key_node.tag, key_node.value)
                if key in seen:
                    raise yaml.MarkedYAMLError(
                        "while reading a mapping", node.start_mark,
                        f"duplicate key {shorten(key_node.value, 60)}; keep one of them", key_node.start_mark)
                seen.add(key)
        return node

    def compose_document(self) -> Any:
        node = super().compose_document()  # type: ignore[no-untyped-call]
        _check_expansion(node)
        return node


def _check_expansion(root: Any) -> None:
    """Count the nodes of ``root`` with every alias expanded (memoised, so it is linear in the
    distinct nodes); refuse recursive aliases and expansions beyond ``MAX_YAML_NODES``."""
    sizes: dict[int, int] = {}
    on_path: set[int] = set()

    def size(node: Any) -> int:
        if id(node) in sizes:
            return sizes[id(node)]
        if id(node) in on_path:
            raise yaml.MarkedYAMLError("while expanding aliases", None,
                                       "an alias refers to a node that contains it", node.start_mark)
        on_path.add(id(node))
        if isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        elif isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        else:
            children = []
        total = 1
        for child in children:
            total += size(child)
            if total > MAX_YAML_NODES:
                raise yaml.MarkedYAMLError(
                    "while expanding aliases", None, f"the document expands to more than "
                    f"{MAX_YAML_NODES:,} values (an alias bomb?); write the values out", node.start_mark)
        on_path.discard(id(node))
        sizes[id(node)] = total
        return total

    if root is not None:
        size(root)


def parse_yaml(text: str, source: str) -> Any:
    """YAML text through :class:`StrictLoader`; a RecipeError naming ``source`` and the line."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # StrictLoader is a SafeLoader
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise RecipeError(f"{source}:{where}: not valid YAML ({clip(problem, 200)})") from None
    except RecursionError:
        raise RecipeError(f"{source}: YAML nested too deeply to read; flatten it") from None


def read_yaml(path: Path, what: str = "recipe") -> Any:
    """A YAML file (at most ``MAX_YAML_BYTES``, UTF-8) parsed with :func:`parse_yaml`."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise RecipeError(f"{path}: cannot read the {what} ({err.strerror}); check the path and "
                          "its permissions") from None
    if len(data) > MAX_YAML_BYTES:
        raise RecipeError(f"{path}: {len(data):,} bytes is too large for a {what} (at most "
                          f"{MAX_YAML_BYTES:,}); is this the right file?")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise RecipeError(f"{path}: not UTF-8 text (invalid byte at offset {err.start}); save the "
                          f"{what} as UTF-8 YAML") from None
    return parse_yaml(text, str(path))


def load(path: str | Path, overrides: list[str] | None = None) -> Recipe:
    """Read, override and validate a recipe file."""
    path = Path(path)
    if not path.is_file():
        raise RecipeError(f"{path}: recipe file not found; list the shipped ones with `ls recipes`")
    raw = read_yaml(path)
    if overrides:
        if not isinstance(raw, dict):
            raise RecipeError(f"{path}: a recipe must be a YAML mapping of keys to values")
        raw = apply_overrides(raw, overrides)
        return validate(raw, f"{path} (with --set {clip(' '.join(overrides), 120)})")
    return validate(raw, str(path))


def with_budget(recipe: Recipe, total: int, source: str) -> Recipe:
    """``recipe`` trained on to ``total`` (in its budget's unit), for a run extended past the
    budget it was started with; refused in one line where the recipe depends on its budget,
    since the run so far was trained under the old one."""
    fix = "train a new run at the larger budget instead"
    if recipe.checkpoint.at_fractions:
        raise RecipeError(f"{source}: key 'checkpoint.at_fractions' ({recipe.checkpoint.at_fractions}) "
                          f"kept checkpoints at fractions of the budget {recipe.budget.total:,}, which "
                          f"mean other steps at {total:,}; {fix} (with checkpoint.at_fractions=[] to "
                          "extend it later)")
    sized = recipe.method.sized_by_budget(recipe.budget.total, recipe.rl.n_envs)
    if sized is not None:
        raise RecipeError(f"{source}: key {sized}; {fix}")
    return recipe.model_copy(update={"budget": BudgetConfig.model_validate({recipe.budget.unit: total})})


def dump(recipe: Recipe) -> str:
    """The resolved recipe as YAML that :func:`load` reads back to an equal object."""
    return yaml.safe_dump(recipe.model_dump(mode="json"), sort_keys=False)
