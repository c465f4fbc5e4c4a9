"""Sweeps: a grid of recipes × ``--set`` overrides × seeds, each point one run.

A spec (``format_version: 1``) names its recipes (paths relative to the spec file; an entry may
instead be ``{recipe: PATH, set: {key: value}, seeds: [...], name: NAME}``, overrides, seeds and
a recipe name of its own, for a set of runs whose budgets differ per task), a ``grid``
of override keys to value lists (their Cartesian product), ``variants`` (override sets taken
together, for values that only make sense as a pair, like a loss ratio) and the seeds. Each grid point gets
its own recipe name, ``<recipe name>-<key><value>…`` (budgets aside), so its runs land in their
own folder and plot as their own curve. Planning against the runs root makes a sweep resumable:
a point whose run finished is skipped, one that was stopped continues from its resume point.

Two points may name the same runs when their recipes differ only in the budget, the later one
larger: it extends the earlier one's runs (``difo train --resume RUN --set budget…``) once they
have finished, instead of training new ones, so a spec can take a run further later in its
order (issue 43: rows past the take-off extend earlier rows' runs).
"""

from __future__ import annotations

import itertools
import os
import re
import socket
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, NamedTuple

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from difo_cli import recipes
from difo_cli.analysis.recipe_keys import counted, flat_keys
from difo_cli.errors import RecipeError, RunError, clip, shorten
from difo_cli.recipes import Recipe
from difo_cli.runfiles.files import held_by, lock_holder, try_lock, write_error
from difo_cli.runfiles.layout import META, rate_here_or_committed
from difo_cli.runfiles.rundir import RunDir, copy_run_files

Seeds = Annotated[list[Annotated[int, Field(ge=0, lt=2**32)]], Field(min_length=1)]


