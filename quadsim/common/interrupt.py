"""SIGINT and SIGTERM as an exception, so a long job stops at once and says what it kept.

:func:`stop_on_signals` turns both signals into :class:`Interrupted` in the main thread for the length
of a ``with`` block; the command line prints its one line and exits 128 + the signal's number (130 for
SIGINT, 143 for SIGTERM), as a shell reports a process killed by it.
"""
from __future__ import annotations

import contextlib
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(BaseException):
    """A stop signal arrived. A BaseException, so no ``except Exception`` (an episode's own error
    handling) swallows it. ``detail``: what the job kept, for the user's one line."""

    def __init__(self, signum: int, detail: str = ""):
        self.signum = int(signum)
        self.detail = detail
        super().__init__(f"{self.signal_name}{': ' + detail if detail else ''}")

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


def _raise(signum, _frame):
    raise Interrupted(signum)


@contextlib.contextmanager
def stop_on_signals():
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block; the old handlers come back after.
    Outside the main thread (where Python cannot set handlers) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _raise) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM back inside the block (a line being appended and fsynced is finished
    first); one that arrived meanwhile is delivered as the block ends."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
