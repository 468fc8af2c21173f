"""The after-solve check: every constraint group of Problem 1 by dense sampling.

The Bernstein bounds of the transcription are sufficient conditions; this check does not rely
on them. It samples each vehicle's curve at ``samples`` points (evenly in each segment, both
ends included), evaluates positions and derivatives with Bernstein basis matrices (one
``einsum`` for the fleet), and reports each group's smallest slack in the group's own unit
(see :class:`~drake_mon.planning.plan.PlanReport`), with the vehicle or pair where it occurs.
"""

from __future__ import annotations

import math

import numpy as np

from drake_mon import bernstein
from drake_mon.planning.plan import PlanReport
from drake_mon.planning.problem import PlanningProblem


def _angle_error(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi))


def sample_fleet(problem: PlanningProblem, control_points: np.ndarray, samples: int):
    """Times (T,), positions, velocities and accelerations (n, T, 2) at ``samples`` points per
    vehicle (at least, rounded up to whole segments)."""
    N, S, h = problem.degree, problem.segments, problem.h
    m = max(int(math.ceil(samples / S)), 2)
    tau = np.linspace(0.0, 1.0, m)
    out = []
    for r in range(3):
        B = bernstein.basis_matrix(N - r, tuple(tau)) @ bernstein.derivative_chain(N, r)
        # B @ c broadcasts over (vehicle, segment): BLAS, ~20× faster than the same
        # contraction by np.einsum (which does not dispatch this pattern to BLAS).
        vals = np.matmul(B, control_points) / h ** r
        out.append(vals.reshape(problem.n, S * m, 2))
    times = (problem.breaks[:-1, None] + h * tau[None, :]).reshape(-1)
    return times, out[0], out[1], out[2]


def check_plan(problem: PlanningProblem, control_points: np.ndarray, samples: int,
               tolerance: float) -> PlanReport:
    """Dense-sampling check of every constraint group; returns the PlanReport."""
    c = np.asarray(control_points, float)
    names = problem.names
    lim = problem.limits
    _, p, v, a = sample_fleet(problem, c, samples)
    margins, worst = {}, {}

    def record(group, slack_per_vehicle, labels=None):
        slack_per_vehicle = np.asarray(slack_per_vehicle, float)
        k = int(np.argmin(slack_per_vehicle))
        margins[group] = float(slack_per_vehicle[k])
        worst[group] = (labels or names)[k]

    speed = np.linalg.norm(v, axis=-1)
    record("speed_min", (speed - lim.v_min).min(axis=1))
    record("speed_max", (lim.v_max - speed).min(axis=1))
    cross = v[..., 0] * a[..., 1] - v[..., 1] * a[..., 0]
    omega = cross / np.maximum(speed, 1e-12) ** 2
    record("turn_rate", (lim.omega_max - np.abs(omega)).min(axis=1))

    min_sep, pair_slack, pair_labels = math.inf, [], []
    for i in range(problem.n):
        for j in range(i + 1, problem.n):
            d = float(np.linalg.norm(p[i] - p[j], axis=-1).min())
            min_sep = min(min_sep, d)
            pair_slack.append(d - problem.d_safe)
            pair_labels.append(f"{names[i]}-{names[j]}")
    if pair_slack:
        record("separation", pair_slack, pair_labels)
    else:  # one vehicle: no pair to keep apart
        margins["separation"], worst["separation"] = math.inf, ""

    # Boundary conditions and intercepts, from the curves themselves.
    for group, slack in _boundary_slacks(problem, c).items():
        record(group, slack)
    record("continuity", _continuity_slacks(problem, c))

    report = PlanReport(margins=margins, samples_per_vehicle=int(p.shape[1]),
                        tolerance=float(tolerance), min_separation=float(min_sep),
                        worst=worst)
    return report


