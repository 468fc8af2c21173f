"""Drake's own log lines (``INFO:drake:Clarabel returns NumericalError``, ``WARNING:drake:IPOPT
terminated …``) kept off the command line's stderr.

pydrake logs through Python's :mod:`logging` as the logger ``"drake"``
(``pydrake.common.configure_logging``). The command line ends every failure with one line
(:mod:`drake_mon.cli`), so :func:`keep_drake_log` gives that logger a handler of its own that
keeps the last records instead of printing them, and stops them from reaching the root logger
(whose first use, through Python's ``lastResort`` or ``basicConfig``, prints them).
:func:`last_warning` returns the newest warning, which the command line adds to a failure's
one line. Library use is untouched: only the command line and its worker processes call it.
"""

from __future__ import annotations

import collections
import logging

KEPT = 20
"""Records kept (the newest)."""
MAX_TEXT = 160
"""Longest Drake message quoted in an error line [characters] (cut with "…")."""


class _Keeper(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.records = collections.deque(maxlen=KEPT)

    def emit(self, record):
        self.records.append(record)


_KEEPER = _Keeper()


def keep_drake_log() -> None:
    """Routes the ``"drake"`` logger to the keeper (idempotent): nothing of Drake's reaches
    stderr; its records are kept for :func:`last_warning`."""
    logger = logging.getLogger("drake")
    if _KEEPER not in logger.handlers:
        logger.addHandler(_KEEPER)
    logger.propagate = False


def last_warning() -> str | None:
    """The newest kept record at WARNING or above, on one line, or None."""
    for record in reversed(_KEEPER.records):
        if record.levelno >= logging.WARNING:
            try:
                text = " ".join(record.getMessage().split())
            except Exception:  # noqa: BLE001 - a record that cannot format is no message
                continue
            return text if len(text) <= MAX_TEXT else text[:MAX_TEXT - 1] + "…"
    return None


def clear() -> None:
    """Forgets the kept records (one command's records are not another's)."""
    _KEEPER.records.clear()
