"""Problem 1 in a known steady wind: the limits on the air-relative velocity.

A vehicle in a steady wind w flies p(t) with airspeed ‖ṗ − w‖ and air-relative heading
atan2(ẏ − w_y, ẋ − w_x), whose rate is ω_a = ((ṗ − w) × p̈)/‖ṗ − w‖². A plan it can fly keeps
v_min ≤ ‖ṗ − w‖ ≤ v_max and |ω_a| ≤ ω_max. In the air-mass coordinates q(t) = p(t) − w t these
are the still-air rows on q (q̇ = ṗ − w, q̈ = p̈), and q is a Bézier curve of the same degree
(w t is one, its control points w (t_k + j h/N) on segment k). So the problem is posed on q
(:func:`air_frame`): the start stays, every later required position moves by −w t (the
target's p_t(t_i) − w t_i, the final position p_f − w t_f), a replan's start velocity by −w,
separation is unchanged (both vehicles move by the same w t), and every heading — the paper's
headings are those of the track over the ground — constrains q̇ + w, a linear row with a
constant (:attr:`PlanningProblem.wind`, :mod:`~.linear`). Every row stays a quadratic form of
the control points, the convex-hull guarantees hold for the air-relative limits, and the
dense check of the solution (:mod:`~.check`, run on q) checks them.
:func:`ground_control_points` returns the plan over the ground.

The pace margin (``planner.pace_margin``) in wind: a plan flown at pace γ̇ has air velocity
γ̇ṗ − w = γ̇ q̇ + (γ̇ − 1) w, so with |γ̇ − 1| ≤ γ̇_max (4) it keeps the airspeed within the
limits when ‖q̇‖ ∈ [(v_min + γ̇_max‖w‖)/(1 − γ̇_max), (v_max − γ̇_max‖w‖)/(1 + γ̇_max)]; the
turn-rate margin stays ω_max/(1 + γ̇_max), that of still air (the (γ̇ − 1)w term of the air
velocity changes ω_a by at most a fraction γ̇_max‖w‖/v_min of it, not covered).
:func:`~drake_mon.planning.planner.plan` poses the problem with this margin first and, when
that fails (the narrower airspeed range can leave no plan, e.g. on a headwind leg), once more
with the still-air margin [v_min/(1 − γ̇_max), v_max/(1 + γ̇_max)] on the airspeed; the plan's
``solver_status`` then ends with "(still-air pace margin)" and its limits say which it is.

:func:`air_relative_margins` checks a ground plan against the air-relative limits by dense
sampling, independently of how it was made (the tests hold every wind-aware plan to it).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.planning.problem import PlanningLimits, PlanningProblem, check_reachability
from drake_mon.util.errors import ScenarioError


def planned_wind(scenario) -> tuple | None:
    """The steady wind (w_x, w_y) [m/s] the plan is made for: the scenario's with
    ``wind.planning: aware`` and a nonzero steady wind, else None (the still-air problem)."""
    w = scenario.wind
    if w is None or w.planning != "aware" or w.steady() == (0.0, 0.0):
        return None
    return w.steady()


def air_limits(scenario, wind, in_wind: bool = True) -> PlanningLimits:
    """The limits on ‖q̇‖ and ω_a (module docstring: with the pace margin in wind; with
    ``in_wind`` False the still-air margin, which leaves the (γ̇ − 1)w term uncovered)."""
    lim = scenario.limits
    if not scenario.planner.pace_margin:
        return PlanningLimits(lim.v_min, lim.v_max, lim.omega_max)
    g = scenario.coordination.gamma_dot_max
    w = math.hypot(*wind) if in_wind else 0.0
    out = PlanningLimits((lim.v_min + g * w) / (1.0 - g), (lim.v_max - g * w) / (1.0 + g),
                         lim.omega_max / (1.0 + g))
    if out.v_min >= out.v_max:
        raise ScenarioError("wind", f"with the pace margin (coordination.gamma_dot_max = {g}) "
                            f"and a steady wind of {w:.3g} m/s the airspeed range of the plan "
                            f"is empty: {out.v_min:.3f} m/s ≥ {out.v_max:.3f} m/s")
    return out


def air_frame(problem: PlanningProblem, wind, limits: PlanningLimits | None = None,
              check: bool = True):
    """``problem`` posed on q = p − w t (module docstring); ``limits`` replace its own (the
    pace margin in wind, :func:`air_limits`). With ``check``, raises ScenarioError when a
    required position is out of reach over the air (:func:`~.problem.check_reachability`).
    A soft intercept heading (``heading_weight``, relaxed replans) penalizes the normal
    component of q̇, not of the ground velocity q̇ + w (its hard half-plane is exact)."""
    w = np.asarray(wind, float)
    tasks = []
    for task in problem.tasks:
        ic = task.intercept
        tasks.append(dataclasses.replace(
            task,
            final=None if task.final is None else task.final - w * problem.t_f,
            start_velocity=None if task.start_velocity is None else task.start_velocity - w,
            intercept=dataclasses.replace(ic, target=ic.target - w * ic.time)))
    out = dataclasses.replace(problem, tasks=tuple(tasks), wind=(float(w[0]), float(w[1])),
                              limits=problem.limits if limits is None else limits)
    if not check:
        return out
    try:
        check_reachability(out)
    except ScenarioError as e:
        raise ScenarioError(e.where, f"in the steady wind [{w[0]:.3g}, {w[1]:.3g}] m/s "
                            f"(wind.planning: aware), over the air: {e.message}") from None
    return out


JOIN_SLACK = 0.02
"""[m/s, rad/s] room left around the join's airspeed and turn rate by :func:`hold_the_join`."""


