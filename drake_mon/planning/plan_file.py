"""The rules of a plan file, ``plan.npz`` and its ``plan.json``, and of a plan flown with a
scenario (read by :func:`drake_mon.planning.io.load_plan`).

``plan.npz`` (n vehicles, S segments of degree N): control_points (n, S, N+1, 2) [m],
segment_breaks (S+1,) [s] increasing from 0 to t_f, t_f () [s], intercept_times (n,) [s] in
(0, t_f], intercept_headings (n,) [rad], target_at_intercepts (n, 2) [m], v_min < v_max [m/s],
omega_max [rad/s], d_safe [m], epsilon [m] ≥ 0, solve_seconds [s] ≥ 0 — every number finite
and within the scenario's bounds (:mod:`drake_mon.scenario`), n ≥ 1, S ≥ 1, 3 ≤ N ≤ 20 (the
planner's own range) and n·S·(N+1)·2 ≤ ``MAX_PLANNER_VARIABLES``. ``plan.json``, when
present: UTF-8 JSON, an object whose ``solver`` and ``solver_status`` are strings, ``report``
an object (a PlanReport) and ``planning_key`` a string.

A plan flown with a scenario (``run --plan``, ``diagram --plan``, ``verify --plan``, a
campaign's ``plan``) must fit it, or it is **refused** (one line naming the file and the
array): the same vehicle count and t_f, limits no wider than the scenario's
(v_min ≥ limits.v_min, v_max ≤ limits.v_max, omega_max ≤ limits.omega_max: a plan of looser
limits would be flown beyond the vehicles'), d_safe ≥ the scenario's, ε ≤ planner.epsilon
(the verdict judges the intercepts by the plan's ε), and its curves no faster than
:data:`SPEED_SLACK` × limits.v_max at any of :data:`SPEED_SAMPLES` samples per segment. A
warm start (``plan --warm-start``) is a plan of a nearby scenario: only the file's own rules
apply.
"""

from __future__ import annotations

import numpy as np

from drake_mon.util.errors import FileFormatError
from drake_mon.scenario.file_fields import ArrayFields, JsonFields
from drake_mon.planning.plan import Plan
from drake_mon.scenario import (MAX_ANGLE, MAX_LENGTH, MAX_PLANNER_VARIABLES, MAX_SPEED,
                                MAX_TIME, MAX_TURN_RATE)

SPEED_SLACK = 1.1
"""A flown plan's sampled speed may exceed the scenario's v_max by this factor at most (the
planner keeps its own plans within v_max to its tolerance; 10 % leaves room for a plan
checked at other samples, not for one of another vehicle)."""

SPEED_SAMPLES = 16
"""Samples per segment and vehicle of the speed check of a flown plan."""

MAX_PLAN_BYTES = 16 * 10 ** 6
"""Most bytes of the arrays of a plan file, checked from its headers before loading (the
largest plan of the planner's bounds, 10⁵ control-point numbers, takes 0.8 MB)."""

REL = 1e-9
"""Relative tolerance of the comparisons of a plan's limits with a scenario's."""


