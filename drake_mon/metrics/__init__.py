"""What a mission log says about the mission: the paper's requirements, and Theorem 1's
assumptions and conditions, kept apart.

Everything here is computed from a :class:`~drake_mon.mission.log.MissionLog` (and the plan and
scenario it came from), never inside a system:

* the mission's **requirements** — monitoring (Eq. 2): each scheduled intercept is judged at
  the instant the vehicle's virtual time reaches it, γ_i(t) = iΔ (the clock time refined
  between log samples); the miss is the distance to the target at that instant, the closest
  approach near it is reported beside it (a timing error hides in the closest approach); and
  safety (Eq. 1): the minimum pairwise distance against d_safe;
* **Theorem 1's assumptions and conditions**, each with its worst value and when: the bounds
  (4) on γ̇_i, (5) on γ̈_i, (17), (18) on γ̇_d and γ̈_d — from the laws (Eq. 13, Eq. 23) on
  the logged state, one-sided at every event (:mod:`drake_mon.metrics.assumptions`; a jump of γ̇_d
  violates (18)), the PE condition (9) on the graphs the run had, the matrix inequality (32) and the
  conditions (19), (20) (:func:`drake_mon.analysis.theorem1.theorem1_of_run`);
* coordination (Eq. 6): max_ij |γ_i − γ_j| and ‖x_TC(t)‖ (:func:`x_tc_norm`, the one
  definition the metrics and the analysis use);
* tracking (Problem 2): ‖x_PF,i(t)‖ = ‖p_i(γ_i(t)) − p̂_i(t)‖;
* a verdict: whether the requirements were met, then what lay outside Theorem 1, e.g.
  ``success — requirements met; outside Theorem 1: (5) |γ̈| = 1.06 > 0.1 at t = 0.0 s``.

Intercept records carry an ``outcome`` (:data:`OUTCOMES`): "intercepted" (within ε at the
instant), "missed" (farther than ε), or "not reached" (γ_i never reached iΔ within the log:
no instant, so no miss distance). How long the run was flown, why it ended and whether the
plans' continuation beyond t_f could be flown are in ``MissionMetrics.horizon``
(:mod:`drake_mon.mission.horizon`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_mon.mission import horizon
from drake_mon.metrics.interception import (_closest_approach, _crossing, _wrap,  # noqa: F401
                                    judge_intercept)
from drake_mon.path import TargetModel

COORDINATED_TOLERANCE = 0.05
"""max_ij |γ_i − γ_j| [s] below which the fleet counts as coordinated (Fig. 5c)."""

OUTCOMES = ("intercepted", "missed", "not reached", "lost")
"""The possible ``outcome`` of an intercept record ("lost": its vehicle was lost before it,
:mod:`drake_mon.metrics.faults`)."""



@dataclasses.dataclass
class MissionMetrics:
    """The figures of one mission (:func:`evaluate_mission`); ``mission.json``'s "metrics" is
    :meth:`to_dict`. Times are clock times [s], distances [m]; sections are plain dicts."""

    intercepts: list
    """One record per scheduled intercept (:func:`intercepts`): vehicle, outcome,
    scheduled_time iΔ [s], time [s], miss_distance [m], heading_error [rad],
    closest_approach {time [s], distance [m]}."""
    intercept_counts: dict
    """outcome -> how many intercepts had it (:data:`OUTCOMES`)."""
    all_over_flown: bool
    """Every intercept "intercepted" (the monitoring requirement, Eq. 2)."""
    worst_miss_distance: float | None
    """The largest miss of the intercepts reached [m] (None: none reached)."""
    min_separation: float
    """The smallest distance between two vehicles [m]."""
    min_separation_time: float
    """When it occurred [s]."""
    min_separation_pair: list
    """The two vehicles' names."""
    d_safe: float
    """The scenario's d_safe [m]."""
    separation_ok: bool
    """min_separation ≥ d_safe (the safety requirement, Eq. 1)."""
    x_tc_initial: float
    """‖x_TC(0)‖ [s] (:func:`x_tc_norm`)."""
    x_tc_max: float
    """max ‖x_TC(t)‖ [s]."""
    x_tc_max_after_transient: float
    """max ‖x_TC(t)‖ for t ≥ 10 s [s]."""
    x_tc_final: float
    """‖x_TC‖ at the end [s]."""
    coordination_error_initial: float
    """max_ij |γ_i − γ_j| at t = 0 [s] (:func:`coordination_error`)."""
    coordination_error_max_after_transient: float
    """Its maximum for t ≥ 10 s [s]."""
    coordination_error_final: float
    """Its value at the end [s]."""
    coordinated_at: float | None
    """The first time it is ≤ COORDINATED_TOLERANCE [s] (None: never)."""
    stays_coordinated_from: float | None
    """The time from which it stays ≤ COORDINATED_TOLERANCE to the end [s]."""
    pace_error_max_after_speed_change: float | None
    """max_i |γ̇_i − γ̇_d| from 20 s after the target's last speed change [–]."""
    gamma_t_error_final: float
    """max_i |γ_i − γ_t| at the end, γ_t from the target's true abscissa [s]."""
    bound_4: dict
    """Bound (4) |γ̇_i − 1| ≤ γ̇_i,max: worst value, when, which vehicle, violated."""
    bound_5: dict
    """Bound (5) |γ̈_i| ≤ γ̈_i,max [1/s]."""
    bound_5_after_transient: dict
    """Bound (5) for t ≥ 10 s."""
    bound_17: dict
    """Bound (17) |γ̇_d − 1| ≤ γ̇_d,max."""
    bound_18: dict
    """Bound (18) |γ̈_d| ≤ γ̈_d,max [1/s]."""
    tracking_error_initial: list
    """‖x_PF,i(0)‖ per vehicle [m]."""
    tracking_error_max_after_transient: list
    """max ‖x_PF,i(t)‖ for t ≥ 10 s per vehicle [m]."""
    tracking_error_final: list
    """‖x_PF,i‖ at the end per vehicle [m]."""
    pace_saturated_fraction: float | None
    """Share of log samples at which a leader's PacePI saturated [–] (None: no coordination)."""
    graph_changes: int
    """How many times the set of working links changed."""
    horizon: dict
    """How long the run was flown and why it ended (:mod:`drake_mon.mission.horizon`)."""
    requirements: dict
    """{"met", "monitoring", "safety"}: the mission's requirements, judged."""
    theorem1: dict | None
    """Theorem 1's assumptions and conditions on the run (None without coordination)."""
    verdict: str
    """One line: requirements met or what failed, then what lay outside Theorem 1."""
    success: bool
    """The requirements were met."""
    sim_wall_seconds: float | None = None
    """Wall time of the simulation [s] (set by a campaign worker)."""
    replanning: dict | None = None
    """A monitoring run's replans in numbers (:func:`drake_mon.mission.replanning.summary`); None
    otherwise."""
    delay: dict | None = None
    """The communication delay flown against the network's delay margin
    (:func:`drake_mon.analysis.delay.delay_section`); None without a delay."""
    faults: list | None = None
    """Per fault of the scenario, the network of the vehicles left judged by (9) and the
    certificates, and when the Replanner learned of it (:func:`drake_mon.metrics.faults.
    fault_section`); None without faults."""

    def to_dict(self) -> dict:
        """Plain data, in field order (the "metrics" of mission.json and of a campaign run)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("sim_wall_seconds", "replanning", "delay", "faults"):
            if out[name] is None:
                del out[name]
        return out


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


def intercepts(log, plan, scenario) -> list[dict]:
    """One record per scheduled intercept (Eq. 2), in vehicle order.

    ``scheduled_time`` iΔ [s] (the intercept's virtual time, also its nominal clock time);
    ``outcome`` (:data:`OUTCOMES`); ``time`` [s], the clock time at which γ_i(t) = iΔ;
    ``miss_distance`` [m], the distance to the target at that instant (the requirement,
    against ``epsilon``); ``heading_error`` [rad] against θ_i at that instant;
    ``closest_approach`` {``time`` [s], ``distance`` [m]} within ±m (m =
    :func:`drake_mon.scenario.horizon.margin`, Δ/4) of that instant (None when the log has no sample
    there); ``gamma_end`` [s], γ_i at the end of the log. An intercept that was not reached has
    no instant, so neither a miss distance nor a closest approach near it (a distance taken at
    the scheduled clock time would measure the schedule, not the intercept): its ``time``,
    ``miss_distance``, ``heading_error`` and ``closest_approach`` are None.
    """
    out = []
    half = horizon.margin(scenario)
    for i in range(log.n):
        T = float(plan.intercept_times[i])
        rec = {"vehicle": scenario.names[i], "scheduled_time": T, "outcome": "not reached",
               "time": None, "miss_distance": None, "heading_error": None,
               "closest_approach": None, "epsilon": float(plan.epsilon),
               "gamma_end": float(log.gamma[-1, i])}
        rec.update(judge_intercept(log, i, log.gamma[:, i], T, plan.intercept_headings[i],
                                   plan.epsilon, half))
        out.append(rec)
    return out


def _bound(values, limit, t, names=None) -> dict:
    """The bound |values| ≤ limit over the run: whether it held, the worst value, when it
    happened (and for which vehicle), the fraction of time it was exceeded, the first time.
    A single sample (a run shorter than the transient, for the after-transient bounds) spans
    no time: its fraction is 1 when it is outside, else 0."""
    a = np.abs(np.asarray(values, float))
    k, i = (np.unravel_index(int(np.argmax(a)), a.shape) if a.ndim > 1
            else (int(np.argmax(a)), None))
    worst = float(a[k] if i is None else a[k, i])
    bad = a > limit + 1e-9
    rows = bad.any(axis=1) if a.ndim > 1 else bad
    span = float(t[-1] - t[0])
    fraction = (float(np.sum(rows * np.gradient(t)) / span) if len(t) > 1 and span > 0
                else float(np.mean(rows)))
    out = {"holds": not bool(rows.any()), "worst": worst, "limit": float(limit),
           "time": float(t[k]), "violated": bool(rows.any()),
           "worst_excess": max(worst - float(limit), 0.0),
           "time_fraction": fraction,
           "first_time": float(t[np.nonzero(rows)[0][0]]) if rows.any() else None}
    if i is not None and names is not None:
        out["vehicle"] = names[int(i)]
    return out


def assumption_bounds(log, scenario, gdd=None) -> dict:
    """bound_4, bound_5, bound_5_after_transient, bound_17, bound_18 of a run.

    From the laws on the logged state, one-sided at every event (:mod:`drake_mon.metrics.assumptions`;
    ``method`` "laws"): independent of ``log_rate``, and a jump of γ̇_d is a violation of (18)
    (``jump``: its largest size, when, how many). Where the laws cannot be evaluated on the log
    (``assumptions.applicable``), from the log's samples and central differences (``method``
    "finite differences of the log", with the reason)."""
    from drake_mon.metrics import assumptions

    c = scenario.coordination
    names = scenario.names
    why = assumptions.applicable(log, scenario)
    if not why:
        v = assumptions.law_values(log, scenario)
        tt = v["t"]
        # after the transient: from 10 s, or the last event of a shorter run (the log may
        # end between events: t_final = 1.25 s on a 10 Hz network ends after its last one)
        late = tt >= min(10.0, float(log.t[-1]), float(tt[-1]))
        out = {"bound_4": _bound(v["gamma_dot"] - 1.0, c.gamma_dot_max, tt, names),
               "bound_5": _bound(v["gamma_ddot"], c.gamma_ddot_max, tt, names),
               "bound_5_after_transient": _bound(v["gamma_ddot"][late], c.gamma_ddot_max,
                                                 tt[late], names),
               "bound_17": _bound(v["gamma_dot_d"] - 1.0, c.gamma_dot_d_max, tt),
               "bound_18": _bound(v["gamma_ddot_d"], c.gamma_ddot_d_max, tt)}
        jump = assumptions.jump_summary(*v["jumps"])
        out["bound_18"]["jump"] = jump
        if jump is not None:
            out["bound_18"].update(holds=False, violated=True)
            first = out["bound_18"]["first_time"]
            out["bound_18"]["first_time"] = (jump["first_time"] if first is None
                                             else min(first, jump["first_time"]))
        for b in out.values():
            b["method"] = "laws (Eq. 13, Eq. 23) at every event, one-sided"
        return out
    t = log.t
    gdd = gamma_ddot(log) if gdd is None else gdd
    transient = t >= min(10.0, t[-1])
    out = {"bound_4": _bound(log.gamma_dot - 1.0, c.gamma_dot_max, t, names),
           "bound_5": _bound(gdd, c.gamma_ddot_max, t, names),
           "bound_5_after_transient": _bound(gdd[transient], c.gamma_ddot_max, t[transient],
                                             names),
           "bound_17": _bound(log.gamma_dot_d - 1.0, c.gamma_dot_d_max, t),
           "bound_18": _bound(np.gradient(log.gamma_dot_d, t), c.gamma_ddot_d_max, t)}
    for b in out.values():
        b["method"] = f"finite differences of the log ({why})"
    out["bound_18"]["jump"] = None
    return out


def _theorem1_section(log, scenario, x_tc0, bounds) -> dict:
    """Theorem 1's assumptions and conditions for this run, keyed by equation number."""
    from drake_mon.analysis.theorem1 import condition_20_for_no_gains, theorem1_of_run

    c = scenario.coordination
    conditions = {"(4)": dict(bounds["bound_4"], what="|γ̇_i − 1| ≤ γ̇_i,max"),
                  "(5)": dict(bounds["bound_5"], what="|γ̈_i| ≤ γ̈_i,max"),
                  "(17)": dict(bounds["bound_17"], what="|γ̇_d − 1| ≤ γ̇_d,max"),
                  "(18)": dict(bounds["bound_18"], what="|γ̈_d| ≤ γ̈_d,max")}
    pe, th = theorem1_of_run(log, scenario, x_tc0)
    conditions["(9)"] = {"holds": bool(pe["mu"] > 0), "worst": pe["mu"], "T": pe["T"],
                         "time": None, "what": "μ(T) > 0 on the recorded graphs",
                         "reason": pe["reason"] or ""}
    conditions["(19)"] = {"holds": bool(c.gamma_dot_d_max < c.gamma_dot_max),
                          "worst": c.gamma_dot_d_max, "limit": c.gamma_dot_max, "time": None,
                          "what": "γ̇_d,max < γ̇_i,max"}
    what20 = ("max(‖x_TC(0)‖, γ̈_d,max) < min((γ̇_i,max − γ̇_d,max)/(κ₁ + κ₂), "
              "γ̈_i,max/(3bκ₁ + 3bκ₂ + 1))")
    if th is None:
        necessary = condition_20_for_no_gains(x_tc0, c.gamma_dot_max, c.gamma_dot_d_max,
                                              c.gamma_ddot_d_max)
        conditions["(32)"] = {"holds": False, "time": None, "what": "(32) feasible",
                              "evaluated": False, "reason": "(9) fails on the recorded graphs"}
        conditions["(20)"] = {"holds": False, "worst": max(x_tc0, c.gamma_ddot_d_max),
                              "limit": None, "time": 0.0, "what": what20,
                              "reason": "; ".join(filter(None, [necessary,
                                                                "no κ₁, κ₂: (9) fails"])),
                              "necessary": necessary}
    else:
        conditions["(32)"] = {"holds": th.lmi.feasible, "time": None, "what": "(32) feasible",
                              "lambda_tc": th.lambda_tc, "delta": th.delta,
                              "reason": th.lmi.reason}
        conditions["(20)"] = {"holds": th.condition_20, "worst": th.condition_20_lhs,
                              "limit": th.condition_20_rhs, "time": 0.0, "what": what20,
                              "kappa1": th.kappa1, "kappa2": th.kappa2,
                              "reason": th.condition_20_reason,
                              "necessary": th.condition_20_necessary}
    return {"inside": all(v["holds"] for v in conditions.values()), "mu": pe["mu"],
            "T": pe["T"], "conditions": conditions}


