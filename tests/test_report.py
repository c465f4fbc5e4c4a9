"""`difo report` and `difo plot --paper`: the paper's curves beside ours, from run files alone.
The committed runs in docs/results and runs written here by hand (the four files a run has),
never mocks; the paper's curves are the package's data."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import ROOT
from typer.testing import CliRunner

from difo_cli.analysis import paper
from difo_cli.analysis.curves import collect_curves
from difo_cli.analysis.plots import learning_curves_figure
from difo_cli.analysis.report import MARKER
from difo_cli.analysis.text import number
from difo_cli.cli import app
from difo_cli.runfiles.layout import RunFiles, find_runs

RESULTS = ROOT / "docs" / "results"
EVAL_HEADER = "env_steps,return_mean,return_std,success_rate,length_mean,wall_s\n"


def write_run(root: Path, task: str, method: str, seed: int, values: list[float], every: int = 2000,
              status: str = "finished", demos: int | None = None, name: str | None = None) -> Path:
    """A run of the four files difo reads: a training row every ``every`` env steps with these
    success rates (a return task gets them as returns), one evaluation at the end."""
    end = every * len(values)
    stamp = f"20260101-{len(list(root.iterdir())) if root.exists() else 0:06d}"  # a new name each time
    path = root / f"{task}__{method}__s{seed}__{stamp}"
    path.mkdir(parents=True)
    recipe = {"format_version": 1, "name": name or f"{task}-{method}", "task": task,
              "demos": {"dataset": f"difo/{task}/expert-v0", "n_trajectories": demos},
              "method": {"name": method}, "rl": {"algo": "sac"},
              "budget": {"env_steps": end, "batches": None}, "seeds": [seed], "precision": "auto"}
    (path / "recipe.yaml").write_text(yaml.safe_dump(recipe))
    (path / "meta.json").write_text(json.dumps({
        "seed": seed, "status": status, "started": "2026-01-01T00:00:00+0000",
        "finished": "2026-01-01T01:30:00+0000", "git_revision": "0123456789abcdef", "precision": "fp32",
        "versions": {"cpu": "AVX2"}, "host": "elsewhere", "pid": 1,
        "command": f"difo train recipes/{task}/{method}.yaml --seed {seed}",
        "demos": {"n_trajectories": demos, "metadata": {"measured_success": 1.0}}}))
    key = "train/return_mean" if task in ("walker", "carracing", "sine") else "train/success_rate"
    (path / "metrics.jsonl").write_text("".join(
        json.dumps({"env_steps": every * (i + 1), key: v}) + "\n" for i, v in enumerate(values)))
    (path / "eval.csv").write_text(f"{EVAL_HEADER}{end},1.0,0.0,{values[-1]},100.0,1.0\n")
    return path


def invoke(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, " ".join(result.output.split())


def report_rows(out: Path) -> dict[tuple[str, str], dict[str, str]]:
    return {(r["task"], r["curve"]): r for r in csv.DictReader((out / "report.csv").open())}


def test_a_report_from_the_committed_runs(tmp_path: Path) -> None:
    out = tmp_path / "report"
    folders = [str(RESULTS / t) for t in ("antmaze", "door", "methods-pointmaze-umaze-issue12")]
    code, said = invoke("report", *folders, "--out", str(out))
    assert code == 0, said
    assert sorted(p.name for p in out.iterdir()) == [
        "aggregate.png", "antmaze.md", "antmaze.png", "door.md", "door.png", "index.md", "pointmaze-umaze.md",
        "pointmaze-umaze.png", "report.csv"]
    index = (out / "index.md").read_text()
    assert index.startswith(MARKER)
    assert [line.split(" | ")[0] for line in index.splitlines() if line.startswith("| [")] == [
        "| [antmaze](antmaze.md)", "| [door](door.md)", "| [pointmaze-umaze](pointmaze-umaze.md)"]
    rows = report_rows(out)
    difo = rows["antmaze", "difo"]
    assert (difo["seeds"], difo["reached"], difo["paper"]) == ("2", "300032", "Fig. 3, AntMaze")
    assert difo["verdict"] == "below" and float(difo["ours_mean"]) == 0
    # before the paper's own take-off (626k) and on two seeds: a "below" that cannot tell
    assert difo["qualifiers"] == "before the paper's take-off; n < 3 seeds"
    assert 0.005 < float(difo["paper_mean"]) < 0.02  # the paper's 1.3% at 300k
    bc = rows["door", "bc"]  # BC counts batches; the paper's BC is a flat line
    assert (bc["unit"], bc["verdict"], float(bc["paper_mean"])) == ("batches", "below", pytest.approx(0.956))
    assert rows["door", "difo"]["verdict"] == "above"
    assert {r["verdict"] for (task, curve), r in rows.items() if curve == "true-reward"} == {"no paper curve"}
    assert {r["verdict"] for (task, _), r in rows.items() if task == "pointmaze-umaze"} == {"no paper curve"}
    page = (out / "antmaze.md").read_text()
    for expected in ("![antmaze: our training curves and the paper's](antmaze.png)",
                     "| difo | 2 (s0, s1) | 300k | 0.0% ± 0.0% [0.0%, 0.0%] (k = 14, 274k–300k) |",
                     "**below** (before the paper's take-off; n < 3 seeds) |",
                     "**When a verdict cannot tell.**",
                     "**How the verdict is computed.**", "| random | 0.0% |",
                     "| expert (the paper's line) | 100.0% |",
                     "`task.horizon` | `70` | `700` |", "984d7b653a3e", "AVX512", "fp32", "1 h 57 min",
                     "no paper curve for true-reward: a privileged reference",
                     "mean ± 1 std over the paper's 5 seeds"):
        assert expected in page, expected
    assert "[antmaze__difo__s0__20261221-115549](../../" in page  # a link from the page to the run

    again = tmp_path / "again"
    assert invoke("report", *folders, "--out", str(again))[0] == 0
    for name in ("report.csv", "antmaze.png"):  # no dates: the same runs give the same files
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    code, said = invoke("report", *folders, "--out", str(out))  # a report is replaced whole
    assert code == 0 and (out / "index.md").read_text() == index, said


def _copy_runs(src: Path, dst: Path, method: str) -> list[Path]:
    runs = sorted(p for p in src.iterdir() if p.name.startswith(f"{src.name}__{method}__"))
    for run in runs:
        shutil.copytree(run, dst / run.name)
    shutil.copy(src / "levels.yaml", dst / "levels.yaml")
    return [dst / r.name for r in runs]


def _set_success_after(run: Path, step: int, value: float) -> None:
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    for row in rows:
        if row["env_steps"] > step and "train/success_rate" in row:
            row["train/success_rate"] = value
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


@pytest.mark.parametrize(("value", "verdict"), [(0.0, "below"), (1.0, "above")])
def test_a_run_edited_out_of_the_band_flips_its_verdict(tmp_path: Path, value: float, verdict: str) -> None:
    """FetchPush's two DIFO seeds are inside the paper's band at 300k; the same runs with their
    last 50k steps at 0% (100%) are below (above) it."""
    runs = _copy_runs(RESULTS / "fetchpush", tmp_path / "fetchpush", "difo")
    assert invoke("report", str(tmp_path / "fetchpush"), "--out", str(tmp_path / "before"))[0] == 0
    assert report_rows(tmp_path / "before")["fetchpush", "difo"]["verdict"] == "inside"
    for run in runs:
        _set_success_after(run, 250_000, value)
    code, said = invoke("report", str(tmp_path / "fetchpush"), "--out", str(tmp_path / "after"))
    assert code == 0 and f"fetchpush / difo: {verdict}" in said, said
    row = report_rows(tmp_path / "after")["fetchpush", "difo"]
    assert (row["verdict"], float(row["ours_mean"])) == (verdict, value)
    assert f"**{verdict}**" in (tmp_path / "after" / "fetchpush.md").read_text()


def test_a_task_method_or_demo_count_without_a_paper_curve_says_so(tmp_path: Path) -> None:
    write_run(tmp_path / "umaze", "pointmaze-umaze", "difo", 0, [0.1, 0.3, 0.5], demos=60)
    write_run(tmp_path / "ant", "antmaze", "true-reward", 0, [0.0, 0.0, 0.01], demos=100)
    write_run(tmp_path / "ant", "antmaze", "difo", 0, [0.0, 0.0, 0.01], demos=7)
    out = tmp_path / "report"
    code, said = invoke("report", str(tmp_path), "--out", str(out))
    assert code == 0, said
    rows = report_rows(out)
    assert {k: (r["verdict"], r["paper_mean"]) for k, r in rows.items()} == {
        ("pointmaze-umaze", "difo"): ("no paper curve", ""), ("antmaze", "difo"): ("no paper curve", ""),
        ("antmaze", "true-reward"): ("no paper curve", "")}
    umaze = (out / "pointmaze-umaze.md").read_text()
    assert "no paper curve for pointmaze-umaze: difo's CPU-sized variant" in umaze
    page = (out / "antmaze.md").read_text()
    assert "no paper curve for true-reward: a privileged reference" in page
    assert "no paper curve for antmaze with 7 demos (the paper's: 200, 100, 50, 25)" in page

    code, said = invoke("plot", str(tmp_path), "--paper", "--out", str(tmp_path / "fig"))
    assert code == 0 and "pointmaze-umaze / difo: no paper curve for pointmaze-umaze" in said, said
    figure = learning_curves_figure(collect_curves(find_runs(tmp_path)), paper=True)
    assert not [t for ax in figure.axes for t in ax.get_legend_handles_labels()[1] if t.startswith("paper")]


def _paper_line(figure: Any, label: str) -> Any:
    return next(line for ax in figure.axes for line in ax.get_lines() if line.get_label() == label)


def test_plot_paper_draws_each_methods_band_over_our_x_range(tmp_path: Path) -> None:
    write_run(tmp_path, "pointmaze", "difo", 0, list(np.linspace(0, 0.8, 100)), demos=60)
    write_run(tmp_path, "pointmaze", "gaifo", 0, list(np.linspace(0, 0.3, 100)), demos=60)
    curves = collect_curves(find_runs(tmp_path))
    figure = learning_curves_figure(curves, paper=True)
    (ax,) = figure.axes
    ours = {line.get_label().split(" ")[0]: line for line in ax.get_lines()}
    for method in ("difo", "gaifo"):
        line = _paper_line(figure, f"paper {method} (Fig. 3, PointMaze, 5 seeds)")
        assert line.get_color() == ours[method].get_color() and line.get_alpha() < 1
        x, y = line.get_data()
        assert x[-1] == 200_000 and x[0] == 0  # our x range, not the paper's 1M
        expected = paper.find("pointmaze", method, 60).curve
        assert expected is not None
        assert y[-1] == pytest.approx(np.interp(200_000, expected.steps, expected.mean))
        assert 0 <= np.max(y) <= 1  # a fraction, as ours, not the paper's percent
    code, said = invoke("plot", str(tmp_path), "--paper", "--out", str(tmp_path / "fig"))
    assert code == 0 and "pointmaze / difo: the paper's curve from Fig. 3, PointMaze" in said, said


def test_a_budget_past_the_papers_last_point_is_not_compared(tmp_path: Path) -> None:
    """CloseDrawer's curves end at 499,712 env steps: 600k is not compared (and not drawn past
    it); 500,224 is the same 500k budget, within 0.5% of the end, and is compared."""
    write_run(tmp_path / "long", "drawer", "difo", 0, [0.5] * 75, every=8192, demos=1)
    write_run(tmp_path / "end", "drawer", "gaifo", 0, [0.3] * 61 + [0.35], every=8064, demos=1)
    out = tmp_path / "report"
    code, said = invoke("report", str(tmp_path), "--out", str(out))
    assert code == 0, said
    rows = report_rows(out)
    past = rows["drawer", "difo"]
    assert (past["reached"], past["verdict"], past["paper_mean"]) == ("614400", "not compared", "")
    assert "614k is past the paper's last point (500k; nothing is extrapolated)" in past["note"]
    end = rows["drawer", "gaifo"]
    assert end["reached"] == "499968" and end["verdict"] in ("inside", "above", "below")
    figure = learning_curves_figure(collect_curves(find_runs(tmp_path / "long")), paper=True)
    x, _ = _paper_line(figure, "paper difo (Fig. 3, CloseDrawer, 5 seeds)").get_data()
    assert x[-1] == 499_712  # the paper's last point, not our 614k


def test_runs_of_one_recipe_at_two_budgets_are_compared_each_at_its_own(tmp_path: Path) -> None:
    write_run(tmp_path, "pointmaze", "difo", 0, [0.1] * 50, demos=60)  # 100k
    for seed in (1, 2):
        write_run(tmp_path, "pointmaze", "difo", seed, [0.1] * 100, demos=60)  # 200k
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    rows = report_rows(out)
    assert {k[1]: (r["seeds"], r["reached"]) for k, r in rows.items()} == {
        "difo @ 100k": ("1", "100000"), "difo @ 200k": ("2", "200000")}
    at_100k, at_200k = (float(rows["pointmaze", f"difo @ {b}"]["paper_mean"]) for b in ("100k", "200k"))
    assert at_100k < at_200k  # each against the paper at its own budget (32% and 78%)


def test_damaged_failed_and_rerun_runs_are_listed_and_left_out(tmp_path: Path) -> None:
    run = write_run(tmp_path, "pointmaze", "difo", 0, [0.2] * 10, demos=60)
    damaged = write_run(tmp_path, "pointmaze", "difo", 1, [0.9] * 10, demos=60)
    (damaged / "metrics.jsonl").write_text('{"env_steps": 2000}\nnot json\n')
    write_run(tmp_path, "pointmaze", "difo", 2, [0.9] * 10, demos=60, status="failed")
    evil = write_run(tmp_path, "pointmaze", "difo", 3, [0.9] * 10, demos=60)
    recipe = (evil / "recipe.yaml").read_text()
    (evil / "recipe.yaml").write_text(recipe.replace("task: pointmaze", "task: ../x"))
    earlier = write_run(tmp_path, "pointmaze", "difo", 0, [0.9] * 10, demos=60)  # seed 0 again, earlier
    meta = json.loads((earlier / "meta.json").read_text())
    (earlier / "meta.json").write_text(json.dumps({**meta, "started": "2025-12-31T00:00:00+0000"}))
    out = tmp_path / "report"
    code, said = invoke("report", str(tmp_path), "--out", str(out))
    assert code == 0, said
    (row,) = report_rows(out).values()
    assert (row["seeds"], float(row["ours_mean"])) == ("1", pytest.approx(0.2))
    page = (out / "pointmaze.md").read_text()
    assert f"damaged: {damaged / 'metrics.jsonl'}: damaged or not a difo file" in page
    assert "| failed: left out, failed |" in page
    assert f"| finished: left out, seed 0 ran again: {run.name} counts |" in page
    index = (out / "index.md").read_text()  # a task that is not a name writes no page of its own
    assert "## Runs that could not be read" in index and "task '../x' is not a task name" in index
    assert sorted(p.name for p in out.iterdir()) == ["index.md", "pointmaze.md", "pointmaze.png",
                                                     "report.csv"]
    assert not (tmp_path / "x.md").exists()


def _stop_at(run: Path, rows: int, status: str) -> None:
    """The run as it was after ``rows`` of its rows, ``status`` (stopped, or still running)."""
    lines = (run / "metrics.jsonl").read_text().splitlines(keepends=True)
    (run / "metrics.jsonl").write_text("".join(lines[:rows]))
    last = json.loads(lines[rows - 1])
    (run / "eval.csv").write_text(f"{EVAL_HEADER}{last['env_steps']},1.0,0.0,0.5,100.0,1.0\n")
    meta = json.loads((run / "meta.json").read_text())
    (run / "meta.json").write_text(json.dumps({**meta, "status": status, "finished": None}))


@pytest.mark.parametrize(("random", "seeds", "expected"), [
    (None, 3, "random level not measured"),
    (0.0, 3, ""),  # PointMaze at 200k: the paper's band (75-80%) is well clear of 0
    (0.76, 3, "band holds random; before the paper's take-off"),  # a random level inside that band
    (0.0, 2, "n < 3 seeds"),
])
def test_a_verdict_says_when_it_cannot_tell(tmp_path: Path, random: float | None, seeds: int,
                                           expected: str) -> None:
    for seed in range(seeds):
        write_run(tmp_path, "pointmaze", "difo", seed, [0.77 + 0.01 * seed] * 100, demos=60)
    if random is not None:
        (tmp_path / "levels.yaml").write_text(f"random: {random}\n")
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    (row,) = report_rows(out).values()
    assert row["verdict"] == "inside" and row["qualifiers"] == expected
    values = [0.77 + 0.01 * s for s in range(seeds)]
    assert float(row["ours_std"]) == pytest.approx(np.std(values, ddof=1))  # the sample std
    low, high = float(row["ours_low"]), float(row["ours_high"])
    assert min(values) <= low < float(row["ours_mean"]) < high <= max(values)


def test_before_the_papers_take_off_is_said_for_every_method(tmp_path: Path) -> None:
    """At 300k the paper's AntMaze DIFO is still at the random level: GAIfO's verdict there
    says so too, and its own band holding random is said apart from it."""
    for seed in range(3):
        write_run(tmp_path, "antmaze", "gaifo", seed, [0.0] * 150, every=2000, demos=200)
    (tmp_path / "levels.yaml").write_text("random: 0.0\n")
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    (row,) = report_rows(out).values()
    assert "before the paper's take-off" in row["qualifiers"].split("; ")


def test_stopped_and_running_runs_count_at_the_steps_they_reached(tmp_path: Path) -> None:
    """Partial evidence counts: a row of a stopped (or running) run is compared at its reach and
    says so; inverted (left out, as before), the rows vanish."""
    alone = write_run(tmp_path / "a", "pointmaze", "difo", 0, [0.3] * 100, demos=60)  # 200k budget
    _stop_at(alone, 64, "stopped")
    write_run(tmp_path / "b", "pointmaze", "gaifo", 0, [0.2] * 100, demos=60)
    _stop_at(write_run(tmp_path / "b", "pointmaze", "gaifo", 1, [0.4] * 100, demos=60), 50, "running")
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out))[0] == 0
    rows = report_rows(out)
    stopped = rows["pointmaze", "difo (stopped at 128k of 200k)"]
    assert (stopped["seeds"], stopped["reached"], stopped["verdict"]) == ("1", "128000", "below")
    assert float(stopped["paper_mean"]) > 0.3  # the paper at 128k, not at the 200k budget
    both = rows["pointmaze", "gaifo (s1 running at 100k of 200k)"]
    assert (both["seeds"], both["reached"], float(both["ours_mean"])) == ("2", "100000", pytest.approx(0.3))
    page = (out / "pointmaze.md").read_text()
    assert "| stopped |" in page and "| running |" in page and "left out" not in page


def test_an_extended_run_is_compared_at_the_budget_it_had_before_too(tmp_path: Path) -> None:
    run = write_run(tmp_path, "pointmaze", "difo", 0, [0.1] * 50 + [0.9] * 50, demos=60)  # 100k, then 200k
    meta = json.loads((run / "meta.json").read_text())
    (run / "meta.json").write_text(json.dumps({**meta, "extended": [{"from": 100_000, "to": 200_000}]}))
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    rows = report_rows(out)
    assert {k[1]: (r["reached"], float(r["ours_mean"])) for k, r in rows.items()} == {
        "difo @ 100k, before its extension": ("100000", pytest.approx(0.1)),
        "difo": ("200000", pytest.approx(0.9))}


def test_half_written_last_lines_are_skipped(tmp_path: Path) -> None:
    """Issue 32: a run still writing (or killed mid-write) has a last line without its newline;
    `difo runs`, `plot` and `report` read the whole lines and go on."""
    run = write_run(tmp_path / "runs", "pointmaze", "difo", 0, [0.2, 0.4, 0.6], demos=60)
    with open(run / "metrics.jsonl", "a") as f:
        f.write('{"env_steps": 8000, "train/succ')
    with open(run / "eval.csv", "a") as f:
        f.write("8000,1.0,0.0,0.")
    files = RunFiles(run)
    assert [r["env_steps"] for r in files.metrics()] == [2000, 4000, 6000]
    assert [r["env_steps"] for r in files.evals()] == [6000]
    code, said = invoke("runs", str(tmp_path / "runs"))
    assert code == 0 and "damaged" not in said and "6,000/6,000" in said, said
    code, said = invoke("plot", str(tmp_path / "runs"), "--out", str(tmp_path / "fig"))
    assert code == 0, said
    code, said = invoke("report", str(tmp_path / "runs"), "--out", str(tmp_path / "report"))
    assert code == 0 and report_rows(tmp_path / "report")["pointmaze", "difo"]["reached"] == "6000", said

    (run / "metrics.jsonl").write_text('{"env_steps": 2000}\n{"env_steps": 40\n')  # a whole bad line
    code, said = invoke("report", str(tmp_path / "runs"), "--out", str(tmp_path / "report"))
    assert code == 0 and "damaged" in (tmp_path / "report" / "pointmaze.md").read_text(), said


@pytest.mark.parametrize("what", ["folder", "file"])
def test_an_out_that_is_not_a_report_is_refused_and_left_alone(tmp_path: Path, what: str) -> None:
    write_run(tmp_path / "runs", "pointmaze", "difo", 0, [0.2], demos=60)
    out = tmp_path / "docs"
    if what == "folder":
        out.mkdir()
        (out / "notes.md").write_text("mine")
    else:
        out.write_text("mine")
    code, said = invoke("report", str(tmp_path / "runs"), "--out", str(out))
    assert code == 2 and said.startswith(f"error: --out {out}") and "Traceback" not in said, said
    assert (out / "notes.md" if what == "folder" else out).read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["docs", "runs"]


def test_report_and_plot_run_without_torch_or_training_code(tmp_path: Path) -> None:
    """In a fresh process where torch, SB3 and the simulators cannot be imported at all, both
    commands work and no training module of difo is loaded."""
    write_run(tmp_path / "runs", "pointmaze", "difo", 0, [0.2, 0.4], demos=60)
    code = f"""
