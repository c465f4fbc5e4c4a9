"""The DIFO paper's learning curves as data, in difo's names and units: Fig. 3 (eight tasks) and
Fig. 4 (AntMaze with 200/100/50/25 demos), read exactly from the authors' vector figures.
``paper/curves.yaml`` holds their provenance (what the band is, that they are smoothed, the
units) and the map from the paper's panel and legend names to difo's tasks and methods.

Success is drawn in percent and returned here as a fraction, difo's unit. The curves are kept
as drawn, x = 0 vertex included (the figures draw it; it is not a logged point, so nothing is
compared before the panel's first logged point), and no value is extrapolated past the last."""

from __future__ import annotations

import csv
import functools
import io
import json
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any, Literal

import numpy as np
import yaml

SPEC = "curves.yaml"
DEPARTURES = "departures.yaml"
# A budget this close past a curve's last point is read at it: the figures end a hair before
# their last tick (998.4k of PointMaze's 1M), which is the same budget, not an extrapolation.
END_TOLERANCE = 0.005
Verdict = Literal["inside", "above", "below"]


def _data(name: str) -> str:
    return (resources.files("difo_cli.analysis") / "paper" / name).read_text(encoding="utf-8")


@functools.cache
def spec() -> dict[str, Any]:
    """``paper/curves.yaml``: provenance, figures, the panel and method maps, what has no curve."""
    loaded: dict[str, Any] = yaml.safe_load(_data(SPEC))
    return loaded


def departures() -> list[dict[str, Any]]:
    """The shipped recipes' declared departures (``paper/departures.yaml``: ``recipes`` globs,
    ``{a,b}`` alternatives expanded, ``key``, ``recipe``, ``reason``, and ``paper``, the paper's
    value, or ``authors``, the authors' code's where the paper does not say), the one list that
    ``tests/test_paper_hyperparameters.py`` holds true against the recipes. ``earlier_recipes``
    (expanded the same way, empty unless given) are recipe files that held ``recipe`` until they
    took the other value: their older runs that hold it still depart."""
    loaded = yaml.safe_load(_data(DEPARTURES))
    found: list[dict[str, Any]] = [*loaded["departures"], *loaded["authors"]]
    return [{**entry, **{key: [g for pattern in entry.get(key, []) for g in _alternatives(pattern)]
                         for key in ("recipes", "earlier_recipes")}}
            for entry in found]


def _alternatives(pattern: str) -> list[str]:
    """``recipes/{a,b}/x.yaml`` → ``recipes/a/x.yaml``, ``recipes/b/x.yaml`` (no nesting)."""
    start = pattern.find("{")
    if start < 0:
        return [pattern]
    end = pattern.index("}", start)
    return [g for choice in pattern[start + 1:end].split(",")
            for g in _alternatives(pattern[:start] + choice + pattern[end + 1:])]


@dataclass(frozen=True)
class Band:
    """The paper's mean and its band (mean ± 1 std over 5 seeds) at some steps, in difo's units."""

    mean: float
    low: float
    high: float

    def verdict(self, value: float) -> Verdict:
        """Where ``value`` lies against the band (its edges count as inside)."""
        return "above" if value > self.high else "below" if value < self.low else "inside"


