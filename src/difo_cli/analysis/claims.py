"""The paper's claim, DIFO ahead of the baselines, in our rows beside the paper's: per task and
budget, DIFO minus each baseline run at that budget (our interval, the paper's difference at
the same steps), and across tasks the interquartile mean of normalised scores and the
probability of improvement (:mod:`.stats`), restricted to the tasks and budgets where both
methods were run."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from difo_cli.analysis import stats
from difo_cli.analysis.comparison import RANDOM, Row
from difo_cli.analysis.curves import EXPERT
from difo_cli.analysis.text import steps_text

SAME_BUDGET = 0.02  # two rows' budgets this close (as a share) are the same budget
DIFO = "difo"
RULES = (
    "**DIFO against the baselines.** A pair is a DIFO row and a baseline row of one task whose "
    f"budgets are within {SAME_BUDGET:.0%} of each other, both counting env steps. Ours is the "
    "difference of the two rows' means over seeds (each seed's value is the window mean of the "
    "verdict rule), with its 95% bootstrap interval (each row's seeds resampled apart; none when a "
    "row has one seed); the paper's is the difference of its two curves' means at the same steps. "
    "**Across tasks**: each seed's value normalised per task (its random level 0, the demos' "
    "expert level 1), then, per baseline, over the pairs where both were run: the interquartile "
    "mean (IQM) of each method's normalised scores with a 95% stratified-bootstrap interval "
    "(seeds resampled within each task), and the probability of improvement P(DIFO > baseline), "
    "the chance that a DIFO seed scores above a baseline seed of the same task, averaged over the "
    "tasks, with its interval (Agarwal et al., NeurIPS 2021; the definitions of rliable 1.2.0, "
    "computed in NumPy since rliable does not import under pandas 3). Where a task has several "
    "rows of one method at a budget, the one with the most seeds counts (then the first listed). "
    "A task without a random level is left out of the aggregates.")


@dataclass(frozen=True)
class Pair:
    """A DIFO row and a baseline row of one task at one budget."""

    difo: Row
    baseline: Row

    @property
    def ours(self) -> float:
        return float(np.mean(self.difo.ours) - np.mean(self.baseline.ours))

    @property
    def interval(self) -> tuple[float, float] | None:
        return stats.difference_interval(self.difo.ours, self.baseline.ours)

    @property
    def paper(self) -> float | None:
        a, b = self.difo.band, self.baseline.band
        return None if a is None or b is None else a.mean - b.mean


@dataclass(frozen=True)
class Aggregate:
    """DIFO against one baseline over the tasks where both ran: IQMs and P(DIFO > baseline)."""

    baseline: str
    tasks: list[str]
    difo_iqm: tuple[float, float, float]  # value, low, high
    baseline_iqm: tuple[float, float, float]
    improvement: tuple[float, float, float]


def pairs(rows: list[Row]) -> list[Pair]:
    """Every DIFO row against every baseline row of its task at the same budget."""
    found = []
    for d in rows:
        if d.curve.method != DIFO or d.curve.unit != "env_steps":
            continue
        for b in rows:
            if (b.task == d.task and b.curve.method not in (None, DIFO, "true-reward")
                    and b.curve.unit == "env_steps"
                    and abs(b.reached - d.reached) <= SAME_BUDGET * d.reached):
                found.append(Pair(d, b))
    return found


def _scores(row: Row) -> np.ndarray | None:
    random, expert = row.curve.levels.get(RANDOM), row.curve.levels.get(EXPERT)
    if random is None or expert is None or expert == random:
        return None
    return stats.normalised(row.ours, random, expert)


def _with(value: float, interval: tuple[float, float]) -> tuple[float, float, float]:
    return value, *interval


def aggregates(found: list[Pair]) -> list[Aggregate]:
    """Per baseline method, over one pair per task and budget (the rows with the most seeds)."""
    chosen: dict[tuple[str, str, int], Pair] = {}
    for pair in found:
        key = (pair.baseline.curve.method or "", pair.difo.task, int(round(pair.difo.reached, -3)))
        best = chosen.get(key)
        if best is None or (len(pair.difo.ours), len(pair.baseline.ours)) > (len(best.difo.ours),
                                                                          len(best.baseline.ours)):
            chosen[key] = pair
    by_method: dict[str, list[tuple[Pair, np.ndarray, np.ndarray]]] = defaultdict(list)
    for (method, _, _), pair in sorted(chosen.items()):
        ours, theirs = _scores(pair.difo), _scores(pair.baseline)
        if ours is not None and theirs is not None:
            by_method[method].append((pair, ours, theirs))
    out = []
    for method, of in sorted(by_method.items()):
        x, y = [s for _, s, _ in of], [s for _, _, s in of]
        out.append(Aggregate(method, [f"{p.difo.task} @ {steps_text(p.difo.reached)}" for p, _, _ in of],
                             _with(stats.iqm(x), stats.iqm_interval(x)),
                             _with(stats.iqm(y), stats.iqm_interval(y)),
                             _with(stats.probability_of_improvement(x, y), stats.improvement_interval(x, y))))
    return out
