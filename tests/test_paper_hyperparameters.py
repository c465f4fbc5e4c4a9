"""Every shipped recipe against the DIFO paper's appendix settings.

The paper's tables are transcribed in ``tests/paper_hyperparameters.yaml`` (its header says
where in the tex, and how a row names a recipe value). Each shipped recipe (``recipes/*.yaml``,
``recipes/*/*.yaml``; not smoke/ or sweeps/) is resolved and every transcribed value that
applies to its task and method is compared with it. A mismatch fails unless it is one of the
declared ``departures`` (package data, ``src/difo_cli/analysis/paper/departures.yaml``, which
``difo report`` lists beside the runs); a departure fails when the recipe no longer holds its
declared value (or no longer departs), so the list stays true; and every departing recipe says
why in a comment on the key's line.
"""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import ROOT

from difo_cli import recipes
from difo_cli.analysis.paper import departures
from difo_cli.envs.registry import TaskSpec, get_task

PAPER: dict[str, Any] = yaml.safe_load(Path(__file__).with_name("paper_hyperparameters.yaml").read_text())
DEPARTURES = [d for d in departures() if "paper" in d]  # from the paper's tables
AUTHORS = [d for d in departures() if "authors" in d]  # from the authors' code, where the paper is silent
SHIPPED = sorted(
    p.relative_to(ROOT).as_posix()
    for p in [*ROOT.glob("recipes/*.yaml"), *ROOT.glob("recipes/*/*.yaml")]
    if p.parent.name not in ("smoke", "sweeps")
)
MISSING = object()


@dataclass(frozen=True)
class Cell:
    """One transcribed value as it applies to one recipe."""

    recipe: str
    key: str
    paper: Any
    actual: Any
    source: str


# --- reading a recipe value by the file's key syntax ---------------------------------------------

def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _path(path: str, dump: Mapping[str, Any], spec: TaskSpec) -> Any:
    m = re.fullmatch(r"(len|each)\((.+)\)", path)
    if m:
        inner = _path(m[2], dump, spec)
        if inner is MISSING or inner is None:
            return inner
        if m[1] == "len":
            return len(inner)
        distinct = {json.dumps(v) for v in inner}
        return inner[0] if len(distinct) == 1 else inner
    parts = path.split(".")
    node: Any = spec if parts[0] == "task" else dump
    for part in parts[1:] if parts[0] == "task" else parts:
        if isinstance(node, Mapping):
            if part not in node:
                return MISSING
            node = node[part]
        elif node is not None and hasattr(node, part):
            node = getattr(node, part)
        else:
            return MISSING
    return _plain(node)


def resolve(expr: str, dump: Mapping[str, Any], spec: TaskSpec) -> Any:
    """``a*b``: the product; ``a|b``: a, or b where a is null; otherwise :func:`_path`."""
    if "*" in expr:
        factors = [resolve(e.strip(), dump, spec) for e in expr.split("*")]
        if any(f is MISSING or f is None for f in factors):
            return MISSING
        return math.prod(factors)
    value: Any = MISSING
    for alt in expr.split("|"):
        value = _path(alt.strip(), dump, spec)
        if value is not None and value is not MISSING:
            return value
    return value


def same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def glob_match(path: str, pattern: str) -> bool:
    """Shell-style match where ``*`` stays inside one path segment."""
    p, g = path.split("/"), pattern.split("/")
    return len(p) == len(g) and all(fnmatchcase(a, b) for a, b in zip(p, g, strict=True))


def matched(patterns: list[str]) -> list[str]:
    return [p for p in SHIPPED if any(glob_match(p, g) for g in patterns)]


# --- the transcribed values that apply to one recipe ---------------------------------------------

def _variants() -> dict[tuple[str, str], dict[str, Any]]:
    return {(v["recipe"], v["key"]): v for v in PAPER["variants"]}


