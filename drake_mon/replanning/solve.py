"""Planning a replan's window: the window problem solved (in the estimated wind's air mass
when it has one), shifted onto the fleet's virtual time, with the vehicles out of the window
put back as ghosts."""

from __future__ import annotations

import dataclasses
import math
import time as _time

import numpy as np

from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import PlanningProblem
from drake_mon.replanning.warp import Warp
from drake_mon.replanning.window import (Anchor, planned_heading_errors, planned_misses,
                                         shifted, too_early, window_problem)
from drake_mon.util.threads import one_blas_thread


WINDOW_ITERATIONS = 60
"""A window's SQP solves stop after this many iterations (a converged window takes 5–15 per
cluster): a window that needs more is not a window the fleet can wait for; the best iterate
is accepted when it passes the dense check (``accept_stalled``), else the retries and the
fallback follow."""

TRUST_SEGMENTS = 1.0
"""A window's SQP trust region is at most this many segments' flight at v_max [m]: no step
moves a control point farther than a vehicle flies in a segment."""


def trust_radius(problem: PlanningProblem) -> float:
    """The window's largest SQP trust region [m]: TRUST_SEGMENTS × v_max × h, at least 10 m."""
    return max(TRUST_SEGMENTS * problem.limits.v_max * problem.h, 10.0)

def solve_window(scenario, anchor: Anchor, warp: Warp, next_index, skip=(),
                 relaxed: bool = False, refine: int = 1, rotation=None, exclude=(),
                 held=None):
    """Plans the window: (plan on γ, intercepts, wall seconds, CPU seconds). Raises
    DrakeMonError (PlanningError, ScenarioError) when the window cannot be planned.
    ``skip``, ``relaxed``, ``refine``, ``rotation``, ``exclude``: see :func:`window_problem`
    (the plan holds every vehicle: the excluded ones by :func:`with_ghosts`, those of
    ``held`` {vehicle: plan on γ} flying that plan's curve); a relaxed
    window's rows carry each intercept's ``planned_miss`` [m] and ``planned_heading_error``
    [rad] (the plan's ε is the scenario's again)."""
    from drake_mon.planning import wind as in_wind
    from drake_mon.planning.planner import solve_problem

    wall, cpu = _time.perf_counter(), _time.process_time()
    problem, rows = window_problem(scenario, anchor, warp, next_index,
                                   match_curvature=scenario.monitoring.match_curvature,
                                   skip=skip, relaxed=relaxed, refine=refine,
                                   rotation=rotation, exclude=exclude)
    if not relaxed:
        too_early(problem, rows)
    posed = problem
    if anchor.wind is not None:  # in the air mass of the estimated wind (planning.wind)
        posed = in_wind.hold_the_join(in_wind.air_frame(
            problem, anchor.wind, in_wind.air_limits(scenario, anchor.wind), check=not relaxed),
            scenario.limits)
    with one_blas_thread():
        solved = solve_problem(posed, scenario,
                               accept_stalled=scenario.monitoring.accept_stalled,
                               trust_radius=trust_radius(posed),
                               max_iterations=WINDOW_ITERATIONS)
    if anchor.wind is not None:
        solved = in_wind.ground_plan(solved, problem, anchor.wind)
    targets = [t.intercept.target for t in problem.tasks]
    if relaxed:
        errors = planned_heading_errors(solved, [t.intercept.heading for t in problem.tasks])
        for r, miss, err in zip(rows, planned_misses(solved, targets), errors):
            r["planned_miss"] = miss
            r["planned_heading_error"] = err
        solved = dataclasses.replace(solved, epsilon=float(scenario.planner.epsilon))
    if exclude:
        solved, targets = with_ghosts(solved, targets, anchor, sorted(exclude), scenario.n,
                                      held)
    plan = shifted(solved, anchor.gamma, targets)
    return plan, rows, _time.perf_counter() - wall, _time.process_time() - cpu


