"""One replan's window problem: Problem 1 on [γ_a, γ_a + H] of the fleet's virtual time,
anchored on the plan in force (:class:`Anchor`), its intercepts placed through the warp.

Each vehicle's new plan starts on the plan in force at γ_a (p, p' and, with
``match_curvature``, p''); its intercept is the next instant it flies (the rotation) at
γ = warp.fleet_time(T); segments at most NEAR_SEGMENT of the time to the nearest intercept.
A relaxed window (:func:`relaxed_problem`) has soft intercepts.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.path import TargetModel
from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import (Intercept, PlanningProblem, VehicleTask, locate,
                                        check_reachability, planning_limits)
from drake_mon.replanning.rotation import Rotation
from drake_mon.replanning.schedule import MIN_INTERCEPT_LEAD, intercept_heading
from drake_mon.replanning.warp import Warp
from drake_mon.util.errors import DrakeMonError, ScenarioError


@dataclasses.dataclass
class Anchor:
    """Where a window starts: the fleet's virtual time γ_a and each vehicle's reference
    p, p', p'' there on the plan in force (n, 2 each)."""

    gamma: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    wind: tuple | None = None
    """The steady wind (w_x, w_y) [m/s] the window is planned for (the fleet's mean wind
    estimate, drake_mon.systems.wind, with ``wind.planning: aware``; None: still air)."""


def anchor_on(plan: Plan, gamma_a: float) -> Anchor:
    """The references of ``plan`` at γ_a (continued straight beyond its window)."""
    g = np.array([gamma_a])
    p, v, a = [], [], []
    for i in range(plan.n):
        (x, y), (dx, dy), (ddx, ddy) = plan.virtual_target(i, g)
        p.append([x[0], y[0]])
        v.append([dx[0], dy[0]])
        a.append([ddx[0], ddy[0]])
    return Anchor(float(gamma_a), np.array(p), np.array(v), np.array(a))


NEAR_SEGMENT = 0.75
"""A window's segments are at most this share of the time to its nearest intercept."""

MIN_SEGMENT = 5.0
"""…but not shorter than this [virtual s] (``max_segments`` caps the count anyway)."""

RELAXED_RADIUS = 1.0e3
"""A relaxed window's intercept ball [m]: far beyond any miss a window can make, so that only
the miss penalty acts (the program keeps its one cone per vehicle)."""


def relaxed_problem(problem: PlanningProblem, weight: float,
                    heading_weight: float = 0.0) -> PlanningProblem:
    """The same window with soft intercepts: the ball of radius ε replaced by RELAXED_RADIUS
    and the miss penalized by ``weight`` Σ‖p_i(t_i) − p_t(t_i)‖² [1/s³]; with
    ``heading_weight`` > 0 the intercept heading too, by w_h Σ v⊥² [1/s] (v⊥ the velocity
    normal to θ there; the heading kept within 90° of θ, :attr:`PlanningProblem.
    heading_weight`). The vehicle limits, separation and the join stay hard."""
    return dataclasses.replace(problem, epsilon=RELAXED_RADIUS, intercept_aim=1.0,
                               intercept_weight=float(weight),
                               heading_weight=float(heading_weight))


def planned_heading_errors(plan: Plan, headings) -> list:
    """|ψ_i(t_i) − θ_i| of each vehicle's planned intercept [rad], ψ the direction of the
    plan's velocity at its intercept time (plan on its own time)."""
    out = []
    for i in range(plan.n):
        _, (dx, dy), _ = plan.virtual_target(i, np.array([float(plan.intercept_times[i])]))
        psi = math.atan2(float(dy[0]), float(dx[0]))
        out.append(abs(math.remainder(psi - float(headings[i]), 2.0 * math.pi)))
    return out


def planned_misses(plan: Plan, targets) -> list:
    """‖p_i(t_i) − p_t(T_i)‖ of each vehicle's planned intercept [m] (plan on its own time)."""
    out = []
    for i in range(plan.n):
        (x, y), _, _ = plan.virtual_target(i, np.array([float(plan.intercept_times[i])]))
        out.append(float(np.hypot(x[0] - targets[i][0], y[0] - targets[i][1])))
    return out