_SYMBOL = {"(4)": "|γ̇ − 1|", "(5)": "|γ̈|", "(17)": "|γ̇_d − 1|", "(18)": "|γ̈_d|"}


def _outside(key, cond) -> str:
    """One short phrase for a condition that failed (the JSON has the details)."""
    if key == "(18)" and cond.get("jump"):
        j = cond["jump"]
        return (f"(18) γ̇_d jumps (by up to {j['size']:.3g} at t = {j['time']:.1f} s, "
                f"{j['count']} jumps, the first at t = {j['first_time']:.2f} s)")
    if key in _SYMBOL:
        who = f" ({cond['vehicle']})" if "vehicle" in cond else ""
        return (f"{key} {_SYMBOL[key]} = {cond['worst']:.3g} > {cond['limit']:g} at "
                f"t = {cond['time']:.1f} s{who}")
    if key == "(9)":
        return "(9) μ = 0 on the recorded graphs"
    if key == "(19)":
        return f"(19) γ̇_d,max = {cond['worst']:g} ≥ γ̇_i,max = {cond['limit']:g}"
    if key == "(32)":
        return ("(32) infeasible for these gains" if cond.get("evaluated", True)
                else "(32) not evaluated ((9) fails)")
    necessary = cond.get("necessary", "")
    if necessary.startswith("(20) fails for every gain"):
        return "(20) fails for every gain"
    if necessary:
        return "(20) fails for every a, k at this b"
    if cond.get("limit") is None:
        return "(20) has no κ₁, κ₂"
    return f"(20) max(‖x_TC(0)‖, γ̈_d,max) = {cond['worst']:.3g} ≥ {cond['limit']:.3g}"


