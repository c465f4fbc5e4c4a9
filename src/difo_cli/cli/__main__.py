"""``python -m difo_cli.cli``: the command line without its installed ``difo`` script."""

from difo_cli.cli import app

app()
