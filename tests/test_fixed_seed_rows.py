"""Refactors must not change behaviour: every method's fixed-seed smoke run on sine (SAC and
PPO for the discriminator methods, their own loop for BC and BCO) writes the same metrics and
eval rows as the golden file recorded before the harness refactor (timing columns aside).

Floating-point results repeat bit for bit only on the same CPU kernels, so there is one golden
file per torch build, CPU capability and CPU vendor
(``golden/fixed_seed_rows/torch-<version>-<cpu>-<vendor>.json``)
and the test compares against this machine's. To re-record after a change that is *meant* to
alter results, or to add a platform (from a revision whose rows match a recorded platform):
``DIFO_WRITE_GOLDEN=1 pytest tests/test_fixed_seed_rows.py`` (and say why in the commit).

A change meant to alter some keys only, on platforms other than the one it was made on, leaves
the rest comparable: those files name the keys per case under ``unrecorded_keys`` (their
values are gone from the file), and the test compares every other key. Issue 29 changed
``train/learned_reward_mean`` where rewards are fixed at collection (PPO, DIFO-NA) from the
last env step's to the rollout's mean and added ``train/learned_reward_first_steps_share``;
its new IQ-Learn χ² default changed every ``iq-learn-own`` row, recorded on the platform it was
made on only.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from difo_cli import recipes
from difo_cli.methods.registry import METHODS
from difo_cli.runfiles.layout import TIMING_COLUMNS
from difo_cli.versions import package_versions
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train

ROOT = Path(__file__).resolve().parents[1]
GOLDEN_DIR = Path(__file__).parent / "golden" / "fixed_seed_rows"
PPO = ("rl={algo: ppo, n_envs: 4, n_steps: 16, batch_size: 32, n_epochs: 2, "
       "net_arch: [32, 32], disc_buffer_size: 1000}")
ADVERSARIAL = sorted(n for n, m in METHODS.items() if m.discriminator_cls is not None)
CASES = [(name, algo) for name in ADVERSARIAL for algo in ("sac", "ppo")] + [
    (name, "own") for name in sorted(set(METHODS) - set(ADVERSARIAL))  # BC's and BCO's own loops
]


def platform() -> dict[str, str]:
    """What decides the floats: torch build, CPU kernels and CPU vendor."""
    versions = package_versions()
    return {"torch": versions["torch"], "cpu": versions["cpu"], "vendor": versions["cpu_vendor"]}


def golden_path() -> Path:
    p = platform()
    return GOLDEN_DIR / f"torch-{p['torch']}-{p['cpu']}-{p['vendor']}.json"


def rows_of(name: str, algo: str, datasets_root: Path, runs_root: Path) -> dict[str, Any]:
    overrides = ["torch_threads=1", "precision=fp32", *([PPO] if algo == "ppo" else [])]
    recipe = recipes.load(ROOT / "recipes" / "smoke" / f"sine-{name}.yaml", overrides)
    run, _ = train(resolve(recipe, datasets_root), 0, runs_root, "pytest")
    metrics = [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in run.metrics()]
    evals = [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in run.evals()]
    return json.loads(json.dumps({"metrics": metrics, "eval": evals}))


def read_golden() -> dict[str, Any]:
    path = golden_path()
    if not path.exists():
        return {"platform": platform(), "runs": {}, "unrecorded_keys": {}}
    return json.loads(path.read_text())


@pytest.mark.parametrize(("name", "algo"), CASES)
def test_fixed_seed_rows_match_the_golden_file(name: str, algo: str, datasets_root: Path,
                                              tmp_path: Path) -> None:
    key = f"{name}-{algo}"
    writing = os.environ.get("DIFO_WRITE_GOLDEN") == "1"
    if not writing and not golden_path().exists():
        recorded = sorted(p.stem for p in GOLDEN_DIR.glob("*.json"))
        pytest.skip(f"no golden rows for {golden_path().stem}; recorded: {', '.join(recorded)}")
    got = rows_of(name, algo, datasets_root, tmp_path)
    golden = read_golden()
    if writing:
        golden["runs"][key] = got
        golden.setdefault("unrecorded_keys", {}).pop(key, None)
        GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
        golden_path().write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        return
    assert golden["platform"] == platform(), f"{golden_path()} holds another platform's rows"
    if key not in golden["runs"]:
        elsewhere = [p.stem for p in GOLDEN_DIR.glob("*.json") if key in json.loads(p.read_text())["runs"]]
        assert elsewhere, f"no golden rows for {key}: record them (see the module docstring)"
        pytest.skip(f"{key}'s golden rows were recorded on {', '.join(elsewhere)} only")
    want = golden["runs"][key]
    unrecorded = set(golden.get("unrecorded_keys", {}).get(key, []))
    got = {part: [{k: v for k, v in row.items() if k not in unrecorded} for row in rows]
           for part, rows in got.items()}
    assert len(got["metrics"]) == len(want["metrics"]) and len(got["eval"]) == len(want["eval"])
    pairs = zip(got["metrics"] + got["eval"], want["metrics"] + want["eval"], strict=True)
    for i, (g, w) in enumerate(pairs):
        assert json.dumps(g, sort_keys=True) == json.dumps(w, sort_keys=True), f"{key} row {i} changed"
