"""What a mission log says about the mission: the monitor of the paper's requirements.

Everything here is computed from a :class:`~drake_mon.mission_log.MissionLog` (and the plan and
scenario it came from), never inside a system:

* intercepts (Eq. 2): for each vehicle, the clock time of its closest approach to the target
  near its scheduled fly-over (refined between log samples), the miss distance and the heading
  error against θ_i;
* safety (Eq. 1): the minimum pairwise distance against d_safe;
* coordination (Eq. 10–12): ‖x_TC(t)‖ with ξ = Qγ, z = γ̇ − γ̇_d 1 (‖Qγ‖ = ‖γ − mean(γ)1‖
  for every Q of Eq. 8, so no particular Q is needed here);
* feasibility bounds (4) and (5) on γ̇_i and γ̈_i (γ̈ from the logged γ̇ by central
  differences), and the pace bounds (17), (18) on γ̇_d;
* tracking (Problem 2): ‖x_PF,i(t)‖ = ‖p_i(γ_i(t)) − p̂_i(t)‖;
* a verdict: "success", or the requirements that failed.
"""

from __future__ import annotations

import numpy as np

from drake_mon.path import TargetModel

COORDINATED_TOLERANCE = 0.05
"""max_ij |γ_i − γ_j| [s] below which the fleet counts as coordinated (Fig. 5c)."""


def x_tc_norm(log) -> np.ndarray:
    """‖x_TC(t)‖ (K,), Eq. 10–12."""
    xi = log.gamma - log.gamma.mean(axis=1, keepdims=True)
    z = log.gamma_dot - log.gamma_dot_d[:, None]
    return np.sqrt(np.sum(xi ** 2, axis=1) + np.sum(z ** 2, axis=1))


def coordination_error(log) -> np.ndarray:
    """max_ij |γ_i(t) − γ_j(t)| (K,) [s]."""
    return log.gamma.max(axis=1) - log.gamma.min(axis=1)


def gamma_ddot(log) -> np.ndarray:
    """γ̈_i(t) (K, n) [1/s] by central differences of the logged γ̇."""
    return np.gradient(log.gamma_dot, log.t, axis=0)


def tracking_error(log, plan) -> np.ndarray:
    """‖x_PF,i(t)‖ = ‖p_i(γ_i(t)) − p̂_i(t)‖ (K, n) [m]."""
    out = np.empty_like(log.gamma)
    for i in range(log.n):
        (x, y), _, _ = plan.virtual_target(i, log.gamma[:, i])
        out[:, i] = np.hypot(x - log.uav_state[:, i, 0], y - log.uav_state[:, i, 1])
    return out


def pairwise_distances(log):
    """Distances (K, n_pairs) [m] and the pairs (i, j)."""
    pairs = [(i, j) for i in range(log.n) for j in range(i + 1, log.n)]
    p = log.uav_state[:, :, :2]
    d = np.stack([np.linalg.norm(p[:, i] - p[:, j], axis=1) for i, j in pairs], axis=1)
    return d, pairs


def _wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _closest_approach(t, rel):
    """Time and distance of the closest approach of a piecewise-linear relative motion."""
    d0 = rel[:-1]
    dd = rel[1:] - rel[:-1]
    denom = np.maximum(np.sum(dd * dd, axis=1), 1e-300)
    u = np.clip(-np.sum(d0 * dd, axis=1) / denom, 0.0, 1.0)
    closest = d0 + u[:, None] * dd
    dist = np.linalg.norm(closest, axis=1)
    j = int(np.argmin(dist))
    return t[j] + u[j] * (t[j + 1] - t[j]), float(dist[j]), j, u[j]


def intercepts(log, plan, scenario):
    """One dict per vehicle: scheduled time, the time γ_i reached it, the clock time of the
    closest approach, miss distance [m] and heading error [rad]."""
    out = []
    t = log.t
    for i in range(log.n):
        T = float(plan.intercept_times[i])
        crossed = np.nonzero(log.gamma[:, i] >= T)[0]
        t_gamma = float(np.interp(T, log.gamma[:, i], t)) if len(crossed) else None
        centre = t_gamma if t_gamma is not None else T
        half = 0.25 * scenario.delta
        window = np.nonzero((t >= centre - half) & (t <= centre + half))[0]
        if len(window) < 2:
            out.append({"vehicle": scenario.names[i], "scheduled_time": T,
                        "gamma_reached_time": t_gamma, "time": None, "miss_distance": None,
                        "heading_error": None, "over_flown": False})
            continue
        rel = log.uav_state[window, i, :2] - log.target_position[window]
        t_star, miss, j, u = _closest_approach(t[window], rel)
        psi = log.uav_state[window, i, 2]
        heading = psi[j] + u * _wrap(psi[min(j + 1, len(psi) - 1)] - psi[j])
        err = float(_wrap(heading - plan.intercept_headings[i]))
        out.append({"vehicle": scenario.names[i], "scheduled_time": T,
                    "gamma_reached_time": t_gamma, "time": float(t_star),
                    "miss_distance": miss, "heading_error": err,
                    "over_flown": bool(miss <= plan.epsilon)})
    return out


def _violation(values, lower, upper, t):
    bad = (values < lower - 1e-9) | (values > upper + 1e-9)
    worst = float(np.max(np.maximum(lower - values, values - upper)))
    dt = np.gradient(t)
    fraction = float(np.sum(np.any(bad, axis=1) * dt) / max(t[-1] - t[0], 1e-12)) \
        if bad.ndim > 1 else float(np.sum(bad * dt) / max(t[-1] - t[0], 1e-12))
    first = float(t[np.nonzero(bad.any(axis=1) if bad.ndim > 1 else bad)[0][0]]) \
        if bad.any() else None
    return {"violated": bool(bad.any()), "worst_excess": max(worst, 0.0),
            "time_fraction": fraction, "first_time": first}