def held_segment(held: Plan, i: int, g0: float, g1: float, degree: int) -> np.ndarray:
    """(N + 1, 2) the control points of vehicle i's curve of ``held`` over γ ∈ [g0, g1] as
    one degree-N Bézier: its ends hold held's p, p', p'' there (C² with the neighbouring
    segments and, at the window's start, with the plan in force), the middle points the
    least-squares fit of 64 samples between. ``held``: a fallback plan
    (:mod:`drake_mon.planning.fallback`), whose last four segments are one loop of its
    loiter: beyond its end the loiter is flown round again."""
    from drake_mon import bernstein
    from drake_mon.planning.fallback import hermite_ends

    b = held.segment_breaks
    loop = float(b[-1] - b[-5]) if len(b) > 5 else 0.0

    def curve(g):
        g = np.asarray(g, float)
        if loop > 0:
            g = np.where(g > b[-1], g - loop * np.ceil((g - b[-1]) / loop), g)
        return held.virtual_target(i, g)

    N, h = int(degree), float(g1 - g0)
    (x, y), (vx, vy), (ax, ay) = curve(np.array([g0, g1]))
    cp = np.zeros((N + 1, 2))
    head = hermite_ends([x[0], y[0]], [vx[0], vy[0]], [ax[0], ay[0]], h, N)
    tail = hermite_ends([x[1], y[1]], [-vx[1], -vy[1]], [ax[1], ay[1]], h, N)[::-1]
    if N < 5:  # no room for both ends: the samples alone
        tau = np.linspace(0.0, 1.0, 64)
        (sx, sy), _, _ = curve(g0 + tau * h)
        B = bernstein.basis_matrix(N, tuple(tau))
        return np.linalg.lstsq(B, np.stack([sx, sy], axis=1), rcond=None)[0]
    cp[:3], cp[N - 2:] = head, tail
    free = list(range(3, N - 2))
    if free:
        tau = np.linspace(0.0, 1.0, 64)
        (sx, sy), _, _ = curve(g0 + tau * h)
        B = bernstein.basis_matrix(N, tuple(tau))
        fixed = [j for j in range(N + 1) if j not in free]
        rhs = np.stack([sx, sy], axis=1) - B[:, fixed] @ cp[fixed]
        cp[free] = np.linalg.lstsq(B[:, free], rhs, rcond=None)[0]
    return cp


def with_ghosts(plan: Plan, targets, anchor: Anchor, excluded, n: int, held=None):
    """(plan, targets) of all n vehicles from a window ``plan`` (window time t' ∈ [0, H])
    of the vehicles not ``excluded``: each excluded vehicle's trajectory is the straight
    line from its join, p(t') = p_a + v_a t' (the plan in force continued at its velocity
    there), in Bézier form on the plan's segments; its "intercept" is the window's end. A
    lost vehicle flies it unplanned: nothing judges it (no intercept, no separation). A
    vehicle of ``held`` ({vehicle: plan on γ}: one that cannot be told a new plan) flies
    that plan's curve instead (:func:`held_segment` on each segment)."""
    excluded = set(int(i) for i in excluded)
    kept = [i for i in range(n) if i not in excluded]
    S, N = plan.segments, plan.degree
    cp = np.zeros((n, S, N + 1, 2))
    cp[kept] = plan.control_points
    b = plan.segment_breaks
    frac = np.arange(N + 1) / N
    times = np.zeros(n)
    times[kept] = plan.intercept_times
    headings = np.zeros(n)
    headings[kept] = plan.intercept_headings
    goals = np.zeros((n, 2))
    goals[kept] = np.asarray(targets, float)
    for i in excluded:
        p0, v = anchor.position[i], anchor.velocity[i]
        for k in range(S):
            t = b[k] + frac * (b[k + 1] - b[k])
            cp[i, k] = p0 + np.outer(t, v)
        times[i] = float(b[-1])
        headings[i] = float(math.atan2(v[1], v[0]))
        goals[i] = p0 + b[-1] * v
        if held and i in held:
            g = anchor.gamma + b
            cp[i] = [held_segment(held[i], i, g[k], g[k + 1], N) for k in range(S)]
            goals[i] = cp[i, -1, -1]
    out = dataclasses.replace(plan, control_points=cp, intercept_times=times,
                              intercept_headings=headings, target_at_intercepts=goals)
    return out, goals
