"""Atomic file writes, shared by data sets, run directories and generated arrays, and the locks
that keep two processes from writing one run.

A write that fails (a full disk, a file-size limit, a read-only folder) leaves every file as it
was before it and raises a :class:`~difo_cli.errors.WriteError` naming the file and the cause."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import os
import shutil
import tempfile
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np

from difo_cli.errors import WriteError

_UMASK = os.umask(0)
os.umask(_UMASK)

_CAUSES = {
    errno.ENOSPC: "no space left on the device",
    errno.EFBIG: "file too large: a file-size limit (ulimit -f) was reached",
    errno.EDQUOT: "the disk quota is used up",
    errno.EROFS: "read-only file system",
    errno.EACCES: "permission denied",
}


def write_error(path: Path | str, err: OSError) -> WriteError:
    """``err``, raised while writing ``path``, as one line: the path and the cause."""
    cause = _CAUSES.get(err.errno or 0) or err.strerror or f"{type(err).__name__}: {err}"
    return WriteError(f"{path}: cannot write it ({cause}); files written before are intact")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write to a temporary file beside ``path``, then rename: readers never see half a file,
    and a failed write leaves the old file."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".tmp-{path.name}-")
    except OSError as err:
        raise write_error(path, err) from None
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp's 0600 would hide runs from other users (Ray)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as err:
        raise write_error(path, err) from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_file(path: Path, data: bytes | Callable[[IO[bytes]], None]) -> None:
    """Write ``data`` (bytes, or a function that writes to the open file) to ``path`` in a
    directory being built (see :func:`atomic_dir`); an OSError names ``path``, as a failed
    ``write()`` would not."""
    try:
        with open(path, "wb") as f:
            f.write(data) if isinstance(data, bytes) else data(f)
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(path)) from None


def append_line(path: Path, line: str) -> None:
    """Append ``line`` (ending in a newline) whole or not at all: a write cut short (a full disk,
    a signal) is truncated away, so the file only ever holds whole lines."""
    data = memoryview(line.encode())
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    except OSError as err:
        raise write_error(path, err) from None
    try:
        start = os.lseek(fd, 0, os.SEEK_END)
        try:
            while data:
                data = data[os.write(fd, data):]
        except BaseException as err:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, start)
            if isinstance(err, OSError):
                raise write_error(path, err) from None
            raise
    finally:
        os.close(fd)


def atomic_save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """A compressed ``.npz`` without pickled objects, written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, allow_pickle=False, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def atomic_dir(final: Path, write: Callable[[Path], None], previous: Path | None = None) -> None:
    """Build a directory next to ``final`` with ``write(tmp)`` and swap it into place only when
    complete: ``final`` is always either the old directory or the whole new one. With
    ``previous``, the old directory is kept there (replacing the one kept before), so that a
    reader finds a complete one in ``final`` or, for a moment during the swap, in ``previous``."""
    tmp = final.parent / f".tmp-{final.name}-{uuid.uuid4().hex[:8]}"
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        if not final.exists():
            os.replace(tmp, final)
            return
        old = final.parent / f".tmp-old-{final.name}-{uuid.uuid4().hex[:8]}"
        if previous is None:
            os.replace(final, old)
        else:
            if previous.exists():
                os.replace(previous, old)
            os.replace(final, previous)
        os.replace(tmp, final)
        if old.exists():
            shutil.rmtree(old)
    except OSError as err:
        raise _dir_write_error(err, tmp, final) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _dir_write_error(err: OSError, tmp: Path, final: Path) -> WriteError:
    """The error of a failed :func:`atomic_dir`, naming the file as it would have been named in
    ``final`` (not its temporary twin)."""
    where: str = str(final)
    if isinstance(err, shutil.Error) and err.args and isinstance(err.args[0], list) and err.args[0]:
        _, dst, why = err.args[0][0]  # copytree gathers (src, dst, reason) of each failed file
        return WriteError(f"{str(dst).replace(str(tmp), str(final))}: cannot write it ({why}); "
                          "files written before are intact")
    if err.filename is not None:
        where = str(err.filename).replace(str(tmp), str(final))
    return write_error(where, err)


# --------------------------------------------------------------------------- locks


def try_lock(path: Path, holder: str) -> int | None:
    """Lock ``path`` (``fcntl.flock``, exclusive) for as long as the returned descriptor stays
    open, or until this process ends however it ends (so a lock never goes stale); the file
    then names ``holder``. None when another process holds it."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as err:
        raise write_error(path, err) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    try:
        os.ftruncate(fd, 0)
        os.write(fd, holder.encode())
    except OSError:
        pass  # the lock holds without the note
    return fd


def held_by(path: Path) -> str | None:
    """Who holds the lock at ``path`` now, or None when nobody does (or there is no such file);
    looking changes nothing."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return lock_holder(path)
    finally:
        os.close(fd)  # (and with it the lock, if this took it)
    return None


def lock_holder(path: Path) -> str:
    """Who holds the lock at ``path``, as its holder wrote it."""
    try:
        return path.read_text().strip() or "another process"
    except (OSError, UnicodeDecodeError):
        return "another process"
