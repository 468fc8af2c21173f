"""Signals of a mission log: ‖x_TC(t)‖ (:func:`x_tc_norm`), the coordination error
max_ij |γ_i − γ_j| (Eq. 6), γ̈_i, the tracking error ‖x_PF,i‖ (Problem 2), the pairwise
distances, and the coordination figures of a run drawn from them. Times [s], distances [m]."""

from __future__ import annotations

import numpy as np

from drake_mon.path import TargetModel
from drake_mon.metrics.record import COORDINATED_TOLERANCE


def x_tc_norm(log) -> np.ndarray:
    """‖x_TC(t)‖ (K,) with x_TC = [ξ; z; ζ'] = [Qγ; γ̇ − γ̇_d 1_n; χ_I − γ̇_d 1_{n−n_l}].

    This is the vector S⁻¹x̄_TC of Appendix B that the bound (21)/(35) is about and that
    condition (20) measures at t = 0: Eq. 10–12 (ξ, z) completed by the followers' integral
    states (ζ' = χ_I − γ̇_d 1; leaders have none). It is the error e of
    :mod:`drake_mon.analysis.error_dynamics` (``CoordinationModel.initial_error`` at t = 0).
    ‖Qγ‖ = ‖γ − mean(γ)1‖ for every Q of Eq. 8, so no particular Q is needed. Without
    coordination (no χ_I) it is ‖[ξ; z]‖.
    """
    xi = log.gamma - log.gamma.mean(axis=1, keepdims=True)
    z = log.gamma_dot - log.gamma_dot_d[:, None]
    total = np.sum(xi ** 2, axis=1) + np.sum(z ** 2, axis=1)
    if log.coordination:
        leaders = {int(j) for j in np.atleast_1d(log.leaders)}
        followers = [i for i in range(log.n) if i not in leaders]
        zeta = log.chi_I[:, followers] - log.gamma_dot_d[:, None]
        total = total + np.sum(zeta ** 2, axis=1)
    return np.sqrt(total)


def coordination_error(log, present=None) -> np.ndarray:
    """The coordination error max_ij |γ_i(t) − γ_j(t)|.

    Args:
        log: a MissionLog.
        present: (K, n) bool, the vehicles still in the mission (lost ones are not,
            :func:`drake_mon.metrics.faults.present`); None: every vehicle.

    Returns:
        np.ndarray: (K,) [s].
    """
    if present is None:
        return log.gamma.max(axis=1) - log.gamma.min(axis=1)
    return (np.where(present, log.gamma, -np.inf).max(axis=1)
            - np.where(present, log.gamma, np.inf).min(axis=1))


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


def coordination_figures(log, scenario, xtc, err, transient) -> dict:
    """Coordination (Eq. 6) over the run: ‖x_TC‖ and max |γ_i − γ_j| at the start, after the
    transient and at the end; when the fleet first was, and stays, coordinated; the pace error
    after the target's last speed change; γ's error against the target's true virtual time."""
    t = log.t
    coordinated = np.nonzero(err <= COORDINATED_TOLERANCE)[0]
    # The first time after which the fleet stays coordinated.
    stays = None
    if len(coordinated) and err[-1] <= COORDINATED_TOLERANCE:
        above = np.nonzero(err > COORDINATED_TOLERANCE)[0]
        stays = float(t[above[-1] + 1]) if len(above) else float(t[0])
    # The target's virtual time at the end, from its true abscissa (known to the monitor).
    model = TargetModel(scenario.target)
    true_gamma_t_end = float(model.eta_t(model.normalized_abscissa(
        model.true.distance(t[-1]))))
    # Pace convergence after the target's last speed change.
    changes = scenario.target.speed_changes
    settle_from = (changes[-1].time + changes[-1].ramp + 20.0) if changes else 20.0
    late = t >= min(settle_from, t[-1])
    pace_error = np.abs(log.gamma_dot - log.gamma_dot_d[:, None])[late]
    return {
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
    }