class SweepEntry(BaseModel):
    """One recipe with overrides (``set``, tagged into its points' names like the grid's) and
    seeds (unset: the spec's) of its own. ``name``, when given, is its points' recipe name
    instead of the recipe's with the ``set`` tags (the grid's tags still follow it): an entry
    that spells out the settings its runs ran with, after its recipe file changed them, goes on
    naming those runs."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    recipe: str
    name: str | None = Field(default=None, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=200)
    set: dict[str, Any] = {}
    seeds: Seeds | None = None


class SweepSpec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    format_version: Literal[1] = 1
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=200)
    recipes: Annotated[list[str | SweepEntry], Field(min_length=1)]
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    variants: Annotated[list[dict[str, Any]], Field(min_length=1)] = [{}]
    seeds: Seeds = [0]

    def entries(self) -> list[SweepEntry]:
        return [SweepEntry(recipe=r) if isinstance(r, str) else r for r in self.recipes]


class GridPoint(NamedTuple):
    recipe: Recipe
    overrides: tuple[str, ...]
    seeds: list[int]


@dataclass(frozen=True)
class SweepPoint:
    """One run of the sweep and what the sweep does with it: ``train`` a new run; ``resume`` a
    stopped one (to this point's budget); ``extend`` a finished one to this point's larger
    budget, ``run``, or, when ``after`` is set, the run that point (an index into the plan)
    trains; ``skip`` one that is at or past this point's budget. A finished run with no resume
    point (a copy of record put back) is not extended but trained again from the start,
    ``train`` with ``again`` naming it; it stays, as the run of the points it reached."""

    recipe: Recipe
    seed: int
    overrides: tuple[str, ...]
    action: Literal["train", "resume", "extend", "skip", "running"]
    run: Path | None = None
    after: int | None = None
    new_budget: bool = False  # the run goes on to this point's budget, not its recipe's
    again: Path | None = None  # ``train``: the finished run with no resume point to extend it from

    @property
    def budget(self) -> tuple[str, int] | None:
        """The budget a resumed or extended run goes on to, where it is not the run's own."""
        return (self.recipe.budget.unit, self.recipe.budget.total) if self.new_budget else None


def load_spec(path: Path) -> SweepSpec:
    if not path.is_file():
        raise RecipeError(f"{path}: sweep spec not found; the shipped ones are in recipes/sweeps/")
    raw = recipes.read_yaml(path, "sweep spec")
    try:
        return SweepSpec.model_validate(raw)
    except ValidationError as err:
        e = err.errors()[0]
        key = clip(".".join(str(p) for p in e["loc"]), 60)
        raise RecipeError(f"{path}: key '{key}': {e['msg']} (got {shorten(e.get('input'))}); keys "
                          "are format_version, name, recipes, grid, variants, seeds") from None


def _override(key: str, value: Any) -> str:
    return f"{key}={yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}"


def _tag(overrides: tuple[str, ...]) -> str:
    """``("demos.n_trajectories=25",)`` → ``n_trajectories25``. The budget is left out: it says
    how far a recipe runs, not which recipe it is, so one point at a larger budget names the
    same runs as the same point at a smaller one."""
    parts = []
    for text in overrides:
        key, value = text.split("=", 1)
        if key.startswith("budget."):
            continue
        parts.append(re.sub(r"[^A-Za-z0-9_.]+", "", f"{key.rsplit('.', 1)[-1]}{value}"))
    return "-".join(parts)


def grid_points(spec: SweepSpec, spec_path: Path, extra: tuple[str, ...] = ()) -> list[GridPoint]:
    """Every (recipe, overrides, seeds) of the sweep, validated before anything runs; ``extra``
    (``--set``) applies to every point, under the entries' and the grid's own keys."""
    keys = list(spec.grid)
    combos = [tuple(_override(k, v) for k, v in variant.items())
              + tuple(_override(k, v) for k, v in zip(keys, values, strict=True))
              for variant in spec.variants
              for values in itertools.product(*(spec.grid[k] for k in keys))]
    points = []
    for entry in spec.entries():
        path = (spec_path.parent / entry.recipe).resolve()
        base = recipes.load(path)
        own = tuple(_override(k, v) for k, v in entry.set.items())
        for combo in combos:
            overrides = own + combo
            tag = _tag(combo if entry.name else overrides)
            stem = entry.name or base.name
            name = f"{stem}-{tag}" if tag else stem
            recipe = recipes.load(path, [*extra, *overrides, f"name={name}"])
            points.append(GridPoint(recipe, overrides, list(entry.seeds or spec.seeds)))
    _check_shared_names(points, spec_path)
    return points


def _check_shared_names(points: list[GridPoint], spec_path: Path) -> None:
    """Points of one name must be one recipe at growing budgets (the later extends the earlier)."""
    first: dict[str, GridPoint] = {}
    for point in points:
        name = point.recipe.name
        earlier = first.get(name)
        first[name] = point
        if earlier is None:
            continue
        if _differing_keys(earlier.recipe, point.recipe):
            raise RecipeError(f"{spec_path}: two grid points share the recipe name {name}; give the "
                              "recipes different names")
        if point.recipe.budget.total <= earlier.recipe.budget.total:
            raise RecipeError(f"{spec_path}: {name} comes again at budget {point.recipe.budget.total:,}, "
                              f"not past the {earlier.recipe.budget.total:,} before it; a later point "
                              "of the same recipe extends the earlier one's runs, so give it the "
                              "larger budget")


def plan(spec: SweepSpec, spec_path: Path, runs_root: Path, extra: tuple[str, ...] = (),
         running_ok: bool = False, grid: list[GridPoint] | None = None) -> list[SweepPoint]:
    """What the sweep does with each of its runs, from what the runs root holds now (``grid``:
    its points, when the caller resolved them already). A run that is being trained is an
    error, unless ``running_ok`` (for ``--status``): then its point is ``running``, and the
    points after it wait for it as for a run this sweep trains."""
    out: list[SweepPoint] = []
    chains: dict[tuple[str, int], _Chain] = {}
    for recipe, overrides, seeds in grid if grid is not None else grid_points(spec, spec_path, extra):
        existing = _runs_by_seed(runs_root / recipe.name)
        for seed in seeds:
            chain = chains.get((recipe.name, seed))
            if chain is None:
                chain = chains[(recipe.name, seed)] = _Chain.of(existing.get(seed, []), recipe, seed,
                                                                running_ok)
            out.append(chain.next_point(recipe, seed, overrides, len(out)))
    return out


@dataclass
class _Chain:
    """The run of one (recipe name, seed) as the plan goes through its points: the run there is,
    the budget its recipe (or the last point planned for it) gives, how far it got, and whether
    it has finished there; and ``covering``, a finished run with no resume point that a later
    point could not extend, so trained again from the start: it still serves the points up to
    its own budget."""

    run: RunDir | None
    target: int
    progress: int
    finished: bool
    index: int | None = None  # the point of the plan that trains, resumes or extends it last
    running: bool = False
    covering: RunDir | None = None

    @classmethod
    def of(cls, runs: list[RunDir], recipe: Recipe, seed: int, running_ok: bool = False) -> _Chain:
        """The run a sweep goes on with: the newest, running, finished or with a resume point.
        An extension keeps its run's folder, so a run begun after the newest finished one is
        that one trained again to a larger budget (it had no resume point), and the finished
        one covers the points up to its budget."""
        running = [r for r in runs if r.status() == "running"]
        finished = [r for r in runs if r.status() == "finished"]
        done = _same_recipe(finished[-1], recipe) if finished else None
        later = [r for r in runs if _begun_after(r, done)]
        if running and running_ok:
            run = _same_recipe(running[-1], recipe)
            return cls(run, run.recipe().budget.total, run.progress(), False, running=True,
                       covering=done if _begun_after(run, done) else None)
        if running:
            raise RunError(f"{recipe.name} seed {seed} is running already; wait for it or stop it")
        resumable = [r for r in later if r.status() in ("stopped", "failed") and r.has_resume_point()]
        if resumable:
            run = _same_recipe(resumable[-1], recipe)
            return cls(run, run.recipe().budget.total, run.progress(), False, covering=done)
        if done is not None:
            total = done.recipe().budget.total
            return cls(done, total, total, True)
        return cls(None, 0, 0, False)

    def past(self, total: int) -> bool:
        """Whether the run is (or will be, by the points planned so far) at or past ``total``
        when this point comes: finished there, or stopped past it on its way to a larger budget."""
        if self.index is not None or self.finished:
            return self.target >= total
        return self.run is not None and self.progress >= total and self.target > total

    def next_point(self, recipe: Recipe, seed: int, overrides: tuple[str, ...], index: int) -> SweepPoint:
        total = recipe.budget.total
        if self.covering is not None and self.covering.recipe().budget.total >= total:
            return SweepPoint(recipe, seed, overrides, "skip", self.covering.path)
        path = None if self.run is None else self.run.path
        if self.past(total):
            return SweepPoint(recipe, seed, overrides, "skip", path)
        if self.running and self.index is None:  # the first point the run being trained now serves
            self.index = index
            return SweepPoint(recipe, seed, overrides, "running", path)
        if self.index is not None:  # an earlier point of this sweep trains the run first
            point = SweepPoint(recipe, seed, overrides, "extend", after=self.index, new_budget=True)
        elif self.run is None:
            point = SweepPoint(recipe, seed, overrides, "train")
        elif self.finished and not self.run.has_resume_point():
            point = SweepPoint(recipe, seed, overrides, "train", again=self.run.path)
            self.covering = self.run
        else:
            point = SweepPoint(recipe, seed, overrides, "extend" if self.finished else "resume", path,
                               new_budget=self.target != total)
        self.target, self.index = total, index
        return point


@dataclass(frozen=True)
class CommittedRun:
    """A copy of record of one (recipe name, seed) of a sweep that the runs root lacks, and what
    a sweep does with it: ``restore`` it (``target``), or ``why`` it is trained again instead."""

    name: str
    seed: int
    copy: RunDir
    target: Path
    why: str | None = None  # None: restored


def committed_runs(grid: list[GridPoint], runs_root: Path, committed: Path) -> list[CommittedRun]:
    """The copies of record (``difo copy-results``: small files, no checkpoints) under
    ``<committed>/<task>/<name>/`` of the runs a sweep has points for and the runs root has not
    (a machine replaced, its run directories gone): per recipe name and seed, the newest finished
    copy is restored when it ran the recipe the sweep gives now, so the sweep skips the points it
    has reached instead of training it again; a later point that takes it further finds no
    resume point in it and trains that run again from the start when its turn comes. A copy that
    stopped short has no resume point to go on from; it stays where it is."""
    chains = {(recipe.name, seed): recipe for recipe, _, seeds in grid for seed in seeds}
    out = []
    for (name, seed), recipe in chains.items():
        if _runs_by_seed(runs_root / name).get(seed):
            continue
        copies = _runs_by_seed(committed / recipe.task / name).get(seed, [])
        if not copies:
            continue
        ranked = sorted(copies, key=lambda r: (r.status() == "finished", str(r.meta().get("started", ""))))
        copy = ranked[-1]
        target = runs_root / name / copy.path.name
        state, reached, ran = copy.status(), copy.progress(), copy.recipe()
        why = None
        if changed := _differing_keys(ran, recipe):
            why = f"it ran another recipe than the sweep now gives (keys {', '.join(changed[:3])})"
        elif state != "finished":
            why = f"{state} at {reached:,} of {ran.budget.total:,}, and a copy keeps no resume point"
        out.append(CommittedRun(name, seed, copy, target, why))
    return out


def restore(found: Iterable[CommittedRun]) -> None:
    """Copy the restorable ones back into the runs root, each whole or not at all."""
    for item in found:
        if item.why is None:
            copy_run_files(item.copy, item.target)


SWEEP_LOCK = ".sweep.lock"


def check_not_swept(runs_root: Path, names: Iterable[str]) -> None:
    """Refuse, writing nothing, when another sweep holds one of these grid points (see
    :func:`hold`): the same spec started twice."""
    for name in sorted(set(names)):
        holder = held_by(runs_root / name / SWEEP_LOCK)
        if holder is not None:
            raise _swept(runs_root / name, holder)


def _swept(folder: Path, holder: str) -> RunError:
    return RunError(f"{folder} is being swept already, by {holder}; wait for that sweep to end or stop "
                    "it, then run this one again (finished runs are skipped, stopped ones resume)")


@contextmanager
def hold(runs_root: Path, names: Iterable[str]) -> Iterator[None]:
    """Hold ``<runs>/<name>/.sweep.lock`` of every grid point while the sweep runs (the locks
    go when its process ends, however it ends), so that a second sweep of the same points, the
    same spec started twice, is refused in one line instead of training them again beside it."""
    held: list[int] = []
    holder = f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%dT%H:%M:%S%z')}"
    try:
        for name in sorted(set(names)):
            folder = runs_root / name
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise write_error(folder, err) from None
            fd = try_lock(folder / SWEEP_LOCK, holder)
            if fd is None:
                raise _swept(folder, lock_holder(folder / SWEEP_LOCK))
            held.append(fd)
        yield
    finally:
        for fd in held:
            os.close(fd)


def _differing_keys(a: Recipe, b: Recipe) -> list[str]:
    """The keys in which two recipes compute differently, their budgets aside."""
    one, two = flat_keys(a.model_dump(mode="json")), flat_keys(b.model_dump(mode="json"))
    return sorted(k for k in one.keys() | two.keys()
                  if counted(k) and not k.startswith("budget.") and one.get(k) != two.get(k))


def _begun_after(run: RunDir, done: RunDir | None) -> bool:
    """Whether ``run`` was begun after the finished run ``done`` (or there is none): a run's
    folder name ends in its start time, and the runs of one seed differ only there."""
    return done is None or run.path.name > done.path.name


def _same_recipe(run: RunDir, recipe: Recipe) -> RunDir:
    """The run, if it ran the recipe the sweep resolves now, budgets aside: one that predates an
    edit of its recipe file would be skipped, or resumed with the old recipe, under the new one's
    name."""
    ran_recipe = run.recipe()
    changed = _differing_keys(ran_recipe, recipe)
    ran = flat_keys(ran_recipe.model_dump(mode="json"))
    now = flat_keys(recipe.model_dump(mode="json"))
    if changed:
        shown = ", ".join(f"{k}: {ran.get(k, '-')} -> {now.get(k, '-')}" for k in changed[:3])
        more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
        raise RunError(f"{run.path / 'recipe.yaml'}: ran another recipe than the sweep now gives "
                       f"{recipe.name} ({shown}{more}); move that run out of {run.path.parent}, "
                       "or rename the recipe, then run the sweep again")
    return run


def _runs_by_seed(folder: Path) -> dict[int, list[RunDir]]:
    found: dict[int, list[RunDir]] = {}
    if folder.is_dir():
        for path in sorted(p.parent for p in folder.glob(f"*/{META}")):
            run = RunDir(path)
            found.setdefault(run.seed(), []).append(run)
    return found


@dataclass(frozen=True)
class PointStatus:
    """Where one run of a sweep stands (``difo sweep SPEC --status``)."""

    STATES: ClassVar[tuple[str, ...]] = ("finished", "running", "stopped", "failed")

    point: SweepPoint
    state: Literal["finished", "running", "stopped", "failed", "pending"]
    progress: int  # env steps (or batches) the run has reached
    remaining: int  # the steps this point still trains (0 for a point skipped)
    rate: float | None  # its recent env steps (batches) per second; None before two rows
    eta_s: float | None  # to this point's budget at ``rate`` (or a sibling run's); None: unknown
    timed_elsewhere: bool = False  # ``eta_s`` is at a committed run's rate, on its own machine


def status(points: list[SweepPoint], runs_root: Path, committed: Path | None = None) -> list[PointStatus]:
    """Each point's state, progress, recent rate and time to its budget; a run not started yet
    takes the rate of another seed of its recipe, else that of the newest run of its task and
    method under the root, else under ``committed`` (a clone's ``docs/results``: another
    machine's rate, flagged), as ``difo train`` times its plan."""
    latest: dict[tuple[str, int], RunDir] = {}
    for name in {pt.recipe.name for pt in points}:
        for seed, runs in _runs_by_seed(runs_root / name).items():
            latest[(name, seed)] = runs[-1]
    rates: dict[str, float] = {}  # a recipe's, from its runs of any seed
    for (name, _), found in sorted(latest.items()):
        rate = found.recent_rate()
        if rate is not None:
            rates.setdefault(name, rate)
    elsewhere: dict[tuple[str, str], tuple[float, bool] | None] = {}  # a task and method's: rate, committed

    def rate_of(recipe: Recipe) -> tuple[float, bool] | None:
        if recipe.name in rates:
            return rates[recipe.name], False
        key = (recipe.task, recipe.method.name)
        if key not in elsewhere:
            timed = rate_here_or_committed(runs_root, committed, *key)
            elsewhere[key] = None if timed is None else (timed[0], timed[2])
        return elsewhere[key]

    out = []
    for pt in points:
        run = RunDir(pt.run) if pt.run is not None else latest.get((pt.recipe.name, pt.seed))
        progress = run.progress() if run is not None and pt.action != "train" else 0
        if pt.after is not None:  # it starts where the point before it leaves the run
            progress = points[pt.after].recipe.budget.total
        state: Any = "pending"
        if run is not None and (pt.action != "extend" or pt.after is None) and pt.again is None:
            found_state = run.status()
            state = found_state if found_state in PointStatus.STATES else "pending"
        rate = run.recent_rate() if run is not None and state != "pending" else None
        known = (rate, False) if rate is not None else rate_of(pt.recipe)
        remaining = 0 if pt.action == "skip" else max(0, pt.recipe.budget.total - progress)
        eta = remaining / known[0] if known else (0.0 if remaining == 0 else None)
        out.append(PointStatus(pt, state, progress, remaining, rate, eta,
                               known is not None and known[1] and remaining > 0))
    return out
