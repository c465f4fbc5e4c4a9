"""Statistics over seeds, for the report and the plots: the sample std, a bootstrap interval of a
mean, and the aggregate measures of Agarwal et al. (NeurIPS 2021, ``rliable``): the interquartile
mean of normalised scores with stratified-bootstrap intervals, and the probability of
improvement. Plain NumPy with a fixed generator, so a report redrawn from the same runs is the
same file."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RESAMPLES = 2000  # bootstrap resamples; the intervals move by < 0.5% of their width between seeds
LEVEL = 0.95
SEED = 0


def seed_std(values: Sequence[float] | np.ndarray, axis: int = 0) -> np.ndarray:
    """The sample standard deviation over seeds (ddof 1: two seeds' spread is not understated);
    0 for a single seed."""
    arr = np.asarray(values, dtype=float)
    if arr.shape[axis] < 2:
        return np.zeros_like(arr.mean(axis=axis))
    return np.asarray(arr.std(axis=axis, ddof=1))


def mean_interval(values: Sequence[float] | np.ndarray) -> tuple[float, float] | None:
    """The 95% percentile-bootstrap interval of the mean over seeds; None for one seed."""
    arr = np.asarray(values, dtype=float)
    if len(arr) < 2:
        return None
    rng = np.random.default_rng(SEED)
    means = arr[rng.integers(0, len(arr), (RESAMPLES, len(arr)))].mean(axis=1)
    low, high = np.quantile(means, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return float(low), float(high)


def difference_interval(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray
                        ) -> tuple[float, float] | None:
    """The 95% bootstrap interval of mean(a) − mean(b), seeds of each resampled apart; None
    when either has one seed only."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(x) < 2 or len(y) < 2:
        return None
    rng = np.random.default_rng(SEED)
    diffs = (x[rng.integers(0, len(x), (RESAMPLES, len(x)))].mean(axis=1)
             - y[rng.integers(0, len(y), (RESAMPLES, len(y)))].mean(axis=1))
    low, high = np.quantile(diffs, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return float(low), float(high)


def normalised(value: float | np.ndarray, random: float, expert: float) -> np.ndarray:
    """A score with the task's random level at 0 and its expert's at 1."""
    return (np.asarray(value, dtype=float) - random) / (expert - random)


def iqm(scores: Sequence[np.ndarray]) -> float:
    """The interquartile mean of every run's score over all tasks (the middle 50%, the ends cut
    as scipy's trim_mean(0.25) does)."""
    flat = np.sort(np.concatenate([np.asarray(s, dtype=float).ravel() for s in scores]))
    cut = int(0.25 * len(flat))
    return float(flat[cut:len(flat) - cut].mean())


def iqm_interval(scores: Sequence[np.ndarray]) -> tuple[float, float]:
    """The 95% stratified-bootstrap interval of :func:`iqm`: each task's runs resampled within
    the task."""
    rng = np.random.default_rng(SEED)
    found = []
    for _ in range(RESAMPLES):
        found.append(iqm([s[rng.integers(0, len(s), len(s))] for s in map(np.asarray, scores)]))
    low, high = np.quantile(found, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return float(low), float(high)


def probability_of_improvement(x: Sequence[np.ndarray], y: Sequence[np.ndarray]) -> float:
    """P(X > Y): per task, the chance a run of X scores above a run of Y (ties count a half,
    the Mann-Whitney U over the runs' pairs), averaged over tasks."""
    per_task = []
    for a, b in zip(x, y, strict=True):
        a, b = np.asarray(a, dtype=float)[:, None], np.asarray(b, dtype=float)[None, :]
        per_task.append(float(((a > b) + 0.5 * (a == b)).mean()))
    return float(np.mean(per_task))


def improvement_interval(x: Sequence[np.ndarray], y: Sequence[np.ndarray]) -> tuple[float, float]:
    """The 95% stratified-bootstrap interval of :func:`probability_of_improvement`."""
    rng = np.random.default_rng(SEED)
    found = []
    for _ in range(RESAMPLES):
        xs = [np.asarray(a)[rng.integers(0, len(a), len(a))] for a in x]
        ys = [np.asarray(b)[rng.integers(0, len(b), len(b))] for b in y]
        found.append(probability_of_improvement(xs, ys))
    low, high = np.quantile(found, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return float(low), float(high)