def hold_the_join(problem: PlanningProblem, vehicle_limits) -> PlanningProblem:
    """A replan posed in the air mass of a *new* wind estimate starts where the plan in force
    is, whose airspeed and air-relative turn rate were within the limits in the wind it was
    made for, not necessarily in this one: the first Bernstein coefficients of the speed and
    turn rows are fixed by the join (p, p', p''), so the window would be infeasible however
    it is flown. The limits are widened just enough to hold every vehicle's start airspeed
    ‖q̇(0)‖ and turn rate (± JOIN_SLACK), never beyond the vehicle's own ``vehicle_limits``
    (the scenario's, without the pace margin). Problems without a start velocity are
    returned unchanged."""
    lim = problem.limits
    v_lo, v_hi, w_hi = lim.v_min, lim.v_max, lim.omega_max
    for task in problem.tasks:
        if task.start_velocity is None:
            continue
        v = np.asarray(task.start_velocity, float)
        speed = float(np.hypot(*v))
        v_lo = min(v_lo, max(speed - JOIN_SLACK, vehicle_limits.v_min))
        v_hi = max(v_hi, min(speed + JOIN_SLACK, vehicle_limits.v_max))
        if task.start_acceleration is not None and speed > 0:
            a = np.asarray(task.start_acceleration, float)
            omega = abs(float(v[0] * a[1] - v[1] * a[0])) / speed ** 2
            w_hi = max(w_hi, min(omega + JOIN_SLACK, vehicle_limits.omega_max))
    if (v_lo, v_hi, w_hi) == (lim.v_min, lim.v_max, lim.omega_max):
        return problem
    return dataclasses.replace(problem, limits=PlanningLimits(v_lo, v_hi, w_hi))


def ground_control_points(control_points: np.ndarray, breaks: np.ndarray, wind) -> np.ndarray:
    """(n, S, N+1, 2): p = q + w t, control point j of segment k moved by w (t_k + j h_k/N)."""
    c = np.asarray(control_points, float)
    N = c.shape[2] - 1
    breaks = np.asarray(breaks, float)
    t = breaks[:-1, None] + (breaks[1:] - breaks[:-1])[:, None] * np.arange(N + 1) / N
    return c + t[None, :, :, None] * np.asarray(wind, float)


def ground_plan(plan, problem_on_ground: PlanningProblem, wind):
    """The Plan over the ground from a Plan solved on q (its report is that of the air-mass
    check: the air-relative limits); the intercepts' targets those of the ground problem."""
    return dataclasses.replace(
        plan, control_points=ground_control_points(plan.control_points, plan.segment_breaks,
                                                   wind),
        target_at_intercepts=np.array([t.intercept.target for t in problem_on_ground.tasks]))


def air_relative_margins(plan, wind, samples: int = 4000) -> dict:
    """Dense-sampling margins of a ground plan against its own limits on the air-relative
    velocity: {speed_min, speed_max, turn_rate} (each min over vehicles and samples of the
    slack: ≥ 0 when the plan is flyable in the steady wind ``wind``) [m/s, m/s, rad/s]."""
    t = np.linspace(0.0, plan.t_f, samples)
    v = plan.evaluate(t, 1) - np.asarray(wind, float)
    a = plan.evaluate(t, 2)
    speed = np.linalg.norm(v, axis=-1)
    omega = (v[..., 0] * a[..., 1] - v[..., 1] * a[..., 0]) / np.maximum(speed, 1e-12) ** 2
    return {"speed_min": float((speed - plan.v_min).min()),
            "speed_max": float((plan.v_max - speed).min()),
            "turn_rate": float((plan.omega_max - np.abs(omega)).min())}
