"""Ctrl-C anywhere ends a command with ``drake-mon: interrupted`` and exit status 130.

Python turns SIGINT into a KeyboardInterrupt at the next bytecode of the main thread, but that
exception does not always reach the command line as itself: raised inside a solver's Python
callback it is caught by Drake, which stops the solver and raises ``RuntimeError("Exception
while evaluating SNOPT costs and constraints: KeyboardInterrupt")``; code on the way may wrap
or even swallow it. So :func:`installed` (the command line's handler) also *records* the
signal: from then on :func:`pending` is true, and the command line treats whatever exception
follows — and a success reached after it — as the interrupt. Nothing is published after an
interrupt (:class:`drake_mon.util.files.OutputDir` calls :func:`check` before it moves its files
in, inside :func:`deferred` so that a signal cannot split the move).

SIGTERM is handled the same way (exit status 143, ``drake-mon: terminated``).
"""

from __future__ import annotations

import contextlib
import signal

_received: list = []   # the signals received since install, in order
_defer_depth = 0


def _handler(signum, frame):
    _received.append(signum)
    if _defer_depth == 0:
        raise KeyboardInterrupt


def pending() -> bool:
    """Whether a SIGINT or SIGTERM arrived since the handler was installed."""
    return bool(_received)


def signal_received():
    """The first signal received (``signal.SIGINT`` or ``signal.SIGTERM``), or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raises KeyboardInterrupt if an interrupt is pending (an interrupt that a callee
    caught and turned into something else, or swallowed, still ends the command)."""
    if _received:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred():
    """A block that a signal does not cut short: the signal is recorded and raised as
    KeyboardInterrupt when the block ends (e.g. moving a command's files into place)."""
    global _defer_depth
    _defer_depth += 1
    try:
        yield
    finally:
        _defer_depth -= 1
    if _defer_depth == 0:
        check()


@contextlib.contextmanager
def installed():
    """Installs the recording handler for SIGINT and SIGTERM (main thread only) for the
    duration of the block and restores the previous handlers afterwards."""
    global _defer_depth
    _received.clear()
    _defer_depth = 0
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[sig] = signal.signal(sig, _handler)
        except ValueError:  # not the main thread: leave Python's default behaviour
            pass
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _received.clear()
