"""Shared fixtures: small real demo sets, collected once per test session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "recipes" / "smoke"


@pytest.fixture(scope="session")
def datasets_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A datasets root with 2,000 Sine pairs and 3 PointMaze expert episodes."""
    from difo_cli.workflows.collection import collect_demos

    root = tmp_path_factory.mktemp("datasets")
    collect_demos("sine", 2000, 0, False, root, "pytest")
    collect_demos("pointmaze", 3, 0, False, root, "pytest")
    return root
