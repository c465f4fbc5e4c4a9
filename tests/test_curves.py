"""`difo plot` reads run files as plain data: old recipes plot, no checkpoints or training code
are needed, and reference levels (``--level``, ``levels.yaml``) reach the figure and the table."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from difo_cli.analysis.curves import collect_curves, summary_table
from difo_cli.analysis.levels import Levels, from_file, from_options
from difo_cli.analysis.plots import learning_curves_figure
from difo_cli.cli import app
from difo_cli.runfiles.layout import find_runs

RECIPE = {
    "format_version": 1, "name": "pointmaze-difo", "task": "pointmaze",
    "demos": {"dataset": "difo/pointmaze/expert-v0", "n_trajectories": 60},
    "method": {"name": "difo", "bce_weight": 0.1},
    "rl": {"algo": "sac"}, "budget": {"env_steps": 256, "batches": None}, "seeds": [0],
}


def write_run(root: Path, seed: int, successes: list[float], recipe: dict[str, Any] | None = None,
              expert: float = 1.0) -> Path:
    """A finished run made of the four files `difo plot` reads, written by hand: a training row
    every 64 env steps with these success rates, and one evaluation at the end."""
    path = root / f"pointmaze__difo__s{seed}__20260101-00000{seed}"
    path.mkdir(parents=True)
    (path / "recipe.yaml").write_text(yaml.safe_dump({**(recipe or RECIPE), "seeds": [seed]}))
    (path / "meta.json").write_text(json.dumps({
        "seed": seed, "status": "finished", "started": "2026-01-01T00:00:00+0000",
        "demos": {"metadata": {"measured_success": expert}}}))
    (path / "metrics.jsonl").write_text("".join(
        json.dumps({"env_steps": 64 * (i + 1), "train/success_rate": v, "train/return_mean": 10.0 * v})
        + "\n" for i, v in enumerate(successes)))
    (path / "eval.csv").write_text("env_steps,return_mean,return_std,success_rate,length_mean,wall_s\n"
                                   f"{64 * len(successes)},1.0,0.0,{successes[-1]},100.0,1.0\n")
    return path


def plot(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["plot", *args])
    return result.exit_code, " ".join(result.output.split())


def table_rows(stem: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(stem.with_suffix(".csv").open()))


@pytest.mark.parametrize("budget", [{"env_steps": 256}, None], ids=["no-batches-key", "no-budget"])
def test_a_recipe_the_current_code_would_refuse_still_plots(tmp_path: Path, budget: Any) -> None:
    """An unknown (renamed or removed) key, and keys with defaults missing: the validated
    Recipe refuses the file, the plot reads it (the budget's unit from its rule, or from the
    columns when the recipe has no budget at all)."""
    from difo_cli import recipes
    from difo_cli.errors import RecipeError

    recipe = {**RECIPE, "method": {**RECIPE["method"], "old_weight": 3}, "retired_option": True}
    recipe.pop("budget")
    if budget is not None:
        recipe["budget"] = budget
    for seed, successes in enumerate([[0.1, 0.4, 0.6, 0.8], [0.2, 0.2, 0.4, 0.6]]):
        run = write_run(tmp_path / "runs", seed, successes, recipe)
    with pytest.raises(RecipeError):
        recipes.load(run / "recipe.yaml")
    stem = tmp_path / "fig" / "curves"
    code, out = plot(str(tmp_path / "runs"), "--out", str(stem))
    assert code == 0, out
    (row,) = table_rows(stem)
    assert (row["panel"], row["curve"], row["metric"]) == ("pointmaze", "difo", "success")
    assert row["steps"] == "256"
    assert float(row["final_mean"]) == pytest.approx(0.7)


def test_plot_needs_only_the_run_files(tmp_path: Path) -> None:
    """recipe.yaml, meta.json, metrics.jsonl and eval.csv: no checkpoints, no datasets."""
    run = write_run(tmp_path, 0, [0.25, 0.5])
    assert sorted(p.name for p in run.iterdir()) == ["eval.csv", "meta.json", "metrics.jsonl", "recipe.yaml"]
    stem = tmp_path / "out" / "c"
    code, out = plot(str(run), "--out", str(stem), "--curve", "eval", "--panels", "demos.n_trajectories",
                     "--label", "method.name")
    assert code == 0, out
    (row,) = table_rows(stem)
    assert (row["panel"], row["curve"], row["source"], row["expert"]) == ("60", "difo", "eval", "1.0")
    assert stem.with_suffix(".png").stat().st_size > 0 and "panels: 60" in out


def test_a_panel_key_the_recipe_lacks_is_named(tmp_path: Path) -> None:
    write_run(tmp_path, 0, [0.5])
    code, out = plot(str(tmp_path), "--out", str(tmp_path / "c"), "--panels", "method.no_such_key")
    assert code == 2 and "recipe key 'method.no_such_key' not found" in out and "recipe.yaml" in out, out


def _lines(figure: Any) -> dict[str, list[float]]:
    """Each panel's horizontal lines by legend label: {label: [y per panel]}."""
    found: dict[str, list[float]] = {}
    for ax in figure.axes:
        for line in ax.get_lines():
            ys = set(line.get_ydata())
            if len(ys) == 1 and not line.get_label().startswith("_"):
                found.setdefault(line.get_label(), []).append(float(ys.pop()))
    return found


