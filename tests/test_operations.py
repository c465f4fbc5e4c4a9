"""Experiment operations on real runs: TensorBoard events, videos, plots, kept checkpoints."""

import time
from pathlib import Path

import pytest
from conftest import ROOT, SMOKE

from difo_cli import recipes
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train


@pytest.fixture(scope="module")
def sine_run(tmp_path_factory: pytest.TempPathFactory) -> RunDir:
    recipe = recipes.load(SMOKE / "sine-difo.yaml")
    run, _ = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path_factory.mktemp("runs"), "pytest")
    return run


def test_tensorboard_events_hold_the_same_metrics(sine_run: RunDir) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(sine_run.path / "tb"))
    events.Reload()
    rows = sine_run.metrics()
    loss_rows = [r for r in rows if "disc/loss" in r]
    logged = events.Scalars("disc/loss")
    assert [e.step for e in logged] == [r["env_steps"] for r in loss_rows]
    assert [e.value for e in logged] == pytest.approx([r["disc/loss"] for r in loss_rows], rel=1e-6)
    evals = sine_run.evals()
    returns = events.Scalars("eval/return_mean")
    assert [e.step for e in returns] == [int(r["env_steps"]) for r in evals]
    assert [e.value for e in returns] == pytest.approx([r["return_mean"] for r in evals], rel=1e-6)


@pytest.mark.slow
def test_eval_video_decodes_with_one_frame_per_step(tmp_path: Path) -> None:
    import cv2

    from difo_cli.workflows.evaluation import record_run_videos

    recipe = recipes.load(SMOKE / "pointmaze-difo.yaml", [
        "task=pointmaze-umaze", "demos.dataset=difo/pointmaze-umaze/expert-v0"])
    run, _ = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    (path,) = record_run_videos(run, "last", 1, True, 7)
    assert path == run.path / "videos" / "last-ep0.mp4"
    video = cv2.VideoCapture(str(path))
    frames = []
    ok, frame = video.read()
    while ok:
        frames.append(frame)
        ok, frame = video.read()
    video.release()
    horizon = 300
    assert len(frames) == horizon + 1  # the reset frame, then one per step
    assert frames[0].ndim == 3 and frames[0].std() > 0  # a real rendering, not a blank frame
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".tmp")]


def test_video_of_a_task_without_rendering_is_a_clear_error(sine_run: RunDir) -> None:
    from difo_cli.errors import RunError
    from difo_cli.workflows.evaluation import record_run_videos

    with pytest.raises(RunError, match="no rgb_array rendering"):
        record_run_videos(sine_run, "last", 1, True, 0)
    assert not (sine_run.path / "videos").exists()


