"""The replanning stage: continuous monitoring for as long as it takes — repeated intercepts
and online replanning, as arithmetic on the scenario and the plans (no Drake system here).

The paper plans one intercept per vehicle on [0, t_f] and absorbs the target's speed changes
by time coordination within Remark 4 (|γ̇_d − 1| ≤ γ̇_d,max). A scenario with a
``monitoring`` section (:class:`drake_mon.scenario.MonitoringConfig`) asks for more:

* **Repeated intercepts.** Vehicle i flies over the target at T_i (its first intercept, iΔ
  by default), then again every ``period`` (nΔ by default: the fleet takes turns), up to the
  virtual time ``until`` (:func:`schedule`). Intercept times are virtual times of the target
  (places on its path: the target is at p_t(T) when its nominal clock η_t reads T).
* **Replanning in the diagram** (:class:`drake_mon.systems.replanner.Replanner`). A replan
  plans a window [γ_a, γ_a + H] of the fleet's virtual time from what the fleet knows when
  it is triggered: the plan in force, each vehicle's virtual time and pace, and the target's
  progress as the leaders measure it (γ̂_t and its rate r̂).
* **The warp.** The fleet's virtual time γ (the coordination state: continuous, never reset)
  and the target's virtual time T are tied by the warp of the plan in force,

      T(γ) = T_0 + r (γ − γ_0),

  the identity (γ_0 = T_0 = 0, r = 1) for the first plan. A replan sets γ_0 to the fleet's
  mean γ predicted for the switch (its plans start at γ_a, the most advanced vehicle's),
  T_0 = γ̂_t at the switch and r = r̂ clamped to [min_rate, max_rate]: the new plan aims
  each intercept T at γ = γ_0 + (T − T_0)/r, with the target's position p_t(T), and the
  leaders' pace law (Eq. 23) sees the target through the inverse map,
  γ̂_t ↦ γ_0 + (γ̂_t − T_0)/r (:func:`warp_law`, in C++). So a target that stops or runs 40 %
  fast is re-planned for at the rate it is measured at, and time coordination only has to
  absorb what the measurement got wrong since the last replan.
* **Re-anchoring** (:func:`window_problem`). Each vehicle's new plan starts on the plan in
  force at γ_a: position, velocity p' (hence heading and speed) and, with
  ``match_curvature`` (default), acceleration p'' (hence curvature and turn rate), through
  the optional start boundary conditions of :mod:`drake_mon.planning.linear`. The reference
  of every vehicle is therefore C² in its virtual time across the switch (C¹ without
  ``match_curvature``); in clock time its velocity p'γ̇ is continuous as γ̇ is.
* **Latency.** The new plan takes effect ``latency`` clock seconds after the trigger
  (default: a configured bound, so the same seed gives the same log bit for bit), rounded
  up to the check grid; γ_a is the fleet's virtual time predicted for the switch,
  γ_i + γ̇_i·latency (mean over the vehicles). A solve that takes longer than that is
  flagged ``late`` in its record (and counted in the summary): its switch came before the
  plan could have existed. ``measured_latency: true`` waits for such a solve instead (the
  switch at the end of the solve, on the check grid; honest timing, not reproducible).
  Vehicles still short of γ_a at the switch fly on along the plan they were flying until
  they reach it (:func:`~drake_mon.planning.regions.plan_regions`, ``before``).
* **Relaxed replans** (``relax``, default true). A window that cannot be planned
  with hard intercepts — unreachable before solving (:func:`too_early`, the Dubins bound of
  :mod:`drake_mon.planning.reach` from the join's pose), infeasible, or a stalled solver —
  is solved again with the intercepts soft (:func:`relaxed_problem`: the miss penalized by
  ``relax_weight``, the heading error by ``relax_heading_weight``; the vehicle limits,
  separation and the join hard), so the fleet always gets the flyable plan that comes
  closest; its record's ``relaxed`` holds the hard window's failure and each intercept's
  planned miss and heading error.
* **Reassignment** (``reassign``, default true). Who flies each scheduled instant
  is a rotation (:mod:`drake_mon.replanning.rotation`); before a window is solved, an instant
  its vehicle cannot reach in time (the Dubins bound) goes to a free vehicle that can, and
  the rotation shifts from then on (:func:`assign`; the record's ``reassigned``).
* **Window segments** are as long as the first plan's but at most NEAR_SEGMENT of the time
  to the window's nearest intercept (one segment holding the join and an intercept cannot
  lose or gain time; :func:`window_problem`).
* **A failed replan** (the relaxed window too cannot be planned: no plan satisfies the
  vehicle limits from the join; the message names the vehicle and the constraint) is logged
  with the planner's message and changes nothing: the fleet keeps flying the plan in force (beyond its window
  it continues straight, as every plan does), and the triggers may try again after
  ``holdoff``. A stalled SQP whose point passes the dense check and holds the join is a
  feasible plan and is accepted (``accept_stalled``); a replan that fails right after a
  failed one is tried once more with the nearest vehicle's next intercept given up
  (``skip_after_failure``, ``skip`` of :func:`window_problem`, logged as ``skipped``).

The intercepts of a monitoring run are judged (:func:`intercepts`) at the instant the
vehicle's target virtual time τ_i(t) = T(γ_i(t)) (under the warp in force, logged as
``target_time``) reaches T_ik: the miss is the distance to the true target then.

The modules, one concept each:

* :mod:`~drake_mon.replanning.schedule` — the scheduled intercepts (:func:`schedule`);
* :mod:`~drake_mon.replanning.rotation` — who flies which instant (:class:`Rotation`);
* :mod:`~drake_mon.replanning.prediction` — the target's predicted rate and miss;
* :mod:`~drake_mon.replanning.warp` — the warp T(γ) (:class:`Warp`);
* :mod:`~drake_mon.replanning.window` — one window's problem (:func:`window_problem`);
* :mod:`~drake_mon.replanning.assignment` — reassignment of instants (:func:`assign`);
* :mod:`~drake_mon.replanning.solve` — the window planned (:func:`solve_window`);
* :mod:`~drake_mon.replanning.hold` — a stop of the target as a hold;
* :mod:`~drake_mon.replanning.records` — the replan records in numbers and in mission.json.

The Replanner system that runs these in the diagram is :mod:`drake_mon.systems.replanner`;
the judgements of a monitoring log are :mod:`drake_mon.metrics.monitoring`.
"""

