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

The package's face: the signals of a log in :mod:`~drake_mon.metrics.signals`, the
requirements in :mod:`~drake_mon.metrics.requirements`, Theorem 1 in
:mod:`~drake_mon.metrics.theorem1`, the verdict and :func:`evaluate_mission` in
:mod:`~drake_mon.metrics.verdict`, the record in :mod:`~drake_mon.metrics.record`; every name
is imported from here.
"""

from __future__ import annotations

from drake_mon.metrics.interception import (_closest_approach, _crossing, _wrap,  # noqa: F401
                                            judge_intercept)
from drake_mon.metrics.record import COORDINATED_TOLERANCE, OUTCOMES, MissionMetrics
from drake_mon.metrics.requirements import (_horizon_section, _judged_intercepts,  # noqa: F401
                                            _label, _monitoring_requirement,
                                            _safety_requirement, intercepts)
from drake_mon.metrics.signals import (coordination_error, coordination_figures, gamma_ddot,
                                       pairwise_distances, tracking_error, x_tc_norm)
from drake_mon.metrics.theorem1 import (_SYMBOL, _bound, _outside,  # noqa: F401
                                        _theorem1_section, _theorem1_verdict,
                                        assumption_bounds)
from drake_mon.metrics.verdict import (VERDICT_LISTS, _failed_requirements,  # noqa: F401
                                       _listed, evaluate_mission)

__all__ = ["evaluate_mission", "MissionMetrics", "OUTCOMES", "COORDINATED_TOLERANCE",
           "VERDICT_LISTS", "x_tc_norm", "coordination_error", "gamma_ddot", "tracking_error",
           "pairwise_distances", "intercepts", "assumption_bounds", "judge_intercept",
           "coordination_figures"]
