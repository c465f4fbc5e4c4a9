"""A recipe is resolved once on the way in: its task looked up, its demos loaded and checked,
its device and precision settled, then the spec is passed down to every seed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, SMOKE

from difo_cli import data, recipes
from difo_cli.cli.training import Where, check_before_launch, train_recipe
from difo_cli.workflows import inputs
from difo_cli.workflows.spec import resolve


def counting(monkeypatch: pytest.MonkeyPatch, module: Any, name: str) -> list[Any]:
    calls: list[Any] = []
    real = getattr(module, name)

    def spy(*args: Any, **kwargs: Any) -> Any:
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, spy)
    return calls


def test_two_seeds_of_difo_train_look_the_task_up_twice_and_load_the_demos_once(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    lookups = counting(monkeypatch, inputs, "get_task")
    loads = counting(monkeypatch, data, "load_demos")
    where = Where(tmp_path / "runs", ROOT / "datasets", "pytest", jobs=1)
    train_recipe(SMOKE / "sine-gaifo.yaml", ["budget.env_steps=64", "eval.every=64"], 2, 0, None, False,
                 where)
    assert len(list((tmp_path / "runs" / "smoke-sine-gaifo").glob("*/meta.json"))) == 2
    assert len(loads) == 1
    assert len(lookups) <= 2  # the task, and the task its demos were recorded for


def test_a_spec_carries_what_its_recipe_resolves_to() -> None:
    recipe = recipes.load(SMOKE / "sine-difo.yaml", ["precision=bf16", "demos.n_trajectories=3",
                                                     "eval.every=32", "budget.env_steps=96"])
    spec = resolve(recipe, ROOT / "datasets", "cpu")
    assert spec.recipe is recipe and spec.task.name == "sine" and spec.device == "cpu"
    assert spec.precision == "bf16" and len(spec.demos.trajectories) == 3
    assert not spec.demos.has_actions  # state-only: difo may not read the expert's actions
    ctx = spec.context(7)
    assert (ctx.seed, ctx.schedule.total, ctx.schedule.eval_every) == (7, 96, 32)
    assert ctx.rl == recipe.rl and ctx.demos is spec.demos
    assert resolve(recipe, ROOT / "datasets", "cpu", precision="fp32").precision == "fp32"


def test_recipes_launched_together_read_a_demo_set_once_and_each_takes_its_own_part(
        monkeypatch: pytest.MonkeyPatch) -> None:
    loads = counting(monkeypatch, data, "load_demos")
    few = recipes.load(SMOKE / "sine-difo.yaml", ["demos.n_trajectories=3"])
    more = recipes.load(SMOKE / "sine-difo.yaml", ["demos.n_trajectories=5", "method.paired_noise=false"])
    bc = recipes.load(SMOKE / "sine-bc.yaml", ["demos.n_trajectories=4"])
    specs = check_before_launch([few, more, bc], ROOT / "datasets")
    assert len(loads) == 1
    assert [s.recipe for s in specs] == [few, more, bc]
    assert [len(s.demos.trajectories) for s in specs] == [3, 5, 4]
    assert [s.demos.has_actions for s in specs] == [False, False, True]  # BC reads the expert's actions
