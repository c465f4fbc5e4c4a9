"""What a process that runs a model sets first: the device its recipe asks for and the seeds of
the global RNGs (a run directory's files are :mod:`difo_cli.runfiles.rundir`' business, not these)."""

from __future__ import annotations

import random

import numpy as np
import torch

from difo_cli.errors import RunError


def resolve_device(device: str) -> str:
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise RunError("recipe key 'device' is 'cuda' but no CUDA device is visible; use 'auto'")
    return device


def seed_everything(seed: int) -> None:
    """The one seeding call of a run: Python, NumPy and torch global RNGs."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
