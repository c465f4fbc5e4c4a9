"""The error boundary of every command: a user's mistake is one line and exit 2, a usage error
one line too, and anything else (a bug) one line that says so, with the traceback in a log."""

from __future__ import annotations

import os
import shlex
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import typer
import typer.core

from difo_cli.cli.render import err_console, print_problem
from difo_cli.errors import DifoError, clip
from difo_cli.runfiles.stopping import RunStopped


def _click_exceptions() -> Any:
    """The click exception classes Typer raises: its vendored copy (Typer ≥ 0.20) or click."""
    import importlib

    try:
        return importlib.import_module("typer._click.exceptions")
    except ImportError:
        return importlib.import_module("click.exceptions")


class OneLineUsageErrors(typer.core.TyperGroup):
    """Typer's group, except that a usage error (an unknown option, a value of the wrong type)
    is one line like every other refusal, instead of a usage block and a boxed panel."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        import sys

        if not kwargs.get("standalone_mode", True) or len(args) > 3:
            return super().main(*args, **kwargs)
        exc = _click_exceptions()
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except exc.NoArgsIsHelpError as e:
            e.show()
            sys.exit(e.exit_code)
        except exc.UsageError as e:
            where = f"; see `{e.ctx.command_path} --help`" if e.ctx is not None else ""
            print_problem("error", e.format_message().rstrip(".") + where)
            sys.exit(e.exit_code)
        except exc.ClickException as e:
            e.show()
            sys.exit(e.exit_code)
        except typer.Abort:
            err_console.print("Aborted!", highlight=False)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


def crash_log_dir() -> Path:
    """Where an unexpected error's traceback goes (``DIFO_LOG_DIR``, default the temp folder),
    never the runs or datasets roots."""
    import tempfile

    return Path(os.environ.get("DIFO_LOG_DIR") or Path(tempfile.gettempdir()) / "difo-logs")


def _write_crash_log(err: BaseException) -> Path | None:
    import sys
    import time
    import traceback

    from difo_cli import __version__

    folder = crash_log_dir()
    path = folder / f"crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path.write_text(f"difo {__version__}\ncommand: {shlex.join(sys.argv)}\ncwd: {os.getcwd()}\n\n"
                        + "".join(traceback.format_exception(err)))
    except OSError:
        return None
    return path


@contextmanager
def user_errors() -> Iterator[None]:
    """Render a DifoError (bad input, a full disk) as one line and exit 2, and a run stopped by
    a signal as one line saying how to continue it, exit 128 + the signal. Anything else is a
    bug: one line that says so, with the traceback in a log file whose path it prints, and exit 1."""
    exc = _click_exceptions()
    try:
        yield
    except DifoError as err:
        print_problem("error", str(err))
        raise typer.Exit(2) from None
    except RunStopped as stop:
        print_problem("stopped", stop.message, colour="yellow")
        raise typer.Exit(stop.exit_code) from None
    except (typer.Exit, typer.Abort, exc.ClickException):
        raise
    except Exception as err:
        log = _write_crash_log(err)
        where = f"traceback in {log}" if log else "the traceback could not be written"
        print_problem("internal error (a bug in difo, not your input)",
                      f"{type(err).__name__}: {clip(str(err).splitlines()[0] if str(err) else '', 200)}"
                      f"; {where}; please report it with that file")
        raise typer.Exit(1) from None
