"""The errors drake_mon raises for bad input, infeasible plans and solver failures.

Each carries the name of the field or constraint group at fault, so that the command line can
end with one line that names it (and exit status 2) instead of a traceback.
"""

import contextlib


class DrakeMonError(Exception):
    """Base class: a problem the user can fix, reported as one line."""

    exit_status = 2

    MAX_WHERE, MAX_MESSAGE = 160, 480
    """Longest ``where`` and ``message`` [characters]: the rules quote a value in at most ~80
    characters; this is the net under them (a 2 MiB field name or value from a file never
    reaches the terminal whole), cut in the middle with "…"."""

    def __init__(self, where: str, message: str):
        """``where``: the field, option or stage at fault ("" when the message names it)."""
        self.where = _clip(str(where), self.MAX_WHERE)
        self.message = _clip(str(message), self.MAX_MESSAGE)
        super().__init__(f"{self.where}: {self.message}" if self.where else self.message)


def _clip(text: str, limit: int) -> str:
    if len(text) <= limit:
        return text
    head = (limit - 1) * 2 // 3
    return text[:head] + "…" + text[len(text) - (limit - 1 - head):]


class ScenarioError(DrakeMonError):
    """An invalid scenario; ``where`` is the dotted field path (e.g. ``vehicles[2].initial_heading``)."""


class PlanningError(DrakeMonError):
    """The planner found no feasible plan; ``where`` names the violated constraint group."""


class FileFormatError(DrakeMonError):
    """A plan, log or campaign file that is missing, malformed or of another version."""


class StageError(DrakeMonError):
    """Drake, a solver or numpy failed on input that passed validation; ``where`` names the
    stage (planning, simulation, …) and the message the fields most likely at fault."""


def one_line(e) -> str:
    """The text of an exception (or any object) on one line."""
    return " ".join(str(e).split())


STAGE_EXCEPTIONS = (RuntimeError, ArithmeticError, ValueError, MemoryError)
"""What Drake (C++ exceptions arrive as RuntimeError), the solvers and numpy raise when the
numbers defeat them; anything else escaping a stage is a bug, not bad input."""


@contextlib.contextmanager
def stage(name: str, suspects: str):
    """Runs one stage of a command. An exception of :data:`STAGE_EXCEPTIONS` raised inside
    becomes a :class:`StageError` naming the stage and ``suspects``, the fields most likely
    at fault (e.g. ``"simulator.max_step_size, simulator.integration_scheme"``); a
    DrakeMonError passes through, and so does everything after an interrupt."""
    from drake_mon.util import interrupts

    try:
        yield
    except DrakeMonError:
        raise
    except STAGE_EXCEPTIONS as e:
        if interrupts.pending():
            raise
        kind = "out of memory" if isinstance(e, MemoryError) else type(e).__name__
        text = one_line(e)
        raise StageError(name, f"{kind}{': ' + text if text else ''} (most likely at fault: "
                         f"{suspects})") from e