@functools.cache
def cells(path: str) -> tuple[Cell, ...]:
    recipe = recipes.load(ROOT / path)
    dump = recipe.model_dump(mode="json")
    spec = get_task(recipe.task)
    method, algo = recipe.method.name, recipe.rl.algo
    variants = _variants()
    out: list[Cell] = []

    def add(key: str, paper: Any, source: str) -> None:
        variant = variants.get((path, key))
        if variant is not None:
            paper, source = variant["paper"], "Sec. 5 'Data efficiency' (a deliberate variant)"
        out.append(Cell(path, key, paper, resolve(key, dump, spec), source))

    column = PAPER["task_columns"].get(recipe.task)
    if column is not None:
        i = PAPER["columns"].index(column)
        for name, section in PAPER["hyperparameters"].items():
            if method not in section.get("methods", [section.get("method")]):
                continue
            for row in section["rows"]:
                key = row["key"]
                if isinstance(key, Mapping):
                    key = key.get(algo)
                if key is None or column in row.get("skip", {}):
                    continue
                add(key, row["values"][i], f"table:hyperparameter, {name} / {row['paper']} / {column}")

    for row in PAPER["rl"].get(algo, []):
        add(row["key"], row["value"], f"table:rl-hyperparameter, {algo.upper()} / {row['paper']}")

    for name, env in PAPER["environments"].items():
        if recipe.task not in env["tasks"]:
            continue
        where = f"table:env-description / {name}"
        if env["id"] is not None:
            add("task.env_id", env["id"], where)
        if "agent_obs" in env:
            add("task.obs_shape", env["agent_obs"], f"{where} (as the appendix's Preprocessing leaves it)")
        else:
            add("task.obs_dim", env["obs"], where)
        if "frame_skip" in env:
            add("task.pixels.frame_skip", env["frame_skip"], f"{where}, Preprocessing")
        trajectories, transitions = env["trajectories"], env["transitions"]
        variant = variants.get((path, "demos.n_trajectories"))
        if variant is not None:
            trajectories, transitions = variant["paper"], variant["transitions"]
        add("demos.n_trajectories", env["trajectories"], f"table:env-expertnum / {name} / # of trajectories")
        if env["fixed_horizon"]:
            assert transitions % trajectories == 0, f"{name}: transitions / trajectories is not whole"
            add("task.horizon", transitions // trajectories,
                f"table:env-expertnum / {name} / # of transitions ÷ # of trajectories")

    if recipe.task in PAPER["sine"]["tasks"]:
        add("demos.n_trajectories|task.n_demos", PAPER["sine"]["transitions"],
            "appendix Sine paragraph (25,000 one-step transitions)")

    for row in PAPER["text"]:
        if recipe.task in row.get("tasks", [recipe.task]) and method in row.get("methods", [method]):
            add(row["key"], row["value"], f"text: {row['paper']}")

    unet = PAPER["pixel_unet"]
    if method in unet["methods"] and recipe.task in unet["tasks"]:
        for row in unet["rows"]:
            add(row["key"], row["value"], f"appendix 'Model architectures' / {row['paper']}")
    return tuple(out)


def all_cells() -> list[Cell]:
    return [c for p in SHIPPED for c in cells(p)]


def departure_for(cell: Cell) -> dict[str, Any] | None:
    for d in DEPARTURES:
        if d["key"] == cell.key and cell.recipe in matched(d["recipes"]):
            return d
    return None


def show(value: Any) -> str:
    return "<no such key>" if value is MISSING else repr(value)


# --- the tests -----------------------------------------------------------------------------------

def test_transcription_is_whole() -> None:
    """Every row has a value per task column, and a row without a recipe key says why."""
    assert "departures" not in PAPER, ("declare departures in src/difo_cli/analysis/paper/departures.yaml "
                                       "(package data `difo report` reads), not in the transcription")
    n = len(PAPER["columns"])
    for name, section in PAPER["hyperparameters"].items():
        assert section["rows"], name
        shipped = "methods" in section or section["method"] is not None
        for row in section["rows"]:
            got = len(row["values"])
            assert got == n, f"{name} / {row['paper']}: {got} values for {n} columns"
            if shipped and row["key"] is None:
                assert row.get("why"), f"{name} / {row['paper']}: no recipe key and no `why`"
            for column in row.get("skip", {}):
                assert column in PAPER["columns"], f"{name} / {row['paper']}: unknown column {column}"
    assert set(PAPER["task_columns"].values()) <= set(PAPER["columns"])
    for v in PAPER["variants"]:
        assert v["recipe"] in SHIPPED, f"variant {v['recipe']} is not a shipped recipe"


@pytest.mark.parametrize("path", SHIPPED)
def test_recipe_matches_the_paper(path: str) -> None:
    checked = cells(path)
    assert checked, f"{path}: no transcribed value applies to it; extend tests/paper_hyperparameters.yaml"
    problems = []
    for c in checked:
        if c.actual is not MISSING and same(c.actual, c.paper):
            continue
        d = departure_for(c)
        if d is not None and same(c.actual, d["recipe"]) and same(c.paper, d["paper"]):
            continue
        if d is not None:
            problems.append(f"{path}: {c.key}: paper {show(c.paper)} ({c.source}), recipe {show(c.actual)}; "
                            f"the declared departure says paper {d['paper']!r}, recipe {d['recipe']!r}")
        else:
            problems.append(f"{path}: {c.key}: paper {show(c.paper)} ({c.source}), recipe {show(c.actual)}; "
                            f"use the paper's value or declare it under `departures` in "
                            f"src/difo_cli/analysis/paper/departures.yaml")
    assert not problems, "\n".join(problems)


def _cells_of(entry: dict[str, Any]) -> list[Cell]:
    for pattern in entry["recipes"]:
        assert matched([pattern]), f"{entry['key']}: {pattern} matches no shipped recipe"
    paths = set(matched(entry["recipes"]))
    found = [c for c in all_cells() if c.recipe in paths and c.key == entry["key"]]
    assert found, f"{entry['key']} in {entry['recipes']}: no transcribed value is checked there"
    return found