def _boundary_slacks(problem: PlanningProblem, c: np.ndarray) -> dict:
    """Per vehicle, the slack of each boundary condition and intercept (≥ 0 holds): minus the
    start and final position errors [m] and heading errors [rad], ε minus the intercept's
    miss [m], minus its heading error [rad] (soft heading: 90° minus it)."""
    N, S = problem.degree, problem.segments
    # In the air mass (problem.wind) a heading is that of the ground velocity q̇ + w: the
    # control-point differences (q̇ h/N) plus w h/N.
    w_tangent = np.asarray(problem.wind, float) * (problem.h / N)
    ip, ih, fp, fh, xp, xh = [], [], [], [], [], []
    for i, task in enumerate(problem.tasks):
        cp = c[i]
        ip.append(-float(np.linalg.norm(cp[0, 0] - task.start)))
        start_vel = cp[0, 1] - cp[0, 0] + w_tangent
        ih.append(-_angle_error(math.atan2(start_vel[1], start_vel[0]), task.start_heading))
        end_vel = cp[S - 1, N] - cp[S - 1, N - 1] + w_tangent
        fp.append(0.0 if task.final is None else
                  -float(np.linalg.norm(cp[S - 1, N] - task.final)))
        fh.append(0.0 if task.final_heading is None else
                  -_angle_error(math.atan2(end_vel[1], end_vel[0]), task.final_heading))
        ic = task.intercept
        tau = (ic.tau,)
        pos = bernstein.basis_matrix(N, tau)[0] @ cp[ic.segment]
        vel = (bernstein.basis_matrix(N - 1, tau)[0] @ bernstein.derivative_matrix(N)
               @ cp[ic.segment]) + w_tangent * N
        xp.append(problem.epsilon - float(np.linalg.norm(pos - ic.target)))
        err = _angle_error(math.atan2(vel[1], vel[0]), ic.heading)
        # soft (problem.heading_weight > 0): only "within 90°" is a constraint
        xh.append(0.5 * math.pi - err if problem.heading_weight > 0 else -err)
    return {"initial_position": ip, "initial_heading": ih, "final_position": fp,
            "final_heading": fh, "intercept_position": xp, "intercept_heading": xh}


def _continuity_slacks(problem: PlanningProblem, c: np.ndarray) -> list:
    """Per vehicle, minus the largest jump of p, p', p'' at the segments' joints (C²), in
    m, m/s, m/s²."""
    N, S = problem.degree, problem.segments
    cont = []
    for i in range(problem.n):
        worst_i = 0.0
        for r in range(3):
            Dr = bernstein.derivative_chain(N, r) / problem.h ** r
            left = np.einsum("aj,kjd->kad", Dr, c[i, :-1])[:, -1]
            right = np.einsum("aj,kjd->kad", Dr, c[i, 1:])[:, 0]
            if S > 1:
                worst_i = max(worst_i, float(np.abs(left - right).max()))
        cont.append(-worst_i)
    return cont


def start_join_error(problem: PlanningProblem, control_points: np.ndarray) -> float:
    """Largest mismatch of the start conditions a replan re-anchors on: |p'(0) − v_0| [m/s]
    and |p''(0) − a_0| [m/s²] over the vehicles that have them (0 when none has); the dense
    check does not see these (they are linear equalities the solver holds)."""
    N, h = problem.degree, problem.h
    worst = 0.0
    for i, task in enumerate(problem.tasks):
        cp = np.asarray(control_points[i, 0], float)
        if task.start_velocity is not None:
            v = N * (cp[1] - cp[0]) / h
            worst = max(worst, float(np.abs(v - task.start_velocity).max()))
        if task.start_acceleration is not None:
            a = N * (N - 1) * (cp[2] - 2 * cp[1] + cp[0]) / h ** 2
            worst = max(worst, float(np.abs(a - task.start_acceleration).max()))
    return worst


