"""A stop of the target as a hold (``monitoring.miss_share``; :class:`~drake_mon.systems.
replanner.Replanner`): the fleet loiters until the target moves.

When the estimated target rate r̂ comes within k = ``miss_sigmas`` √P_rr of 0 (and below
``min_rate``) the Replanner flies the fallback (:func:`drake_mon.planning.fallback.
flyable_fallback`) of the plan in force **cut** at the end of the segment that holds the
window's start γ_a (:func:`cut_at`): each vehicle flies on the plan in force to that break,
then its C² transition, then its loiter — it waits where it is instead of flying on through
intercept points the stopped target has not reached. The warp of the hold ties the fleet's
mean γ to the target's estimated virtual time T̂ at the rate of the warp in force (at least
``min_rate``) and **slides** at every check of the hold (:func:`slide`: T = T̂(t) + r (γ −
γ̄(t))), so that each vehicle's target virtual time τ_i stays on the target's estimate
while the fleet loiters — no intercept is counted passed that the target has not reached,
and the pace law sees the leaders where the fleet is (its error is the spread of the fleet
alone). While the hold lasts no coordination trigger and no ``window`` trigger fires; when
the fleet enters the last loop of its loiter the hold is renewed (the same fallback again,
from where it is: a ``stop`` record). The hold ends when r̂ > 2k: a ``moved`` replan plans
the window from the loiter, anchored on T̂ at the switch, at the estimator's rate (clamped to
[``min_rate``, ``max_rate``] as every window's).
"""

from __future__ import annotations

import dataclasses

import numpy as np


def slide(warp, gamma_mean: float, target_time: float):
    """The hold's warp at a check (a :class:`~drake_mon.replanning.Warp`): ``warp``'s
    rate, re-anchored so that the fleet's mean γ [s] maps to the target's estimated virtual
    time T̂ [s] now."""
    return dataclasses.replace(warp, gamma0=float(gamma_mean), T0=float(target_time))


def cut_at(plan, gamma_a: float):
    """``plan`` ended at the first segment break after γ_a [s] (the plan in force itself when
    γ_a is in, or beyond, its last segment): the plan the hold's fallback continues with its
    transition and loiter."""
    b = np.asarray(plan.segment_breaks, float)
    k = int(np.searchsorted(b, float(gamma_a), side="right"))  # b[k - 1] <= γ_a < b[k]
    if k >= len(b) - 1:
        return plan
    k = max(k, 1)
    return dataclasses.replace(plan, control_points=plan.control_points[:, :k],
                               segment_breaks=b[:k + 1].copy(), t_f=float(b[k]))


def hold_state(rate: float, var_rate: float, sigmas: float, min_rate: float,
               holding: bool):
    """The hold test at a check, from the estimate r̂ [–] and its variance P_rr [–]:
    "stop" when not ``holding`` and |r̂| ≤ k = ``sigmas`` √P_rr and r̂ < ``min_rate``;
    "moved" when ``holding`` and r̂ > 2k; "" while a hold lasts; None outside one."""
    k = float(sigmas) * float(np.sqrt(max(float(var_rate), 0.0)))
    if not holding:
        return "stop" if abs(rate) <= k and rate < min_rate else None
    return "moved" if rate > 2.0 * k else ""


def loiter_renewal(plan) -> float:
    """γ [s] at which a hold's fallback ``plan`` enters the last loop of its loiter (its last
    four quarter-circle segments): where the hold is renewed."""
    b = np.asarray(plan.segment_breaks, float)
    return float(b[-5]) if len(b) >= 5 else float(b[0])