def _label(record) -> str:
    """'uav2' for the paper's intercepts, 'uav2 #3' for the k-th of a monitoring run,
    'uav2 #3 (flown by uav1)' when a replan reassigned it."""
    if "index" in record:
        by = record.get("assigned")
        flown = f" (flown by {by})" if by and by != record["vehicle"] else ""
        return f"{record['vehicle']} #{record['index'] + 1}{flown}"
    return record["vehicle"]


def _judged_intercepts(log, plan, scenario, monitored):
    """The tracking error ‖x_PF,i‖ and the intercept records: against the plan flown, or, in a
    monitoring run, against the plan in force and every scheduled intercept."""
    from drake_mon.metrics.faults import mark_lost
    if monitored:  # repeated intercepts, plans that switch (drake_mon.mission.replanning)
        from drake_mon.mission import replanning
        return (replanning.tracking_error(log),
                mark_lost(replanning.intercepts(log, scenario), scenario))
    return tracking_error(log, plan), mark_lost(intercepts(log, plan, scenario), scenario)


def _monitoring_requirement(inter, plan) -> dict:
    """Eq. 2 over the intercept records: met when every one was intercepted (but those lost
    with their vehicle); the worst miss."""
    reached = [x for x in inter if x["outcome"] not in ("not reached", "lost")]
    worst = max(reached, key=lambda x: x["miss_distance"], default=None)
    counts = {o: sum(x["outcome"] == o for x in inter) for o in OUTCOMES}
    lost = counts.pop("lost")
    if lost:  # only a run with faults has intercepts lost with their vehicle
        counts["lost"] = lost
    return {"met": counts["intercepted"] == len(inter) - lost,
            "worst": worst["miss_distance"] if worst else None,
            "vehicle": worst["vehicle"] if worst else None,
            "time": worst["time"] if worst else None,
            "limit": float(plan.epsilon), "counts": counts,
            "outcomes": {_label(x): x["outcome"] for x in inter}}


