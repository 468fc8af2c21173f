"""Problem 1 as numbers: the planning limits, each vehicle's required poses, and a reachability
pre-check that names the vehicle and the leg it cannot fly.

Everything the transcription, the initial guess and the after-solve check need from a
scenario is computed once here, so they agree on it (limits with the pace margin, where each
intercept falls on the segment grid, the target's nominal position at each intercept).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.util.errors import ScenarioError
from drake_mon.path import TargetModel
from drake_mon.scenario import Scenario


@dataclasses.dataclass(frozen=True)
class PlanningLimits:
    """The limits the plan is constrained to [m/s, m/s, rad/s]."""

    v_min: float
    v_max: float
    omega_max: float


def planning_limits(scenario: Scenario) -> PlanningLimits:
    """The vehicle limits, shrunk by the pace margin when ``planner.pace_margin`` is set.

    A plan flown at pace γ̇ has speed γ̇‖ṗ‖ and turn rate γ̇ω; with 1 − γ̇_max ≤ γ̇ ≤ 1 + γ̇_max
    (bound 4) it stays within the vehicle's limits when v ∈ [v_min/(1−γ̇_max), v_max/(1+γ̇_max)]
    and |ω| ≤ ω_max/(1+γ̇_max).
    """
    lim = scenario.limits
    if not scenario.planner.pace_margin:
        return PlanningLimits(lim.v_min, lim.v_max, lim.omega_max)
    g = scenario.coordination.gamma_dot_max
    out = PlanningLimits(lim.v_min / (1.0 - g), lim.v_max / (1.0 + g), lim.omega_max / (1.0 + g))
    if out.v_min >= out.v_max:
        raise ScenarioError(
            "limits", f"with the pace margin (coordination.gamma_dot_max = {g}) the speed range "
            f"of the plan is empty: v_min/(1−γ̇_max) = {out.v_min:.3f} m/s ≥ "
            f"v_max/(1+γ̇_max) = {out.v_max:.3f} m/s")
    return out


@dataclasses.dataclass(frozen=True)
class Intercept:
    """Vehicle i over the target at time ``time`` with heading ``heading``."""

    time: float
    heading: float
    target: np.ndarray  # (2,) nominal target position p_t(time) [m]
    segment: int  # segment holding the time (the later one on a break, S−1 at t_f)
    tau: float  # normalized time in that segment, in [0, 1]
    on_break: bool  # time is a segment break: the constraint acts on one control point


@dataclasses.dataclass(frozen=True)
class VehicleTask:
    """One vehicle's boundary conditions and intercept."""

    name: str
    start: np.ndarray  # (2,)
    start_heading: float
    final: np.ndarray | None  # (2,) or None (free)
    final_heading: float | None
    intercept: Intercept
    start_velocity: np.ndarray | None = None
    """(2,) p'(0) [m/s] or None. Optional boundary condition of a replan (re-anchoring,
    :mod:`drake_mon.replanning`): with it the start heading is implied (``start_heading``
    must be its direction) and the plan joins the previous one C¹ at the switch."""
    start_acceleration: np.ndarray | None = None
    """(2,) p''(0) [m/s²] or None (needs ``start_velocity``): the join is then C², so the
    curvature and the turn rate are continuous too."""

    def waypoints(self, t_f: float):
        """(time, position, heading or None) of every required pose, in time order."""
        pts = [(0.0, self.start, self.start_heading)]
        ic = self.intercept
        pts.append((ic.time, ic.target, ic.heading))
        if self.final is not None and ic.time < t_f:
            pts.append((t_f, self.final, self.final_heading))
        elif self.final_heading is not None and ic.time < t_f:
            pts.append((t_f, None, self.final_heading))
        return pts


@dataclasses.dataclass(frozen=True)
class PlanningProblem:
    """Problem 1 for a scenario: n vehicles, S segments of degree N on [0, t_f]."""

    n: int
    degree: int
    segments: int
    elevation: int
    t_f: float
    breaks: np.ndarray  # (S+1,)
    limits: PlanningLimits
    d_safe: float
    epsilon: float
    tasks: tuple
    intercept_weight: float = 0.0  # w of the aiming term w Σ‖p_i(t_i) − p_t(t_i)‖² [1/s³]
    intercept_aim: float = 1.0  # the program's miss bound as a fraction of ε
    separation_margin: float = 0.0  # [m] the program keeps d_safe + this between vehicles
    heading_weight: float = 0.0
    """w_h [1/s] of a soft intercept heading (relaxed replans): 0 keeps the heading
    hard (the tangent ∥ (cos θ, sin θ)); > 0 penalizes w_h v⊥², v⊥ the velocity's component
    normal to θ at the intercept [m/s] (:func:`drake_mon.planning.linear.
    intercept_normal_map`), and keeps only ⟨v, (cos θ, sin θ)⟩ ≥ 0 hard (within 90°)."""

    wind: tuple = (0.0, 0.0)
    """(w_x, w_y) [m/s] of a problem posed in the air mass (:mod:`drake_mon.planning.wind`): the
    curves are the air-relative positions q = p − w t, so the limits bound the airspeed and
    the air-relative turn rate, and every heading constrains the ground velocity q̇ + w.
    (0, 0): still air, the paper's problem."""

    @property
    def h(self) -> float:
        """Duration of a segment [s]."""
        return self.t_f / self.segments

    @property
    def names(self) -> list:
        return [t.name for t in self.tasks]


