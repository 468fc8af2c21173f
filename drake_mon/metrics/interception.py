"""An intercept judged on a mission log: the instant a vehicle's virtual time reaches the
intercept's virtual time, the miss distance and heading error there, and the closest approach
near it (Eq. 2's monitoring requirement, one intercept at a time).

The one judge both readers of a log use: :func:`drake_mon.metrics.intercepts` (the plan's
intercepts, judged on γ_i) and :func:`drake_mon.metrics.monitoring.intercepts` (a monitoring
run's, judged on the target virtual time τ_i). It lives apart from both so neither imports the
other for it.
"""

from __future__ import annotations

import numpy as np

def _wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _closest_approach(t, rel):
    """Time and distance of the closest approach of a piecewise-linear relative motion."""
    d0 = rel[:-1]
    dd = rel[1:] - rel[:-1]
    denom = np.maximum(np.sum(dd * dd, axis=1), 1e-300)
    u = np.clip(-np.sum(d0 * dd, axis=1) / denom, 0.0, 1.0)
    dist = np.linalg.norm(d0 + u[:, None] * dd, axis=1)
    j = int(np.argmin(dist))
    return float(t[j] + u[j] * (t[j + 1] - t[j])), float(dist[j])


def _crossing(t, values, level):
    """The first time a sampled, piecewise-linear signal reaches ``level``, or None:
    (time, j, u) with the crossing at fraction u between samples j and j + 1."""
    above = np.nonzero(values >= level)[0]
    if not len(above):
        return None
    k = int(above[0])
    if k == 0:
        return float(t[0]), 0, 0.0
    v0, v1 = float(values[k - 1]), float(values[k])
    u = (level - v0) / (v1 - v0)
    return float(t[k - 1] + u * (t[k] - t[k - 1])), k - 1, u


def judge_intercept(log, i: int, virtual_time, T: float, heading: float, epsilon: float,
                    half: float) -> dict:
    """Vehicle i's intercept at virtual time T, judged at the first clock time at which
    ``virtual_time`` (K,) reaches T (linear interpolation between samples).

    Args:
        log: the mission log (``t``, ``uav_state``, ``target_position``).
        i: the vehicle's index.
        virtual_time: the vehicle's virtual time at each sample [s] (γ_i, or the target
            virtual time τ_i of a monitoring run).
        T: the intercept's virtual time [s].
        heading: the planned heading θ at the intercept [rad].
        epsilon: the sensor radius ε of Eq. 2 [m].
        half: the half-width of the window searched for the closest approach [s].

    Returns:
        {} when T is never reached; otherwise ``time`` [s], ``miss_distance`` [m] at that
        instant, ``heading_error`` [rad], ``outcome`` ("intercepted" within ε, else
        "missed") and ``closest_approach`` ({``time``, ``distance``} within ±half, or None).
    """
    t = log.t
    hit = _crossing(t, virtual_time, T)
    if hit is None:
        return {}
    centre, j, u = hit
    k = min(j + 1, len(t) - 1)
    p = (1 - u) * log.uav_state[j, i, :2] + u * log.uav_state[k, i, :2]
    q = (1 - u) * log.target_position[j] + u * log.target_position[k]
    psi = log.uav_state[j, i, 2] + u * _wrap(log.uav_state[k, i, 2] - log.uav_state[j, i, 2])
    miss = float(np.linalg.norm(p - q))
    rec = {"time": centre, "miss_distance": miss, "heading_error": float(_wrap(psi - heading)),
           "outcome": "intercepted" if miss <= epsilon else "missed",
           "closest_approach": None}
    window = np.nonzero((t >= centre - half) & (t <= centre + half))[0]
    if len(window) >= 2:
        rel = log.uav_state[window, i, :2] - log.target_position[window]
        tc, dc = _closest_approach(t[window], rel)
        rec["closest_approach"] = {"time": tc, "distance": dc}
    return rec
