"""The Replanner block: online replanning inside the mission diagram (:mod:`drake_mon.replanning`).

A LeafSystem whose only Python runs at its periodic check (``monitoring.check_period``,
0.1 s by default: a discrete update event of its own state — an unrestricted update would have
Drake copy the whole diagram's state at every check) and, when a trigger holds, the planner. What
the rest of the diagram reads from it are state output ports, copied by Drake in C++:

* ``plan_scale``, ``plan`` — the plan in force, in the layout of
  :mod:`drake_mon.systems.plan_switch` (the Tracker's inputs: the window of three regions
  of the plan around the fleet's mean γ, slid at the check when the fleet moves on);
* ``warp`` — [γ_0, T_0, 1/r] of the plan in force (:class:`drake_mon.replanning.Warp`: the
  target's virtual time T = T_0 + r(γ − γ_0) at the fleet's γ);
* ``pace_offset`` — [δ_ℓ, t_s]: the jump the last switch made in what each leader's pace law
  sees, faded out over ``monitoring.pace_blend`` seconds by the warp block.

Inputs: ``gamma``, ``gamma_dot`` (n: the coordination state), ``gamma_t_sample`` (3 n_l: the
leaders' raw sensor samples [γ̂_k, r̂_k, t_k] in the target's virtual time) and ``saturated``
(n_l: PacePI's flags). ``gamma`` and ``gamma_dot`` are read from the coordination state
directly, not through the lossy network: the Replanner is a central planner that knows every
vehicle's virtual time (a ground station with a reliable link, or the fleet's consensus
value), while the target is known only as the leaders measure it. At each check t:

1. a pending plan whose switch time has come becomes the plan in force (the trackers, the
   pace law's warp and the window end switch together);
2. the intercepts passed are counted (vehicle i's τ_i = T(γ_i) reached the time of its
   next instant in the rotation in force, :mod:`drake_mon.replanning.rotation`);
3. the triggers (``monitoring.triggers``):
   * ``window``: the window in force runs out — a vehicle has passed the intercept it was
     planned for (so each vehicle always flies towards its next one), or the mean γ is
     within ``lead`` of the window's end;
   * ``saturation``: every leader's γ̇_d at its bound (17) at every check of the last
     ``saturation_time`` s (at least ``holdoff`` after the last switch);
   * ``gamma_error``: a leader's |γ̂_t − γ_i| as its pace law sees it (through the warp)
     > ``gamma_error`` (at least ``holdoff`` after the last switch);
   * ``drift``: the target's arrival at a vehicle's next intercept, predicted at the
     leaders' measured rate, has drifted from the plan's by more than the plan absorbs
     (``monitoring.drift``, :meth:`Replanner.drift`; at least ``holdoff`` after the last
     switch);
   * with ``monitoring.miss_share``: ``predicted_miss`` (the predicted miss at a vehicle's
     next intercept beyond its share of ε), and a stop as a hold (:mod:`drake_mon.systems.
     hold`: ``stop`` flies the fallback's loiter under a sliding warp, no coordination or
     window trigger until ``moved``);
   a trigger that holds while a vehicle's next intercept is less than ``min_lead`` ahead
   waits until that intercept is passed (a switch there would move it);
4. on a trigger: the switch time t_s = t + latency (rounded up to the check grid, at least
   the next check), the warp's
   γ_0 = mean_i(γ_i + γ̇_i (t_s − t)), the new plans' start γ_a = max_i(γ_i + γ̇_i (t_s − t))
   (every vehicle is still on the plan in force at the switch and joins the new one where
   it starts), T_0 = mean over the leaders of
   γ̂_k + r̂_k (t_s − t_k), r = clamp(mean r̂_k, min_rate, max_rate); an intercept of the
   window that its vehicle cannot make goes to a free vehicle that can, the rotation
   shifting from then on (``monitoring.reassign``,
   :func:`drake_mon.replanning.assign`; the record's ``reassigned``; the new
   rotation takes effect with the plan, at the switch); the window is planned
   (:func:`drake_mon.replanning.solve_window`); a window that cannot be planned with hard
   intercepts is planned relaxed (``monitoring.relax``: soft intercepts, the record's
   ``relaxed``); success makes it the pending plan, failure is logged and the plan in force
   stays. A failure right after a failed replan (no switch
   since) is retried once giving up the next intercept of the vehicle nearest to it
   (``skip_after_failure``; the record's ``skipped``).

Faults (:mod:`drake_mon.scenario.faults`) are events the Replanner learns of at its first
check at or after ``at + detection_delay``, each one entry of :attr:`faults` (what, when it
happened, when it was learned):

* a vehicle **lost** triggers a replan at once (trigger ``fault``; no holdoff, retried
  after ``holdoff`` while it fails): the vehicle is taken out of the rotation from its next
  instant on, its instants go round the vehicles left (the rotation of n − 1,
  :func:`drake_mon.replanning.fleet_assignment`; the record's ``lost``), and the
  window is planned without it (``exclude``);
* a **radio lost** for good is answered as a loss for the planning (the vehicle cannot be
  told a new plan: it holds the plan in force at the first replan after the loss and then
  that replan's fallback loiter, ``held`` in :func:`~drake_mon.replanning.
  with_ghosts`); while a radio is lost for a
  while no replan is triggered (the plan in force stays everybody's);
* a leader's sensor known **lost** (or the leader lost) leaves its samples out of the
  replan's T_0 and rate and of the triggers; with no sensor left the replans plan on the
  estimators' prediction (``unobserved`` in :attr:`faults`).

The Replanner's parts, one module each: the bookkeeping state's slots
(:mod:`~drake_mon.systems.replan_book`), the triggers (:mod:`~drake_mon.systems.
replan_triggers`), the solve ladder (:mod:`~drake_mon.systems.replan_solve`), the fallbacks
and the hold (:mod:`~drake_mon.systems.replan_fallback`), the faults learned
(:mod:`~drake_mon.systems.replan_faults`); the arithmetic they run is
:mod:`drake_mon.replanning`.

Every replan is one record in :attr:`records` (trigger time, trigger, solve seconds, window,
outcome, message); the plans flown are in :attr:`plans`. Both are plain Python lists beside
the context (Drake never rolls a discrete update back); a Replanner serves one run.
"""