import sys
for name in ("torch", "stable_baselines3", "gymnasium", "gymnasium_robotics", "mujoco", "metaworld"):
    sys.modules[name] = None  # an import of it fails
from difo_cli.cli import app
for args in (["report", {str(tmp_path / "runs")!r}, "--out", {str(tmp_path / "report")!r}],
             ["plot", {str(tmp_path / "runs")!r}, "--paper", "--out", {str(tmp_path / "fig")!r}]):
    try:
        app(args=args)
    except SystemExit as end:
        assert end.code in (0, None), (args, end.code)
print(sorted(m for m in sys.modules if m.startswith((
    "difo_cli.recipes", "difo_cli.runfiles.rundir", "difo_cli.methods", "difo_cli.engine", "difo_cli.rewards",
    "difo_cli.rl", "difo_cli.envs", "difo_cli.workflows"))))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]", result.stdout
    assert (tmp_path / "report" / "pointmaze.png").is_file() and (tmp_path / "fig.png").is_file()


def test_the_papers_curves_ship_as_package_data_with_difos_names() -> None:
    """Every curve of both figures loads, in difo's task and method names, success as a
    fraction; the data files are package data in pyproject.toml."""
    import tomllib

    curves = paper.curves()
    assert {c.task for c in curves} == {"pointmaze", "antmaze", "fetchpush", "door", "walker", "microwave",
                                        "carracing", "drawer"}
    assert {c.method for c in curves} == {"difo", "difo-uncond", "difo-na", "gaifo", "waifo", "airlfo",
                                          "depo", "iq-learn", "ot", "bco", "bc", "expert"}
    assert {c.demos for c in curves if c.figure == "fig4"} == {200, 100, 50, 25}
    walker = paper.find("walker", "difo", 1).curve
    door = paper.find("door", "difo", 50).curve
    assert walker is not None and door is not None
    assert walker.metric == "return" and walker.mean[-1] == pytest.approx(5740.8387)
    assert door.metric == "success" and door.mean[-1] == pytest.approx(0.961, abs=1e-3)
    assert np.allclose(door.high - door.mean, door.mean - door.low, atol=1e-5)  # ± 1 std
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    shipped = data["difo_cli.analysis"]
    for path in (ROOT / "src" / "difo_cli" / "analysis" / "paper").iterdir():
        assert any(Path("paper", path.name).match(p) for p in shipped), f"{path.name} is not package data"


