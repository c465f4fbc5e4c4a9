"""End to end through the CLI: collect → train → eval, errors, determinism, state-only data."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SMOKE
from typer.testing import CliRunner

from difo_cli.cli import app
from difo_cli.methods.registry import METHODS
from difo_cli.runfiles.rundir import RunDir

runner = CliRunner()


def invoke(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.output


def test_collect_train_eval_end_to_end(tmp_path: Path) -> None:
    data, runs = str(tmp_path / "data"), str(tmp_path / "runs")
    code, out = invoke("collect", "pointmaze", "--episodes", "2", "--datasets", data)
    assert code == 0, out
    assert "kept 2 demos" in out and "expert success" in out
    meta = json.loads((tmp_path / "data/difo/pointmaze/expert-v0/data/metadata.json").read_text())
    difo_meta = json.loads(meta["difo"])
    assert difo_meta["command"].startswith("difo collect pointmaze")
    assert difo_meta["measured_success"] >= 0.9 and difo_meta["n_attempted"] >= 50
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "data").rglob("*")}
    code, out = invoke("collect", "pointmaze", "--episodes", "2", "--datasets", data)  # again
    assert code == 0 and "is there already, checked whole: 2 demos" in " ".join(out.split()), out
    assert "difo collect pointmaze --force" in out and {p: p.stat().st_mtime_ns for p in before} == before

    code, out = invoke("train", str(SMOKE / "pointmaze-difo.yaml"), "--datasets", data, "--runs", runs)
    assert code == 0, out
    (run_path,) = (tmp_path / "runs" / "smoke-pointmaze-difo").iterdir()
    assert run_path.name.startswith("pointmaze__difo__s0__")
    meta = json.loads((run_path / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["seed"] == 0
    assert isinstance(meta["torch_threads"], int) and meta["torch_threads"] >= 1  # as it resolved them
    assert {"torch", "cpu", "cpu_vendor"} <= set(meta["versions"])
    assert meta["demos"]["n_trajectories"] == 2
    assert "seeds:\n- 0" in (run_path / "recipe.yaml").read_text()
    evals = RunDir(run_path).evals()
    assert [e["env_steps"] for e in evals] == [640, 1280]
    rows = RunDir(run_path).metrics()
    assert rows and all("disc/loss" in r and "train/success_rate" in r for r in rows[1:])
    for name in ("best", "last"):
        assert (run_path / "checkpoints" / name / "policy.pt").is_file()
        assert (run_path / "checkpoints" / name / "discriminator.pt").is_file()

    code, out = invoke("eval", str(run_path), "--episodes", "2", "--checkpoint", "last")
    assert code == 0, out
    assert "success" in out and "evaluation of 'last'" in out


def test_the_users_collect_example_as_written_says_what_the_shipped_demos_hold() -> None:
    """`difo collect fetchpush` in a fresh clone: the demos ship, so it checks them and exits 0
    with their episodes, measured success, how they were made and how to collect again."""
    code, out = invoke("collect", "fetchpush", "--datasets", str(ROOT / "datasets"))
    flat = " ".join(out.split())
    assert code == 0, out
    assert "is there already, checked whole: 50 demos (2,500 transitions) of fetchpush" in flat
    assert "made by `difo collect fetchpush` (seed 0)" in flat and "expert success 100.0% over 50" in flat
    assert "to collect again: difo collect fetchpush --force" in flat


def test_train_says_its_plan_and_times_it_by_an_earlier_run(datasets_root: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str],
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """The steps per seed before anything trains; the second time, the time they take at the
    rate the first run went (a plan long enough also says how to shorten it); with no run under
    the runs root, at the rate of a clone's committed run files."""
    from difo_cli import recipes
    from difo_cli.cli.training import say_plan

    monkeypatch.chdir(tmp_path)  # not the checkout, whose docs/results may hold sine runs
    args = ("--datasets", str(datasets_root), "--runs", str(tmp_path))
    code, first = invoke("train", str(SMOKE / "sine-difo.yaml"), "--seed", "0", *args)
    assert code == 0 and "plan: 1 seed × 256 env steps of smoke-sine-difo" in first, first
    assert "no earlier sine difo run under" in " ".join(first.split())
    code, second = invoke("train", str(SMOKE / "sine-difo.yaml"), "--seed", "1", *args)
    assert code == 0 and "an earlier sine difo run went here" in " ".join(second.split()), second
    long = recipes.load(SMOKE / "sine-difo.yaml", ["budget.env_steps=3000000000"])
    capsys.readouterr()
    say_plan(long, 5, 2, tmp_path)
    said = " ".join(capsys.readouterr().out.split())
    assert "plan: 5 seeds × 3,000,000,000 env steps of smoke-sine-difo, 2 at a time" in said
    assert "a seed, ~" in said and "for all 5" in said
    assert "to shorten it: --set budget.env_steps=N (e.g. 300000000)" in said
    # with no run of it under the runs root, a clone times it by its committed run files
    clone = tmp_path / "clone"
    shutil.copytree(tmp_path / "smoke-sine-difo", clone / "docs" / "results" / "sine" / "smoke-sine-difo")
    monkeypatch.chdir(clone)
    say_plan(long, 1, 1, tmp_path / "empty")
    said = " ".join(capsys.readouterr().out.split())
    assert "an earlier committed sine difo run went on its own machine (docs/results/sine/" in said, said
    assert "machines differ" in said and "to shorten it" in said