from __future__ import annotations

from drake_mon.replanning.assignment import Assignment, assign, fleet_assignment
from drake_mon.replanning.records import JSON_FIELDS, replans_json, summary
from drake_mon.replanning.rotation import GONE, Rotation
from drake_mon.replanning.schedule import (MIN_INTERCEPT_LEAD, final_goal, intercept_heading,
                                           intercept_time, schedule)
from drake_mon.replanning.solve import (TRUST_SEGMENTS, WINDOW_ITERATIONS, held_segment,
                                        solve_window, trust_radius, with_ghosts)
from drake_mon.replanning.warp import Warp, blend_fade, warp_fleet_time, warp_target_time
from drake_mon.replanning.window import (MIN_SEGMENT, NEAR_SEGMENT, RELAXED_RADIUS, Anchor,
                                         anchor_on, instant_window, planned_heading_errors,
                                         planned_misses, relaxed_problem, shifted, too_early,
                                         window_instant, window_problem)

__all__ = ["schedule", "intercept_time", "intercept_heading", "final_goal",
           "MIN_INTERCEPT_LEAD", "Rotation", "GONE", "Warp", "warp_target_time",
           "warp_fleet_time", "blend_fade", "Anchor", "anchor_on", "window_problem",
           "relaxed_problem", "window_instant", "instant_window", "shifted", "too_early",
           "planned_misses", "planned_heading_errors", "NEAR_SEGMENT", "MIN_SEGMENT",
           "RELAXED_RADIUS", "Assignment", "assign", "fleet_assignment", "solve_window",
           "trust_radius", "with_ghosts", "held_segment", "WINDOW_ITERATIONS",
           "TRUST_SEGMENTS", "summary", "replans_json", "JSON_FIELDS"]
"""The stage's names (each defined in the module above that holds its concept)."""