def test_levels_from_options_and_levels_yaml_reach_the_figure_and_table(tmp_path: Path) -> None:
    for task in ("pointmaze", "antmaze"):
        write_run(tmp_path / task, 0, [0.1, 0.3], {**RECIPE, "name": f"{task}-difo", "task": task})
    (tmp_path / "levels.yaml").write_text("random: 0.05\nantmaze: {random: 0.0, oracle: 0.99}\n")
    levels = from_file(tmp_path / "levels.yaml").then(from_options(["expert=0.93"]))
    curves = collect_curves(find_runs(tmp_path), levels=levels)
    assert {c.panel: c.levels for c in curves} == {
        "antmaze": {"expert": 0.93, "random": 0.0, "oracle": 0.99},
        "pointmaze": {"expert": 0.93, "random": 0.05}}
    assert _lines(learning_curves_figure(curves)) == {
        "expert": [0.93, 0.93], "random": [0.0, 0.05], "oracle": [0.99]}
    markdown, table_csv = summary_table(curves)
    assert "| expert | random | oracle |" in markdown
    assert "| 93.0% | 0.0% | 99.0% |" in markdown and "| 93.0% | 5.0% |  |" in markdown
    rows = list(csv.DictReader(table_csv.splitlines()))
    assert [(r["panel"], r["expert"], r["random"], r["oracle"]) for r in rows] == [
        ("antmaze", "0.93", "0.0", "0.99"), ("pointmaze", "0.93", "0.05", "")]

    stem = tmp_path / "fig" / "c"  # the command: the folder's levels.yaml, an option on top
    code, out = plot(str(tmp_path), "--out", str(stem), "--level", "random=0.2")
    assert code == 0 and f"levels from {tmp_path / 'levels.yaml'}" in out, out
    assert [(r["panel"], r["expert"], r["random"]) for r in table_rows(stem)] == [
        ("antmaze", "1.0", "0.2"), ("pointmaze", "1.0", "0.2")]  # the demos' expert level


def test_without_levels_only_the_demos_expert_is_drawn(tmp_path: Path) -> None:
    write_run(tmp_path, 0, [0.1, 0.3], expert=0.8)
    curves = collect_curves(find_runs(tmp_path), levels=Levels())
    assert _lines(learning_curves_figure(curves)) == {"expert": [0.8]}
    assert summary_table(curves)[0].splitlines()[0].endswith("| expert |")


@pytest.mark.parametrize(("args", "levels_yaml", "message"), [
    (["--level", "random"], None, "--level 'random': no '='; give NAME=VALUE"),
    (["--level", "random=high"], None, "--level 'random=high': 'high' is not a finite number"),
    (["--level", "random=93"], None, "--level random: level 'random' = 93 on panel 'pointmaze' is not a "
                                     "success rate; give success as a fraction"),
    (["--level", "seeds=0.5"], None, "level name 'seeds' is a column of the summary table"),
    ([], "random: high\n", "levels.yaml: key 'random': 'high' is not a finite number; give `name: number`"),
    ([], "pointmaze: {expert: .nan}\n", "levels.yaml: key 'pointmaze.expert': nan is not a finite number"),
    ([], "- 0.5\n", "levels.yaml: not a YAML mapping"),
    ([], "random: [0.5\n", "levels.yaml: not YAML"),
])
def test_bad_levels_are_one_line(tmp_path: Path, args: list[str], levels_yaml: str | None,
                                 message: str) -> None:
    write_run(tmp_path / "runs", 0, [0.5])
    if levels_yaml is not None:
        (tmp_path / "runs" / "levels.yaml").write_text(levels_yaml)
    code, out = plot(str(tmp_path / "runs"), "--out", str(tmp_path / "c"), *args)
    assert code == 2 and message in out and "Traceback" not in out, out
    assert not (tmp_path / "c.png").exists()