def test_a_departure_is_listed_only_for_runs_whose_recipe_holds_it(tmp_path: Path) -> None:
    """CarRacing's DIFO recipe departs to disc_lr 1e-3 since issue 29; its issue-15 runs ran at
    the paper's 1e-4, so the page must not list that departure for them, and must once a run
    holds it."""
    results = tmp_path / "results"
    shutil.copytree(RESULTS / "carracing", results / "carracing")
    for run in (results / "carracing").glob("*__difo__*"):  # issue 29's own run at 1e-3 goes
        if yaml.safe_load((run / "recipe.yaml").read_text())["method"]["disc_lr"] != 1e-4:
            shutil.rmtree(run)
    assert invoke("report", str(results), "--out", str(tmp_path / "before"))[0] == 0
    assert "method.disc_lr" not in (tmp_path / "before" / "carracing.md").read_text()
    run = next(p for p in (results / "carracing").iterdir() if "__difo__" in p.name)
    recipe = yaml.safe_load((run / "recipe.yaml").read_text())
    assert recipe["method"]["disc_lr"] == 1e-4
    recipe["method"]["disc_lr"] = 1e-3
    (run / "recipe.yaml").write_text(yaml.safe_dump(recipe))
    assert invoke("report", str(results), "--out", str(tmp_path / "after"))[0] == 0
    assert "| `method.disc_lr` | `0.0001` | `0.001` | difo method.disc_lr=0.001 |" in (
        tmp_path / "after" / "carracing.md").read_text()  # that run only, not the 1e-4 one


