import math
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, SMOKE

from difo_cli import recipes
from difo_cli.errors import RecipeError, RunError

SHIPPED = sorted(p for p in (ROOT / "recipes").glob("**/*.yaml") if p.parent.name != "sweeps")
SWEEPS = sorted((ROOT / "recipes" / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_recipes_validate_and_round_trip(path: Path, tmp_path: Path) -> None:
    recipe = recipes.load(path)
    out = tmp_path / "r.yaml"
    out.write_text(recipes.dump(recipe))
    assert recipes.load(out) == recipe


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_shipped_sweeps_expand_to_valid_recipes(path: Path) -> None:
    from difo_cli.launching.sweeps import grid_points, load_spec

    spec = load_spec(path)
    points = grid_points(spec, path)
    n_combos = len(spec.variants) * math.prod(len(v) for v in spec.grid.values())
    assert len(points) == len(spec.recipes) * n_combos
    for recipe, overrides, seeds in points:  # every point is its own recipe, with the overrides applied
        assert seeds
        assert recipe.name.startswith(recipe.task) and overrides
        for text in overrides:
            key, value = text.split("=", 1)
            node = recipe.model_dump(mode="json")
            for part in key.split("."):
                node = node[part]
            assert node == yaml.safe_load(value)


def test_paper_settings_in_pointmaze_recipe() -> None:
    r = recipes.load(ROOT / "recipes" / "pointmaze.yaml")
    m = r.method
    assert (m.bce_weight, m.mse_weight, m.logit_scale, m.emb_dim) == (0.1, 1.0, 10, 128)
    assert m.units == [256, 256, 256] and m.reward_t_range == (250, 750)
    assert r.rl.n_envs * r.rl.train_freq == 64 and r.rl.gradient_steps == 8
    assert r.demos.n_trajectories == 60 and r.budget.env_steps == 1_000_000


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(text)
    return p


BASE = (SMOKE / "sine-difo.yaml").read_text()


def test_unknown_key_says_did_you_mean(tmp_path: Path) -> None:
    p = write(tmp_path, BASE.replace("emb_dim: 16", "emb_dimm: 16"))
    with pytest.raises(RecipeError, match=r"unknown key 'method.emb_dimm' \(did you mean 'emb_dim'\?\)"):
        recipes.load(p)
    with pytest.raises(RecipeError, match=r"r.yaml: unknown key 'budgt'"):
        recipes.load(write(tmp_path, BASE + "budgt: {env_steps: 3}\n"))


def test_overrides_are_typed_and_validated(tmp_path: Path) -> None:
    p = write(tmp_path, BASE)
    r = recipes.load(p, ["method.bce_weight=0.01", "rl.net_arch=[8, 8]", "seeds=[3]"])
    assert r.method.bce_weight == 0.01 and r.rl.net_arch == [8, 8] and r.seeds == [3]
    with pytest.raises(RecipeError, match=r"method\.bce_weight"):
        recipes.load(p, ["method.bce_weight=-1"])
    with pytest.raises(RecipeError, match=r"unknown key 'method\.bce'"):
        recipes.load(p, ["method.bce=1"])
    with pytest.raises(RecipeError, match="key=value"):
        recipes.load(p, ["method.bce_weight"])


def test_bad_files(tmp_path: Path) -> None:
    with pytest.raises(RecipeError, match="not found"):
        recipes.load(tmp_path / "nope.yaml")
    with pytest.raises(RecipeError, match="not valid YAML"):
        recipes.load(write(tmp_path, "a: [1, 2"))
    with pytest.raises(RecipeError, match="mapping"):
        recipes.load(write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(RecipeError, match=r"method\.name"):
        recipes.load(write(tmp_path, BASE.replace("name: difo,", "name: difoo,")))


def test_a_sweep_entry_brings_its_own_overrides_and_seeds(tmp_path: Path) -> None:
    """An entry ``{recipe, set, seeds}`` (issue 31: one budget per task): its overrides go into
    its points' recipes and names (a budget in their recipes only), its seeds replace the
    spec's; a plain path keeps the spec's."""
    from difo_cli.launching.sweeps import grid_points, load_spec, plan

    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(
        "format_version: 1\nname: per-entry\n"
        f"recipes:\n  - {SMOKE / 'sine-difo.yaml'}\n"
        f"  - {{recipe: {SMOKE / 'sine-gaifo.yaml'}, set: {{budget.env_steps: 512}}, seeds: [3, 4]}}\n"
        "grid: {method.batch_size: [16, 32]}\nseeds: [0]\n")
    spec = load_spec(spec_path)
    points = grid_points(spec, spec_path)
    assert [(p.recipe.name, p.seeds) for p in points] == [
        ("smoke-sine-difo-batch_size16", [0]), ("smoke-sine-difo-batch_size32", [0]),
        ("smoke-sine-gaifo-batch_size16", [3, 4]),
        ("smoke-sine-gaifo-batch_size32", [3, 4])]
    assert points[2].recipe.budget.env_steps == 512 and points[0].recipe.budget.env_steps != 512
    assert [(p.recipe.name[-12:], p.seed) for p in plan(spec, spec_path, tmp_path / "runs")][-2:] == [
        ("batch_size32", 3), ("batch_size32", 4)]


def test_a_sweep_refuses_to_skip_or_resume_a_run_of_another_recipe(tmp_path: Path) -> None:
    """A finished run of a sweep point is skipped only if it ran the recipe the sweep resolves
    now (where it ran, e.g. its torch threads, aside); one from before the recipe file was edited
    is a clear error, not a silent skip."""
    from difo_cli.launching.sweeps import grid_points, load_spec, plan
    from difo_cli.runfiles.rundir import RunDir

    spec_path = tmp_path / "spec.yaml"
    spec_path.write_text(f"format_version: 1\nname: edited\nrecipes: [{SMOKE / 'sine-difo.yaml'}]\n"
                         "grid: {method.batch_size: [16]}\nseeds: [0, 1]\n")
    spec = load_spec(spec_path)
    (point,) = grid_points(spec, spec_path)
    runs = tmp_path / "runs"

    def finished_run(seed: int, recipe: recipes.Recipe) -> None:
        RunDir.create(runs, recipe, seed, "difo sweep spec.yaml", "cpu").finish("finished")

    finished_run(0, point.recipe.model_copy(update={"torch_threads": 2}))
    assert [(p.seed, p.action) for p in plan(spec, spec_path, runs)] == [(0, "skip"), (1, "train")]
    method = point.recipe.method.model_copy(update={"bce_weight": 0.5})
    finished_run(1, point.recipe.model_copy(update={"method": method}))
    with pytest.raises(RunError, match=r"s1__.*recipe\.yaml: ran another recipe .*bce_weight: 0\.5 -> "):
        plan(spec, spec_path, runs)


def test_a_sweep_entry_named_after_its_runs_keeps_them_once_its_recipe_file_changes(tmp_path: Path) -> None:
    """A recipe file edited after its runs (a new default) would rename or refuse them; an entry
    that spells out the settings they ran with under their name keeps skipping them, and the
    grid's tags still follow the name."""
    from difo_cli.launching.sweeps import grid_points, load_spec, plan
    from difo_cli.runfiles.rundir import RunDir

    recipe_path = tmp_path / "sine-difo.yaml"
    text = (SMOKE / "sine-difo.yaml").read_text()
    recipe_path.write_text(text)
    runs = tmp_path / "runs"
    ran = recipes.load(recipe_path)
    RunDir.create(runs, ran, 0, "difo sweep spec.yaml", "cpu").finish("finished")
    recipe_path.write_text(text.replace("emb_dim: 16,", "emb_dim: 16, paired_noise: false,"))
    assert recipes.load(recipe_path).method.paired_noise is False  # type: ignore[union-attr]

    def spec_of(entry: str, grid: str = "") -> Path:
        path = tmp_path / "spec.yaml"
        path.write_text(f"format_version: 1\nname: pinned\nrecipes:\n  - {entry}\n{grid}seeds: [0]\n")
        return path

    spelled = f"{{recipe: {recipe_path}, set: {{method.paired_noise: true}}"
    named = spec_of(spelled + f", name: {ran.name}}}")
    assert [(p.recipe.name, p.action) for p in plan(load_spec(named), named, runs)] == [(ran.name, "skip")]
    untagged = spec_of(spelled + "}")
    assert [p.action for p in plan(load_spec(untagged), untagged, runs)] == ["train"]  # a new name
    gridded = spec_of(spelled + f", name: {ran.name}}}", "grid: {method.batch_size: [16]}\n")
    (point,) = grid_points(load_spec(gridded), gridded)
    assert point.recipe.name == f"{ran.name}-batch_size16" and point.recipe.method.paired_noise is True  # type: ignore[union-attr]
