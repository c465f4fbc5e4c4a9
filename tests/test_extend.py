"""A finished run extended to a larger budget (issue 43): ``difo train --resume RUN --set
budget.env_steps=N`` continues it in place from the resume point written at its end, and is
refused, writing nothing, where the recipe depends on its budget; a sweep point at a larger
budget extends the runs of the same point at a smaller one."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from conftest import ROOT, SMOKE
from test_bad_inputs import assert_refused
from test_faults import FIXED, comparable
from typer.testing import CliRunner

from difo_cli import recipes
from difo_cli.cli import app
from difo_cli.errors import RecipeError
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows import training
from difo_cli.workflows.spec import resolve

DATASETS = ROOT / "datasets"
SINE = SMOKE / "sine-difo.yaml"


def finished(tmp_path: Path, *overrides: str) -> RunDir:
    recipe = recipes.load(SINE, [*FIXED, "checkpoint.at_fractions=[]", *overrides])
    run, _ = training.train(resolve(recipe, DATASETS), 0, tmp_path / "runs", "pytest")
    return run


def extend(run: RunDir, *args: str) -> str:
    done = CliRunner().invoke(app, ["train", "--resume", str(run.path), "--datasets", str(DATASETS), *args],
                              env={"COLUMNS": "250"})
    assert done.exit_code == 0, done.output
    return " ".join(done.output.split())


def test_a_finished_run_extended_goes_on_from_its_end(tmp_path: Path) -> None:
    run = finished(tmp_path)  # 256 env steps; resume points every 100k: none but the last one
    rows, evals = comparable(run.metrics()), (run.path / "eval.csv").read_text().splitlines()
    assert json.loads((run.checkpoint_dir("resume") / "state.json").read_text())["step"] == 256
    out = extend(run, "--set", "budget.env_steps=512")
    assert "trained again" not in out
    assert run.status() == "finished" and run.recipe().budget.env_steps == 512
    steps = [r["env_steps"] for r in run.metrics()]
    assert steps == list(range(64, 513, 64))
    assert comparable(run.metrics())[:len(rows)] == rows  # what it had is kept as it was
    assert [e["env_steps"] for e in run.evals()] == [128, 256, 384, 512]
    assert (run.path / "eval.csv").read_text().splitlines()[:3] == evals
    (entry,) = run.meta()["extended"]
    assert (entry["from"], entry["to"], entry["resume_point"]) == (256, 512, 256)
    assert json.loads((run.checkpoint_dir("resume") / "state.json").read_text())["step"] == 512


def test_a_run_whose_last_resume_point_is_before_its_end_trains_the_rest_again(tmp_path: Path) -> None:
    """A run finished before runs wrote a resume point at their end (its newest is 128 here):
    extended from that one, the rows after it are replaced, and the output says so."""
    run = finished(tmp_path, "checkpoint.every=128")
    shutil.rmtree(run.checkpoint_dir("resume"))
    run.checkpoint_dir("resume-previous").rename(run.checkpoint_dir("resume"))
    out = extend(run, "--set", "budget.env_steps=384")
    assert "the resume point is at 128 env steps of the 256 the run reached: the rows after it are " \
           "trained again" in out
    assert [r["env_steps"] for r in run.metrics()] == list(range(64, 385, 64))
    assert run.meta()["extended"][0]["resume_point"] == 128


@pytest.mark.parametrize(("overrides", "args", "culprit"), [
    ((), ("--set", "budget.env_steps=256"), "budget.env_steps=256 is not past the 256 the run reached"),
    ((), ("--set", "budget.batches=512"), "it counts env steps, not batches"),
    ((), ("--set", "method.bce_weight=1"), "with --resume only one --set budget.env_steps=N"),
    ((), (), "has finished; --resume continues a stopped or failed run, or extends a finished one with "
             "--set budget.env_steps=N"),
    (("checkpoint.at_fractions=[0.5]",), ("--set", "budget.env_steps=512"), "key 'checkpoint.at_fractions'"),
])
def test_an_extension_that_cannot_be_made_is_refused_and_writes_nothing(
        tmp_path: Path, overrides: tuple[str, ...], args: tuple[str, ...], culprit: str) -> None:
    run = finished(tmp_path, *overrides)
    assert_refused(["train", "--resume", str(run.path), "--datasets", str(DATASETS), *args], culprit,
                   (tmp_path,))


def test_a_buffer_sized_to_the_budget_refuses_an_extension() -> None:
    """BCO's agent buffer holds min(buffer_size, budget) rows, fixed when the run starts."""
    capped = recipes.load(SMOKE / "sine-bco.yaml", ["checkpoint.at_fractions=[]", "method.buffer_size=10000"])
    with pytest.raises(RecipeError, match=r"key method\.buffer_size"):
        recipes.with_budget(capped, 2 * capped.budget.total, "run/recipe.yaml")
    roomy = recipes.load(SMOKE / "sine-bco.yaml", ["checkpoint.at_fractions=[]", "method.buffer_size=64"])
    total = 2 * roomy.budget.total
    assert recipes.with_budget(roomy, total, "run/recipe.yaml").budget.total == total