def test_plot_draws_one_panel_per_task_and_a_table(tmp_path: Path) -> None:
    import csv

    import matplotlib.image as mpimg
    from typer.testing import CliRunner

    from difo_cli.cli import app

    runs = tmp_path / "runs"
    for method in ("difo", "gaifo"):
        recipe = recipes.load(SMOKE / f"sine-{method}.yaml")
        for seed in (0, 1):
            train(resolve(recipe, ROOT / "datasets"), seed, runs, "pytest")
    out = tmp_path / "fig" / "curves"
    result = CliRunner().invoke(app, ["plot", str(runs / "*"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "panels: sine" in result.output
    assert mpimg.imread(out.with_suffix(".png")).ndim == 3
    assert out.with_suffix(".pdf").read_bytes().startswith(b"%PDF")
    rows = list(csv.DictReader(out.with_suffix(".csv").open()))
    assert [(r["curve"], r["seeds"], r["metric"]) for r in rows] == [
        ("smoke-sine-difo", "2", "return"), ("smoke-sine-gaifo", "2", "return")]
    for r in rows:  # final = mean over seeds of each run's last training-episode return
        recipe_runs = [RunDir(p.parent) for p in runs.glob(f"{r['curve']}/*/recipe.yaml")]
        finals = [run.metrics()[-1]["train/return_mean"] for run in recipe_runs]
        assert r["source"] == "train"
        assert float(r["final_mean"]) == pytest.approx(sum(finals) / 2)
    assert "| sine | smoke-sine-difo | 2 | return | training episodes |" in out.with_suffix(".md").read_text()


def test_runs_lists_the_runs_root_of_difo_runs(tmp_path: Path) -> None:
    """`difo runs` with no folder reads the same runs root as `difo train` ($DIFO_RUNS)."""
    from typer.testing import CliRunner

    from difo_cli.cli import app

    root = tmp_path / "elsewhere"
    _fake_run(root / "set-a", "sine-gaifo.yaml", 0, [{"env_steps": 64}], [(64, 0.5)])
    result = CliRunner().invoke(app, ["runs"], env={"DIFO_RUNS": str(root), "COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "smoke-sine-gaifo" in result.output and "finished" in result.output


def _fake_run(root: Path, recipe_file: str, seed: int, metrics: list[dict[str, float]],
              evals: list[tuple[int, float]]) -> RunDir:
    """A finished run directory whose metrics.jsonl and eval.csv are written as given (eval rows:
    step and success rate), so the two sources plot different numbers."""
    import json

    recipe = recipes.load(SMOKE / recipe_file)
    run = RunDir.create(root, recipe, seed, "pytest", "cpu")
    run.update_meta(status="finished")
    (run.path / "metrics.jsonl").write_text("".join(json.dumps(m) + "\n" for m in metrics))
    unit = recipe.budget.unit
    (run.path / "eval.csv").write_text(
        f"{unit},return_mean,return_std,success_rate,length_mean,wall_s\n"
        + "".join(f"{step},-1.0,0.0,{success},1.0,1.0\n" for step, success in evals))
    return run


def _train_rows(successes: list[float]) -> list[dict[str, float]]:
    """A pre-training row without training-episode keys and a row before the first episode
    ended (NaN), then one row every 64 steps with these training success rates."""
    nan = float("nan")
    return [{"env_steps": 0, "pretrain/steps": 10},
            {"env_steps": 32, "train/success_rate": nan, "train/return_mean": nan}] + [
        {"env_steps": 64 * (i + 1), "train/success_rate": v, "train/return_mean": -1.0, "disc/loss": 0.5}
        for i, v in enumerate(successes)]


def test_plot_reads_training_episodes_by_default_and_eval_csv_when_asked(tmp_path: Path) -> None:
    import csv

    from typer.testing import CliRunner

    from difo_cli.cli import app

    runs = tmp_path / "runs"
    _fake_run(runs, "sine-difo.yaml", 0, _train_rows([0.1, 0.3, 0.6, 0.5]), [(128, 0.9), (256, 0.7)])
    _fake_run(runs, "sine-difo.yaml", 1, _train_rows([0.2, 0.5, 0.4, 0.3]), [(128, 0.8), (256, 1.0)])
    # BC counts batches and logs no training episodes: its curve comes from eval.csv, marked so.
    _fake_run(runs, "sine-bc.yaml", 0, [{"batches": 16, "bc/loss": 1.0}, {"batches": 32, "bc/loss": 0.5}],
              [(32, 0.25), (64, 0.75)])

    def table(*args: str) -> tuple[str, list[dict[str, str]], str]:
        out = tmp_path / "fig" / "curves"
        result = CliRunner().invoke(app, ["plot", str(runs / "*"), "--out", str(out), *args])
        assert result.exit_code == 0, result.output
        return result.output, list(csv.DictReader(out.with_suffix(".csv").open())), \
            out.with_suffix(".md").read_text()

    output, rows, markdown = table()
    bc, difo = rows
    assert (difo["curve"], difo["metric"], difo["source"]) == ("smoke-sine-difo", "success", "train")
    assert float(difo["final_mean"]) == pytest.approx((0.5 + 0.3) / 2)  # last training rows
    assert float(difo["oracle_best_mean"]) == pytest.approx((0.6 + 0.5) / 2)  # max over time
    assert int(difo["steps"]) == 256
    assert (bc["curve"], bc["source"]) == ("smoke-sine-bc", "eval-fallback")
    assert float(bc["final_mean"]) == pytest.approx(0.75)
    assert "| final | best (oracle: max over time) |" in markdown
    assert ("| smoke-sine-difo | 2 | success | training episodes | **40.0% ± 14.1%** | 55.0% ± 7.1% |"
            in markdown)
    assert "| smoke-sine-bc | 1 | success | eval.csv: no training episodes |" in markdown
    assert "smoke-sine-bc has no training episodes" in " ".join(output.split())

    _, rows, markdown = table("--curve", "eval")
    bc, difo = rows
    assert (difo["source"], bc["source"]) == ("eval", "eval")
    assert float(difo["final_mean"]) == pytest.approx((0.7 + 1.0) / 2)  # last eval.csv rows
    assert float(difo["oracle_best_mean"]) == pytest.approx((0.9 + 1.0) / 2)
    assert "| smoke-sine-difo | 2 | success | eval.csv | **85.0% ± 21.2%** | 95.0% ± 7.1% |" in markdown


def test_plot_without_training_episodes_yet_names_the_fix(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from difo_cli.cli import app

    _fake_run(tmp_path, "sine-difo.yaml", 0, _train_rows([]), [(128, 0.5)])
    result = CliRunner().invoke(app, ["plot", str(tmp_path), "--out", str(tmp_path / "c")])
    assert result.exit_code == 2, result.output
    assert "--curve eval" in " ".join(result.output.split())
    result = CliRunner().invoke(app, ["plot", str(tmp_path), "--out", str(tmp_path / "c"), "--curve", "eval"])
    assert result.exit_code == 0, result.output


def test_checkpoints_kept_at_fractions_of_the_budget(sine_run: RunDir) -> None:
    """Budget 256, evaluations at 128 and 256: 20% and 40% come from the first, 60% and 80%
    from the second, as the appendix's reward-stability rows need."""
    import json

    steps = {}
    for pct in (20, 40, 60, 80):
        state = json.loads(sine_run.checkpoint_file(f"at-{pct}pct", "trainer_state.json").read_text())
        steps[pct] = state["env_steps"]
        assert sine_run.checkpoint_file(f"at-{pct}pct", "discriminator.pt").is_file()
    assert steps == {20: 128, 40: 128, 60: 256, 80: 256}


def test_a_seed_trained_twice_counts_once_in_the_curves(tmp_path: Path) -> None:
    """A stopped run and the finished rerun of the same seed (a sweep after a crash) make one
    seed, the finished one."""
    from difo_cli.analysis.curves import collect_curves

    recipe = recipes.load(SMOKE / "sine-difo.yaml")
    stopped, _ = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    stopped.update_meta(status="running", pid=2**22 + 12345)  # as a killed run looks
    lines = (stopped.path / "eval.csv").read_text().splitlines(keepends=True)
    (stopped.path / "eval.csv").write_text("".join(lines[:2]))  # it got as far as step 128
    time.sleep(1.1)  # run dirs are named by the second
    train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    assert stopped.status() == "stopped"
    (curve,) = collect_curves(RunDir.find(tmp_path), curve="eval")
    assert curve.n_seeds == 1 and list(curve.steps) == [128, 256]  # the finished run's evaluations
