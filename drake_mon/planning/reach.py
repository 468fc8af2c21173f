"""Reachability of an intercept pose by a vehicle, decided before any solve.

A vehicle of the model (a unicycle: speed v ∈ [v_min, v_max], turn rate |ω| ≤ ω_max, no
acceleration limit) flies from the pose (p_0, ψ_0) to the pose (p_1, θ) in T seconds when
some curve of length ℓ joins them with curvature ≤ ω_max/v along it, flown in T. Bounds from
Dubins paths (:func:`drake_mon.planning.dubins.dubins_path`):

* **earliest** arrival: no curve is shorter than the Dubins path of the tightest radius
  r_min = v_min/ω_max, and none is flown faster than v_max, so T ≥ L(r_min)/v_max is
  necessary (``earliest_bound``); the Dubins path of radius r_max = v_max/ω_max flown at v_max
  (turn rate ω_max exactly) arrives at L(r_max)/v_max (``earliest_flown``): sufficient.
* a **constructed** flight (:func:`~drake_mon.planning.dubins.constant_speed_witness`): a Dubins path of some radius
  ρ with k loiter circles, flown at the constant speed its length asks; it exists ⇒ T is
  reachable;
* **late** arrival costs nothing but loiters: once the vehicle can arrive at T_1 along a
  path of length ℓ_1, it can arrive at every T ∈ [T_1, ℓ_1/v_min] by flying slower (a slower
  speed only loosens the curvature bound), and later still by inserting loiter circles of
  radius r_min (2π/ω_max seconds each at v_min) — so every T ≥ T_1 is reachable when
  ℓ_1/v_min − ℓ_1/v_max ≥ 2π/ω_max (``loiter`` below); a shorter path gets the planner.

``intercept_window`` gives these numbers for one vehicle and one intercept; ``leg_reachable``
decides one leg: by the bounds where they decide, and between them by the planner itself on
that leg (one vehicle, Problem 1 with the start pose and the intercept at the end), which is
also what the oracle of benchmarks/monitoring_scenarios.py calls. The ε of the intercept is
subtracted from the distances (the intercept may be missed by up to ε).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.planning.dubins import constant_speed_witness, dubins_path


@dataclasses.dataclass(frozen=True)
class Window:
    """When a vehicle can be at an intercept pose, relative to now [s]."""

    earliest_bound: float
    """No flight arrives earlier (necessary)."""
    earliest_flown: float
    """The Dubins path at r_max flown at v_max arrives then (sufficient)."""
    loiter_length: float
    """Length of that path [m]: with ℓ/v_min − ℓ/v_max ≥ 2π/ω_max every later time is
    reachable by slowing down and loitering."""
    loiter_free: bool
    """Whether every T ≥ earliest_flown is reachable (the condition above)."""

    witness: object = None
    """``witness(T)``: a constant-speed flight arriving at T, or None (see
    :func:`~drake_mon.planning.dubins.constant_speed_witness`)."""

    def decide(self, T: float):
        """True / False when the bounds or a constructed flight decide T, None when only a
        solve can."""
        if T < self.earliest_bound - 1e-9:
            return False
        if T >= self.earliest_flown and self.loiter_free:
            return True
        if self.witness is not None and self.witness(T) is not None:
            return True
        return None


def intercept_window(p0, h0, p1, h1, v_min, v_max, omega_max, epsilon=0.0) -> Window:
    """The :class:`Window` of the leg (p0, h0) → (p1, h1) (see the module docstring)."""
    tight = dubins_path(p0, h0, p1, h1, v_min / omega_max).length
    wide = dubins_path(p0, h0, p1, h1, v_max / omega_max).length
    lb = max(tight - epsilon, 0.0) / v_max
    flown = wide / v_max
    free = wide / v_min - wide / v_max >= 2.0 * math.pi / omega_max

    def witness(T):
        return constant_speed_witness(p0, h0, p1, h1, T, v_min, v_max, omega_max)
    return Window(lb, flown, wide, bool(free), witness)


def leg_problem(p0, h0, p1, h1, T, v_min, v_max, omega_max, epsilon, scenario):
    """Problem 1 for one vehicle on [0, T]: start pose, the intercept (p1, h1) at T, the end
    free; the vehicle's own limits (no pace margin), segments of ≤ 25 s."""
    from drake_mon.planning.problem import (Intercept, PlanningLimits, PlanningProblem,
                                            VehicleTask)

    p = scenario.planner
    S = max(1, int(math.ceil(T / 25.0 - 1e-9)))
    breaks = np.linspace(0.0, T, S + 1)
    ic = Intercept(time=float(T), heading=float(h1), target=np.asarray(p1, float),
                   segment=S - 1, tau=1.0, on_break=True)
    task = VehicleTask(name="leg", start=np.asarray(p0, float), start_heading=float(h0),
                       final=None, final_heading=None, intercept=ic)
    return PlanningProblem(
        n=1, degree=p.degree, segments=S, elevation=p.elevation, t_f=float(T), breaks=breaks,
        limits=PlanningLimits(v_min, v_max, omega_max), d_safe=float(scenario.d_safe),
        epsilon=float(epsilon), tasks=(task,), intercept_aim=float(p.intercept_aim))


def leg_reachable(p0, h0, p1, h1, T, v_min, v_max, omega_max, epsilon, scenario,
                  use_planner: bool = True):
    """(reachable, how) for flying (p0, h0) → (p1, h1) in T seconds: "dubins bound" (T is
    below the earliest possible arrival), "dubins" (the flown Dubins path and loiters, or a
    constructed constant-speed flight, suffice), "planner" / "planner failed: …" (the
    bounds left it open; without ``use_planner``: (None, "undecided …"))."""
    from drake_mon.util.errors import DrakeMonError
    from drake_mon.planning.planner import solve_problem

    if T <= 0:
        return False, "no time"
    w = intercept_window(p0, h0, p1, h1, v_min, v_max, omega_max, epsilon)
    verdict = w.decide(T)
    if verdict is not None:
        return verdict, ("dubins" if verdict else
                         f"dubins bound: {T:.1f} s < earliest {w.earliest_bound:.1f} s")
    if not use_planner:
        return None, "undecided by the bounds"
    try:
        solve_problem(leg_problem(p0, h0, p1, h1, T, v_min, v_max, omega_max, epsilon,
                                  scenario), scenario, accept_stalled=True)
    except DrakeMonError as e:
        return False, f"planner failed: {e}"
    return True, "planner"
