"""The offline planner (Problem 1): ``plan(scenario) -> Plan``, ``save_plan``, ``load_plan``.

Modules: :mod:`.problem` (the numbers of Problem 1, limits with the pace margin, reachability
pre-check), :mod:`.dubins` and :mod:`.guess` (the initial guess), :mod:`.linear` (the linear
constraints, the cost and the null-space basis as matrices), :mod:`.forms` (the nonlinear rows
as quadratic forms), :mod:`.nlp` (a cluster's program as one row description),
:mod:`.sqp` (the default solver: exact-Hessian SQP on Clarabel), :mod:`.ipopt` (IPOPT with
the exact Hessian through cyipopt), :mod:`.transcription` (the same program as a
MathematicalProgram for Drake's IPOPT and SNOPT), :mod:`.clusters` (solve what decouples
apart; large clusters by priority planning), :mod:`.warm` (warm starts), :mod:`.check` (dense-sampling check,
PlanReport), :mod:`.planner` (plan), :mod:`.io` (files), :mod:`.plan` (the Plan),
:mod:`.reference` (an optimizer-free plan for tests and benchmarks), :mod:`.regions` (the plan
as polynomials in the scaled virtual time with its region tree, PlanRegions).
"""

from drake_mon.planning.io import load_plan, save_plan
from drake_mon.planning.plan import Plan, PlanReport
from drake_mon.planning.planner import plan

__all__ = ["Plan", "PlanReport", "load_plan", "plan", "save_plan"]