def test_small_returns_keep_their_digits(tmp_path: Path) -> None:
    """Sine's returns are hundredths: at 0.1 its two arms would both read -0.0 ± 0.0."""
    assert (number(-0.037, False), number(-44.24, False), number(0.71, True)) == ("-0.037", "-44.2", "71.0%")
    assert number(0.5, False, scale=440.5) == "0.5"  # a std beside a large mean keeps the mean's digits
    shutil.copytree(RESULTS / "sine", tmp_path / "results" / "sine")
    assert invoke("report", str(tmp_path / "results"), "--out", str(tmp_path / "out"))[0] == 0
    page = (tmp_path / "out" / "sine.md").read_text()
    assert "| difo | 2 (s0, s1) | 64k | -0.037 ± 0.001 [" in page
    assert "| difo-authors | 2 (s0, s1) | 64k | -0.060 ± 0.009 [" in page


def test_a_departure_a_recipe_left_is_still_listed_for_its_older_runs(tmp_path: Path) -> None:
    """PointMaze's DIFO recipe took the authors' independent noise after issue 43's A/B: the A/B's
    runs of difo's paired noise still depart (``earlier_recipes``), the authors' arm does not."""
    results = tmp_path / "results" / "pointmaze"
    arms = {"difo": "pointmaze-difo",
            "authors": "pointmaze-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5"}
    for folder in arms.values():
        shutil.copytree(RESULTS / "pointmaze" / folder, results / folder)
    assert invoke("report", str(tmp_path / "results"), "--out", str(tmp_path / "out"))[0] == 0
    page = (tmp_path / "out" / "pointmaze.md").read_text().splitlines()
    rows = {cells[0]: cells[3] for cells in (line.split(" | ") for line in page)
            if cells[0].startswith("| `method.")}
    assert rows["| `method.paired_noise`"] == "difo"  # not the authors' arm, "difo [a]"
    assert rows["| `method.state_normalizer`"] == "difo"


