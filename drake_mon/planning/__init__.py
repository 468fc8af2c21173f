"""The offline planner (Problem 1): ``plan(scenario) -> Plan``, ``save_plan``, ``load_plan``.

Modules: :mod:`.problem` (the numbers of Problem 1, limits with the pace margin, reachability
pre-check), :mod:`.dubins` and :mod:`.guess` (the initial guess), :mod:`.linear` (the linear
constraints and the cost as matrices), :mod:`.transcription` (the MathematicalProgram),
:mod:`.check` (dense-sampling check, PlanReport), :mod:`.planner` (solve), :mod:`.io` (files),
:mod:`.plan` (the Plan).
"""

from drake_mon.planning.io import load_plan, save_plan
from drake_mon.planning.plan import Plan, PlanReport
from drake_mon.planning.planner import plan

__all__ = ["Plan", "PlanReport", "load_plan", "plan", "save_plan"]