def evaluate_mission(log, plan, scenario) -> dict:
    """The metrics and verdict of a mission (the content of mission.json's "metrics")."""
    c = scenario.coordination
    xtc = x_tc_norm(log)
    err = coordination_error(log)
    gdd = gamma_ddot(log)
    dist, pairs = pairwise_distances(log)
    track = tracking_error(log, plan)
    inter = intercepts(log, plan, scenario)
    names = scenario.names
    t = log.t

    coordinated = np.nonzero(err <= COORDINATED_TOLERANCE)[0]
    # The first time after which the fleet stays coordinated.
    stays = None
    if len(coordinated) and err[-1] <= COORDINATED_TOLERANCE:
        above = np.nonzero(err > COORDINATED_TOLERANCE)[0]
        stays = float(t[above[-1] + 1]) if len(above) else float(t[0])
    transient = t >= min(10.0, t[-1])
    bound4 = _violation(log.gamma_dot, 1 - c.gamma_dot_max, 1 + c.gamma_dot_max, t)
    bound5 = _violation(gdd, -c.gamma_ddot_max, c.gamma_ddot_max, t)
    bound5_after = _violation(gdd[transient], -c.gamma_ddot_max, c.gamma_ddot_max,
                              t[transient])
    gdd_d = np.gradient(log.gamma_dot_d, t)
    bound17 = _violation(log.gamma_dot_d, 1 - c.gamma_dot_d_max, 1 + c.gamma_dot_d_max, t)
    bound18 = _violation(gdd_d, -c.gamma_ddot_d_max, c.gamma_ddot_d_max, t)
    j_min = np.unravel_index(np.argmin(dist), dist.shape)
    # The target's virtual time at the end, from its true abscissa (known to the monitor).
    model = TargetModel(scenario.target)
    true_gamma_t_end = float(model.eta_t(model.normalized_abscissa(
        model.true.distance(t[-1]))))

    # Pace convergence after the target's last speed change.
    changes = scenario.target.speed_changes
    settle_from = (changes[-1].time + changes[-1].ramp + 20.0) if changes else 20.0
    late = t >= min(settle_from, t[-1])
    pace_error = np.abs(log.gamma_dot - log.gamma_dot_d[:, None])[late]

    metrics = {
        "intercepts": inter,
        "all_over_flown": all(x["over_flown"] for x in inter),
        "worst_miss_distance": max((x["miss_distance"] for x in inter
                                    if x["miss_distance"] is not None), default=None),
        "min_separation": float(dist[j_min]),
        "min_separation_time": float(t[j_min[0]]),
        "min_separation_pair": [names[pairs[j_min[1]][0]], names[pairs[j_min[1]][1]]],
        "d_safe": float(scenario.d_safe),
        "separation_ok": bool(dist[j_min] >= scenario.d_safe),
        "x_tc_initial": float(xtc[0]),
        "x_tc_max": float(xtc.max()),
        "x_tc_max_after_transient": float(xtc[transient].max()),
        "x_tc_final": float(xtc[-1]),
        "coordination_error_initial": float(err[0]),
        "coordination_error_max_after_transient": float(err[transient].max()),
        "coordination_error_final": float(err[-1]),
        "coordinated_at": float(t[coordinated[0]]) if len(coordinated) else None,
        "stays_coordinated_from": stays,
        "pace_error_max_after_speed_change": float(pace_error.max()) if pace_error.size else None,
        "gamma_t_error_final": float(np.abs(log.gamma[-1] - true_gamma_t_end).max()),
        "bound_4": bound4,
        "bound_5": bound5,
        "bound_5_after_transient": bound5_after,
        "bound_17": bound17,
        "bound_18": bound18,
        "tracking_error_initial": track[0].tolist(),
        "tracking_error_max_after_transient": track[transient].max(axis=0).tolist(),
        "tracking_error_final": track[-1].tolist(),
        "pace_saturated_fraction": (float(np.mean(np.abs(log.saturation) > 0))
                                    if log.saturation is not None else None),
        "graph_changes": int(len(log.graph_times)),
    }
    failed = []
    if not metrics["all_over_flown"]:
        missed = [x["vehicle"] for x in inter if not x["over_flown"]]
        failed.append(f"monitoring (Eq. 2): {', '.join(missed)} missed the target by more "
                      f"than ε = {plan.epsilon} m")
    if not metrics["separation_ok"]:
        failed.append(f"safety (Eq. 1): {metrics['min_separation_pair'][0]}–"
                      f"{metrics['min_separation_pair'][1]} came within "
                      f"{metrics['min_separation']:.3f} m < d_safe = {scenario.d_safe} m")
    if log.coordination and metrics["coordination_error_final"] > COORDINATED_TOLERANCE:
        failed.append(f"coordination (Eq. 6): final max|γ_i − γ_j| = "
                      f"{metrics['coordination_error_final']:.3f} s > "
                      f"{COORDINATED_TOLERANCE} s")
    if bound4["violated"]:
        failed.append(f"bound (4) on γ̇_i exceeded by {bound4['worst_excess']:.3g}")
    if not np.all(np.isfinite(log.gamma)):
        failed.append("numerics: the simulation diverged")
    metrics["verdict"] = "success" if not failed else "failed: " + "; ".join(failed)
    metrics["success"] = not failed
    return metrics
