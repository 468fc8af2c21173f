"""The figures of one mission as a record: :class:`MissionMetrics` (``mission.json``'s
"metrics"), the outcomes an intercept can have and the tolerance of "coordinated"."""

from __future__ import annotations

import dataclasses

COORDINATED_TOLERANCE = 0.05
"""max_ij |γ_i − γ_j| [s] below which the fleet counts as coordinated (Fig. 5c)."""

OUTCOMES = ("intercepted", "missed", "not reached", "lost")
"""The possible ``outcome`` of an intercept record ("lost": its vehicle was lost before it,
:mod:`drake_mon.metrics.faults`)."""


@dataclasses.dataclass
class MissionMetrics:
    """The figures of one mission (:func:`~drake_mon.metrics.verdict.evaluate_mission`); ``mission.json``'s "metrics" is
    :meth:`to_dict`. Times are clock times [s], distances [m]; sections are plain dicts."""

    intercepts: list
    """One record per scheduled intercept (:func:`~drake_mon.metrics.requirements.intercepts`): vehicle, outcome,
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
    """‖x_TC(0)‖ [s] (:func:`~drake_mon.metrics.signals.x_tc_norm`)."""
    x_tc_max: float
    """max ‖x_TC(t)‖ [s]."""
    x_tc_max_after_transient: float
    """max ‖x_TC(t)‖ for t ≥ 10 s [s]."""
    x_tc_final: float
    """‖x_TC‖ at the end [s]."""
    coordination_error_initial: float
    """max_ij |γ_i − γ_j| at t = 0 [s] (:func:`~drake_mon.metrics.signals.coordination_error`)."""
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
    """How long the run was flown and why it ended (:mod:`drake_mon.mission.horizon`, :mod:`drake_mon.metrics.horizon`)."""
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
    """A monitoring run's replans in numbers (:func:`drake_mon.replanning.records.summary`); None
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