@pytest.mark.parametrize("entry", DEPARTURES, ids=lambda d: f"{d['key']}@{d['recipes'][0]}")
def test_declared_departure_is_true(entry: dict[str, Any]) -> None:
    assert entry.get("reason"), f"{entry['key']}: a departure needs its reason"
    for c in _cells_of(entry):
        assert not same(c.actual, c.paper), (
            f"{c.recipe}: {c.key} is the paper's {c.paper!r} again; remove it from this departure")
        assert same(c.paper, entry["paper"]), (
            f"{c.recipe}: {c.key}: the departure quotes paper {entry['paper']!r}, the transcription has "
            f"{c.paper!r} ({c.source})")
        assert same(c.actual, entry["recipe"]), (
            f"{c.recipe}: {c.key}: the departure declares recipe {entry['recipe']!r}, the recipe has "
            f"{show(c.actual)} (paper {c.paper!r})")


def recipe_value(path: str, key: str) -> Any:
    """The shipped recipe's resolved value at a plain dotted ``key``."""
    node: Any = recipes.load(ROOT / path).model_dump(mode="json")
    for part in key.split("."):
        node = node[part]
    return node


@pytest.mark.parametrize("entry", AUTHORS, ids=lambda d: f"{d['key']}@authors")
def test_declared_departure_from_the_authors_is_true(entry: dict[str, Any]) -> None:
    """Each recipe it names holds the declared value, not the authors': switching a recipe to
    theirs fails here until the entry no longer names it."""
    assert entry.get("reason") and entry["authors"] != entry["recipe"], entry["key"]
    for pattern in entry["recipes"]:
        assert matched([pattern]), f"{entry['key']}: {pattern} matches no shipped recipe"
    for path in matched(entry["recipes"]):
        node = recipe_value(path, entry["key"])
        assert same(node, entry["recipe"]), (
            f"{path}: {entry['key']} is {node!r}, not the declared {entry['recipe']!r} (the authors' "
            f"{entry['authors']!r}); update the entry in src/difo_cli/analysis/paper/departures.yaml")


@pytest.mark.parametrize("entry", [d for d in AUTHORS if d["earlier_recipes"]],
                         ids=lambda d: f"{d['key']}@earlier")
def test_a_recipe_that_left_a_departure_holds_the_other_value(entry: dict[str, Any]) -> None:
    """``earlier_recipes`` name recipes that no longer hold the departure: one that holds it
    again belongs in ``recipes``, where its value is checked."""
    for pattern in entry["earlier_recipes"]:
        assert matched([pattern]), f"{entry['key']}: {pattern} matches no shipped recipe"
    for path in matched(entry["earlier_recipes"]):
        node = recipe_value(path, entry["key"])
        assert not same(node, entry["recipe"]), (
            f"{path}: {entry['key']} holds {node!r} again; move it from earlier_recipes to recipes")


@pytest.mark.parametrize("entry", PAPER["resolved"], ids=lambda d: f"{d['key']}@{d['recipes'][0]}")
def test_resolved_cells_hold_the_papers_value(entry: dict[str, Any]) -> None:
    for c in _cells_of(entry):
        assert same(c.paper, entry["paper"]), f"{c.recipe}: {c.key}: transcription has {c.paper!r}"
        assert same(c.actual, c.paper), f"{c.recipe}: {c.key}: paper {c.paper!r}, recipe {show(c.actual)}"


def key_line(text: str, key: str) -> str | None:
    """The recipe line that sets ``key`` (for ``task.*``, the ``task:`` line)."""
    path = re.sub(r"^(len|each)\((.+)\)$", r"\2", key.split("|")[0].split("*")[0].strip())
    parts = ["task"] if path.startswith("task.") else path.split(".")
    block = None
    for line in text.splitlines():
        top = re.match(r"^([A-Za-z_]\w*):(.*)$", line)
        if top:
            block = top[1]
            if block == parts[0] and (len(parts) == 1 or re.search(rf"[{{,]\s*{parts[-1]}:", top[2])):
                return line
            continue
        if block == parts[0] and len(parts) > 1 and re.match(rf"^\s+{parts[-1]}:", line):
            return line
    return None


@pytest.mark.parametrize("entry", DEPARTURES, ids=lambda d: f"{d['key']}@{d['recipes'][0]}")
def test_departing_recipe_says_why(entry: dict[str, Any]) -> None:
    for path in sorted({c.recipe for c in _cells_of(entry)}):
        line = key_line((ROOT / path).read_text(), entry["key"])
        assert line is not None, f"{path}: no line sets {entry['key']}"
        comment = line.partition("#")[2]
        assert "paper" in comment, (
            f"{path}: {entry['key']} departs from the paper ({entry['paper']!r}); say why in a comment on "
            f"its line, e.g. `# paper {entry['paper']}; ...`: {line.strip()!r}")