def test_plotting_modules_import_no_training_code() -> None:
    modules = ", ".join(["difo_cli.runfiles.layout", *(f"difo_cli.analysis.{m}" for m in (
        "curves", "plots", "levels", "paper", "comparison", "report"))])
    code = (f"import sys, {modules}\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'stable_baselines3')"
            " or m.startswith(('difo_cli.recipes', 'difo_cli.runfiles.rundir', 'difo_cli.methods',"
            " 'difo_cli.rl', 'difo_cli.engine', 'difo_cli.rewards', 'difo_cli.envs',"
            " 'difo_cli.workflows'))))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout


def test_a_curve_counting_batches_beside_env_steps_is_a_level_that_says_so(tmp_path: Path) -> None:
    """BC's x is gradient batches, not env steps: on a shared axis it is its final value, a
    level whose legend says after how many batches, not a curve racing along the env steps."""
    write_run(tmp_path, 0, [0.1, 0.3])
    bc = tmp_path / "pointmaze__bc__s0__20260101-000009"
    bc.mkdir()
    bc_recipe = {**RECIPE, "name": "pointmaze-bc", "method": {"name": "bc"},
                 "rl": {"algo": "supervised"}, "budget": {"env_steps": None, "batches": 1000}}
    (bc / "recipe.yaml").write_text(yaml.safe_dump(bc_recipe))
    (bc / "meta.json").write_text(json.dumps({"seed": 0, "status": "finished"}))
    (bc / "metrics.jsonl").write_text(json.dumps({"batches": 1000, "bc/loss": 0.5}) + "\n")
    (bc / "eval.csv").write_text("batches,return_mean,return_std,success_rate,length_mean,wall_s\n"
                                 "500,1.0,0.0,0.4,100.0,1.0\n1000,1.0,0.0,0.6,100.0,2.0\n")
    figure = learning_curves_figure(collect_curves(find_runs(tmp_path)))
    (ax,) = figure.axes
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    bc_label = "bc: final after 1k batches (n=1, eval.csv: no training episodes)"
    assert bc_label in labels and _lines(figure)[bc_label] == [0.6]
    assert "difo (n=1)" in labels and ax.get_xlabel() == "env steps"


def test_step_ticks_are_short() -> None:
    from difo_cli.analysis.plots import step_label

    assert [step_label(x) for x in (0, 500, 50_000, 250_000, 1_500_000, 2e6)] == [
        "0", "500", "50k", "250k", "1.5M", "2M"]


def test_every_curve_has_its_own_style_a_whole_legend_and_a_y_range_that_fits(tmp_path: Path) -> None:
    """25 recipes on one panel: 25 distinct (colour, line style) pairs, every one in the legend,
    which the saved figure holds whole; y fits the curves (0.1-0.3), with the expert's level
    (1.0) written at the top edge instead of stretching the axis."""
    from difo_cli.analysis.plots import figure_bytes

    for i in range(25):
        write_run(tmp_path / f"r{i}", 0, [0.1 + 0.2 * i / 24] * 3, {**RECIPE, "name": f"pointmaze-r{i:02d}"})
    figure = learning_curves_figure(collect_curves(find_runs(tmp_path)))
    (ax,) = figure.axes
    ours = [line for line in ax.get_lines() if line.get_label().startswith("r")]
    assert len(ours) == 25 and len({(line.get_color(), line.get_linestyle()) for line in ours}) == 25
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert all(f"r{i:02d} (n=1)" in labels for i in range(25)) and "expert" in labels
    low, high = ax.get_ylim()
    assert 0.05 < low < 0.1 and 0.3 < high < 0.35
    assert any("expert 100% ↑" in t.get_text() for t in ax.texts)
    from io import BytesIO

    from PIL import Image

    fig_h = figure.get_size_inches()[1] * 120
    saved = Image.open(BytesIO(figure_bytes(figure, "png")))
    assert saved.size[1] > 1.5 * fig_h  # the saved image grew to hold the legend below the panel


def test_plot_by_a_key_says_each_run_a_seed_run_again_leaves_out(tmp_path: Path) -> None:
    """With --label, one run per seed of a curve counts (the finished, else the latest); the
    other is said, not dropped silently."""
    kept = write_run(tmp_path, 0, [0.1, 0.3])
    again = tmp_path / "pointmaze__difo__s0__20251231-000000"
    shutil.copytree(kept, again)
    meta = json.loads((again / "meta.json").read_text())
    (again / "meta.json").write_text(json.dumps({**meta, "started": "2025-12-31T00:00:00+0000"}))
    code, out = plot(str(tmp_path), "--out", str(tmp_path / "fig" / "c"), "--label", "method.name")
    assert code == 0 and f"left out: {again} (seed 0 ran again: {kept.name} counts)" in out, out
