"""The errors drake_mon raises for bad input, infeasible plans and solver failures.

Each carries the name of the field or constraint group at fault, so that the command line can
end with one line that names it (and exit status 2) instead of a traceback.
"""


class DrakeMonError(Exception):
    """Base class: a problem the user can fix, reported as one line."""

    exit_status = 2

    def __init__(self, where: str, message: str):
        self.where = where
        self.message = message
        super().__init__(f"{where}: {message}")


class ScenarioError(DrakeMonError):
    """An invalid scenario; ``where`` is the dotted field path (e.g. ``vehicles[2].initial_heading``)."""


class PlanningError(DrakeMonError):
    """The planner found no feasible plan; ``where`` names the violated constraint group."""


class FileFormatError(DrakeMonError):
    """A plan, log or campaign file that is missing, malformed or of another version."""
