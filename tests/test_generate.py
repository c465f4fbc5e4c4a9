"""`difo generate`: DDPM sampling from a trained DIFO run, arrays and a figure."""

from pathlib import Path

import numpy as np
import torch
from conftest import SMOKE
from typer.testing import CliRunner

from difo_cli.analysis.plots import plot_generated
from difo_cli.cli import app

runner = CliRunner()


def train_smoke(name: str, datasets: Path, runs: Path, *extra: str) -> Path:
    result = runner.invoke(app, ["train", str(SMOKE / f"{name}.yaml"),
                                 "--datasets", str(datasets), "--runs", str(runs), *extra])
    assert result.exit_code == 0, result.output
    (run,) = (runs / f"smoke-{name}").iterdir()
    return run


def test_sine_generation_stays_in_the_state_space(datasets_root: Path, tmp_path: Path) -> None:
    run = train_smoke("sine-difo", datasets_root, tmp_path)
    result = runner.invoke(app, ["generate", str(run), "--denoising-steps", "20",
                                 "--datasets", str(datasets_root)])
    assert result.exit_code == 0, result.output
    with np.load(run / "generated" / "last.npz", allow_pickle=False) as z:
        s, s_next = z["pairs_s"], z["pairs_next"]
    assert s.shape == s_next.shape == (2000, 1)
    assert s_next.min() >= -1e-5 and s_next.max() <= 1 + 1e-5  # inside the observation bounds
    assert plot_generated(run / "generated" / "last.npz", tmp_path / "f.png") == [
        "expert (s, s')", "generated (s, ŝ')"]
    assert (run / "generated" / "last.png").stat().st_size > 1000


def test_pointmaze_trajectories_from_expert_starts(datasets_root: Path, tmp_path: Path) -> None:
    run = train_smoke("pointmaze-difo", datasets_root, tmp_path)
    result = runner.invoke(app, ["generate", str(run), "--length", "3", "--trajectories", "2",
                                 "--denoising-steps", "10", "--datasets", str(datasets_root)])
    assert result.exit_code == 0, result.output
    with np.load(run / "generated" / "last.npz", allow_pickle=False) as z:
        expert, generated, walls = z["expert"], z["generated"], z["walls"]
    assert expert.shape == generated.shape == (2, 4, 8)
    np.testing.assert_allclose(generated[:, 0], expert[:, 0])  # starts at the expert's s_0
    assert len(walls) > 0
    state = torch.load(run / "checkpoints" / "last" / "discriminator.pt", weights_only=True)
    lo = (state["normalizer.center"] - state["normalizer.half_range"]).numpy()
    hi = (state["normalizer.center"] + state["normalizer.half_range"]).numpy()
    assert (generated >= lo - 1e-4).all() and (generated <= hi + 1e-4).all()  # the expert range


def test_generate_needs_a_difo_run(datasets_root: Path, tmp_path: Path) -> None:
    run = train_smoke("sine-gaifo", datasets_root, tmp_path)
    result = runner.invoke(app, ["generate", str(run), "--datasets", str(datasets_root)])
    assert result.exit_code == 2 and "needs a DIFO run" in " ".join(result.output.split())


def test_plot_reward_panels_for_difo_and_gaifo(datasets_root: Path, tmp_path: Path) -> None:
    difo = train_smoke("sine-difo", datasets_root, tmp_path / "a")
    gaifo = train_smoke("sine-gaifo", datasets_root, tmp_path / "b")
    out = tmp_path / "fig6.png"
    result = runner.invoke(app, ["plot-reward", str(difo), str(gaifo), "--out", str(out), "--grid", "16",
                                 "--samples", "1", "--denoising-steps", "20",
                                 "--datasets", str(datasets_root)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "expert (s, s'); generated (s, ŝ'); difo:" in text and "; gaifo:" in text
    assert out.stat().st_size > 1000
    with np.load(gaifo / "reward" / "last.npz", allow_pickle=False) as z:
        assert z["reward"].shape == (16, 16) and (z["reward"] > 0).all()  # softplus > 0
        assert "pairs_s" not in z.files  # GAIfO has no generative model


def test_plot_reward_refuses_vector_tasks(datasets_root: Path, tmp_path: Path) -> None:
    run = train_smoke("pointmaze-difo", datasets_root, tmp_path)
    result = runner.invoke(app, ["plot-reward", str(run), "--datasets", str(datasets_root)])
    assert result.exit_code == 2 and "1-D tasks" in " ".join(result.output.split())


def test_reward_stability_table(datasets_root: Path, tmp_path: Path) -> None:
    from difo_cli.runfiles.rundir import RunDir
    from difo_cli.workflows.analysis import reward_stability

    run = train_smoke("sine-difo", datasets_root, tmp_path)
    result = runner.invoke(app, ["reward-stability", str(run), "--repeats", "20", "--transitions", "64",
                                 "--samples", "1", "--samples", "10", "--datasets", str(datasets_root)])
    assert result.exit_code == 0, result.output
    assert "paired noise" in result.output and "independent noise" in result.output
    rows = reward_stability(RunDir(run), "best", datasets_root, [1, 10], 20, 64, 0)
    (_, paired_1, indep_1), (_, paired_10, indep_10) = rows
    assert indep_10 < indep_1 and paired_10 < paired_1  # more samples, steadier reward


def test_plot_reward_needs_a_discriminator_method(datasets_root: Path, tmp_path: Path) -> None:
    run = train_smoke("sine-bc", datasets_root, tmp_path)
    result = runner.invoke(app, ["plot-reward", str(run), "--out", str(tmp_path / "r.png"),
                                 "--datasets", str(datasets_root)])
    assert result.exit_code == 2
    assert "method bc learns no reward or discriminator" in " ".join(result.output.split())