def spec_at(tmp_path: Path, *budgets: int) -> Path:
    """A spec of the Sine smoke recipe at growing budgets: one name, one run per seed."""
    entries = "".join(f"  - {{recipe: {SINE}, set: {{budget.env_steps: {b}}}}}\n" for b in budgets)
    path = tmp_path / "spec.yaml"
    path.write_text(f"format_version: 1\nname: growing\nrecipes:\n{entries}seeds: [0, 1]\n")
    return path


def test_a_sweep_point_at_a_larger_budget_extends_the_runs_of_the_point_before(tmp_path: Path) -> None:
    """Planned from nothing, the larger point extends the run the smaller one trains, once it
    has finished (a second job waits for the first); run again, everything is skipped; a point
    added later at a larger budget extends the finished runs."""
    import subprocess

    from test_launch import difo

    from difo_cli.launching.sweeps import load_spec, plan

    runs = tmp_path / "runs"
    spec = spec_at(tmp_path, 256, 384)
    extra = (*FIXED, "checkpoint.at_fractions=[]")
    planned = plan(load_spec(spec), spec, runs, extra)
    assert [(p.action, p.seed, p.after) for p in planned] == [
        ("train", 0, None), ("train", 1, None), ("extend", 0, 0), ("extend", 1, 1)]
    cmd = [*difo("sweep", str(spec), "--jobs", "2", "--runs", str(runs), "--datasets", str(DATASETS)),
           *[a for o in extra for a in ("--set", o)]]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**__import__("os").environ, "COLUMNS": "250"})
    assert done.returncode == 0, done.stdout + done.stderr
    assert "4 runs: 4 to run (0 resumed, 2 extended)" in done.stdout
    found = RunDir.find(runs)
    assert len(found) == 2 and {r.seed() for r in found} == {0, 1}  # one run per seed, in place
    for run in found:
        assert run.status() == "finished" and run.recipe().budget.env_steps == 384
        assert [r["env_steps"] for r in run.metrics()] == list(range(64, 385, 64))
        assert [(e["from"], e["to"]) for e in run.meta()["extended"]] == [(256, 384)]
    again = plan(load_spec(spec), spec, runs, extra)
    assert [p.action for p in again] == ["skip"] * 4
    later = spec_at(tmp_path, 256, 384, 512)
    assert [(p.action, p.run) for p in plan(load_spec(later), later, runs, extra)][-2:] == [
        ("extend", r.path) for r in sorted(found, key=lambda r: r.seed())]


def test_a_point_of_the_same_name_must_grow_its_budget(tmp_path: Path) -> None:
    from difo_cli.launching.sweeps import grid_points, load_spec

    spec = spec_at(tmp_path, 384, 256)
    with pytest.raises(RecipeError, match="not past the 384 before it"):
        grid_points(load_spec(spec), spec)


def test_sweep_status_says_where_each_run_stands_and_what_the_next_sweep_does(tmp_path: Path) -> None:
    from difo_cli.launching.sweeps import load_spec, plan, status

    runs = tmp_path / "runs"
    extra = [*FIXED, "checkpoint.at_fractions=[]"]
    recipe = recipes.load(SINE, [*extra, "budget.env_steps=256"])
    done, _ = training.train(resolve(recipe, DATASETS), 0, runs, "pytest")
    stopped, _ = training.train(resolve(recipe, DATASETS), 2, runs, "pytest")
    stopped.update_meta(status="stopped")
    path = tmp_path / "spec.yaml"
    path.write_text(f"format_version: 1\nname: growing\nrecipes:\n"
                    f"  - {{recipe: {SINE}, set: {{budget.env_steps: 256}}}}\n"
                    f"  - {{recipe: {SINE}, set: {{budget.env_steps: 384}}}}\nseeds: [0, 1, 2]\n")
    before = sorted(p.stat().st_mtime_ns for p in runs.rglob("*") if p.is_file())
    rows = status(plan(load_spec(path), path, runs, tuple(extra), running_ok=True), runs)
    rate = done.recent_rate()
    assert rate is not None and rate > 0
    assert [(r.point.seed, r.point.recipe.budget.total, r.state, r.progress, r.point.action, r.remaining)
            for r in rows] == [
        (0, 256, "finished", 256, "skip", 0), (1, 256, "pending", 0, "train", 256),
        (2, 256, "stopped", 256, "resume", 0), (0, 384, "finished", 256, "extend", 128),
        (1, 384, "pending", 256, "extend", 128), (2, 384, "pending", 256, "extend", 128)]
    assert rows[0].rate == rate and rows[3].eta_s == pytest.approx(128 / rate)
    assert rows[1].eta_s == pytest.approx(256 / rate)  # a run not started yet: at its sibling seed 0's rate
    assert (rows[4].point.after, rows[5].point.after) == (1, 2)  # once lines 2 and 3 have run
    shown = CliRunner().invoke(app, ["sweep", str(path), "--status", "--runs", str(runs),
                                     *[a for o in extra for a in ("--set", o)]])
    assert shown.exit_code == 0, shown.output
    assert "2 finished, 1 stopped, 3 pending of 6 points; 640 steps to go in 4 of them" in " ".join(
        shown.output.split())
    assert sorted(p.stat().st_mtime_ns for p in runs.rglob("*") if p.is_file()) == before  # reads only


