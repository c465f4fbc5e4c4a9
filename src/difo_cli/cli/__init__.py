"""The ``difo`` command line: thin Typer commands over the library. Only this package prints,
and nothing outside it imports it (``tests/test_layout.py``).

``commands`` declares the commands; ``training`` and ``results`` hold what they orchestrate;
``render`` and ``progress`` draw tables and progress; ``checks`` and ``options`` read the
arguments; ``boundary`` turns errors into one line and an exit code."""

from difo_cli.cli.commands import app

__all__ = ["app"]