def window_problem(scenario, anchor: Anchor, warp: Warp, next_index, *,
                   match_curvature: bool = True, skip=(), relaxed: bool = False,
                   refine: int = 1, rotation=None, exclude=()):
    """Problem 1 on the window that starts at the anchor, in the window's own time
    t' = γ − γ_a ∈ [0, H], and the intercepts it plans.

    Vehicle i's intercept is its k-th (``next_index[i]``) at T_ik, planned at
    γ = warp.fleet_time(T_ik) over the target's nominal position p_t(T_ik) with heading
    :func:`intercept_heading`. With a ``rotation`` (:class:`~drake_mon.replanning.rotation.
    Rotation`: who flies which instant), ``next_index[i]`` is the number of the instant
    vehicle i flies next, and the intercept is that instant's (its time, place and heading
    are the instant's, whichever vehicle flies it). H = the latest of them + ``tail`` (Δ/2
    by default). Returns (problem, intercepts), intercepts a list of dicts (vehicle: who
    flies it; index: the intercept k of the instant's scheduled vehicle, ``scheduled``;
    instant; time T; gamma).
    Raises DrakeMonError when an intercept would come less than MIN_INTERCEPT_LEAD after
    the anchor, ScenarioError (from the reachability pre-check) when one cannot be reached.
    ``skip``: vehicles whose next intercept is given up (they plan the one after it).
    ``relaxed``: the intercepts soft (:func:`relaxed_problem`); an intercept closer than
    MIN_INTERCEPT_LEAD to the anchor is then passed over for the vehicle's next one instead
    of raising, and the reachability pre-check is not made (the relaxed window is what
    handles unreachable ones). ``refine``: that many times the segments (and the cap
    ``max_segments``), for the retry of a window that failed. ``exclude``: vehicles out of
    the window (lost, :mod:`drake_mon.scenario.faults`): no task, no row, no separation;
    the problem holds the others, in order (:func:`with_ghosts` puts them back).
    """
    m, p = scenario.monitoring, scenario.planner
    if rotation is None:  # the schedule: next_index[i] is vehicle i's own intercept k
        rotation = Rotation.of(scenario)
        next_index = [rotation.instant(i, k) for i, k in enumerate(next_index)]
    rows = window_rows(scenario, anchor, warp, rotation, next_index, skip=skip,
                       least=MIN_INTERCEPT_LEAD if relaxed else 0.0, exclude=exclude)
    tail = 0.5 * scenario.delta if m.tail is None else float(m.tail)
    H = max(r["gamma"] for r in rows) - anchor.gamma + tail
    S = window_segments(scenario, rows, anchor.gamma, H) * int(refine)
    breaks = np.linspace(0.0, H, S + 1)
    tasks = window_tasks(scenario, anchor, rotation, rows, breaks, match_curvature)
    problem = PlanningProblem(
        n=len(tasks), degree=p.degree, segments=S, elevation=p.elevation, t_f=float(H),
        breaks=breaks, limits=planning_limits(scenario), d_safe=float(scenario.d_safe),
        epsilon=float(p.epsilon), tasks=tuple(tasks),
        intercept_weight=float(p.intercept_weight), intercept_aim=float(p.intercept_aim),
        separation_margin=float(p.separation_margin))
    if relaxed:
        return relaxed_problem(problem, m.relax_weight, m.relax_heading_weight), rows
    check_reachability(
        problem, where=f"replan window from γ = {anchor.gamma:.1f} s", origin=anchor.gamma,
        clock="γ", intercepts=[f"its intercept #{r['index'] + 1} of {r['scheduled']} (target "
                               f"time {r['time']:.1f} s)" if r["scheduled"] != r["vehicle"]
                               else f"its intercept #{r['index'] + 1} (target time "
                               f"{r['time']:.1f} s)" for r in rows])
    return problem, rows


def window_rows(scenario, anchor: Anchor, warp: Warp, rotation, next_index, *, skip=(),
                least: float = 0.0, exclude=()) -> list[dict]:
    """The intercepts a window plans, one per vehicle not in ``exclude``: the first instant
    at or after ``next_index[i]`` (after it for a vehicle of ``skip``) that vehicle i flies
    and that comes at γ ≥ γ_a + ``least`` (:func:`window_instant`); each a dict (vehicle,
    index k of the instant's scheduled vehicle, scheduled, instant, time T [s], gamma =
    warp.fleet_time(T) [s]). Raises DrakeMonError when one comes less than
    MIN_INTERCEPT_LEAD after the anchor."""
    rows = []
    for i in range(scenario.n):
        if i in exclude:
            continue
        x = int(next_index[i])
        if i in skip:
            x = rotation.next_owned(i, x + 1)
        x = window_instant(rotation, warp, anchor.gamma + least, i, x)
        T = float(rotation.time(x))
        G = float(warp.fleet_time(T))
        owner, k = rotation.scheduled(x)
        if G - anchor.gamma < MIN_INTERCEPT_LEAD:
            raise DrakeMonError("monitoring", f"{scenario.names[i]}'s intercept {k + 1} "
                                f"at T = {T:g} s would come {G - anchor.gamma:.2f} s after the "
                                f"switch (< {MIN_INTERCEPT_LEAD} s): left to the plan in force")
        rows.append({"vehicle": scenario.names[i], "index": k,
                     "scheduled": scenario.names[owner], "instant": x, "time": T,
                     "gamma": G})
    return rows


def window_segments(scenario, rows, gamma_a: float, H: float) -> int:
    """The window's Bézier segments over [0, H]: ``monitoring.segments`` when given, else as
    long as the first plan's and shorter than NEAR_SEGMENT of the time to the nearest
    intercept (at least MIN_SEGMENT [virtual s]), at most ``max_segments``. One segment of
    degree N holding the join (p, p', p'') and an intercept (p, heading) has too few free
    coefficients left to lose or gain time along the way."""
    m, p = scenario.monitoring, scenario.planner
    if m.segments is not None:
        return int(m.segments)
    nearest = min(r["gamma"] for r in rows) - gamma_a
    h = min(scenario.t_f / p.segments, max(NEAR_SEGMENT * nearest, MIN_SEGMENT))
    return min(m.max_segments, max(1, int(math.ceil(H / h - 1e-9))))