def test_seeds_run_one_after_another_with_summary(datasets_root: Path, tmp_path: Path) -> None:
    code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--seeds", "2", "--jobs", "1",
                       "--datasets", str(datasets_root), "--runs", str(tmp_path))
    assert code == 0, out
    assert "mean ± std" in out
    runs = sorted((tmp_path / "smoke-sine-difo").iterdir())
    assert [RunDir(r).meta()["seed"] for r in runs] == [0, 1]
    code, out = invoke("eval", str(tmp_path / "smoke-sine-difo"), "--episodes", "4")
    assert code == 0 and "2 seeds" in out, out


def test_same_seed_same_metrics(datasets_root: Path, tmp_path: Path) -> None:
    def metrics(where: Path) -> list[str]:
        code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--seed", "3",
                           "--datasets", str(datasets_root), "--runs", str(where))
        assert code == 0, out
        (run,) = (where / "smoke-sine-difo").iterdir()
        rows = RunDir(run).metrics() + RunDir(run).evals()
        return [json.dumps({k: v for k, v in r.items() if k not in ("wall_s", "train/steps_per_s")})
                for r in rows]

    first, second = metrics(tmp_path / "a"), metrics(tmp_path / "b")
    assert first == second and len(first) > 2


def test_state_only_demos_without_actions_train(datasets_root: Path, tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    s = rng.uniform(0, 1, (500, 1))
    obs = np.stack([s, np.clip(s + 0.1, 0, 1)], axis=1).astype(np.float32)  # (N, 2, 1), no acts
    np.savez(tmp_path / "obs_only.npz", obs=obs)
    code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--set",
                       f"demos.dataset={tmp_path / 'obs_only.npz'}", "--runs", str(tmp_path / "r"),
                       "--datasets", str(datasets_root))
    assert code == 0, out


def test_difo_never_sees_expert_actions(datasets_root: Path) -> None:
    from difo_cli import recipes
    from difo_cli.workflows.inputs import load_task_demos

    recipe = recipes.load(SMOKE / "sine-difo.yaml")
    _, demos = load_task_demos(recipe, datasets_root)
    assert not demos.has_actions


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["collect", "pointmase"], "unknown task 'pointmase'; did you mean 'pointmaze'?"),
        (["train", "nope.yaml"], "nope.yaml: recipe file not found"),
        (["train", str(SMOKE / "sine-difo.yaml"), "--set", "method.bce_wieght=1"],
         "unknown key 'method.bce_wieght' (did you mean 'bce_weight'?)"),
        (["train", str(SMOKE / "sine-difo.yaml"), "--set", "task=sinus"], "did you mean 'sine'"),
        (["train", str(SMOKE / "pointmaze-difo.yaml"), "--datasets", "/nonexistent"],
         "create it with `difo collect pointmaze`"),
        (["eval", "{tmp}"], "no run directories found"),
        (["train", str(SMOKE / "sine-difo.yaml"), "--seed", "1", "--seeds", "2"], "not both"),
    ],
)
def test_bad_input_gives_one_line_and_exit_2(args: list[str], message: str, tmp_path: Path) -> None:
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out = invoke(*args, *(["--runs", str(tmp_path)] if args[0] == "train" else []))
    assert code == 2
    assert message in " ".join(out.split()), out
    assert "Traceback" not in out
    assert not (tmp_path / "smoke-sine-difo").exists()  # nothing half-written