def _safety_requirement(log, scenario) -> dict:
    """Eq. 1: the minimum pairwise distance, when and which pair, against d_safe (a lost
    vehicle is out from its loss on)."""
    from drake_mon.metrics.faults import present
    dist, pairs = pairwise_distances(log)
    if scenario.faults:
        here = present(log, scenario)
        dist = np.where(np.stack([here[:, i] & here[:, j] for i, j in pairs], axis=1), dist,
                        np.inf)
    j_min = np.unravel_index(np.argmin(dist), dist.shape)
    names = scenario.names
    return {"met": bool(dist[j_min] >= scenario.d_safe), "worst": float(dist[j_min]),
            "time": float(log.t[j_min[0]]),
            "pair": [names[pairs[j_min[1]][0]], names[pairs[j_min[1]][1]]],
            "limit": float(scenario.d_safe)}


def _horizon_section(log, plan, scenario, monitored) -> dict:
    """How long the run was flown, why it ended, and the plans' continuation beyond t_f."""
    ending = getattr(log, "ending", None)
    beyond = (horizon.beyond_t_f(log, plan, scenario) if not monitored else
              {"flown": None, "holds": None, "speed": None, "separation": None,
               "gamma_max": float(np.max(log.gamma[-1])), "t_f": float(plan.t_f),
               "note": "not checked in a monitoring run: the plans in force change, and what "
                       "was flown is judged by the separation (Eq. 1) and every intercept"})
    return {"t_end": float(log.t[-1]), "t_f": float(plan.t_f),
            "ended_by": ending.reason if ending else None,
            "explained": ending.explain() if ending else None,
            "margin": horizon.margin(scenario),
            "longest": horizon.longest(scenario), "beyond_t_f": beyond}


