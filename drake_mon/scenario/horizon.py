"""The bounds of a mission's duration from its scenario alone [s].

Arithmetic on the scenario's fields: the margin past each intercept the run is flown, the
slowest pace the bounds (4) and (17) allow, and the longest a default run can last.
:mod:`drake_mon.mission.horizon` flies a run to these bounds; the scenario's size rules check
them before anything is built.
"""

from __future__ import annotations


def margin(scenario) -> float:
    """m = Δ/4 [s]: how far past its intercept time each virtual time is flown, the
    half-width of the window in which the intercept records seek the closest approach."""
    return 0.25 * float(scenario.delta)


def slowest_pace(scenario) -> float:
    """1 − max(γ̇_i,max, γ̇_d,max): the slowest pace the bounds (4) and (17) allow."""
    c = scenario.coordination
    return 1.0 - max(c.gamma_dot_max, c.gamma_dot_d_max)


def longest(scenario) -> float:
    """The longest a default run lasts [s] (see the module docstring)."""
    m = margin(scenario)
    late = max((T + m - v.initial_gamma) / slowest_pace(scenario)
               for T, v in zip(scenario.intercept_times(), scenario.vehicles))
    return max(float(scenario.t_f), float(late))
