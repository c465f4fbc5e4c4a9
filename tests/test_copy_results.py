"""``difo copy-results``: a run's small files kept where they are committed, finished or not,
replacing an earlier copy of the same run; never its checkpoints."""

from __future__ import annotations

from pathlib import Path

from conftest import ROOT, SMOKE
from test_bad_inputs import assert_refused
from test_faults import FIXED
from typer.testing import CliRunner

from difo_cli import recipes
from difo_cli.cli import app
from difo_cli.runfiles.layout import RESULT_FILES
from difo_cli.workflows import training
from difo_cli.workflows.spec import resolve


def test_copies_of_record_hold_the_small_files_and_replace_the_earlier_copy(tmp_path: Path) -> None:
    run, _ = training.train(resolve(recipes.load(SMOKE / "sine-difo.yaml", FIXED), ROOT / "datasets"), 0,
                            tmp_path / "runs", "pytest")
    to = tmp_path / "results"
    done = CliRunner().invoke(app, ["copy-results", str(tmp_path / "runs"), "--to", str(to)])
    assert done.exit_code == 0, done.output
    copy = to / "sine" / "smoke-sine-difo" / run.path.name
    assert sorted(p.name for p in copy.iterdir()) == sorted(RESULT_FILES)  # no checkpoints, no tb
    assert all((copy / n).read_bytes() == (run.path / n).read_bytes() for n in RESULT_FILES)
    with (run.path / "metrics.jsonl").open("a") as f:  # a row the run is still writing
        f.write('{"env_steps": 320, "train/return_m')
    (copy / "stale.txt").write_text("from an earlier copy")
    again = CliRunner().invoke(app, ["copy-results", str(run.path), "--to", str(to)])
    assert again.exit_code == 0, again.output
    assert not (copy / "stale.txt").exists()  # the copy is replaced whole
    assert (copy / "metrics.jsonl").read_text().endswith("}\n")  # whole lines only
    assert_refused(["copy-results", str(copy), "--to", str(to)], "is under --to", (tmp_path,))
    # the user's `difo eval runs/<run>` on such a copy: it says what the copy is and what to do
    assert_refused(["eval", str(copy)], "a results-only copy", (tmp_path,))
    assert_refused(["eval", str(copy)], f"`difo plot {copy} --curve eval`", (tmp_path,))
