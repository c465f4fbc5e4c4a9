"""Reference levels drawn across learning curves (a random policy's success, the expert's
return, …): from ``--level NAME=VALUE`` options and from a ``levels.yaml`` beside the runs it
describes, so committed results redraw with their levels in one command.

``levels.yaml`` maps ``name: value`` (every panel) and/or ``panel: {name: value}`` (the panel
of that title, e.g. a task). Values are in the metric's units, success as a fraction. Per-panel
values win over every-panel ones of the same name, and options win over files."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from difo_cli.errors import DifoError, RunError, shorten

FILE_NAME = "levels.yaml"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9 _.+-]{0,39}")


@dataclass(frozen=True)
class Level:
    """One named value, and where it was given (for error messages)."""

    name: str
    value: float
    where: str


@dataclass(frozen=True)
class Levels:
    """Levels for every panel, and per panel title."""

    everywhere: dict[str, Level] = field(default_factory=dict)
    per_panel: dict[str, dict[str, Level]] = field(default_factory=dict)

    def then(self, other: Levels) -> Levels:
        """These levels with ``other``'s on top: a name ``other`` gives (for every panel or for
        this one) replaces this one's, per-panel values included."""
        panels = {p: {**{n: v for n, v in self.per_panel.get(p, {}).items() if n not in other.everywhere},
                      **other.per_panel.get(p, {})}
                  for p in {*self.per_panel, *other.per_panel}}
        return Levels({**self.everywhere, **other.everywhere}, panels)

    def of_panel(self, panel: str) -> list[Level]:
        return list({**self.everywhere, **self.per_panel.get(panel, {})}.values())


def _name(name: object, where: str, fix: str) -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise DifoError(f"{where}: level name {shorten(name)} is not a name (letters, digits, "
                        f"' _.+-', at most 40); {fix}")
    return name


def _value(value: object, where: str, fix: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise DifoError(f"{where}: {shorten(value)} is not a finite number; {fix}")
    return float(value)


def from_options(texts: list[str]) -> Levels:
    """``--level NAME=VALUE`` options, in order (a repeated name: the last wins)."""
    fix = "give NAME=VALUE, e.g. --level random=0.05 (success as a fraction)"
    found = {}
    for text in texts:
        where = f"--level {shorten(text)}"
        if "=" not in text:
            raise DifoError(f"{where}: no '='; {fix}")
        name, raw = (part.strip() for part in text.rsplit("=", 1))
        try:
            number: object = float(raw)
        except ValueError:
            number = raw
        level = Level(_name(name, where, fix), _value(number, where, fix), f"--level {name}")
        found[level.name] = level
    return Levels(found)


def from_file(path: Path) -> Levels:
    """A ``levels.yaml``, or a RunError naming it, the key and the fix."""
    fix = "give `name: number` (every panel) or `panel: {name: number}`"
    try:
        data: Any = yaml.safe_load(path.read_bytes().decode("utf-8"))
    except OSError as err:
        raise RunError(f"{path}: cannot read it ({err.strerror})") from None
    except (UnicodeDecodeError, yaml.YAMLError) as err:
        raise RunError(f"{path}: not YAML ({str(err).splitlines()[0]}); {fix}") from None
    if not isinstance(data, dict):
        raise RunError(f"{path}: not a YAML mapping; {fix}")
    everywhere, per_panel = {}, {}
    try:
        for key, value in data.items():
            if isinstance(value, dict):
                per_panel[str(key)] = {
                    _name(n, f"{path}: key '{key}'", fix): Level(
                        str(n), _value(v, f"{path}: key '{key}.{n}'", fix), str(path))
                    for n, v in value.items()}
            else:
                name = _name(key, str(path), fix)
                everywhere[name] = Level(name, _value(value, f"{path}: key '{name}'", fix), str(path))
    except DifoError as err:
        raise RunError(str(err)) from None
    return Levels(everywhere, per_panel)


def beside(folders: list[Path]) -> tuple[Levels, list[Path]]:
    """The levels of every ``levels.yaml`` directly in one of ``folders`` (later files win),
    and the files read."""
    files = [f / FILE_NAME for f in dict.fromkeys(folders) if (f / FILE_NAME).is_file()]
    levels = Levels()
    for path in files:
        levels = levels.then(from_file(path))
    return levels, files


def along(run: Path, roots: list[Path]) -> tuple[Levels, list[Path]]:
    """The levels of every ``levels.yaml`` from the folder given (one of ``roots``) that holds
    ``run`` down to the folder the run is in, nearer files winning, and the files read: each
    task's folder of committed results keeps its own levels."""
    folders = [run.parent]
    for root in roots:
        if run.parent.is_relative_to(root):
            parts = run.parent.relative_to(root).parts
            folders = [root.joinpath(*parts[:i]) for i in range(len(parts) + 1)]
            break
    return beside(folders)
