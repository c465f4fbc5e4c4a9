"""``python -m difo_cli``: the ``difo`` command line."""

from difo_cli.cli import app

app()
