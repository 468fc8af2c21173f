"""The monitoring schedule: who flies over the target when (virtual times of the target [s]).

Vehicle i's first intercept is at T_i (iΔ by default), then every ``monitoring.period``
(nΔ by default: the fleet takes turns) up to ``monitoring.until``; with a
:class:`~drake_mon.replanning.rotation.Rotation` the instants each vehicle flies after
reassignments and losses.
"""

from __future__ import annotations

import numpy as np

from drake_mon.path import TargetModel
from drake_mon.scenario.horizon import margin
from drake_mon.util.tolerance import floor_count

MIN_INTERCEPT_LEAD = 0.5
"""A replan whose next intercept would come less than this after the switch [virtual s] is
not tried (the plan in force flies that intercept)."""
def schedule(scenario, rotation=None) -> list[list[float]]:
    """Per vehicle, its scheduled intercept times T_ik ≤ ``monitoring.until`` [s]; with a
    :class:`~drake_mon.replanning.rotation.Rotation`, the times of the instants it flies."""
    m = scenario.monitoring
    if rotation is not None:
        return [[float(rotation.time(x)) for x in rotation.owned(i, m.until)]
                for i in range(scenario.n)]
    period = scenario.monitoring_period()
    out = []
    for T in scenario.intercept_times():
        count = floor_count(m.until - T, period) + 1
        out.append([float(T + k * period) for k in range(max(count, 1))])
    return out


def intercept_time(scenario, vehicle: int, k: int) -> float:
    """T_ik [s], also beyond ``until`` (a window plans each vehicle's next intercept)."""
    return float(scenario.intercept_times()[vehicle] + k * scenario.monitoring_period())


def intercept_heading(scenario, model: TargetModel, vehicle: int, k: int) -> float:
    """θ of intercept k of a vehicle: its first θ_i for k = 0; then the path's heading at the
    intercept place ("path") or θ_i again ("same")."""
    first = float(scenario.intercept_headings()[vehicle])
    if k == 0 or scenario.monitoring.repeat_heading == "same":
        return first
    s = model.nominal_abscissa(intercept_time(scenario, vehicle, k))
    return float(model.path.heading(s))
def final_goal(scenario, rotation=None) -> np.ndarray:
    """Per vehicle, its last intercept T (under ``rotation``: of the instants it flies) +
    Δ/4 [s]: the target virtual time at which the run may end (:func:`drake_mon.mission.horizon.fly_monitoring`); −∞ for a
    vehicle that a shifted rotation left without an instant up to ``until``."""
    return (np.array([times[-1] if times else -np.inf
                      for times in schedule(scenario, rotation)])
            + margin(scenario))
