"""Stopping a run on SIGTERM or Ctrl-C (SIGINT) without losing what it did since its last
resume point (a logout or a shutdown sends SIGTERM to every process of the session).

The first signal only asks: the trainer stops at its next safe point (the start of a rollout,
between BC's batches, between BCO's iterations), writes a resume point there and raises
:class:`RunStopped`. If no safe point comes within the grace time (a long evaluation, a huge
replay buffer to write), :class:`LateStop` is raised at once, wherever the process is; a trainer
that holds a copy of its last safe point's resume point (a PPO run, whose safe points are
minutes apart) writes that one then. A second signal raises :class:`RunStopped` at once and
writes nothing, as the default handlers would stop it; the previous resume point is whole,
since every write is atomic.

Handlers are installed only by :func:`stop_on_signals` (the CLI and the launcher's workers), so
code that trains in a library call or a test keeps Python's defaults.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

GRACE_S = 10.0  # a safe point (and its resume point) within this long after the first signal
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunStopped(BaseException):
    """A run stopped on a signal: at a safe point, ``step`` being where its resume point was
    written, or without one (``step`` None), ``why`` saying why not. A BaseException, like
    KeyboardInterrupt, so that ``except Exception`` in training code lets it through.
    ``message`` is the line to print, filled in by whoever knows the run."""

    def __init__(self, signum: int, step: int | None = None, why: str = "") -> None:
        super().__init__(signal.Signals(signum).name, step, why)
        self.signum, self.step, self.why = signum, step, why
        self.message = f"by {self.signal_name}" + (f" ({why})" if why else "")

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + its number."""
        return 128 + self.signum


class LateStop(RunStopped):
    """No safe point came within the grace time after the first signal."""


_asked: int | None = None  # the signal that asked for a stop, once one has
_signalled = False  # a signal reached this process itself (not only a launcher's request)
_grace_s: float | None = GRACE_S


def requested() -> int | None:
    """The signal that asked this process to stop (None: none has)."""
    return _asked


def ask(signum: int) -> None:
    """Ask for a stop at the next safe point, as a first signal does (a launcher calls it for
    its workers), and start the grace time. Asking again changes nothing."""
    global _asked
    if _asked is not None:
        return
    _asked = signum
    if _grace_s is not None:
        signal.setitimer(signal.ITIMER_REAL, _grace_s)


def at_safe_point(step: int | None) -> RunStopped:
    """What a trainer raises at the safe point after it wrote its resume point at ``step``; the
    grace timer is stopped, so that recording the stop is not cut short."""
    signal.setitimer(signal.ITIMER_REAL, 0)
    return RunStopped(_asked or signal.SIGTERM, step, "" if step is not None else "before its first step")


def _on_signal(signum: int, frame: Any) -> None:
    global _signalled
    if _signalled:
        # The stop is now: the first signal's grace timer must not cut short its recording.
        signal.setitimer(signal.ITIMER_REAL, 0)
        raise RunStopped(signum, why="a second signal")
    _signalled = True
    ask(signum)


def _on_deadline(signum: int, frame: Any) -> None:
    raise LateStop(_asked or signal.SIGTERM, why=f"no safe point within {_grace_s:g} s")


@contextmanager
def stop_on_signals(grace_s: float | None = GRACE_S) -> Iterator[None]:
    """SIGINT and SIGTERM ask for a stop (see the module) while inside; ``grace_s`` None: no
    deadline (a launcher, which waits for its workers instead). Outside the main thread, where
    Python cannot handle signals, nothing changes."""
    global _asked, _signalled, _grace_s
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {s: signal.getsignal(s) for s in (*SIGNALS, signal.SIGALRM)}
    _asked, _signalled, _grace_s = None, False, grace_s
    for s in SIGNALS:
        signal.signal(s, _on_signal)
    signal.signal(signal.SIGALRM, _on_deadline)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        for s, handler in saved.items():
            signal.signal(s, handler)
        _asked, _signalled, _grace_s = None, False, GRACE_S


def watch(flag: Any, poll_s: float = 0.2) -> None:
    """Ask for a stop when ``flag.value`` (a ``multiprocessing.Value`` the launcher sets to
    the signal it received) becomes non-zero: a stop asked for on a worker's behalf, which is
    not a signal of its own, so a signal that reaches the worker too does not count twice."""

    def poll() -> None:
        while not flag.value:
            time.sleep(poll_s)
        ask(int(flag.value))

    threading.Thread(target=poll, name="difo-stop-watch", daemon=True).start()