def test_demos_that_do_not_fit_the_task(datasets_root: Path, tmp_path: Path) -> None:
    code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--set",
                       "demos.dataset=difo/pointmaze/expert-v0", "--datasets", str(datasets_root),
                       "--runs", str(tmp_path))
    flat = " ".join(out.split())
    assert code == 2 and "has 8 features, task 'sine' expects 1" in flat, out
    assert not (tmp_path / "smoke-sine-difo").exists()


def test_tasks_and_methods_list() -> None:
    code, out = invoke("tasks")
    assert code == 0 and "pointmaze" in out and "sine" in out
    code, out = invoke("methods")
    assert code == 0
    names = [line.split("│")[1].strip() for line in out.splitlines() if line.count("│") == 4]
    assert [n for n in names if n] == list(METHODS)  # every registered method, in the registry's order
    assert "yes (privileged)" in out and out.count("yes (privileged)") == 1


def test_train_collects_missing_demos_when_asked(tmp_path: Path) -> None:
    data = tmp_path / "data"
    code, out = invoke("train", str(SMOKE / "pointmaze-difo.yaml"), "--collect", "--datasets", str(data),
                       "--runs", str(tmp_path / "runs"), "--set", "budget.env_steps=64",
                       "--set", "eval.every=64")
    assert code == 0, out
    assert (data / "difo" / "pointmaze" / "expert-v0" / "data" / "metadata.json").is_file()


def test_eval_of_a_run_without_that_checkpoint(datasets_root: Path, tmp_path: Path) -> None:
    code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--datasets", str(datasets_root),
                       "--runs", str(tmp_path))
    assert code == 0, out
    (run,) = (tmp_path / "smoke-sine-difo").iterdir()
    import shutil

    shutil.rmtree(run / "checkpoints" / "best")
    code, out = invoke("eval", str(run), "--checkpoint", "best")
    assert code == 2 and "no checkpoint 'best'" in " ".join(out.split()), out


def test_train_expert_refuses_a_scripted_task(tmp_path: Path) -> None:
    code, out = invoke("train-expert", "door", "--datasets", str(tmp_path))
    assert code == 2 and "scripted expert" in out and "walker, antmaze" in out
    assert not any(tmp_path.iterdir())


def test_eval_defaults_to_the_last_checkpoint_and_can_sample_actions(datasets_root: Path,
                                                                    tmp_path: Path) -> None:
    """`best` is chosen by the ground-truth evaluation (an oracle); `difo eval` does not use it
    unless asked, and `--stochastic` reaches the evaluation."""
    import re
    import shutil

    code, out = invoke("train", str(SMOKE / "sine-difo.yaml"), "--datasets", str(datasets_root),
                       "--runs", str(tmp_path))
    assert code == 0, out
    (run,) = (tmp_path / "smoke-sine-difo").iterdir()
    shutil.rmtree(run / "checkpoints" / "best")  # a default of `best` would fail here

    def returns(*args: str) -> tuple[float, str]:
        code, out = invoke("eval", str(run), "--episodes", "8", *args)
        assert code == 0, out
        flat = " ".join(out.split())
        assert "evaluation of 'last' checkpoints" in flat and "checkpoint 'last' (end of training)" in flat
        match = re.search(r"│ 0 +│ (-?[0-9.]+) ± ([0-9.]+)", out)
        assert match, out
        return float(match[1]), flat

    deterministic, flat = returns()
    assert "deterministic actions" in flat
    assert returns("--deterministic")[0] == deterministic
    stochastic, flat = returns("--stochastic")
    assert "stochastic actions" in flat and "deterministic" not in flat
    assert stochastic != deterministic
    assert returns("--stochastic")[0] == stochastic  # the agent is seeded: sampling repeats
    code, out = invoke("eval", str(run), "--help")
    assert "oracle" in out