def test_a_key_an_older_run_did_not_record_counts_at_the_value_it_keeps(tmp_path: Path) -> None:
    """A run from before ``method.condition_crop_mode`` existed ran the translation crop: it shares
    a row with a run that records ``translate`` and not with one that sets ``resized``."""
    def with_crop(run: Path, mode: str) -> None:
        recipe = yaml.safe_load((run / "recipe.yaml").read_text())
        recipe["method"]["condition_crop_mode"] = mode
        (run / "recipe.yaml").write_text(yaml.safe_dump(recipe))

    write_run(tmp_path, "drawer", "difo", 0, [0.1] * 10)  # records no crop mode
    with_crop(write_run(tmp_path, "drawer", "difo", 1, [0.3] * 10), "translate")
    with_crop(write_run(tmp_path, "drawer", "difo", 0, [0.5] * 10), "resized")
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    rows = {r["recipe_keys"]: (r["seeds"], float(r["ours_mean"])) for r in report_rows(out).values()}
    assert rows == {"difo method.condition_crop_mode=translate": ("2", pytest.approx(0.2)),
                    "difo method.condition_crop_mode=resized": ("1", pytest.approx(0.5))}


def test_a_long_row_label_is_a_letter_with_its_keys_beside_the_figure(tmp_path: Path) -> None:
    """Rows of one task that differ in several keys are named ``difo [a]``, ``[b]`` in the tables
    and the legend; the page's key table and the CSV keep what each set."""
    for rate, lr in ((0.2, 1e-3), (0.4, 1e-4)):
        run = write_run(tmp_path, "drawer", "difo", 0, [rate] * 10, every=20000)
        recipe = yaml.safe_load((run / "recipe.yaml").read_text())
        recipe["method"].update(condition_crop_mode="resized", disc_lr=lr, paired_noise=lr > 5e-4)
        (run / "recipe.yaml").write_text(yaml.safe_dump(recipe))
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    rows = report_rows(out)
    assert sorted(curve for _, curve in rows) == ["difo [a]", "difo [b]"]
    keys = {r["curve"]: r["recipe_keys"] for r in rows.values()}
    assert keys["difo [a]"] == "difo method.disc_lr=0.001 method.paired_noise=true"
    page = (out / "drawer.md").read_text()
    assert "| difo [b] | difo method.disc_lr=0.0001 method.paired_noise=false |" in page
    assert "| difo [a] | 1 (s0) |" in page and "difo [a] **" in (out / "index.md").read_text()