def locate(t: float, breaks: np.ndarray):
    S = len(breaks) - 1
    h = breaks[1] - breaks[0]
    k_real = t / h
    k_near = int(round(k_real))
    if abs(k_real - k_near) < 1e-9:
        k = min(k_near, S - 1)
        return k, (1.0 if k_near == S else 0.0), True
    k = min(int(math.floor(k_real)), S - 1)
    return k, float(k_real - k), False


def build_problem(scenario: Scenario) -> PlanningProblem:
    """The numbers of Problem 1 for ``scenario``; raises ScenarioError when a vehicle cannot
    reach a required pose within the plan's speed limit (see :func:`check_reachability`)."""
    p = scenario.planner
    limits = planning_limits(scenario)
    breaks = np.linspace(0.0, scenario.t_f, p.segments + 1)
    target = TargetModel(scenario.target)
    times = scenario.intercept_times()
    headings = scenario.intercept_headings()
    tasks = []
    for i, v in enumerate(scenario.vehicles):
        t = float(times[i])
        k, tau, on_break = locate(t, breaks)
        ic = Intercept(time=t, heading=float(headings[i]),
                       target=np.asarray(target.nominal_position(t), float).reshape(2),
                       segment=k, tau=tau, on_break=on_break)
        tasks.append(VehicleTask(
            name=v.name, start=np.asarray(v.initial_position, float),
            start_heading=float(v.initial_heading),
            final=None if v.final_position is None else np.asarray(v.final_position, float),
            final_heading=None if v.final_heading is None else float(v.final_heading),
            intercept=ic))
    problem = PlanningProblem(
        n=scenario.n, degree=p.degree, segments=p.segments, elevation=p.elevation,
        t_f=float(scenario.t_f), breaks=breaks, limits=limits, d_safe=float(scenario.d_safe),
        epsilon=float(p.epsilon), tasks=tuple(tasks),
        intercept_weight=float(p.intercept_weight), intercept_aim=float(p.intercept_aim),
        separation_margin=float(p.separation_margin))
    check_reachability(problem)
    return problem


def check_reachability(problem: PlanningProblem, *, where=None, origin: float = 0.0,
                       clock: str = "t", intercepts=None) -> None:
    """Raises ScenarioError when the straight line between two consecutive required positions
    of a vehicle (start, intercept, final) is longer than the plan's v_max times the time
    between them (no trajectory can fly it); the error names the vehicle and the leg.

    A scenario's problem names the field (``vehicles[i].intercept_time``) and its times t;
    a replan window's gives ``where`` (what to name instead of a field), ``origin`` (the
    fleet's virtual time γ_a of the window's t' = 0, so that the times read in the run's
    own ``clock``, "γ") and ``intercepts`` (how to call each vehicle's intercept, e.g.
    "its intercept #3 (target time 215.3 s)"); its start is the reference at the join."""
    v_max = problem.limits.v_max

    def at(t):
        return f"{t:g}" if where is None else f"{origin + t:.1f}"

    for i, task in enumerate(problem.tasks):
        pts = [(t, p) for t, p, _ in task.waypoints(problem.t_f) if p is not None]
        labels = (["its start", "its intercept point", "its final position"] if where is None
                  else ["its reference at the join", intercepts[i], "its final position"])
        fields = ["intercept_time", "final_position"]
        for j in range(len(pts) - 1):
            (t0, p0), (t1, p1) = pts[j], pts[j + 1]
            dist = float(np.linalg.norm(p1 - p0))
            # Every leg ends or starts at the intercept, which the program lets the vehicle
            # miss by up to intercept_aim·ε.
            if dist - problem.intercept_aim * problem.epsilon > v_max * (t1 - t0) * (1.0 + 1e-9):
                raise ScenarioError(
                    f"vehicles[{i}].{fields[j]}" if where is None else where,
                    f"unreachable: {task.name} cannot fly from {labels[j]} at {clock} = "
                    f"{at(t0)} s to {labels[j + 1]} ({p1[0]:.1f}, {p1[1]:.1f}) m at "
                    f"{clock} = {at(t1)} s: "
                    f"{dist:.1f} m in {t1 - t0:g} s needs {dist / max(t1 - t0, 1e-12):.2f} m/s "
                    f"> the plan's v_max {v_max:.2f} m/s")