def _coordination_figures(log, scenario, xtc, err, transient) -> dict:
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


def _failed_requirements(log, plan, scenario, inter, monitoring, safety, diverged) -> list:
    """One sentence per requirement not met (monitoring, safety, numerics), naming what failed."""
    t = log.t
    ending = getattr(log, "ending", None)
    failed = []
    if not monitoring["met"]:
        parts = []
        for i, x in enumerate(inter):
            if x["outcome"] == "missed":
                parts.append(f"{_label(x)} missed by {x['miss_distance']:.3g} m at "
                             f"t = {x['time']:.1f} s")
            elif x["outcome"] == "not reached" and "index" in x:
                parts.append(f"{_label(x)} not reached: τ = {x['gamma_end']:.1f} s < "
                             f"{x['scheduled_time']:g} s at the end, t = {t[-1]:.1f} s")
            elif x["outcome"] == "not reached":
                parts.append(f"{x['vehicle']} not reached: γ_{i + 1} = {x['gamma_end']:.1f} s "
                             f"< {x['scheduled_time']:g} s at the end, t = {t[-1]:.1f} s")
        why = f" ({ending.explain()})" if ending and monitoring["counts"]["not reached"] else ""
        failed.append(f"monitoring (Eq. 2, ε = {plan.epsilon:g} m): "
                      + _listed(parts, inter, monitoring["counts"]) + why)
    if not safety["met"]:
        failed.append(f"safety (Eq. 1): {safety['pair'][0]}–{safety['pair'][1]} came within "
                      f"{safety['worst']:.3f} m < d_safe = {scenario.d_safe:g} m at "
                      f"t = {safety['time']:.1f} s")
    if diverged:
        failed.append("numerics: the simulation diverged")
    return failed