def test_a_run_is_grouped_at_the_precision_it_ran_in(tmp_path: Path) -> None:
    """A recipe's ``precision: auto`` runs bf16 on some machines: meta.json's resolved precision
    splits the rows, not the recipe's word."""
    for seed, precision in ((0, "fp32"), (1, "fp32"), (2, "bf16")):
        run = write_run(tmp_path, "pointmaze", "difo", seed, [0.5] * 100, demos=60)
        meta = json.loads((run / "meta.json").read_text())
        (run / "meta.json").write_text(json.dumps({**meta, "precision": precision}))
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    assert {curve: r["seeds"] for (_, curve), r in report_rows(out).items()} == {
        "difo precision=fp32": "2", "difo precision=bf16": "1"}


def test_the_keys_older_runs_lack_are_listed_at_the_schemas_defaults() -> None:
    """Every key today's schema resolves that a committed run's recipe does not record is in
    ``ADDED_KEYS``, at the value the schema fills in (the value the report counts it at)."""
    from difo_cli.analysis.comparison import ADDED_KEYS
    from difo_cli.analysis.recipe_keys import flat_keys
    from difo_cli.recipes import Recipe

    lacking: dict[str, set[str]] = {}
    for path in RESULTS.rglob("recipe.yaml"):
        recorded = yaml.safe_load(path.read_text())
        resolved = flat_keys(Recipe.model_validate(recorded).model_dump(mode="json"))
        for key in resolved.keys() - flat_keys(recorded).keys():
            lacking.setdefault(key, set()).add(resolved[key])
    assert lacking, "no committed run predates a key: nothing here is checked"
    assert {k: {json.dumps(v, sort_keys=True)} for k, v in ADDED_KEYS.items() if k in lacking} == lacking


