"""The verdict of a mission: :func:`evaluate_mission` gathers the signals, the requirements
and Theorem 1's section into a :class:`~drake_mon.metrics.record.MissionMetrics`, and one
line says whether the requirements were met (naming what failed) and what lay outside
Theorem 1."""

from __future__ import annotations

import numpy as np

from drake_mon.metrics import horizon
from drake_mon.metrics.record import MissionMetrics
from drake_mon.metrics.signals import (coordination_error, coordination_figures, gamma_ddot,
                                       x_tc_norm)
from drake_mon.metrics.requirements import (_horizon_section, _judged_intercepts, _label,
                                            _monitoring_requirement, _safety_requirement)
from drake_mon.metrics.theorem1 import _theorem1_verdict, assumption_bounds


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


def evaluate_mission(log, plan, scenario) -> MissionMetrics:
    """The metrics and verdict of a mission.

    A monitoring run (repeated intercepts, plans that switch: drake_mon.replanning) is judged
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
        **coordination_figures(log, scenario, xtc, err, transient),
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
        from drake_mon.replanning.records import summary
        metrics["replanning"] = summary(log.replans)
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
