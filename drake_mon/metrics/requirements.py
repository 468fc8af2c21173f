"""The mission's requirements judged on its log: monitoring (Eq. 2) over the intercept
records — each judged at the instant γ_i(t) reaches its scheduled time — safety (Eq. 1) by
the minimum pairwise distance against d_safe, and the horizon flown (how long, why it ended,
the plans' continuation beyond t_f)."""

from __future__ import annotations

import numpy as np

from drake_mon.metrics import horizon
from drake_mon.scenario.horizon import longest, margin
from drake_mon.metrics.interception import judge_intercept
from drake_mon.metrics.record import OUTCOMES
from drake_mon.metrics.signals import pairwise_distances, tracking_error


def intercepts(log, plan, scenario) -> list[dict]:
    """One record per scheduled intercept (Eq. 2), in vehicle order.

    ``scheduled_time`` iΔ [s] (the intercept's virtual time, also its nominal clock time);
    ``outcome`` (:data:`~drake_mon.metrics.record.OUTCOMES`); ``time`` [s], the clock time at which γ_i(t) = iΔ;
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
    half = margin(scenario)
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
    if monitored:  # repeated intercepts, plans that switch (drake_mon.replanning)
        from drake_mon.metrics import monitoring
        return (monitoring.tracking_error(log),
                mark_lost(monitoring.intercepts(log, scenario), scenario))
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
            "margin": margin(scenario),
            "longest": longest(scenario), "beyond_t_f": beyond}