def describe_violations(report: PlanReport) -> str:
    """'separation (uav1-uav3, -0.42 m), speed_min (uav2, -0.05 m/s)' for the violated groups."""
    units = {"speed_min": "m/s", "speed_max": "m/s", "turn_rate": "rad/s", "separation": "m",
             "intercept_position": "m", "intercept_heading": "rad", "initial_position": "m",
             "final_position": "m", "initial_heading": "rad", "final_heading": "rad",
             "continuity": ""}
    worst = report.worst
    parts = []
    for g in report.violated():
        where = worst.get(g, "")
        parts.append(f"{g} ({where + ', ' if where else ''}{report.margins[g]:.3g}"
                     f"{' ' + units.get(g, '') if units.get(g) else ''})")
    return ", ".join(parts)


def sample_curves(breaks, control_points: np.ndarray, samples: int):
    """Times (T,), positions, velocities and accelerations (n, T, 2) of piecewise Béziers on
    any breaks (segments of unequal length, e.g. a fallback plan), ``samples`` per vehicle
    at least (rounded up to whole segments, both ends of each included)."""
    c = np.asarray(control_points, float)
    n, S, N1, _ = c.shape
    N = N1 - 1
    breaks = np.asarray(breaks, float)
    h = np.diff(breaks)
    m = max(int(math.ceil(samples / S)), 2)
    tau = np.linspace(0.0, 1.0, m)
    out = []
    for r in range(3):
        B = bernstein.basis_matrix(N - r, tuple(tau)) @ bernstein.derivative_chain(N, r)
        vals = np.matmul(B, c) / (h ** r)[None, :, None, None]
        out.append(vals.reshape(n, S * m, 2))
    times = (breaks[:-1, None] + h[:, None] * tau[None, :]).reshape(-1)
    return times, out[0], out[1], out[2]


def check_flyable(breaks, control_points: np.ndarray, limits, d_safe: float, samples: int,
                  tolerance: float, names=None) -> PlanReport:
    """The dense check of a plan that has no intercepts or boundary poses to meet (a
    fallback, :mod:`drake_mon.planning.fallback`): speed_min, speed_max [m/s], turn_rate
    [rad/s], separation [m] and continuity (C² at the joints, per segment length) by the
    same rules as :func:`check_plan`, on breaks of any spacing."""
    c = np.asarray(control_points, float)
    n, S, N1, _ = c.shape
    N = N1 - 1
    names = names or [f"vehicle {i + 1}" for i in range(n)]
    _, p, v, a = sample_curves(breaks, c, samples)
    margins, worst = {}, {}

    def record(group, slack, labels=None):
        slack = np.asarray(slack, float)
        k = int(np.argmin(slack))
        margins[group], worst[group] = float(slack[k]), (labels or names)[k]

    speed = np.linalg.norm(v, axis=-1)
    record("speed_min", (speed - limits.v_min).min(axis=1))
    record("speed_max", (limits.v_max - speed).min(axis=1))
    omega = (v[..., 0] * a[..., 1] - v[..., 1] * a[..., 0]) / np.maximum(speed, 1e-12) ** 2
    record("turn_rate", (limits.omega_max - np.abs(omega)).min(axis=1))
    min_sep, slack, labels = math.inf, [], []
    for i in range(n):
        for j in range(i + 1, n):
            d = float(np.linalg.norm(p[i] - p[j], axis=-1).min())
            min_sep = min(min_sep, d)
            slack.append(d - d_safe)
            labels.append(f"{names[i]}-{names[j]}")
    if slack:
        record("separation", slack, labels)
    else:
        margins["separation"], worst["separation"] = math.inf, ""
    h = np.diff(np.asarray(breaks, float))
    cont = []
    for i in range(n):
        worst_i = 0.0
        for r in range(3):
            D = bernstein.derivative_chain(N, r)
            left = np.einsum("aj,kjd->kad", D, c[i, :-1])[:, -1] / h[:-1, None] ** r
            right = np.einsum("aj,kjd->kad", D, c[i, 1:])[:, 0] / h[1:, None] ** r
            if S > 1:
                worst_i = max(worst_i, float(np.abs(left - right).max()))
        cont.append(-worst_i)
    record("continuity", cont)
    return PlanReport(margins=margins, samples_per_vehicle=int(p.shape[1]),
                      tolerance=float(tolerance), min_separation=float(min_sep), worst=worst)