from __future__ import annotations

import dataclasses
import time as _time

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_mon.replanning.assignment import fleet_assignment
from drake_mon.replanning.hold import slide
from drake_mon.replanning.rotation import GONE, Rotation
from drake_mon.replanning.schedule import final_goal
from drake_mon.replanning.warp import Warp
from drake_mon.replanning.window import anchor_on
from drake_mon.systems.pace import measured_target_time
from drake_mon.planning.regions import plan_regions
from drake_mon.systems.replan_book import (HOLD, LAST_FAILURE, LAST_SWITCH, PENDING_INDEX,
                                           PENDING_ROTATION, PENDING_TIME, PLAN_INDEX, REGION,
                                           ROTATION, SAT_SINCE, WINDOW_END)
from drake_mon.systems.replan_fallback import Fallbacks
from drake_mon.systems.replan_faults import FaultBook
from drake_mon.systems.replan_solve import REFINE, REPLAN_ITERATIONS, SolveLadder, message
from drake_mon.systems.replan_triggers import FIRED_TRIGGERS, Triggers
from drake_mon.util.errors import DrakeMonError

__all__ = ["Replanner", "FIRED_TRIGGERS", "REFINE", "REPLAN_ITERATIONS", "HOLD"]


class Replanner(Triggers, FaultBook, SolveLadder, Fallbacks, LeafSystem):
    """Replans the fleet online; see the module docstring.

    Args:
      scenario: a Scenario with a ``monitoring`` section.
      plan: the first plan (Problem 1 on [0, t_f]).
    """

    def __init__(self, scenario, plan):
        LeafSystem.__init__(self)
        self.scenario, self.config = scenario, scenario.monitoring
        self.n, self.leaders = scenario.n, list(scenario.leaders)
        self.period = float(self.config.check_period)
        rotation = Rotation.of(scenario)
        self._rotations = [rotation]  # every rotation made, by index (the state holds the index)
        self._in_force = rotation  # the rotation of the state's index, set at each check
        self.goal = final_goal(scenario, rotation)
        """Per vehicle, its last intercept + Δ/4 under the rotation in force [s] (the end of
        the run: :func:`drake_mon.mission.horizon.fly_monitoring`)."""
        self.plans = [(plan, Warp(), 0.0)]
        """(plan, warp, switch time) of every plan flown, the first at t = 0."""
        self._planned = [plan]  # every plan made, by index (the state holds the index)
        self._regions = [plan_regions(plan)]
        self.records: list[dict] = []
        self.faults: list[dict] = []
        """The faults learned: {vehicle, kind, at, until, learned} [s] (None: for good)."""
        self._fault_plan = self._fault_schedule(scenario)
        self._held = {}  # {vehicle: plan on γ} it keeps flying (radio lost for good)
        from drake_mon.scenario.faults import handover_plan
        self._handovers = handover_plan(scenario)
        self._streak = 0  # fallbacks flown in a row
        self._failed = {}  # window key -> its failure (:meth:`_window`)
        self._in_force_plan = 0
        self._spent = 0
        self._holds = set()  # the plans (indices) that are holds (drake_mon.replanning.hold)
        n, n_l = self.n, len(self.leaders)
        self._gamma = self.DeclareVectorInputPort("gamma", n)
        self._gamma_dot = self.DeclareVectorInputPort("gamma_dot", n)
        self._sample = self.DeclareVectorInputPort("gamma_t_sample", 3 * n_l)
        self._saturated = self.DeclareVectorInputPort("saturated", n_l)
        self._pose = self._reference = self._covariance = None
        if self.config.miss_share is not None:  # the predicted_miss trigger's inputs
            self._pose = self.DeclareVectorInputPort("pose", 3 * n)
            self._reference = self.DeclareVectorInputPort("reference", 6 * n)
            if scenario.target.estimator == "kalman":
                self._covariance = self.DeclareVectorInputPort("gamma_t_covariance", 3)
        self._wind = None  # the fleet's wind estimates, when the windows are planned for them
        from drake_mon.planning.wind import planned_wind
        if planned_wind(scenario) is not None:
            self._wind = self.DeclareVectorInputPort("wind_estimate", 2 * n)
        first = self._regions[0]
        r0 = first.window_start(0.0)
        self._scale_state = self.DeclareDiscreteState(BasicVector(first.scale))
        self._plan_state = self.DeclareDiscreteState(BasicVector(first.window(r0)))
        self._warp_state = self.DeclareDiscreteState(BasicVector(Warp().vector()))
        book = np.array([-1.0, 0.0, -np.inf, -1.0, float(plan.t_f), 0.0, -1.0, float(r0),
                         0.0, 0.0, -1.0])
        self._book = self.DeclareDiscreteState(BasicVector(book))
        # Each vehicle's next instant (not yet passed) under the rotation in force.
        firsts = np.array([rotation.instant(i, 0) for i in range(n)], float)
        self._done = self.DeclareDiscreteState(BasicVector(firsts))
        self._planned_index = self.DeclareDiscreteState(BasicVector(firsts))  # their aims
        self._pending = self.DeclareDiscreteState(3 + 1 + n)  # warp, window end, indices
        # Per vehicle: 0 in the fleet, 1 learned lost, 2 out of the rotation in force.
        self._lost = self.DeclareDiscreteState(n)
        self.DeclareStateOutputPort("plan_scale", self._scale_state)
        self.DeclareStateOutputPort("plan", self._plan_state)
        self.DeclareStateOutputPort("warp", self._warp_state)
        # [δ_ℓ (n_l), t_s]: the jump in the leaders' view at the last switch (see warp_law_block)
        self._offset_state = self.DeclareDiscreteState(
            BasicVector(np.concatenate([np.zeros(n_l), [-np.inf]])))
        self.DeclareStateOutputPort("pace_offset", self._offset_state)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._check)

    # ----- the check ------------------------------------------------------------------------
    def _check(self, context, xd):
        t = context.get_time()
        if self._fault_plan:
            self._learn(t, xd)
        book = np.array(xd.get_vector(self._book).value())
        done = np.array(xd.get_vector(self._done).value())
        warp = Warp.from_vector(xd.get_vector(self._warp_state).value())
        if book[PENDING_TIME] >= 0 and t >= book[PENDING_TIME] - 1e-9:  # 1. switch
            warp, done = self._switch(context, xd, t, book, done, warp)

        gamma = np.array(self._gamma.Eval(context))
        est = (self.timing_estimate(context, t) if book[HOLD] >= 0
               and int(book[PLAN_INDEX]) in self._holds else None)
        if est is not None:  # the hold's warp slides on the target's estimate
            warp = slide(warp, float(np.mean(gamma)), est[0])
            xd.get_mutable_vector(self._warp_state).SetFromVector(warp.vector())
        regions = self._regions[int(book[PLAN_INDEX])]  # the trackers' window of the plan
        r0 = regions.window_start(float(gamma.sum()) / self.n)
        if r0 != book[REGION]:
            xd.get_mutable_vector(self._plan_state).SetFromVector(regions.window(r0))
            book[REGION] = r0
        tau = warp.target_time(gamma)  # 2. intercepts passed
        rot = self._in_force = self._rotations[int(book[ROTATION])]
        passed = tau >= rot.time(done)
        if passed.any():
            for i in np.flatnonzero(passed):
                while tau[i] >= rot.time(int(done[i])):
                    done[i] = rot.next_owned(i, int(done[i]) + 1)
            xd.get_mutable_vector(self._done).SetFromVector(done)

        trigger = None
        if book[PENDING_TIME] < 0:  # 3. triggers
            planned = np.array(xd.get_vector(self._planned_index).value())
            trigger = self._trigger(context, xd, t, gamma, warp, book, done > planned, done)
        if trigger is not None and self._known(t, ("radio_lost",)) and any(
                f["until"] is not None for f in self._known(t, ("radio_lost",))):
            trigger = None  # a vehicle cannot be told a new plan: wait for its radio
        if trigger is not None:
            latency = self.config.latency
            lost = np.array(xd.get_vector(self._lost).value())
            imminent = self._imminent(context, t, gamma, warp, np.where(lost > 0, GONE, done),
                                      latency)
            if imminent is None and trigger == "stop":
                self._fly_hold(context, xd, t, gamma, done, book)
            elif imminent is None:
                self._replan(context, xd, t, trigger, gamma, done, book)
            elif trigger == "stop" and book[HOLD] == t:  # the hold begins with its fallback
                book[HOLD] = -1.0
        xd.get_mutable_vector(self._book).SetFromVector(book)

    def _switch(self, context, xd, t, book, done, warp):
        """Step 1 at the check at t: the pending plan becomes the plan in force — its warp
        (with the jump in the leaders' view, faded by the warp block), window end, aims and,
        when its replan shifted it, the rotation (the vehicles it lost out of it; ``done``
        renumbered). Returns (the new warp, done)."""
        pend = np.array(xd.get_vector(self._pending).value())
        old_view = self._view(context, t, warp, xd)
        warp = Warp.from_vector(pend[:3])
        xd.get_mutable_vector(self._offset_state).SetFromVector(np.concatenate(
            [old_view - self._view(context, t, warp, None), [t]]))
        xd.get_mutable_vector(self._warp_state).SetFromVector(pend[:3])
        book[WINDOW_END] = pend[3]
        xd.get_mutable_vector(self._planned_index).SetFromVector(pend[4:])
        book[PLAN_INDEX] = book[PENDING_INDEX]
        if book[PENDING_ROTATION] != book[ROTATION]:  # the rotation shifts
            rot = self._rotations[int(book[PENDING_ROTATION])]
            last = self.records[-1]
            since = min(int(m["instant"]) for m in
                        (last["reassigned"] or []) + (last.get("lost") or []))
            if last.get("lost"):
                lost = np.array(xd.get_vector(self._lost).value())
                for gone in last["lost"]:
                    lost[self.scenario.names.index(gone["vehicle"])] = 2.0
                xd.get_mutable_vector(self._lost).SetFromVector(lost)
            done = rot.renumber(done, since)
            xd.get_mutable_vector(self._done).SetFromVector(done)
            book[ROTATION] = book[PENDING_ROTATION]
            self.goal = final_goal(self.scenario, rot)
        book[PENDING_TIME] = -1.0
        book[LAST_SWITCH] = t
        book[SAT_SINCE] = -1.0
        book[REGION] = -1.0  # the window of the new plan is set below
        regions = self._regions[int(book[PLAN_INDEX])]
        xd.get_mutable_vector(self._scale_state).SetFromVector(regions.scale)
        self.plans.append((self._planned[int(book[PLAN_INDEX])], warp, t))
        self.records[-1]["outcome"] = "switched"
        return warp, done

    # ----- a replan -------------------------------------------------------------------------
    def _replan(self, context, xd, t, trigger, gamma, done, book):
        """Step 4 at the check at t: the window and its warp for the switch at t_s, the
        fallback and who flies what (before any solve), the solve ladder; then the plan
        pending for t_s, or the fallback after a failure, or (no fallback either) the plan
        in force kept and the failure logged."""
        c = self.config
        plan_in_force = self._planned[int(book[PLAN_INDEX])]
        self._in_force_plan = int(book[PLAN_INDEX])
        t_s = self._switch_time(t, c.latency)
        anchor, warp = self._window_at(context, t, t_s, gamma, plan_in_force)
        record = self._open_record(t, trigger, warp, anchor)
        wall0, cpu0 = _time.perf_counter(), _time.process_time()
        # Before any solve: the fallback (flyable by construction) and who flies what.
        fallback, no_fallback = self._fallback(plan_in_force, anchor)
        self._hold_radio_lost(t, fallback)
        warp_in_force = Warp.from_vector(xd.get_vector(self._warp_state).value())
        rotation = self._rotations[int(book[ROTATION])]
        learned = np.flatnonzero(np.array(xd.get_vector(self._lost).value()) == 1)
        # the fleet, not the vehicle, watches the target (the one place it is decided)
        rotation, done, moves, losses = fleet_assignment(self.scenario, anchor, warp,
                                                         rotation, done, learned)
        record["reassigned"] = moves or None
        record["lost"] = losses or None
        wall1, cpu1 = _time.perf_counter(), _time.process_time()  # the decisions' time
        failure, seconds = None, None
        try:
            plan, rows, rotation, done, seconds = self._solve_ladder(anchor, warp, done,
                                                                     record, rotation, book)
        except DrakeMonError as e:
            failure = message(e)
        if failure is None and record["relaxed"] and fallback is not None:
            failure = self._fallback_flies(record, fallback, warp_in_force, rows)
        if seconds is None or record["reassigned"]:  # retries: all of their time
            wall, cpu = _time.perf_counter() - wall0, _time.process_time() - cpu0
        else:  # one solve: its own seconds and those of the decisions before it
            wall, cpu = seconds[0] + wall1 - wall0, seconds[1] + cpu1 - cpu0
        record.update(solve_seconds=wall, solve_cpu_seconds=cpu)
        if failure is not None:
            if fallback is None:
                record["message"] = f"{failure}; {no_fallback}"
                book[LAST_FAILURE] = t
                return
            self._fly_fallback(xd, t, t_s, book, record, fallback, failure, plan_in_force,
                               warp_in_force)
            return
        self._streak = 0
        if c.measured_latency and wall > c.latency:
            # The window was anchored for the configured latency (the prediction); the
            # switch waits until the solve is done (rounded up to the check grid).
            t_s = self._switch_time(t, wall)
        self._pend(xd, t, t_s, book, record, (plan, rows, rotation, warp), plan_in_force,
                   (wall, cpu))

    def _window_at(self, context, t, t_s, gamma, plan_in_force):
        """(anchor, warp) of a window that switches at t_s: the warp ties the fleet's mean
        virtual time predicted for t_s (γ_i + γ̇_i (t_s − t)) to the leaders' T̂ then, at
        their mean rate clamped to [min_rate, max_rate]; the new plans start where the most
        advanced vehicle will be, so that every vehicle is still on the plan in force at the
        switch (plan_regions' ``before``) and joins the new one where it starts, to second
        order. With planned wind the anchor holds the vehicles' mean estimate
        (drake_mon.systems.wind)."""
        c = self.config
        gamma_dot = np.array(self._gamma_dot.Eval(context))
        s = self._samples(context, t)
        predicted = gamma + gamma_dot * (t_s - t)
        gamma_a = float(np.mean(predicted))
        T0 = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t_s)))
        rate = float(np.clip(np.mean(s[:, 1]), c.min_rate, c.max_rate))
        anchor = anchor_on(plan_in_force, float(np.max(predicted)))
        if self._wind is not None:
            w = np.array(self._wind.Eval(context)).reshape(-1, 2).mean(axis=0)
            anchor = dataclasses.replace(anchor, wind=(float(w[0]), float(w[1])))
        return anchor, Warp(gamma_a, T0, rate)

    def _open_record(self, t, trigger, warp, anchor) -> dict:
        """A new replan's record in :attr:`records` (failed until it switches), its SQP
        budget reset (REPLAN_ITERATIONS × n)."""
        record = {"time": float(t), "trigger": trigger, "plan": len(self._planned),
                  "switch_time": None, "latency": None, "solve_seconds": None,
                  "solve_cpu_seconds": None, "window": None, "target_window": None,
                  "rate": warp.rate, "intercepts": [], "outcome": "failed", "message": "",
                  "skipped": None, "relaxed": None, "refined": None, "reassigned": None,
                  "lost": None, "fallback": None,
                  **({} if anchor.wind is None else {"wind": list(anchor.wind)})}
        self.records.append(record)
        self._spent = 0  # SQP iterations of this replan
        return record

    def _hold_radio_lost(self, t, fallback) -> None:
        """A vehicle whose radio is lost for good cannot be told a new plan: from the first
        replan after the loss on it flies the plan in force then and its loiter (that
        replan's ``fallback``), whatever the others do (``_held``)."""
        for f in self._known(t, ("radio_lost",)):
            i = self.scenario.names.index(f["vehicle"])
            if f["until"] is None and i not in self._held and fallback is not None:
                self._held[i] = fallback.plan

    def _pend(self, xd, t, t_s, book, record, solved, plan_in_force, seconds) -> None:
        """The solved window ``solved`` = (plan, rows, rotation, warp) made the pending plan
        for t_s (with its rotation when the replan moved or lost an instant), its record
        completed; ``seconds`` (wall, CPU) of the replan."""
        plan, rows, rotation, warp = solved
        wall, cpu = seconds
        xd.get_mutable_vector(self._pending).SetFromVector(np.concatenate(
            [warp.vector(), [float(plan.segment_breaks[-1])], self._aims(rows)]))
        book[PENDING_TIME] = t_s
        book[PENDING_INDEX] = len(self._planned)
        book[PENDING_ROTATION] = book[ROTATION]
        if record["reassigned"] or record["lost"]:
            book[PENDING_ROTATION] = len(self._rotations)
            self._rotations.append(rotation)
        self._planned.append(plan)
        self._regions.append(plan_regions(plan, before=plan_in_force))
        record.update(switch_time=float(t_s), latency=float(t_s - t), outcome="planned",
                      late=bool(wall > t_s - t), late_cpu=bool(cpu > t_s - t),
                      window=[float(plan.segment_breaks[0]), float(plan.segment_breaks[-1])],
                      target_window=[float(warp.target_time(plan.segment_breaks[0])),
                                     float(warp.target_time(plan.segment_breaks[-1]))],
                      intercepts=rows, segments=int(plan.segments),
                      timings={k: float(v) for k, v in plan.report.timings.items()})
