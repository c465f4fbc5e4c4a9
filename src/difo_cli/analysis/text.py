"""How numbers read, shared by the command line's tables and the plot summaries, so that a
success rate (a percentage) or a return reads the same everywhere."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def metric_text(value: float, percent: bool) -> str:
    """A success rate as a percentage (``71.0%``), anything else as a return (``352.449``)."""
    return f"{value:.1%}" if percent else f"{value:.3f}"


def mean_std(values: Sequence[float] | np.ndarray, percent: bool) -> str:
    """``mean ± std`` over seeds (the sample std, ddof 1; 0 for one seed), NaN left out; ``–``
    when no value is known."""
    arr = np.asarray(values, dtype=float)
    known = arr[~np.isnan(arr)]
    if not len(known):
        return "–"
    std = float(known.std(ddof=1)) if len(known) > 1 else 0.0
    return f"{metric_text(float(known.mean()), percent)} ± {metric_text(std, percent)}"


def success_or_return(success: float, return_mean: float, padded: bool = False) -> str:
    """``success 71.0%`` where the task reports success (not NaN), else ``return 352.449``;
    ``padded`` gives fixed widths for lines that update in place."""
    if not math.isnan(success):
        return f"success {success:{'5' if padded else ''}.1%}"
    return f"return {return_mean:{'8' if padded else ''}.3f}"


def number(value: float, percent: bool, scale: float | None = None) -> str:
    """A report's value: a success rate to 0.1% (``12.6%``), a return to 0.1 (``-44.2``), or to
    0.001 where the figure it belongs to (``scale``: a cell's mean; the value itself unless
    given) is under 1 in size, as Sine's returns are (``-0.037 ± 0.001``)."""
    if percent:
        return f"{value:.1%}"
    return f"{value:,.3f}" if abs(value if scale is None else scale) < 1 else f"{value:,.1f}"


def steps_text(steps: float) -> str:
    """A budget in three significant digits: ``300k``, ``106k``, ``1.5M`` (``300,032`` env steps
    read as the 300k budget they are)."""
    for scale, suffix in ((1e6, "M"), (1e3, "k")):
        if abs(steps) >= scale:
            return f"{steps / scale:.3g}{suffix}"
    return f"{steps:g}"
