"""Judgements of a monitoring run's log: every scheduled intercept (instant) judged on the
vehicle assigned to it, the fleet's cover of each instant, the tracking error against the plan
in force."""

from __future__ import annotations

import numpy as np

from drake_mon.metrics.interception import judge_intercept
from drake_mon.path import TargetModel
from drake_mon.replanning.rotation import Rotation
from drake_mon.replanning.schedule import intercept_heading, schedule
from drake_mon.scenario.horizon import margin


def intercepts(log, scenario) -> list[dict]:
    """One record per scheduled intercept (instant) of a monitoring run, by its scheduled
    vehicle, in time order: the fields of :func:`drake_mon.metrics.intercepts` plus
    ``index`` (k, 0-based), ``heading``, ``assigned`` (the vehicle that was to fly it: the
    scheduled one, or the one a replan reassigned it to, :meth:`~drake_mon.replanning.rotation.
    Rotation.replay` of the log's replans) and the fleet's cover of that instant
    (:func:`covered`). Intercept k of vehicle i is judged on its assigned vehicle j, at the
    first clock time at which j's target virtual time τ_j(t) (the logged ``target_time``)
    reaches T_ik; "not reached" when it never does within the log."""
    model = TargetModel(scenario.target)
    half = margin(scenario)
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
