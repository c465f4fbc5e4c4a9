"""Options several commands share, and what the Typer context tells about the command line."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

DatasetsOpt = Annotated[Path, typer.Option("--datasets", envvar="DIFO_DATASETS",
                                           help="Root of the demo datasets (Minari root).")]
RunsOpt = Annotated[Path, typer.Option("--runs", envvar="DIFO_RUNS", help="Root of run directories.")]
LauncherOpt = Annotated[str, typer.Option(
    help="local (a process per run on this machine) or ray (Ray tasks on a cluster).")]
AddressOpt = Annotated[str | None, typer.Option(
    help="Ray cluster address for --launcher ray (default: RAY_ADDRESS or a local Ray).")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON (one object per row) for scripts.")]


def given(ctx: typer.Context, name: str) -> bool:
    """Whether the user gave the option ``name`` (not its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name in ("COMMANDLINE", "ENVIRONMENT")


def command_line(ctx: typer.Context) -> str:
    """The command as the user gave it (rebuilt from the parsed parameters, so it is the same
    under a test runner), recorded in datasets and runs."""
    words = ["difo", ctx.info_name or ""]
    for param in ctx.command.params:
        value = ctx.params.get(param.name or "")
        source = ctx.get_parameter_source(param.name or "")
        if source is None or source.name != "COMMANDLINE":
            continue
        if param.param_type_name == "argument":
            words += [str(v) for v in value] if isinstance(value, list | tuple) else [str(value)]
        elif isinstance(value, bool):
            words.append(param.opts[0] if value else (param.secondary_opts or [param.opts[0]])[0])
        else:
            for v in value if isinstance(value, list | tuple) else [value]:
                words += [param.opts[0], str(v)]
    return shlex.join(words)
