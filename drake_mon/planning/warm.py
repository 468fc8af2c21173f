"""Warm starts: a plan of a nearby scenario as the planner's start.

A replan after a small change (a campaign point, a notebook edit) starts from the nearest
stored plan instead of the initial guess. :func:`adapt_plan` makes a stored plan a start for the
new problem: each vehicle's control points, moved by least squares onto the new problem's
linear equalities (boundary poses, headings, continuity; the intercept ball is left to the
solver, so an unchanged vehicle keeps its curve); a vehicle whose moved curve breaks a heading
row or lies elsewhere (another fleet size, grid or degree) starts from the initial guess
instead. :func:`coupled_pairs` hands the planner the
pairs the stored plan kept apart with separation rows, so that they are coupled from the first
solve instead of being planned apart and re-coupled.
"""

from __future__ import annotations

import numpy as np

from drake_mon.planning import linear
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.problem import PlanningProblem


def adapt_plan(problem: PlanningProblem, plan) -> np.ndarray:
    """Start control points (n, S, N+1, 2) for ``problem`` from ``plan`` (a Plan)."""
    shape = (problem.n, problem.segments, problem.degree + 1, 2)
    cold = None
    out = np.empty(shape)
    same_grid = (plan.control_points.shape == shape
                 and np.allclose(plan.segment_breaks, problem.breaks))
    for i, task in enumerate(problem.tasks):
        z = None
        if same_grid:
            z = _project(problem, task, plan.control_points[i].reshape(-1))
        if z is None:
            if cold is None:
                cold = initial_guess(problem)
            out[i] = cold[i]
        else:
            out[i] = z.reshape(shape[1:])
    return out


def _project(problem: PlanningProblem, task, z0: np.ndarray):
    """argmin ‖z − z0‖ subject to the vehicle's linear equalities; None when
    the result breaks a heading inequality (a heading that turned by more than 90°)."""
    A_eq, b_eq, A_in, b_in = linear.linear_constraints(problem, task)
    # z = z0 + A⁺(b − A z0): the least-norm correction.
    dz = np.linalg.lstsq(A_eq, b_eq - A_eq @ z0, rcond=None)[0]
    z = z0 + dz
    if len(b_in) and np.any(A_in @ z < b_in - 1e-9):
        return None
    return z


def coupled_pairs(problem: PlanningProblem, plan) -> list:
    """The (i, j, segments) of ``plan``'s report that had separation rows, for the vehicles
    of ``problem`` with the same names (others are left out)."""
    index = {name: i for i, name in enumerate(problem.names)}
    out = {}
    for cluster in plan.report.clusters:
        for a, b, segs in cluster.get("pairs", []):
            if a in index and b in index:
                key = tuple(sorted((index[a], index[b])))
                out.setdefault(key, set()).update(int(k) for k in segs
                                                  if 0 <= int(k) < problem.segments)
    return [(i, j, tuple(sorted(s))) for (i, j), s in sorted(out.items()) if s]


def distance(problem: PlanningProblem, plan) -> float:
    """How far ``plan`` is from solving ``problem`` [m]: the largest distance between a
    required position of the problem (start, intercept target, final) and the plan's curve at
    that time; ∞ for another fleet size, segment grid or degree."""
    shape = (problem.n, problem.segments, problem.degree + 1, 2)
    if plan.control_points.shape != shape or not np.allclose(plan.segment_breaks,
                                                             problem.breaks):
        return np.inf
    worst = 0.0
    for i, task in enumerate(problem.tasks):
        for t, p, _ in task.waypoints(problem.t_f):
            if p is not None:
                q = plan.evaluate([t], vehicles=[i])[0, 0]
                worst = max(worst, float(np.linalg.norm(q - p)))
    return worst


def nearest_plan(problem: PlanningProblem, plans):
    """The plan of ``plans`` nearest to ``problem`` (:func:`distance`), or None when none
    fits its grid."""
    best, best_d = None, np.inf
    for p in plans:
        d = distance(problem, p)
        if d < best_d:
            best, best_d = p, d
    return best