def window_tasks(scenario, anchor: Anchor, rotation, rows, breaks,
                 match_curvature: bool = True) -> list:
    """One :class:`~drake_mon.planning.problem.VehicleTask` per row: the vehicle starts on
    the anchor (p, heading and p', with ``match_curvature`` p'') and meets its row's instant
    at t' = γ − γ_a over the target's nominal position there, with the instant's heading."""
    model = TargetModel(scenario.target)
    index = {name: i for i, name in enumerate(scenario.names)}
    tasks = []
    for r in rows:
        i = index[r["vehicle"]]
        t = r["gamma"] - anchor.gamma
        kseg, tau, on_break = locate(t, breaks)
        heading = intercept_heading(scenario, model, rotation.scheduled(r["instant"])[0],
                                    r["index"])
        ic = Intercept(time=t, heading=heading,
                       target=np.asarray(model.nominal_position(r["time"]), float).reshape(2),
                       segment=kseg, tau=tau, on_break=on_break)
        v = anchor.velocity[i]
        tasks.append(VehicleTask(
            name=scenario.names[i], start=anchor.position[i].copy(),
            start_heading=float(math.atan2(v[1], v[0])), final=None, final_heading=None,
            intercept=ic, start_velocity=v.copy(),
            start_acceleration=anchor.acceleration[i].copy() if match_curvature else None))
    return tasks


def window_instant(rotation, warp: Warp, gamma_least: float, vehicle: int, x: int) -> int:
    """The first instant ≥ x that ``vehicle`` flies and that is not in the past under the
    new warp (planned at γ ≥ ``gamma_least``): one in the past is not planned again.
    Relaxed, one closer than MIN_INTERCEPT_LEAD is not planned either (the join holds p, p',
    p'' there, so over < 0.5 s the new plan flies where the plan in force did) and the next
    one is."""
    x = rotation.next_owned(vehicle, x)
    while float(warp.fleet_time(rotation.time(x))) < gamma_least:
        x = rotation.next_owned(vehicle, x + 1)
    return x


def shifted(plan: Plan, gamma_a: float, targets) -> Plan:
    """The window's plan (solved in t' = γ − γ_a) on the fleet's virtual time γ."""
    return dataclasses.replace(
        plan, segment_breaks=plan.segment_breaks + gamma_a, t_f=float(plan.t_f + gamma_a),
        intercept_times=plan.intercept_times + gamma_a,
        target_at_intercepts=np.asarray(targets, float))


def too_early(problem: PlanningProblem, rows) -> None:
    """Raises ScenarioError when a vehicle cannot reach its intercept pose in the window's
    time even at best (:func:`drake_mon.planning.reach.intercept_window`: the Dubins path of
    the tightest turn flown at v_max, from the join's pose, under the plan's limits): such a
    window is not solved with hard intercepts at all."""
    from drake_mon.planning.reach import intercept_window

    lim = problem.limits
    for i, (task, row) in enumerate(zip(problem.tasks, rows)):
        ic = task.intercept
        w = intercept_window(task.start, task.start_heading, ic.target, ic.heading, lim.v_min,
                             lim.v_max, lim.omega_max, problem.intercept_aim * problem.epsilon)
        if w.decide(ic.time) is False:
            raise ScenarioError(
                f"vehicles[{i}]", f"unreachable: {task.name} cannot be over its intercept "
                f"{row['index'] + 1} (T = {row['time']:g} s) {ic.time:.2f} s after the switch: "
                f"it needs at least {w.earliest_bound:.2f} s (speed ≤ {lim.v_max:.2f} m/s, "
                f"turn radius ≥ {lim.v_min / lim.omega_max:.2f} m)")


def instant_window(scenario, anchor: Anchor, warp: Warp, rotation, vehicle: int, x: int,
                   limits=None):
    """(t', :class:`~drake_mon.planning.reach.Window`): how long after the join instant x
    comes (t' = γ − γ_a [virtual s]) and when ``vehicle`` can be over it from its pose at
    the join, under the window's limits (:func:`drake_mon.planning.problem.planning_limits`,
    or ``limits``: e.g. the vehicle's own, ``scenario.limits``) and ε·``intercept_aim`` —
    the numbers :func:`too_early` decides on."""
    from drake_mon.planning.reach import intercept_window

    p = scenario.planner
    lim = planning_limits(scenario) if limits is None else limits
    model = TargetModel(scenario.target)
    owner, k = rotation.scheduled(x)
    T = float(rotation.time(x))
    v = anchor.velocity[vehicle]
    w = intercept_window(anchor.position[vehicle], float(math.atan2(v[1], v[0])),
                         np.asarray(model.nominal_position(T), float).reshape(2),
                         intercept_heading(scenario, model, owner, k), lim.v_min, lim.v_max,
                         lim.omega_max, float(p.intercept_aim * p.epsilon))
    return float(warp.fleet_time(T)) - anchor.gamma, w