def test_the_aggregate_statistics_are_rliables() -> None:
    """IQM and the probability of improvement as rliable 1.2.0 computes them (its
    metrics.aggregate_iqm and metrics.probability_of_improvement on these scores, run with pandas
    2.3.3, under which it imports); swapped arguments give the complement."""
    from difo_cli.analysis import stats

    rng = np.random.default_rng(1)
    a, b = rng.uniform(0, 1, (5, 3)), rng.uniform(0, 1, (5, 3))  # runs × tasks, rliable's layout
    x, y = [a[:, j] for j in range(3)], [b[:, j] for j in range(3)]
    assert stats.iqm(x) == pytest.approx(0.5128432435052356, abs=1e-12)
    assert stats.probability_of_improvement(x, y) == pytest.approx(0.5333333333333333, abs=1e-12)
    assert stats.probability_of_improvement(y, x) == pytest.approx(1 - 0.5333333333333333, abs=1e-12)
    low, high = stats.iqm_interval(x)
    assert low < stats.iqm(x) < high
    assert stats.seed_std([1.0, 3.0]) == pytest.approx(np.sqrt(2)) and stats.mean_interval([1.0]) is None


def test_the_index_puts_difo_against_each_baseline_at_the_same_budget(tmp_path: Path) -> None:
    """DIFO minus GAIfO on one task at 200k, ours (+50 points: a flipped difference fails) and
    the paper's, and across tasks the IQM and the probability of improvement; a baseline run at
    another budget makes no pair."""
    for seed in range(3):
        write_run(tmp_path / "a", "pointmaze", "difo", seed, [0.8 + 0.01 * seed] * 100, demos=60)
        write_run(tmp_path / "a", "pointmaze", "gaifo", seed, [0.3 + 0.01 * seed] * 100, demos=60)
        write_run(tmp_path / "a", "pointmaze", "waifo", seed, [0.3] * 50, demos=60)  # 100k: no pair
    (tmp_path / "a" / "levels.yaml").write_text("random: 0.0\n")
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path / "a"), "--out", str(out))[0] == 0
    index = (out / "index.md").read_text()
    (line,) = [ln for ln in index.splitlines() if ln.startswith("| pointmaze | 200k | difo |")]
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[3:5] == ["gaifo", "3 / 3"] and cells[5].startswith("50.0% [")
    assert float(cells[6].rstrip("%")) > 0  # the paper's DIFO is above its GAIfO at 200k too
    assert "| gaifo | pointmaze @ 200k | 0.81 [" in index and "| 1.00 [1.00, 1.00] |" in index
    assert "waifo" not in index.split("## DIFO against the baselines")[1].split("**DIFO against")[0]
    assert (out / "aggregate.png").is_file()