VERDICT_LISTS = 3
"""Most failed intercepts a verdict names one by one; beyond, it counts them and names the
first and the worst (every one is in ``metrics.intercepts``)."""


def _listed(parts: list, inter: list, counts: dict) -> str:
    """The failed intercepts' phrases (``parts``, in schedule order), all of them when at
    most :data:`VERDICT_LISTS`, else counted with the first and the worst miss."""
    if len(parts) <= VERDICT_LISTS:
        return ", ".join(parts)
    failed = [x for x in inter if x["outcome"] != "intercepted"]
    head = ", ".join(f"{counts[k]} {k}" for k in ("missed", "not reached") if counts[k])
    text = f"{head} of {len(inter)} intercepts; the first {parts[0]}"
    missed = [(x["miss_distance"], k) for k, x in enumerate(failed) if x["outcome"] == "missed"]
    if missed:
        k = max(missed)[1]
        if k != 0:
            text += f", the worst {parts[k]}"
    return text + " (each in metrics.intercepts)"


def _theorem1_verdict(log, scenario, x_tc0, bounds, diverged):
    """Theorem 1's section (None without coordination or after divergence) and its phrase."""
    if log.coordination and not diverged:
        th = _theorem1_section(log, scenario, x_tc0, bounds)
        order = sorted(th["conditions"], key=lambda key: int(key.strip("()")))
        outside = [_outside(k, th["conditions"][k]) for k in order
                   if not th["conditions"][k]["holds"]]
        return th, ("inside Theorem 1's assumptions and conditions" if not outside
                    else "outside Theorem 1: " + "; ".join(outside))
    return None, ("Theorem 1 does not apply (no coordination)" if not log.coordination
                  else "Theorem 1 not evaluated (the simulation diverged)")