def test_sweep_status_times_a_run_nothing_here_has_timed_by_a_committed_run(tmp_path: Path) -> None:
    from difo_cli.launching.sweeps import load_spec, plan, status

    runs, committed = tmp_path / "runs", tmp_path / "committed"
    extra = [*FIXED, "checkpoint.at_fractions=[]"]
    other, _ = training.train(resolve(recipes.load(SINE, [*extra, "budget.env_steps=256"]), DATASETS), 0,
                              committed, "pytest")
    rate = other.recent_rate()
    assert rate is not None and rate > 0
    path = spec_at(tmp_path, 512)
    points = plan(load_spec(path), path, runs, tuple(extra))
    rows = status(points, runs, committed)
    assert [(r.point.seed, r.state, r.remaining, r.timed_elsewhere) for r in rows] == [
        (0, "pending", 512, True), (1, "pending", 512, True)]
    assert [r.eta_s for r in rows] == pytest.approx([512 / rate] * 2)
    assert [(r.eta_s, r.timed_elsewhere) for r in status(points, runs)] == [(None, False)] * 2


def test_a_dry_run_plans_around_a_run_another_sweep_is_training(tmp_path: Path) -> None:
    import os
    import socket

    runs = tmp_path / "runs"
    extra = [*FIXED, "checkpoint.at_fractions=[]"]
    run, _ = training.train(resolve(recipes.load(SINE, [*extra, "budget.env_steps=256"]), DATASETS), 0, runs,
                            "pytest")
    run.update_meta(status="running", host=socket.gethostname(), pid=os.getpid())  # as if a sweep ran it
    spec = spec_at(tmp_path, 256, 384)
    shown = CliRunner().invoke(app, ["sweep", str(spec), "--dry-run", "--runs", str(runs),
                                     *[a for o in extra for a in ("--set", o)]])
    assert shown.exit_code == 0, shown.output
    said = " ".join(shown.output.split())
    assert "4 runs: 3 to run (0 resumed, 2 extended), 1 being trained by another sweep, 0 finished" in said


def committed_sine(tmp_path: Path) -> tuple[Path, list[str]]:
    """docs/results-style copies of record of two Sine runs at 256 env steps: seed 0 finished,
    seed 1 stopped there on its way to 512 (as if its machine went down)."""
    from difo_cli.runfiles.rundir import copy_results

    trained, committed = tmp_path / "trained", tmp_path / "committed"
    extra = [*FIXED, "checkpoint.at_fractions=[]"]
    for seed, budget in ((0, 256), (1, 512)):
        run, _ = training.train(resolve(recipes.load(SINE, [*extra, "budget.env_steps=256"]), DATASETS),
                                seed, trained, "pytest")
        if budget != 256:
            text = (run.path / "recipe.yaml").read_text()
            (run.path / "recipe.yaml").write_text(text.replace("env_steps: 256", f"env_steps: {budget}"))
            run.update_meta(status="stopped")
        copy_results(run, committed)
    return committed, extra


