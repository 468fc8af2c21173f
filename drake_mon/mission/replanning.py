"""Continuous monitoring for as long as it takes: repeated intercepts and online replanning.

The paper plans one intercept per vehicle on [0, t_f] and absorbs the target's speed changes
by time coordination within Remark 4 (|γ̇_d − 1| ≤ γ̇_d,max). A scenario with a
``monitoring`` section (:class:`drake_mon.scenario.MonitoringConfig`) asks for more:

* **Repeated intercepts.** Vehicle i flies over the target at T_i (its first intercept, iΔ
  by default), then again every ``period`` (nΔ by default: the fleet takes turns), up to the
  virtual time ``until`` (:func:`schedule`). Intercept times are virtual times of the target
  (places on its path: the target is at p_t(T) when its nominal clock η_t reads T).
* **Replanning in the diagram** (:class:`drake_mon.systems.replanner.Replanner`). A replan
  plans a window [γ_a, γ_a + H] of the fleet's virtual time from what the fleet knows when
  it is triggered: the plan in force, each vehicle's virtual time and pace, and the target's
  progress as the leaders measure it (γ̂_t and its rate r̂).
* **The warp.** The fleet's virtual time γ (the coordination state: continuous, never reset)
  and the target's virtual time T are tied by the warp of the plan in force,

      T(γ) = T_0 + r (γ − γ_0),

  the identity (γ_0 = T_0 = 0, r = 1) for the first plan. A replan sets γ_0 to the fleet's
  mean γ predicted for the switch (its plans start at γ_a, the most advanced vehicle's),
  T_0 = γ̂_t at the switch and r = r̂ clamped to [min_rate, max_rate]: the new plan aims
  each intercept T at γ = γ_0 + (T − T_0)/r, with the target's position p_t(T), and the
  leaders' pace law (Eq. 23) sees the target through the inverse map,
  γ̂_t ↦ γ_0 + (γ̂_t − T_0)/r (:func:`warp_law`, in C++). So a target that stops or runs 40 %
  fast is re-planned for at the rate it is measured at, and time coordination only has to
  absorb what the measurement got wrong since the last replan.
* **Re-anchoring** (:func:`window_problem`). Each vehicle's new plan starts on the plan in
  force at γ_a: position, velocity p' (hence heading and speed) and, with
  ``match_curvature`` (default), acceleration p'' (hence curvature and turn rate), through
  the optional start boundary conditions of :mod:`drake_mon.planning.linear`. The reference
  of every vehicle is therefore C² in its virtual time across the switch (C¹ without
  ``match_curvature``); in clock time its velocity p'γ̇ is continuous as γ̇ is.
* **Latency.** The new plan takes effect ``latency`` clock seconds after the trigger
  (default: a configured bound, so the same seed gives the same log bit for bit), rounded
  up to the check grid; γ_a is the fleet's virtual time predicted for the switch,
  γ_i + γ̇_i·latency (mean over the vehicles). A solve that takes longer than that is
  flagged ``late`` in its record (and counted in the summary): its switch came before the
  plan could have existed. ``measured_latency: true`` waits for such a solve instead (the
  switch at the end of the solve, on the check grid; honest timing, not reproducible).
  Vehicles still short of γ_a at the switch fly on along the plan they were flying until
  they reach it (:func:`~drake_mon.systems.plan_switch.plan_regions`, ``before``).
* **Relaxed replans** (``relax``, default true; issue 20). A window that cannot be planned
  with hard intercepts — unreachable before solving (:func:`too_early`, the Dubins bound of
  :mod:`drake_mon.planning.reach` from the join's pose), infeasible, or a stalled solver —
  is solved again with the intercepts soft (:func:`relaxed_problem`: the miss penalized by
  ``relax_weight``, the heading error by ``relax_heading_weight``; the vehicle limits,
  separation and the join hard), so the fleet always gets the flyable plan that comes
  closest; its record's ``relaxed`` holds the hard window's failure and each intercept's
  planned miss and heading error.
* **Reassignment** (``reassign``, default true; issue 20). Who flies each scheduled instant
  is a rotation (:mod:`drake_mon.mission.rotation`); before a window is solved, an instant
  its vehicle cannot reach in time (the Dubins bound) goes to a free vehicle that can, and
  the rotation shifts from then on (:func:`assign`; the record's ``reassigned``).
* **Window segments** are as long as the first plan's but at most NEAR_SEGMENT of the time
  to the window's nearest intercept (one segment holding the join and an intercept cannot
  lose or gain time; :func:`window_problem`).
* **A failed replan** (the relaxed window too cannot be planned: no plan satisfies the
  vehicle limits from the join; the message names the vehicle and the constraint) is logged
  with the planner's message and changes nothing: the fleet keeps flying the plan in force (beyond its window
  it continues straight, as every plan does), and the triggers may try again after
  ``holdoff``. A stalled SQP whose point passes the dense check and holds the join is a
  feasible plan and is accepted (``accept_stalled``); a replan that fails right after a
  failed one is tried once more with the nearest vehicle's next intercept given up
  (``skip_after_failure``, ``skip`` of :func:`window_problem`, logged as ``skipped``).

The intercepts of a monitoring run are judged (:func:`intercepts`) at the instant the
vehicle's target virtual time τ_i(t) = T(γ_i(t)) (under the warp in force, logged as
``target_time``) reaches T_ik: the miss is the distance to the true target then.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time

import numpy as np

from drake_mon.mission import horizon
from drake_mon.mission.rotation import GONE, Rotation
from drake_mon.util.errors import DrakeMonError, ScenarioError
from drake_mon.metrics.interception import judge_intercept
from drake_mon.path import TargetModel
from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import (Intercept, PlanningProblem, VehicleTask, locate,
                                        check_reachability, planning_limits)
from pydrake.symbolic import Variable, max as sym_max

from drake_mon.systems.block import SymbolicBlock, variables
from drake_mon.util.threads import one_blas_thread
from drake_mon.util.tolerance import floor_count

MIN_INTERCEPT_LEAD = 0.5
"""A replan whose next intercept would come less than this after the switch [virtual s] is
not tried (the plan in force flies that intercept)."""


# ----- the schedule --------------------------------------------------------------------------
def schedule(scenario, rotation=None) -> list[list[float]]:
    """Per vehicle, its scheduled intercept times T_ik ≤ ``monitoring.until`` [s]; with a
    :class:`~drake_mon.mission.rotation.Rotation`, the times of the instants it flies."""
    m = scenario.monitoring
    if rotation is not None:
        return [[float(rotation.time(x)) for x in rotation.owned(i, m.until)]
                for i in range(scenario.n)]
    period = scenario.monitoring_period()
    out = []
    for T in scenario.intercept_times():
        count = floor_count(m.until - T, period) + 1
        out.append([float(T + k * period) for k in range(max(count, 1))])
    return out


def intercept_time(scenario, vehicle: int, k: int) -> float:
    """T_ik [s], also beyond ``until`` (a window plans each vehicle's next intercept)."""
    return float(scenario.intercept_times()[vehicle] + k * scenario.monitoring_period())


def intercept_heading(scenario, model: TargetModel, vehicle: int, k: int) -> float:
    """θ of intercept k of a vehicle: its first θ_i for k = 0; then the path's heading at the
    intercept place ("path") or θ_i again ("same")."""
    first = float(scenario.intercept_headings()[vehicle])
    if k == 0 or scenario.monitoring.repeat_heading == "same":
        return first
    s = model.nominal_abscissa(intercept_time(scenario, vehicle, k))
    return float(model.path.heading(s))


# ----- the warp ------------------------------------------------------------------------------
def warp_target_time(gamma, gamma0, T0, inv_r):
    """T(γ) = T_0 + r (γ − γ_0) with r = 1/inv_r [s]. Scalar-type generic (floats, arrays,
    symbolic Expressions): :class:`Warp` and :func:`warp_law_block` evaluate this one map."""
    return T0 + (gamma - gamma0) / inv_r


def warp_fleet_time(T, gamma0, T0, inv_r):
    """γ(T) = γ_0 + (T − T_0)/r, the inverse of :func:`warp_target_time` [s] (generic)."""
    return gamma0 + (T - T0) * inv_r


def blend_fade(t, t_s, blend, maximum=max):
    """b(t) = max(0, 1 − (t − t_s)/blend): the weight of a switch's pace offset δ at t
    (``maximum``: ``max`` for floats, ``pydrake.symbolic.max`` for Expressions)."""
    return maximum(0.0, 1.0 - (t - t_s) / float(blend))


@dataclasses.dataclass(frozen=True)
class Warp:
    """T(γ) = T_0 + r (γ − γ_0): the target's virtual time at the fleet's virtual time γ."""

    gamma0: float = 0.0
    T0: float = 0.0
    rate: float = 1.0

    def target_time(self, gamma):
        return warp_target_time(np.asarray(gamma, float), self.gamma0, self.T0, 1.0 / self.rate)

    def fleet_time(self, T):
        return warp_fleet_time(np.asarray(T, float), self.gamma0, self.T0, 1.0 / self.rate)

    def vector(self) -> np.ndarray:
        """The Replanner's ``warp`` output: [γ_0, T_0, 1/r]."""
        return np.array([self.gamma0, self.T0, 1.0 / self.rate])

    @staticmethod
    def from_vector(v) -> "Warp":
        return Warp(float(v[0]), float(v[1]), 1.0 / float(v[2]))


def warp_law_block(name: str, n: int, n_l: int, blend: float = 0.0) -> SymbolicBlock:
    """The warp in C++ (a SymbolicBlock). In ``gamma_t_sample`` (3 n_l: the leaders'
    [γ̂_k, r̂_k, t_k]), ``warp`` ([γ_0, T_0, 1/r]), ``gamma`` (n) and, with ``blend`` > 0,
    ``pace_offset`` ([δ_1 … δ_nl, t_s]); out ``gamma_t_sample`` (3 n_l: the samples in the
    fleet's virtual time, [γ_0 + (γ̂_k − T_0)/r + δ_ℓ b(t), r̂_k/r, t_k], for the pace law) and
    ``target_time`` (n: τ_i = T_0 + r(γ_i − γ_0)).

    b(t) = max(0, 1 − (t − t_s)/blend) fades out, over ``blend`` seconds after the switch at
    t_s, the jump δ_ℓ that the new warp makes in what leader ℓ's pace law sees (the Replanner
    sets δ_ℓ = old view − new view at the switch): the pace law's error is continuous across a
    switch and γ̇_d ramps instead of stepping. The plan and τ_i switch at once."""
    t = Variable(name + "/t")
    sample = variables(name + "/gamma_t_sample", 3 * n_l)
    warp = variables(name + "/warp", 3)
    gamma = variables(name + "/gamma", n)
    g0, T0, inv_r = warp
    inputs = {"gamma_t_sample": sample, "warp": warp, "gamma": gamma}
    if blend > 0:
        offset = variables(name + "/pace_offset", n_l + 1)
        fade = blend_fade(t, offset[n_l], blend, sym_max)
        inputs["pace_offset"] = offset
    mapped = []
    for j in range(n_l):
        g, r, t_k = sample[3 * j:3 * j + 3]
        seen = warp_fleet_time(g, g0, T0, inv_r)
        if blend > 0:
            seen = seen + offset[j] * fade
        mapped += [seen, r * inv_r, t_k + 0.0 * g]
    tau = [warp_target_time(g, g0, T0, inv_r) for g in gamma]
    return SymbolicBlock(name, inputs=inputs,
                         outputs={"gamma_t_sample": mapped, "target_time": tau},
                         time=t if blend > 0 else None)


# ----- one replan ----------------------------------------------------------------------------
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
    :func:`intercept_heading`. With a ``rotation`` (:class:`~drake_mon.mission.rotation.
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
    model = TargetModel(scenario.target)
    tail = 0.5 * scenario.delta if m.tail is None else float(m.tail)
    S = p.segments if m.segments is None else int(m.segments)
    if rotation is None:  # the schedule: next_index[i] is vehicle i's own intercept k
        rotation = Rotation.of(scenario)
        next_index = [rotation.instant(i, k) for i, k in enumerate(next_index)]
    least = MIN_INTERCEPT_LEAD if relaxed else 0.0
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
    H = max(r["gamma"] for r in rows) - anchor.gamma + tail
    if m.segments is None:
        # Segments as long as the first plan's, and shorter than NEAR_SEGMENT of the time to
        # the nearest intercept: one segment of degree N holding the join (p, p', p'') and
        # an intercept (p, heading) has too few free coefficients left to lose or gain time
        # along the way (measured: a window whose intercept came 17 s after the join failed
        # with 9 segments of 17.7 s and converged with 12 of 13.2 s).
        nearest = min(r["gamma"] for r in rows) - anchor.gamma
        h = min(scenario.t_f / p.segments, max(NEAR_SEGMENT * nearest, MIN_SEGMENT))
        S = min(m.max_segments, max(1, int(math.ceil(H / h - 1e-9))))
    S *= int(refine)
    breaks = np.linspace(0.0, H, S + 1)
    tasks = []
    index = {name: i for i, name in enumerate(scenario.names)}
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


class Assignment:
    """The reachability figures of one window's join (:func:`instant_window`, cached) and
    the shifted rotations that give an instant to another vehicle (:meth:`candidates`)."""

    def __init__(self, scenario, anchor: Anchor, warp: Warp, rotation):
        self.scenario, self.anchor, self.warp = scenario, anchor, warp
        self._base = rotation  # an instant's time, place and heading do not depend on shifts
        self._cache = {}

    def window(self, j: int, x: int, own: bool = False):
        """(t', Window) of vehicle j and instant x (:func:`instant_window`) under the
        window's limits, or with ``own`` the vehicle's own (no pace margin)."""
        if (j, x, own) not in self._cache:
            self._cache[(j, x, own)] = instant_window(
                self.scenario, self.anchor, self.warp, self._base, j, x,
                self.scenario.limits if own else None)
        return self._cache[(j, x, own)]

    def bounds(self, xs) -> dict:
        """The reachability bounds of every vehicle (rows) at the instants ``xs``
        (columns), for :func:`drake_mon.planning.assignment.assign_instants`: time_to_go
        (m,), earliest_own, earliest, flown (k, m) [s], sure (k, m) and tier (k, m)."""
        from drake_mon.planning.assignment import tiers

        n = self.scenario.n
        out = {"time_to_go": np.array([self.window(0, x)[0] for x in xs])}
        own = [[self.window(v, x, own=True)[1] for x in xs] for v in range(n)]
        win = [[self.window(v, x)[1] for x in xs] for v in range(n)]
        out["earliest_own"] = np.array([[w.earliest_bound for w in r] for r in own])
        out["earliest"] = np.array([[w.earliest_bound for w in r] for r in win])
        out["flown"] = np.array([[w.earliest_flown for w in r] for r in win])
        out["sure"] = np.array([[win[v][q].decide(out["time_to_go"][q]) is True
                                 for q in range(len(xs))] for v in range(n)])
        out["tier"] = tiers(out["time_to_go"], out["earliest_own"], out["earliest"],
                            out["sure"])
        return out

    def instants(self, rotation, nexts) -> list:
        """Each vehicle's first instant of the window (:func:`window_instant`)."""
        return [window_instant(rotation, self.warp, self.anchor.gamma, i, int(x))
                for i, x in enumerate(nexts)]

    def late(self, i: int, x: int) -> bool:
        """Whether vehicle i cannot make instant x even at its own limits: it comes sooner
        after the join than the Dubins bound of the earliest possible arrival at the
        vehicle's v_max and tightest turn (and not within MIN_INTERCEPT_LEAD). Late only
        under the window's limits (the pace margin) is left to the relaxed solve, which the
        Replanner may then reassign (the plan in force, re-timed by later replans and flown
        up to the vehicle's own limits, often still makes it)."""
        t, w = self.window(i, x, own=True)
        return MIN_INTERCEPT_LEAD <= t < w.earliest_bound - 1e-9

    def candidates(self, rotation, nexts, x: int, i: int) -> list:
        """The shifted rotations that give vehicle i's instant x to a free vehicle j that
        may make it, each leaving every vehicle's first instant of the window at or above
        its Dubins bound: [(sure, slack, j, rotation, nexts)], best first (see
        :func:`assign`)."""
        current = self.instants(rotation, nexts)
        out = []
        for j in (int(v) for v in np.roll(rotation.order, -int(rotation.slot[i]))[1:]):
            if not rotation.flies(j, x):  # lost
                continue
            t, w = self.window(j, x)
            sure = w.decide(t)
            if current[j] <= x or sure is False:
                continue
            rot = rotation.reassign(x, j)
            nx = rot.renumber(nexts, x)
            checks = [self.window(v, y) for v, y in enumerate(self.instants(rot, nx))
                      if y < GONE]
            if any(tt < ww.earliest_bound - 1e-9 for tt, ww in checks):
                continue
            out.append((sure is True, min(tt - ww.earliest_flown for tt, ww in checks), j,
                        rot, nx))
        # a sure one first, then the most slack, then the order after i (stable sort)
        out.sort(key=lambda c: (not c[0], -round(c[1], 9)))
        return out

    def move(self, rotation, x: int, i: int, j: int, sure: bool, why: str,
             decided_by: str = "bound") -> dict:
        """The log of giving instant x from vehicle i to j (see :func:`assign`):
        ``decided_by`` "bound" (i's own limits, ``from_earliest`` at those) or "solve"
        (the relaxed window's planned miss; ``from_earliest`` under the window's)."""
        names = list(self.scenario.names)
        (t_i, w_i), (_, w_j) = self.window(i, x, own=decided_by == "bound"), self.window(j, x)
        owner, k = rotation.scheduled(x)
        return {"instant": int(x), "index": k, "scheduled": names[owner],
                "time": float(rotation.time(x)), "from": names[i], "to": names[j],
                "decided_by": decided_by,
                "time_to_go": t_i, "from_earliest": float(w_i.earliest_bound),
                "to_earliest": float(w_j.earliest_bound), "to_sure": bool(sure),
                "reason": why + f"; {names[j]}, free, " + (
                    f"can (it needs ≥ {w_j.earliest_bound:.2f} s and a flight exists)" if sure
                    else f"may (it needs ≥ {w_j.earliest_bound:.2f} s; the bounds leave it "
                         "to the solve)")}


def assign(scenario, anchor: Anchor, warp: Warp, rotation, nexts, exclude=()):
    """The fleet, not the vehicle, watches the target: who flies which of the window's
    instants, decided before the window is solved. Returns (rotation, nexts, moves).

    ``nexts``: each vehicle's next instant under ``rotation``. The window holds each
    vehicle's first instant not in the past under ``warp`` (:func:`window_instant`); these
    instants (a lost vehicle's :data:`GONE` is none) are assigned to the vehicles by
    :func:`drake_mon.planning.assignment.assign_instants` on the reachability bounds from
    each vehicle's pose at the join (:meth:`Assignment.bounds`): a vehicle keeps its instant
    unless another can make it in a better tier (a known flight, or within the window's
    limits, where it could make it only beyond them or not at all). ``exclude``: vehicles
    that get none of these instants (their owners' next free vehicle in the order flies
    them). The rotation is shifted at each
    instant, in time order, whose vehicle changes (:meth:`~drake_mon.mission.rotation.
    Rotation.reassign`: the following instants go round the order from there). Each change
    is a move {instant, index, scheduled, time, from (its vehicle under ``rotation``), to,
    decided_by "assignment", time_to_go, from_earliest, to_earliest, to_sure, reason} (s)
    (:meth:`Assignment.move`); a move with from = to sets an instant back after a shift
    before it (every shift is logged, so that :meth:`~drake_mon.mission.rotation.Rotation.
    replay` rebuilds the rotation; :func:`summary` counts the others)."""
    from drake_mon.planning.assignment import assign_instants

    a = Assignment(scenario, anchor, warp, rotation)
    names = list(scenario.names)
    nexts = np.array(nexts, float)
    current = a.instants(rotation, nexts)
    xs = sorted(set(x for x in current if x < GONE))  # a lost vehicle has no instant
    bounds = a.bounds(xs)
    owner_now = np.array([current.index(x) if x in current else -1 for x in xs])
    decision = assign_instants(bounds["time_to_go"], bounds["earliest_own"],
                               bounds["earliest"], bounds["flown"], bounds["sure"],
                               owner_now, exclude)
    rot, moves = rotation, []
    tier_words = ("a flight is known", "the window's solve decides",
                  "only beyond the window's limits", "not at all")
    for q, x in enumerate(xs):
        j, i = int(decision.owner[q]), int(rotation.owner(x))
        if j < 0 or j == int(rot.owner(x)):
            continue
        rot = rot.reassign(x, j)
        t_i, w_i = a.window(i, x)
        tier_i, tier_j = int(bounds["tier"][i, q]), int(bounds["tier"][j, q])
        if i == j:  # a shift before it moved the order round: it is set back
            why = f"{names[j]} keeps it"
        else:
            why = (f"{names[i]} can be over it {t_i:.2f} s after the switch: "
                   f"{tier_words[tier_i]} (it needs ≥ {w_i.earliest_bound:.2f} s at the "
                   f"window's limits); {names[j]}: {tier_words[tier_j]}")
        move = a.move(rot, x, i, j, bool(bounds["sure"][j, q]), why, "assignment")
        move["reason"] = why
        moves.append(move)
    if moves:
        shifted_nexts = rot.renumber(nexts, min(m["instant"] for m in moves))
        kept = sorted(x for x in a.instants(rot, shifted_nexts) if x < GONE)
        if kept != xs:  # never for one block of instants
            return rotation, nexts, []
        nexts = shifted_nexts
    return rot, nexts, moves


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


def fleet_assignment(scenario, anchor: Anchor, warp: Warp, rotation, nexts, lost=()):
    """Who flies which instant of a replan's window: the one place the Replanner decides
    it. Each vehicle of ``lost`` (learned lost since the rotation in force was made) is
    taken out of the rotation from its next instant on (:meth:`~drake_mon.mission.
    rotation.Rotation.without`: the rotation of n − 1), then, with ``monitoring.reassign``,
    the window's instants that their vehicle cannot make are reassigned (:func:`assign`).
    Returns (rotation, nexts, moves, losses): losses [{vehicle, instant, time}] in the
    order applied (Rotation.replay applies them before the moves)."""
    names = list(scenario.names)
    nexts = np.array(nexts, float)
    losses = []
    for v in lost:
        m = int(nexts[v])
        if m >= GONE:
            continue
        losses.append({"vehicle": names[v], "instant": m, "time": float(rotation.time(m))})
        rotation = rotation.without(m, v)
        nexts = rotation.renumber(nexts, m)
    moves = []
    if scenario.monitoring.reassign:
        gone = tuple(int(i) for i in np.flatnonzero(nexts >= GONE))
        rotation, nexts, moves = assign(scenario, anchor, warp, rotation, nexts, exclude=gone)
    return rotation, nexts, moves, losses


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


# ----- after the run -------------------------------------------------------------------------
def intercepts(log, scenario) -> list[dict]:
    """One record per scheduled intercept (instant) of a monitoring run, by its scheduled
    vehicle, in time order: the fields of :func:`drake_mon.metrics.intercepts` plus
    ``index`` (k, 0-based), ``heading``, ``assigned`` (the vehicle that was to fly it: the
    scheduled one, or the one a replan reassigned it to, :meth:`~drake_mon.mission.rotation.
    Rotation.replay` of the log's replans) and the fleet's cover of that instant
    (:func:`covered`). Intercept k of vehicle i is judged on its assigned vehicle j, at the
    first clock time at which j's target virtual time τ_j(t) (the logged ``target_time``)
    reaches T_ik; "not reached" when it never does within the log."""
    model = TargetModel(scenario.target)
    half = horizon.margin(scenario)
    eps = float(scenario.planner.epsilon)
    plan = Rotation.of(scenario)
    flown = Rotation.replay(scenario, getattr(log, "replans", None))
    out = []
    for i, times in enumerate(schedule(scenario)):
        for k, T in enumerate(times):
            theta = intercept_heading(scenario, model, i, k)
            j = flown.owner(plan.instant(i, k))
            rec = {"vehicle": scenario.names[i], "index": k, "scheduled_time": T,
                   "assigned": scenario.names[j],
                   "heading": theta, "outcome": "not reached", "time": None,
                   "miss_distance": None, "heading_error": None, "closest_approach": None,
                   "epsilon": eps, "gamma_end": float(log.target_time[-1, j])}
            rec.update(judge_intercept(log, j, log.target_time[:, j], T, theta, eps, half))
            rec.update(covered(log, rec["time"], eps, scenario.names))
            out.append(rec)
    return out


def covered(log, t, epsilon: float, names) -> dict:
    """Whether the fleet, not only the scheduled vehicle, is over the target at clock time t:
    ``fleet_miss`` (the least distance of any vehicle to the target then [m]) and
    ``covered_by`` (the nearest vehicle's name when within ε, else None); both None when t
    is None (the instant was never reached)."""
    if t is None:
        return {"fleet_miss": None, "covered_by": None}
    rel = [np.hypot(np.interp(t, log.t, log.uav_state[:, i, 0] - log.target_position[:, 0]),
                    np.interp(t, log.t, log.uav_state[:, i, 1] - log.target_position[:, 1]))
           for i in range(log.n)]
    j = int(np.argmin(rel))
    return {"fleet_miss": float(rel[j]),
            "covered_by": names[j] if rel[j] <= epsilon else None}


def tracking_error(log) -> np.ndarray:
    """‖p_i(γ_i(t)) − p̂_i(t)‖ (K, n) [m] from the logged reference (the plan in force)."""
    ref = log.reference.reshape(len(log.t), log.n, 6)[:, :, :2]
    return np.linalg.norm(ref - log.uav_state[:, :, :2], axis=2)


def without_replanning(scenario):
    """The scenario with ``monitoring.replan`` false (the ablation)."""
    return dataclasses.replace(scenario, monitoring=dataclasses.replace(
        scenario.monitoring, replan=False))


JSON_FIELDS = ("time", "trigger", "outcome", "message", "skipped", "relaxed", "refined",
               "reassigned", "lost", "fallback",
               "switch_time", "latency",
               "late", "late_cpu",
               "solve_seconds", "solve_cpu_seconds", "window", "target_window", "rate",
               "segments", "intercepts", "plan", "timings")
"""The fields of a replan in mission.json (in this order)."""


def replans_json(records) -> dict:
    """mission.json's "replanning": the summary and every replan (time [s] of the trigger,
    trigger, outcome "switched" / "failed" (with the planner's message) / "planned" (the
    run ended before the switch), switch time and latency [s], ``late`` (the solve took
    longer than the latency it was granted: the switch came before the plan could have
    existed), solve seconds (wall and CPU), window [γ_a, γ_a + H] in the fleet's virtual time and in the target's, the target
    rate planned for, segments and the intercepts planned)."""
    out = []
    for r in records:
        out.append({k: r.get(k) for k in JSON_FIELDS})
    return {**summary(records), "records": out}


def summary(records) -> dict:
    """The replans of a run in numbers (for mission.json and the benchmark)."""
    solved = [r for r in records if r["outcome"] == "switched"]
    seconds = [r["solve_seconds"] for r in solved if r.get("solve_seconds") is not None]
    triggers = {}
    for r in records:
        triggers[r["trigger"]] = triggers.get(r["trigger"], 0) + 1
    return {"replans": len(records), "switched": len(solved),
            "relaxed": sum(bool(r.get("relaxed")) for r in solved),
            "reassigned": sum(m["from"] != m["to"] for r in solved
                              for m in r.get("reassigned") or ()),
            "fallback": sum(bool(r.get("fallback")) for r in solved),
            "failed": sum(r["outcome"] == "failed" for r in records),
            "late": sum(bool(r.get("late")) for r in records),
            "late_cpu": sum(bool(r.get("late_cpu")) for r in records),
            "triggers": triggers,
            "solve_seconds_median": float(np.median(seconds)) if seconds else None,
            "solve_seconds_max": float(np.max(seconds)) if seconds else None,
            "solve_seconds_total": float(sum(r["solve_seconds"] for r in records
                                             if r.get("solve_seconds") is not None))}


def final_goal(scenario, rotation=None) -> np.ndarray:
    """Per vehicle, its last intercept T (under ``rotation``: of the instants it flies) +
    Δ/4 [s]: the target virtual time at which the run may end (:func:`fly`); −∞ for a
    vehicle that a shifted rotation left without an instant up to ``until``."""
    return (np.array([times[-1] if times else -np.inf
                      for times in schedule(scenario, rotation)])
            + horizon.margin(scenario))


def fly(simulator, scenario, target_time_port, t_final=None, on_step=None,
        replanner=None) -> horizon.Ending:
    """Advances an initialized monitoring mission to the end of its run: ``t_final`` when
    given; otherwise at least t_f, then on until every vehicle's target virtual time has
    passed its last intercept by Δ/4 (a Simulator monitor on ``target_time``), at most until
    :meth:`Scenario.monitoring_duration`. With a ``replanner``, its last intercepts are
    those of the rotation in force (:attr:`Replanner.goal
    <drake_mon.systems.replanner.Replanner.goal>`: reassignments move them). ``on_step(context)``, when given, is
    called after every step (progress)."""
    if t_final is not None:
        with horizon.watched(simulator, on_step):
            simulator.AdvanceTo(float(t_final))
        return horizon.Ending(float(t_final), "t_final")
    goal = final_goal(scenario) if replanner is None else (lambda: replanner.goal)
    return horizon.fly_until_passed(simulator, target_time_port, goal, float(scenario.t_f),
                                    scenario.monitoring_duration(),
                                    ("schedule passed", "max_duration"), on_step)
