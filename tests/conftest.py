"""Shared test helpers and fixtures: the repository's paths, one episode of an env, and small
real demo sets collected once per test session.

Test modules import the helpers with ``from conftest import ROOT, run_episode``: pytest's
default import mode puts this folder on ``sys.path``."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import torch

os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_configure() -> None:
    """Under pytest-xdist each worker takes its share of the cores: two workers with two torch
    threads each on a 2-core machine would fight over them."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if workers > 1:
        torch.set_num_threads(max(1, len(os.sched_getaffinity(0)) // workers))

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "recipes" / "smoke"


@dataclass(frozen=True)
class Episode:
    """How one episode ended: its length, the last step's flags, info and observation, and
    the summed reward."""

    length: int
    terminated: bool
    truncated: bool
    info: dict[str, Any]
    obs: Any
    total_reward: float


def run_episode(env: Any, obs: Any, act: Callable[[Any], Any]) -> Episode:
    """Step ``env`` from ``obs`` (its reset observation) with ``act(obs)`` until it terminates
    or truncates."""
    length, total, done = 0, 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        length, total = length + 1, total + float(reward)
        done = terminated or truncated
    return Episode(length, bool(terminated), bool(truncated), info, obs, total)


@pytest.fixture(scope="session")
def datasets_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A datasets root with 2,000 Sine pairs and 3 PointMaze expert episodes."""
    from difo_cli.workflows.collection import collect_demos

    root = tmp_path_factory.mktemp("datasets")
    collect_demos("sine", 2000, 0, False, root, "pytest")
    collect_demos("pointmaze", 3, 0, False, root, "pytest")
    return root