def test_a_sweep_on_a_replaced_machine_restores_the_finished_runs_from_their_copies(tmp_path: Path) -> None:
    """``--restore-from docs/results``: a finished copy of record is put back and skipped (also
    where a later point takes it further: that point trains it again, see below); one that
    stopped short has no resume point in its copy and is trained again, and the output says why."""
    import subprocess

    from test_launch import difo

    from difo_cli.launching.sweeps import committed_runs, grid_points, load_spec

    committed, extra = committed_sine(tmp_path)
    later = spec_at(tmp_path, 256, 384)
    found = committed_runs(grid_points(load_spec(later), later, tuple(extra)), tmp_path / "runs", committed)
    assert [(c.seed, c.why is None) for c in found] == [(0, True), (1, False)]
    assert "stopped at 256 of 512" in str(found[1].why)

    runs, spec = tmp_path / "runs", spec_at(tmp_path, 256)
    cmd = [*difo("sweep", str(spec), "--jobs", "1", "--runs", str(runs), "--datasets", str(DATASETS),
                 "--restore-from", str(committed)), *[a for o in extra for a in ("--set", o)]]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**__import__("os").environ, "COLUMNS": "250"})
    assert done.returncode == 0, done.stdout + done.stderr
    said = " ".join(done.stdout.split())
    assert "trained again: stopped at 256 of 512" in said
    assert "2 runs: 1 to run (0 resumed), 1 finished already" in said
    found_runs = RunDir.find(runs)
    by_seed = {r.seed(): r for r in found_runs}
    assert len(found_runs) == 2  # the stopped copy stays out: one run per seed
    (copy,) = (p.parent for p in (committed / "sine").glob("*/*s0*/meta.json"))
    assert by_seed[0].path.name == copy.name and not (by_seed[0].path / "checkpoints").exists()
    assert by_seed[0].metrics() == RunDir(copy).metrics()  # the copy of record, as it was
    assert by_seed[1].status() == "finished" and (by_seed[1].path / "checkpoints").is_dir()  # trained here


def test_a_finished_run_with_no_resume_point_is_trained_again_where_a_later_point_extends_it(
        tmp_path: Path) -> None:
    """A copy of record put back (no checkpoints) that a later point would extend: it stays, as
    the run of the points it reached, and the later point trains the seed again from the start
    to its budget, in a run of its own; stopped on the way, that newer run is the one resumed."""
    import subprocess

    from test_launch import difo

    from difo_cli.launching.sweeps import load_spec, plan

    committed, extra = committed_sine(tmp_path)
    runs = tmp_path / "runs"
    shutil.copytree(committed / "sine", runs)
    spec = spec_at(tmp_path, 256, 384)
    sets_ = [a for o in extra for a in ("--set", o)]
    (copy,) = (p.parent for p in runs.glob("*/*s0*/meta.json"))
    planned = plan(load_spec(spec), spec, runs, tuple(extra))
    assert [(p.action, p.seed, p.again, p.after) for p in planned] == [
        ("skip", 0, None, None), ("train", 1, None, None), ("train", 0, copy, None), ("extend", 1, None, 1)]
    shown = CliRunner().invoke(app, ["sweep", str(spec), "--status", "--runs", str(runs), *sets_],
                               env={"COLUMNS": "120"})
    assert shown.exit_code == 0, shown.output
    said = " ".join(shown.output.split())
    cell = "".join(c for c in shown.output if not c.isspace() and c != "│")  # a wrapped cell, joined
    assert "".join(f"train again from the start to 384: the finished run ({copy.name}) has no resume "
                   "point to extend it from".split()) in cell
    assert "1 finished, 1 stopped, 2 pending of 4 points" in said  # seed 1: its copy, stopped short

    done = subprocess.run([*difo("sweep", str(spec), "--jobs", "2", "--runs", str(runs), "--datasets",
                                 str(DATASETS)), *sets_],
                          cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**__import__("os").environ, "COLUMNS": "250"})
    assert done.returncode == 0, done.stdout + done.stderr
    assert "4 runs: 3 to run (0 resumed, 1 extended), 1 finished already" in done.stdout
    old, new = sorted(p.parent for p in runs.glob("*/*s0*/meta.json"))
    assert old == copy and RunDir(old).metrics() == RunDir(committed / "sine" / copy.parent.name
                                                            / copy.name).metrics()  # kept as it was
    assert RunDir(new).status() == "finished" and RunDir(new).recipe().budget.env_steps == 384
    assert [r["env_steps"] for r in RunDir(new).metrics()] == list(range(64, 385, 64))
    assert [p.action for p in plan(load_spec(spec), spec, runs, tuple(extra))] == ["skip"] * 4

    RunDir(new).update_meta(status="stopped")  # as if stopped on its way: the newer run goes on
    assert [(p.action, p.run) for p in plan(load_spec(spec), spec, runs, tuple(extra))][::2] == [
        ("skip", copy), ("resume", new)]
    assert_refused(["sweep", str(spec), "--dry-run", "--restore-from", str(committed), "--runs", str(runs)],
                   "--restore-from writes runs; give it without --status and --dry-run", (tmp_path,))