def check_plan_arrays(arrays: dict, source) -> None:
    """Checks the arrays of a plan file; raises FileFormatError naming ``source: ARRAY``."""
    f = ArrayFields(arrays, source)
    f.present(Plan.ARRAYS)
    cp = f.array("control_points", ("n", "S", "N+1", 2), minimum={"n": 1, "S": 1, "N": 3},
                 maximum={"N": 20})
    f.require(cp.size <= MAX_PLANNER_VARIABLES, "control_points",
              f"holds {cp.size} numbers n·S·(N+1)·2 (at most {MAX_PLANNER_VARIABLES:,}), got "
              f"shape {cp.shape}")
    f.within("control_points", ge=-MAX_LENGTH, le=MAX_LENGTH, unit="m")
    t_f = f.scalar("t_f", gt=0, le=MAX_TIME, unit="s")
    f.array("segment_breaks", ("S+1",))
    f.increasing("segment_breaks", start=0.0, end=t_f)
    f.array("intercept_times", ("n",))
    f.within("intercept_times", ge=0, le=t_f * (1 + REL), unit="s")
    f.array("intercept_headings", ("n",))
    f.within("intercept_headings", ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")
    f.array("target_at_intercepts", ("n", 2))
    f.within("target_at_intercepts", ge=-MAX_LENGTH, le=MAX_LENGTH, unit="m")
    v_min = f.scalar("v_min", gt=0, le=MAX_SPEED, unit="m/s")
    v_max = f.scalar("v_max", gt=0, le=MAX_SPEED, unit="m/s")
    f.require(v_max > v_min, "v_max", f"must be > v_min = {v_min:g} m/s, got {v_max:g}")
    f.scalar("omega_max", gt=0, le=MAX_TURN_RATE, unit="rad/s")
    f.scalar("d_safe", ge=0, le=MAX_LENGTH, unit="m")
    f.scalar("epsilon", ge=0, le=MAX_LENGTH, unit="m")
    f.scalar("solve_seconds", ge=0, le=MAX_TIME, unit="s")


def check_plan_sidecar(meta: dict, source) -> dict:
    """The keys of plan.json that the loader reads, checked; returns them
    (solver, solver_status, report, planning_key)."""
    j = JsonFields(meta, source)
    out = {"solver": j.get("solver", "string", ""),
           "solver_status": j.get("solver_status", "string", ""),
           "planning_key": j.get("planning_key", "string")}
    report = j.get("report", "object", {})
    r = j.at("report", report)
    for key in ("margins", "worst", "timings"):
        for name in r.get(key, "object", {}):
            r.at(key, report[key]).get(name, "string" if key == "worst" else "number")
    for key in ("samples_per_vehicle", "tolerance", "min_separation", "iterations"):
        r.get(key, "number")
    r.get("clusters", "list")
    out["report"] = report
    return out


def check_plan_fits(plan, scenario, source) -> None:
    """Refuses a plan (valid as a file) that does not fit ``scenario`` (see the module)."""
    def refuse(name, message):
        raise FileFormatError(f"{source}: {name}", message + " (a plan is flown only with a "
                              "scenario it fits; plan it anew with `drake-mon plan`)")

    if plan.n != scenario.n:
        refuse("control_points", f"is a plan of {plan.n} vehicles, the scenario has "
               f"{scenario.n}")
    if not np.isclose(plan.t_f, scenario.t_f):
        refuse("t_f", f"is a plan for t_f = {plan.t_f:g} s, the scenario has t_f = "
               f"{scenario.t_f:g} s")
    lim = scenario.limits
    if plan.v_min < lim.v_min * (1 - REL):
        refuse("v_min", f"{plan.v_min:g} m/s is below the scenario's limits.v_min = "
               f"{lim.v_min:g} m/s")
    if plan.v_max > lim.v_max * (1 + REL):
        refuse("v_max", f"{plan.v_max:g} m/s is above the scenario's limits.v_max = "
               f"{lim.v_max:g} m/s")
    if plan.omega_max > lim.omega_max * (1 + REL):
        refuse("omega_max", f"{plan.omega_max:g} rad/s is above the scenario's "
               f"limits.omega_max = {lim.omega_max:g} rad/s")
    if plan.d_safe < scenario.d_safe * (1 - REL):
        refuse("d_safe", f"{plan.d_safe:g} m is below the scenario's d_safe = "
               f"{scenario.d_safe:g} m")
    if plan.epsilon > scenario.planner.epsilon * (1 + REL):
        refuse("epsilon", f"{plan.epsilon:g} m is above the scenario's planner.epsilon = "
               f"{scenario.planner.epsilon:g} m")
    b = plan.segment_breaks
    tau = (np.arange(SPEED_SAMPLES) + 0.5) / SPEED_SAMPLES
    t = (b[:-1, None] + np.diff(b)[:, None] * tau).ravel()
    speed = np.linalg.norm(plan.evaluate(t, derivative=1), axis=-1)
    worst = np.unravel_index(int(np.argmax(speed)), speed.shape)
    if speed[worst] > SPEED_SLACK * lim.v_max:
        refuse("control_points", f"vehicle {scenario.names[worst[0]]} flies at "
               f"{speed[worst]:.4g} m/s at t = {t[worst[1]]:.4g} s, beyond "
               f"{SPEED_SLACK:g} × limits.v_max = {SPEED_SLACK * lim.v_max:.4g} m/s")
