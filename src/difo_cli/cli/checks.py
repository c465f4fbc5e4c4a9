"""Argument checks shared by the commands: each refuses a bad value with one line that names
the option and what to give instead (a DifoError), before anything is read or written."""

from __future__ import annotations

from pathlib import Path

from difo_cli.errors import DifoError, shorten

MAX_SEED = 2**31 - 1  # NumPy's global seed must be below 2**32; room for per-env offsets


def check_range(option: str, value: int | None, low: int, high: int | None = None,
                what: str = "") -> None:
    """A numeric option inside [low, high], or a DifoError naming it and the range."""
    if value is None or (value >= low and (high is None or value <= high)):
        return
    allowed = f"at least {low}" if high is None else f"{low} to {high:,}"
    raise DifoError(f"{option} {value}: give {allowed}" + (f" ({what})" if what else ""))


def check_seed(option: str, value: int | None) -> None:
    check_range(option, value, 0, MAX_SEED, "seeds are non-negative integers")


def check_seed_options(seeds: int | None, start_seed: int, seed: int | None, start_given: bool) -> None:
    """``--seeds N [--start-seed S]`` or ``--seed S``, with every seed in range."""
    if seeds is not None and seed is not None:
        raise DifoError("give either --seeds N or --seed S, not both")
    if seeds is None and start_given:
        raise DifoError("--start-seed S goes with --seeds N (seeds S..S+N-1); for one seed "
                        "give --seed S")
    check_range("--seeds", seeds, 1, what="the number of seeds to run")
    check_seed("--start-seed", start_seed)
    check_seed("--seed", seed)
    if seeds is not None and start_seed + seeds - 1 > MAX_SEED:
        raise DifoError(f"--start-seed {start_seed} --seeds {seeds}: the last seed would pass "
                        f"{MAX_SEED:,}; start lower")


def extension_budget(sets: list[str]) -> tuple[str, int] | None:
    """What ``--set`` may say beside ``--resume``: one larger budget to extend the run to,
    ``budget.env_steps=N`` or ``budget.batches=N``; anything else would make it another recipe."""
    from difo_cli.recipes import parse_override

    if not sets:
        return None
    parts, total = parse_override(sets[0])
    key = ".".join(parts)
    if len(sets) > 1 or key not in ("budget.env_steps", "budget.batches"):
        raise DifoError(f"--set {shorten(' '.join(sets))}: with --resume only one --set "
                        "budget.env_steps=N (or budget.batches=N) is taken, to extend the run; "
                        "anything else is another recipe: train that instead")
    if not isinstance(total, int) or isinstance(total, bool):
        raise DifoError(f"--set {shorten(sets[0])}: give a whole number, e.g. {key}=2000000")
    check_range(f"--set {key}", total, 1, what="the budget to extend the run to")
    return parts[1], total


def check_checkpoint(checkpoint: str, at_fractions: bool = False) -> None:
    import re

    if checkpoint in ("last", "best") or (at_fractions and re.fullmatch(r"at-[0-9]{2}pct", checkpoint)):
        return
    choices = "last, best or at-<NN>pct (e.g. at-20pct)" if at_fractions else "'last' or 'best'"
    raise DifoError(f"--checkpoint {shorten(checkpoint)}: choose {choices}")


def check_task(task: str) -> None:
    if len(task) > 100:
        raise DifoError(f"TASK {shorten(task)}: not a task name; run `difo tasks` for the list")


def check_out(option: str, path: Path) -> None:
    """An output path whose folder can be made: no file where a folder has to be."""
    if path.is_dir():
        raise DifoError(f"{option} {path}: is a folder; give a file name (or stem) inside it")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise DifoError(f"{option} {path}: {parent} is a file, not a folder; choose another path")
            break


def check_root(option: str, path: Path, write: bool = True) -> None:
    """``--runs``/``--datasets`` must be a folder (or not exist yet), not a file, and, where the
    command writes there (``write``), one this process can create and write in: tried for real
    (root passes every permission check, a read-only mount fails none), leaving nothing behind."""
    if path.exists() and not path.is_dir():
        raise DifoError(f"{option} {path}: is a file, not a folder; point it at a folder")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise DifoError(f"{option} {path}: {parent} is a file, not a folder; choose another path")
            break
    if not write:
        return
    import tempfile

    made = [p for p in (path, *path.parents) if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as err:
        raise DifoError(f"{option} {path}: cannot {'create' if made else 'write in'} it "
                        f"({err.strerror or type(err).__name__}); point it at a folder you can write in"
                        ) from None
    finally:
        for p in made:  # the probe leaves nothing: a refused command leaves no empty folders
            try:
                p.rmdir()
            except OSError:
                break


def check_launcher(launcher: str, address: str | None) -> None:
    if launcher not in ("local", "ray"):
        raise DifoError(f"--launcher {launcher!r}: choose local or ray")
    if address is not None and launcher != "ray":
        raise DifoError("--address is the Ray cluster's; add --launcher ray")
    if launcher == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise DifoError("--launcher ray: Ray is not installed; pip install -e \".[ray]\" "
                            "(or use --launcher local)")


def check_plot_choices(metric: str, curve: str) -> None:
    if metric not in ("auto", "success", "return"):
        raise DifoError(f"--metric {shorten(metric)}: choose success, return or auto")
    if curve not in ("train", "eval"):
        raise DifoError(f"--curve {shorten(curve)}: choose train (training episodes) or eval (eval.csv)")
