"""Errors a user can fix. The CLI (``difo_cli.cli``) renders them as one line and exits with code 2."""


class DifoError(Exception):
    """Base class: the message says what is wrong, where, and how to fix it."""


class RecipeError(DifoError):
    """A recipe file or a ``--set`` override is invalid."""


class TaskError(DifoError):
    """An unknown task or an environment that cannot be built."""


class DataError(DifoError):
    """A demonstration set is missing, malformed or does not fit the task."""


class RunError(DifoError):
    """A run directory is missing, incomplete or would be overwritten."""


class WriteError(DifoError):
    """A file could not be written: the disk is full, a file-size limit or quota was reached,
    or the folder is not writable. Files finished before are intact (every write is atomic or
    a whole line), so the fix is space, then the same command (a run: ``--resume``)."""


def clip(text: str, limit: int = 80) -> str:
    """``text`` cut to about ``limit`` characters, so that a message never echoes a huge input."""
    return text if len(text) <= limit else f"{text[: limit - 15]}… ({len(text):,} chars)"


def shorten(value: object, limit: int = 80) -> str:
    """``repr(value)``, clipped (see :func:`clip`)."""
    return clip(repr(value), limit)