@dataclass(frozen=True)
class PaperCurve:
    """One method's curve in one panel of the paper: ``mean``, ``low`` and ``high`` (the band) at
    ``steps`` (env steps), in difo's units; ``flat`` for a reference line (BC, Expert)."""

    task: str
    method: str
    panel: str
    figure: str
    demos: int
    metric: str
    steps: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    flat: bool
    first_logged: float  # the panel's first logged env step (the x = 0 vertex is drawn, not data)
    interval: float  # env steps between two of the panel's logged points
    variant: str = ""  # an ablation figure's curve: its legend entry (``n=5``)

    @property
    def last_step(self) -> float:
        return float(self.steps[-1])

    @property
    def source(self) -> str:
        """``Fig. 3, AntMaze`` style (an ablation's: ``Fig. 8, PointMaze, n=5``): where in the
        paper this curve is."""
        panel = spec()["panels"][self.panel]
        figures = {**spec()["figures"], **spec()["ablations"]["figures"]}
        where = f"{figures[self.figure]['title'].split(' (')[0]}, {panel['title']}"
        return where + (f", {self.variant.removeprefix('lambda_MSE:lambda_BCE=')}" if self.variant else "")

    def reaches(self, step: float) -> bool:
        """Whether the curve covers ``step`` without extrapolating (a flat line covers any step)."""
        return self.flat or step <= self.last_step * (1 + END_TOLERANCE)

    def logged(self, step: float) -> bool:
        """Whether ``step`` is at or after the panel's first logged point (a flat line: always)."""
        return self.flat or step >= self.first_logged

    def band_at(self, steps: np.ndarray) -> Band:
        """The band averaged at ``steps`` (each interpolated between the plotted vertices, and
        held at the last one within :data:`END_TOLERANCE`); the caller checks :meth:`reaches`."""
        at = np.minimum(np.asarray(steps, dtype=float), self.last_step)
        return Band(*(float(np.mean(np.interp(at, self.steps, y))) for y in (self.mean, self.low, self.high)))

    def clipped(self, end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``steps, mean, low, high`` up to ``end`` (a panel's x range), never past the curve's
        last point; a flat line spans [0, end]."""
        if self.flat:
            x = np.array([0.0, end])
        else:
            x = self.steps[self.steps <= end]
            if end < self.last_step and x[-1] < end:  # the panel ends between two vertices
                x = np.append(x, end)
        return x, np.interp(x, self.steps, self.mean), np.interp(x, self.steps, self.low), np.interp(
            x, self.steps, self.high)


@dataclass(frozen=True)
class Match:
    """The paper's curve for a task, method and demo count, or why there is none (``note``)."""

    curve: PaperCurve | None
    note: str = ""


def _vertex(row: dict[str, str]) -> tuple[float, float, float, float]:
    """A plotted vertex of a curve CSV: env steps, mean, band low, band high."""
    return float(row["env_steps"]), float(row["mean"]), float(row["band_low"]), float(row["band_high"])


def _read(figure: str, file: str) -> list[PaperCurve]:
    panels, methods, flat = spec()["panels"], spec()["methods"], set(spec()["flat"])
    rows: dict[tuple[str, str], list[tuple[float, float, float, float]]] = {}
    for row in csv.DictReader(io.StringIO(_data(file))):
        rows.setdefault((row["task"], row["method"]), []).append(_vertex(row))
    data_of = {key: np.array(sorted(points)) for key, points in rows.items()}
    # The panel's first logged point and logging interval, from its DIFO curve's vertices past
    # x = 0 (other curves collapse straight stretches into fewer vertices: Kitchen's GAIfO is one
    # segment from (0, 0) to 3.65M; their first vertex is not their first logged point).
    first, interval = {}, {}
    for (panel, legend), data in data_of.items():
        if legend == "DIFO":
            logged = data[data[:, 0] > 0, 0]
            first[panel], interval[panel] = float(logged[0]), float(np.median(np.diff(logged)))
    found = []
    for (panel, legend), data in data_of.items():
        info = panels[panel]
        scale = 0.01 if info["metric"] == "success" else 1.0
        found.append(PaperCurve(
            task=info["task"], method=methods[legend], panel=panel, figure=figure, demos=int(info["demos"]),
            metric=info["metric"], steps=data[:, 0], mean=data[:, 1] * scale, low=data[:, 2] * scale,
            high=data[:, 3] * scale, flat=legend in flat, first_logged=first[panel],
            interval=interval[panel]))
    return found


@functools.cache
def curves() -> tuple[PaperCurve, ...]:
    """Every curve of Fig. 3 and Fig. 4."""
    return tuple(c for figure, info in spec()["figures"].items() for c in _read(figure, info["file"]))


@functools.cache
def ablation_curves() -> tuple[PaperCurve, ...]:
    """Every curve of the ablation figures (Expert lines aside), each with its own first logged
    point and interval, on the task its variant ran (the stochastic AntMaze: antmaze-noisy)."""
    info = spec()["ablations"]
    panels = spec()["panels"]
    rows: dict[tuple[str, str, str], list[tuple[float, float, float, float]]] = {}
    for row in csv.DictReader(io.StringIO(_data(info["file"]))):
        if row["variant"] != "Expert":
            rows.setdefault((row["figure"], row["task"], row["variant"]), []).append(_vertex(row))
    found = []
    for (figure, panel, variant), points in rows.items():
        data = np.array(sorted(points))
        logged = data[data[:, 0] > 0, 0]
        scale = 0.01 if panels[panel]["metric"] == "success" else 1.0
        task = info["figures"][figure]["variants"][variant].get("task", panels[panel]["task"])
        found.append(PaperCurve(
            task=task, method="difo", panel=panel, figure=figure, demos=int(panels[panel]["demos"]),
            metric=panels[panel]["metric"], steps=data[:, 0], mean=data[:, 1] * scale,
            low=data[:, 2] * scale, high=data[:, 3] * scale, flat=False, first_logged=float(logged[0]),
            interval=float(np.median(np.diff(logged))), variant=variant))
    return tuple(found)


def _holds(keys: dict[str, str], key: str, wanted: Any) -> bool:
    """Whether the flat recipe ``keys`` (JSON text) hold ``wanted`` at ``key`` (numbers equal
    to float precision)."""
    if key not in keys:
        return False
    value = json.loads(keys[key])
    if isinstance(wanted, bool) or isinstance(value, bool):
        return value is wanted
    if isinstance(wanted, int | float) and isinstance(value, int | float):
        return math.isclose(value, wanted, rel_tol=1e-9, abs_tol=1e-12)
    return bool(value == wanted)


def ablation(task: str, method: str, keys: dict[str, str]) -> PaperCurve | None:
    """The ablation curve a DIFO run on ``task`` with recipe ``keys`` was run as: a variant whose
    every key the recipe holds and that is not its panel's default (at the default the run is
    Fig. 3's)."""
    if method != "difo":
        return None
    figures = spec()["ablations"]["figures"]
    for curve in ablation_curves():
        variants = figures[curve.figure]["variants"]
        if curve.task != task or curve.variant == figures[curve.figure]["default"].get(curve.panel):
            continue
        if all(_holds(keys, k, v) for k, v in variants[curve.variant].items() if k != "task"):
            return curve
    return None


def find(task: str, method: str, demos: int | None, keys: dict[str, str] | None = None) -> Match:
    """The paper's curve of ``method`` on ``task`` with ``demos`` demonstrations (Fig. 3 where it
    has that count, else Fig. 4); ``demos`` None takes the paper's main count. With the runs'
    recipe ``keys``, a DIFO run of an ablation's variant gets that variant's curve."""
    found = ablation(task, method, keys or {})
    if found is not None:
        return Match(found)
    missing = spec()["no_curve"]
    if task in missing["tasks"]:
        return Match(None, f"no paper curve for {task}: {missing['tasks'][task]}")
    if method in missing["methods"]:
        return Match(None, f"no paper curve for {method}: {missing['methods'][method]}")
    of_task = [c for c in curves() if c.task == task]
    if not of_task:
        return Match(None, f"no paper curve for {task}: the paper has no panel of it")
    counts = sorted({c.demos for c in of_task}, reverse=True)
    wanted = [c for c in of_task if c.demos == demos] if demos is not None else [
        c for c in of_task if c.figure == "fig3"]
    if not wanted:
        return Match(None, f"no paper curve for {task} with {demos} demos (the paper's: "
                           f"{', '.join(map(str, counts))})")
    chosen = [c for c in wanted if c.method == method]
    if not chosen:
        return Match(None, f"no paper curve for {method} on {task} (the paper draws "
                           f"{', '.join(sorted({c.method for c in wanted}))})")
    return Match(min(chosen, key=lambda c: c.figure))  # Fig. 3 before Fig. 4
