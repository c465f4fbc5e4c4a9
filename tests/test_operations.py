"""Experiment operations on real runs: TensorBoard events."""

from pathlib import Path

import pytest

from difo_cli import recipes
from difo_cli.experiment import train
from difo_cli.runs import RunDir

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "recipes" / "smoke"


@pytest.fixture(scope="module")
def sine_run(tmp_path_factory: pytest.TempPathFactory) -> RunDir:
    recipe = recipes.load(SMOKE / "sine-difo.yaml")
    run, _ = train(recipe, 0, tmp_path_factory.mktemp("runs"), ROOT / "datasets", "pytest")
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