def evaluate_mission(log, plan, scenario) -> MissionMetrics:
    """The metrics and verdict of a mission.

    A monitoring run (repeated intercepts, plans that switch: drake_mon.mission.replanning) is judged
    on every scheduled intercept, its tracking error against the plan in force, and its
    replans are summarized in ``replanning``.

    Args:
        log: the run's MissionLog.
        plan: the Plan flown (a monitoring run's first plan).
        scenario: the Scenario flown.

    Returns:
        MissionMetrics: every figure (``to_dict()`` is mission.json's "metrics").
    """
    from drake_mon.metrics import faults as fault_metrics
    xtc = x_tc_norm(log)
    err = coordination_error(log, fault_metrics.present(log, scenario)
                             if scenario.faults else None)
    monitored = getattr(log, "target_time", None) is not None and scenario.monitoring
    track, inter = _judged_intercepts(log, plan, scenario, monitored)
    transient = log.t >= min(10.0, log.t[-1])
    bounds = assumption_bounds(log, scenario, gamma_ddot(log))
    monitoring = _monitoring_requirement(inter, plan)
    safety = _safety_requirement(log, scenario)
    horizon_section = _horizon_section(log, plan, scenario, monitored)
    metrics = {
        "intercepts": inter,
        "intercept_counts": monitoring["counts"],
        "all_over_flown": monitoring["met"],
        "worst_miss_distance": monitoring["worst"],
        "min_separation": safety["worst"],
        "min_separation_time": safety["time"],
        "min_separation_pair": safety["pair"],
        "d_safe": float(scenario.d_safe),
        "separation_ok": safety["met"],
        **_coordination_figures(log, scenario, xtc, err, transient),
        **bounds,
        "tracking_error_initial": track[0].tolist(),
        "tracking_error_max_after_transient": track[transient].max(axis=0).tolist(),
        "tracking_error_final": track[-1].tolist(),
        "pace_saturated_fraction": (float(np.mean(np.abs(log.saturation) > 0))
                                    if log.saturation is not None else None),
        "graph_changes": int(len(log.graph_times)),
        "horizon": horizon_section,
    }
    diverged = not np.all(np.isfinite(log.gamma))
    failed = _failed_requirements(log, plan, scenario, inter, monitoring, safety, diverged)
    metrics["requirements"] = {"met": not failed, "monitoring": monitoring, "safety": safety}
    if monitored and getattr(log, "replans", None) is not None:
        from drake_mon.mission import replanning
        metrics["replanning"] = replanning.summary(log.replans)
    metrics["theorem1"], theorem = _theorem1_verdict(log, scenario, float(xtc[0]), bounds,
                                                     diverged)
    head = "success — requirements met" if not failed else "failed — " + "; ".join(failed)
    extension = horizon.beyond_t_f_phrase(horizon_section["beyond_t_f"])
    from drake_mon.analysis.delay import delay_phrase, delay_section
    metrics["delay"] = delay_section(scenario) if log.coordination else None
    metrics["faults"] = fault_metrics.fault_section(log, scenario)
    metrics["verdict"] = "; ".join(filter(None, [head, extension,
                                                 delay_phrase(metrics["delay"]), theorem,
                                                 fault_metrics.fault_phrase(metrics["faults"])]))
    metrics["success"] = not failed
    return MissionMetrics(**metrics)