def test_plot_splits_runs_by_recipe_content_and_says_what_it_leaves_out(tmp_path: Path) -> None:
    """Two variants of one recipe name are two curves, as in the report (not one curve of two
    of the runs); a failed run left out is said; a run given twice counts once, and is said,
    and so does a report's."""
    for seed in (0, 1):
        for rate, lr in ((0.2, 1e-4), (0.4, 1e-3)):
            run = write_run(tmp_path, "drawer", "difo", seed, [rate] * 10, every=20000)
            recipe = yaml.safe_load((run / "recipe.yaml").read_text())
            recipe["method"]["disc_lr"] = lr
            (run / "recipe.yaml").write_text(yaml.safe_dump(recipe))
    failed = write_run(tmp_path, "drawer", "difo", 2, [0.9] * 10, every=20000, status="failed")
    (tmp_path / "elsewhere").mkdir()
    result = CliRunner().invoke(app, ["plot", str(tmp_path), str(failed), "--out",
                                      str(tmp_path / "p" / "c")], env={"COLUMNS": "250"})
    said = " ".join(result.output.split())
    assert result.exit_code == 0, said
    rows = list(csv.DictReader((tmp_path / "p" / "c.csv").open()))
    assert sorted((r["curve"], r["seeds"]) for r in rows) == [
        ("difo method.disc_lr=0.0001", "2"), ("difo method.disc_lr=0.001", "2")]
    assert f"left out: {failed} (failed: failed)" in said
    assert f"note: {failed} is given twice; it counts once" in said
    out = tmp_path / "report"
    code, reported = invoke("report", str(tmp_path), str(failed), "--out", str(out))
    assert code == 0 and f"note: {failed} is given twice; it counts once" in reported
    assert "## Notes on the inputs" in (out / "index.md").read_text()


def test_a_run_without_metrics_and_a_report_that_compares_nothing_say_so(tmp_path: Path) -> None:
    run = write_run(tmp_path, "pointmaze", "difo", 0, [0.5] * 100, demos=60)
    (run / "metrics.jsonl").unlink()
    out = tmp_path / "report"
    code, said = invoke("report", str(tmp_path), "--out", str(out))
    assert code == 0 and "note: no row is compared with the paper (0 rows; 1 runs left out" in said
    assert "left out, no metrics.jsonl" in (out / "pointmaze.md").read_text()


@pytest.mark.parametrize(("task", "changes", "source"), [
    ("pointmaze", {"bce_weight": 0.001}, "Fig. 7, PointMaze, 1:0.001"),
    ("pointmaze", {"bce_weight": 0.1}, "Fig. 3, PointMaze"),  # the default: Fig. 3's runs
    ("pointmaze", {"n_reward_samples": 5}, "Fig. 8, PointMaze, n=5"),
    ("pointmaze", {"mse_on_agent": True}, "Fig. 9, PointMaze, L_MSE w/ agent data"),
    ("antmaze-noisy", {}, "Fig. 10, AntMaze, Stochastic"),
])
def test_an_ablation_run_is_compared_with_its_curve(tmp_path: Path, task: str, changes: dict[str, Any],
                                                    source: str) -> None:
    run = write_run(tmp_path, task, "difo", 0, [0.5] * 100, demos=100 if "antmaze" in task else 60)
    recipe = yaml.safe_load((run / "recipe.yaml").read_text())
    recipe["method"].update({"mse_weight": 1.0, "bce_weight": 0.1, "n_reward_samples": 1,
                             "mse_on_agent": False, **changes})
    (run / "recipe.yaml").write_text(yaml.safe_dump(recipe))
    out = tmp_path / "report"
    assert invoke("report", str(tmp_path), "--out", str(out))[0] == 0
    (row,) = report_rows(out).values()
    assert row["paper"] == source and row["verdict"] in ("inside", "above", "below")


def test_the_ablation_curves_ship_with_their_variants_mapped_to_recipe_keys() -> None:
    from difo_cli.analysis import paper

    found = {(c.figure, c.task, c.variant) for c in paper.ablation_curves()}
    assert len(found) == 38  # 49 curves read, less the 11 Expert lines
    figures = paper.spec()["ablations"]["figures"]
    for figure, _, variant in found:
        assert variant in figures[figure]["variants"], (figure, variant)
    assert ("loss_ratio", "walker", "lambda_MSE:lambda_BCE=1:0.001") in found
    assert ("stochastic", "antmaze-noisy", "Stochastic") in found
