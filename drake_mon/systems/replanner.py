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

Every replan is one record in :attr:`records` (trigger time, trigger, solve seconds, window,
outcome, message); the plans flown are in :attr:`plans`. Both are plain Python lists beside
the context (Drake never rolls a discrete update back); a Replanner serves one run.
"""

from __future__ import annotations

import dataclasses

import math
import time as _time

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_mon.util.errors import DrakeMonError
from drake_mon.planning.fallback import flyable_fallback
from drake_mon.planning.problem import planning_limits
from drake_mon.replanning.assignment import Assignment, fleet_assignment
from drake_mon.replanning.hold import cut_at, hold_state, loiter_renewal, slide
from drake_mon.replanning.rotation import GONE, Rotation
from drake_mon.replanning.schedule import final_goal
from drake_mon.replanning.solve import solve_window
from drake_mon.replanning.warp import Warp, blend_fade
from drake_mon.replanning.window import anchor_on
from drake_mon.systems.pace import measured_target_time
from drake_mon.systems.plan_switch import plan_regions

REFINE = 2
"""A window that fails with hard intercepts is retried with this many times the segments,
hard and then relaxed (measured on a generated mission, seed 2001: a window that must lose
time stalled 0.003 m/s under v_min with 8 and 12 segments and converged in 0.3 s with 16;
on long_watch a window at t = 560 s stalled with separation violated on 7 and 14 segments,
hard and relaxed, and converged relaxed, every intercept kept, on 21)."""

REPLAN_ITERATIONS = 35
"""The SQP iterations one replan may spend over its retries, per vehicle (summed over the
clusters and the windows solved; counted, so the same seed gives the same log): once spent,
no further window is solved and a replan without a plan flies the fallback. A replan is
worth only what arrives within its latency (long_watch's replans took 617 iterations over 23
replans, 27 each, ≈ 6 ms each of CPU on a quiet machine; a 6-UAV window of seed 2002 took
54: a window's work grows with its clusters, one per vehicle at least)."""

# Slots of the bookkeeping state.
(SAT_SINCE, LAST_SWITCH, LAST_FAILURE, PENDING_TIME, WINDOW_END, PLAN_INDEX, PENDING_INDEX,
 REGION, ROTATION, PENDING_ROTATION, HOLD) = range(11)


def _message(e) -> str:
    return f"{e.where}: {e.message}" if hasattr(e, "where") else str(e)


FIRED_TRIGGERS = ("window", "saturation", "gamma_error", "drift", "fault", "predicted_miss",
                  "stop", "moved")
"""The triggers a replan record names (``replanning.records[].trigger``): the "window"
trigger of ``monitoring.triggers``, those of its "coordination" trigger ("predicted_miss",
"stop" and "moved" with ``monitoring.miss_share``), and "fault" (a vehicle learned lost)
(:meth:`Replanner._trigger`)."""


class Replanner(LeafSystem):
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
            if getattr(scenario.target, "estimator", "alpha_beta") == "kalman":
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

    # ----- faults ---------------------------------------------------------------------------
    @staticmethod
    def _fault_schedule(scenario) -> list:
        """(learn time, fault index, vehicle index) of every fault, in time order."""
        names = scenario.names
        out = [(float(f.at + f.detection_delay), j, names.index(f.vehicle))
               for j, f in enumerate(scenario.faults)]
        return sorted(out)

    def _learn(self, t, xd) -> None:
        """The faults learned by the check at t (:attr:`faults`; a loss, or a radio lost for
        good, marks the vehicle learned lost)."""
        lost = None
        for when, j, v in self._fault_plan:
            if when > t + 1e-9 or any(f["fault"] == j for f in self.faults):
                continue
            f = self.scenario.faults[j]
            until = None if f.duration is None else float(f.at + f.duration)
            self.faults.append({"fault": j, "vehicle": f.vehicle, "kind": f.kind,
                                "at": float(f.at), "until": until, "learned": float(t)})
            if f.kind == "lost" or (f.kind == "radio_lost" and until is None):
                lost = np.array(xd.get_vector(self._lost).value()) if lost is None else lost
                lost[v] = max(lost[v], 1.0)
            if f.kind in ("lost", "sensor_lost") and not self._seeing(t).any():
                self.faults[-1]["unobserved"] = float(t)
        if lost is not None:
            xd.get_mutable_vector(self._lost).SetFromVector(lost)
        names = self.scenario.names
        for h in self._handovers:
            if t >= h["at"] - 1e-9 and not any(f["kind"] == "handover" and f["at"] == h["at"]
                                               for f in self.faults):
                self.faults.append({"fault": None, "vehicle": names[h["from"]],
                                    "kind": "handover", "to": names[h["to"]],
                                    "at": float(h["at"]), "until": None, "learned": float(t)})

    def _owners(self, t) -> list:
        """The vehicle of each leader's pace-law channel at t (a hand-over moves one)."""
        out = list(self.leaders)
        for h in self._handovers:
            if t >= h["at"] - 1e-9:
                out[h["channel"]] = h["to"]
        return out

    def _known(self, t, kinds, vehicle=None) -> list:
        """The learned faults of ``kinds`` in force at t (of ``vehicle`` when given)."""
        return [f for f in self.faults if f["kind"] in kinds
                and (vehicle is None or f["vehicle"] == self.scenario.names[vehicle])
                and (f["until"] is None or t < f["until"] - 1e-9)]

    def _seeing(self, t) -> np.ndarray:
        """(n_l,) bool: the leaders whose sensor the Replanner knows to measure at t."""
        return np.array([not self._known(t, ("lost", "sensor_lost"), i)
                         for i in self._owners(t)], bool)

    def _samples(self, context, t) -> np.ndarray:
        """(m, 3) the samples [γ̂, r̂, t_k] of the leaders known to see the target at t (all
        of them, each flying on its prediction, when none does)."""
        s = np.array(self._sample.Eval(context)).reshape(-1, 3)
        seeing = self._seeing(t)
        return s[seeing] if seeing.any() else s

    # ----- the check ------------------------------------------------------------------------
    def _check(self, context, xd):
        t = context.get_time()
        if self._fault_plan:
            self._learn(t, xd)
        book = np.array(xd.get_vector(self._book).value())
        done = np.array(xd.get_vector(self._done).value())
        warp = Warp.from_vector(xd.get_vector(self._warp_state).value())

        if book[PENDING_TIME] >= 0 and t >= book[PENDING_TIME] - 1e-9:  # 1. switch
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

    def _trigger(self, context, xd, t, gamma, warp, book, passed, done):
        """The name of the trigger that holds at this check, or None. ``passed``: which
        vehicles have passed the intercept the plan in force was made for; ``done``: the
        intercepts each vehicle has passed."""
        c = self.config
        self.rate_estimate(context, observe=True)  # the drift trigger's fit sees every check
        triggers = c.triggers
        retry = t - book[LAST_FAILURE] >= c.holdoff - 1e-9
        learned = np.array(xd.get_vector(self._lost).value()) == 1
        if retry and (learned & (done < GONE)).any():
            return "fault"  # a vehicle learned lost: its instants go to the others
        holding = c.miss_share is not None and book[HOLD] >= 0  # no window trigger in a hold
        if "window" in triggers and retry and not holding and (
                passed.any() or gamma.sum() / self.n >= book[WINDOW_END] - c.lead):
            return "window"
        if "coordination" not in triggers:
            return None
        saturated = np.array(self._saturated.Eval(context))
        if np.all(saturated != 0):
            if book[SAT_SINCE] < 0:
                book[SAT_SINCE] = t
        else:
            book[SAT_SINCE] = -1.0
        settled = t - book[LAST_SWITCH] >= c.holdoff - 1e-9 and retry
        if not settled:
            return None
        if c.miss_share is not None:  # a hold: the pace law at its bound is expected
            held = self._hold(context, t, book)
            if held == "stop":
                return "stop"
            if held == "moved":
                return "moved"
            if held == "":  # the hold renewed when its loiter enters its last loop
                return "stop" if gamma.sum() / self.n >= book[WINDOW_END] else None
        if book[SAT_SINCE] >= 0 and t - book[SAT_SINCE] >= c.saturation_time - 1e-9:
            return "saturation"
        if self.pace_error(context, t, gamma, warp, xd) > c.gamma_error:
            return "gamma_error"
        if c.drift is not None and self.drift(context, t, warp, done) > 0:
            return "drift"
        if c.miss_share is not None and (np.max(self.predicted_miss(context, t, gamma, warp,
                                                                    done))
                                         > c.miss_share * self.scenario.planner.epsilon):
            return "predicted_miss"
        return None

    def _hold(self, context, t, book):
        """A stop as a hold (``monitoring.miss_share``, :mod:`drake_mon.replanning.hold`):
        "stop" when the estimated rate comes within ``miss_sigmas`` σ_r of 0 (the hold
        begins, book[HOLD] = t), "moved" when a hold ends (the rate above 2 ``miss_sigmas``
        σ_r), "" while it lasts (no coordination trigger), None outside a hold
        (:func:`~drake_mon.replanning.hold.hold_state`)."""
        est = self.timing_estimate(context, t)
        if est is None:
            return None
        _, rate, cov = est
        state = hold_state(rate, cov[2], self.config.miss_sigmas, self.config.min_rate,
                           book[HOLD] >= 0)
        if state == "stop":
            book[HOLD] = t
        elif state == "moved":
            book[HOLD] = -1.0
        return state

    def timing_estimate(self, context, t):
        """(T̂ [s], r̂ [–], (P_γγ [s²], P_γr [s], P_rr [–])): the target's virtual time at t,
        its rate and their covariance — the Kalman filter's (``target.estimator: kalman``;
        its latest estimate predicted to t, :func:`~drake_mon.systems.target_estimator.predict`)
        or else the leaders' samples extrapolated to t with the ``rate_window`` fit's rate and
        σ_r (P_γγ one sample's σ_γ², P_γr 0); None while the fit has too few samples."""
        from drake_mon.systems.target_estimator import TimingModel, predict

        s = self._samples(context, t)
        T = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t)))
        target = self.scenario.target
        if self._covariance is not None:  # every leader's row is the one estimate
            model = getattr(self, "_model", None) or TimingModel.of(target)
            self._model = model
            _, cov = predict((s[0, 0], s[0, 1]), np.array(self._covariance.Eval(context)),
                             max(t - s[0, 2], 0.0), model.q)
            return T, float(s[0, 1]), cov
        fit = self.rate_estimate(context)
        if fit is None:
            return None
        sigma_gamma = max(target.sensor_noise, 1e-3) / target.nominal_speed
        return T, fit.rate, (sigma_gamma ** 2, 0.0, fit.sigma ** 2)

    def predicted_miss(self, context, t, gamma, warp, done) -> np.ndarray:
        """Per vehicle, the predicted miss at its next intercept [m]
        (:func:`drake_mon.replanning.prediction.predicted_miss` of :meth:`timing_estimate`
        against the warp, plus the tracking error ‖(x_i, y_i) − p_i(γ_i)‖ now), for the
        vehicles whose next intercept is within ``lead`` clock s (the window trigger's
        horizon: a farther one is replanned before it comes); −∞ for the others and while
        there is no estimate."""
        from drake_mon.replanning.prediction import predicted_miss

        est = self.timing_estimate(context, t)
        if est is None:
            return np.full(self.n, -math.inf)
        T, rate, cov = est
        pose = np.array(self._pose.Eval(context)).reshape(-1, 3)[:, :2]
        ref = np.array(self._reference.Eval(context)).reshape(-1, 6)[:, :2]
        tracking = np.linalg.norm(pose - ref, axis=1)
        c = self.config
        authority = c.drift_share * self.scenario.coordination.gamma_dot_d_max * warp.rate
        return predicted_miss(T, rate, cov, warp.target_time(gamma), self._next_times(done),
                              warp.rate, self.scenario.target.nominal_speed, c.miss_sigmas,
                              authority, tracking, horizon=c.lead)

    def drift(self, context, t, warp, done) -> float:
        """How far (clock s) the worst vehicle's next intercept has drifted beyond what the
        plan absorbs: the target's arrival there predicted at the fitted rate of the
        leaders' samples (:meth:`rate_estimate`) against the warp's rate, minus
        max(drift, drift_share γ̇_d,max × time to go) + drift_sigmas × its standard error
        (:func:`drake_mon.replanning.prediction.drift_excess`); > 0 triggers
        (``monitoring.drift``); −∞ while the fit has too few samples."""
        from drake_mon.replanning.prediction import drift_excess

        c = self.config
        estimate = self.rate_estimate(context)
        if estimate is None:
            return -math.inf
        s = self._samples(context, t)
        seen = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t)))
        ahead = self._next_times(done) - seen
        ahead = ahead[done < GONE]
        return float(np.max(drift_excess(
            ahead, warp.rate, estimate, c.min_rate, c.max_rate, c.drift, c.drift_share,
            self.scenario.coordination.gamma_dot_d_max, c.drift_sigmas)))

    def rate_estimate(self, context, observe: bool = False):
        """The windowed fit of the leaders' γ̂_t samples (``monitoring.rate_window``;
        :class:`drake_mon.replanning.prediction.RateFit`), or None before it has enough;
        ``observe``: first add the samples at the input now (each check does, once)."""
        from drake_mon.replanning.prediction import RateFit

        fit = getattr(self, "_rate_fit", None)
        if fit is None:
            target = self.scenario.target
            fit = self._rate_fit = RateFit(self.config.rate_window,
                                           target.sensor_noise / target.nominal_speed)
        if observe:
            fit.add_samples(self._sample.Eval(context))
        return fit.estimate()

    def _next_times(self, done, rotation=None) -> np.ndarray:
        """T of each vehicle's next instant ``done`` under ``rotation`` (default: the
        rotation in force) [s]."""
        return (self._in_force if rotation is None else rotation).time(done)

    def _view(self, context, t, warp, xd):
        """What each leader's pace law sees of the target at t (fleet virtual time [s]):
        through ``warp``, plus the fading offset of the last switch when ``xd`` is given —
        the laws of PacePI and the warp block (:func:`~drake_mon.systems.pace.
        measured_target_time`, :func:`~drake_mon.replanning.warp_fleet_time`,
        :func:`~drake_mon.replanning.blend_fade`), evaluated here on floats."""
        s = np.array(self._sample.Eval(context)).reshape(-1, 3)
        seen = warp.fleet_time(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t))
        blend = float(self.config.pace_blend)
        if xd is not None and blend > 0:
            off = np.array(xd.get_vector(self._offset_state).value())
            seen = seen + off[:-1] * blend_fade(t, off[-1], blend)
        return seen

    def pace_error(self, context, t, gamma, warp, xd=None) -> float:
        """max over the leaders known to see the target of |γ̂_t − γ_i| as the pace law sees
        it at t [s] (with the fading offset of the last switch when ``xd`` is given)."""
        error = np.abs(self._view(context, t, warp, xd) - gamma[self._owners(t)])
        seeing = self._seeing(t) if self._fault_plan else np.ones(len(error), bool)
        return float(np.max(error[seeing])) if seeing.any() else 0.0

    def _switch_time(self, t, latency):
        """t + latency rounded up to the check grid (at least the next check)."""
        steps = max(1, math.ceil(latency / self.period - 1e-9))
        return t + steps * self.period

    def _imminent(self, context, t, gamma, warp, done, latency):
        """The vehicle whose next intercept (under the warp in force) is less than
        ``min_lead`` after the switch, or None."""
        t_s = self._switch_time(t, latency)
        gamma_dot = np.array(self._gamma_dot.Eval(context))
        G = warp.fleet_time(self._next_times(done))
        close = np.flatnonzero(G - (gamma + gamma_dot * (t_s - t)) < self.config.min_lead)
        return int(close[0]) if len(close) else None

    def _nearest(self, warp, gamma_a, done, rotation=None) -> int:
        """The vehicle whose next instant ``done`` (under ``warp`` and ``rotation``, by
        default the one in force) comes first after γ_a."""
        G = warp.fleet_time(self._next_times(done, rotation))
        ahead = np.where(G >= gamma_a, G - gamma_a, np.inf)
        return int(np.argmin(ahead))

    def _solve(self, anchor, warp, done, record, rotation, hard_only=False):
        """(plan, intercepts, wall s, CPU s) of the window: with hard intercepts; when that fails (and
        ``monitoring.relax``), hard on a grid of REFINE times the segments (a window that
        must lose time often needs them; the record's ``refined`` keeps the first failure;
        not when the failure is the separation of a pair, which finer segments do not mend),
        then relaxed on that grid and, when that stalls too, on REFINE + 1 times the segments
        (the record's ``relaxed``: the first failure and each intercept's planned miss).
        Raises DrakeMonError when the last of them fails. A window already solved and
        failed (:meth:`_window`) is not solved again. ``hard_only``: the hard window alone
        (after a failure or a fallback the skip comes next, :meth:`_solve_ladder`)."""
        solve_window = self._window
        exclude = tuple(int(i) for i in np.flatnonzero(np.asarray(done) >= GONE))
        try:
            return solve_window(self.scenario, anchor, warp, done, rotation=rotation,
                                exclude=exclude)
        except DrakeMonError as e:
            if not self.config.relax or hard_only:
                raise
            first = {"first_failure": _message(e)}
        try:
            if "separation" in first["first_failure"]:
                # two vehicles the hard window cannot keep apart: finer segments do not part
                # them, the relaxed window's soft intercepts may
                raise DrakeMonError("monitoring", first["first_failure"])
            out = solve_window(self.scenario, anchor, warp, done, refine=REFINE,
                               rotation=rotation, exclude=exclude)
            record["refined"] = first
            return out
        except DrakeMonError:
            record["relaxed"] = first
        try:
            out = solve_window(self.scenario, anchor, warp, done, relaxed=True,
                               refine=REFINE, rotation=rotation, exclude=exclude)
        except DrakeMonError:  # a stalled solve, not an infeasible window: finer still
            out = solve_window(self.scenario, anchor, warp, done, relaxed=True,
                               refine=REFINE + 1, rotation=rotation, exclude=exclude)
            first["refine"] = REFINE + 1
        first["planned_miss"] = {f"{r['scheduled']}[{r['index']}]": r["planned_miss"]
                                 for r in out[1]}
        first["planned_heading_error"] = {f"{r['scheduled']}[{r['index']}]":
                                          r["planned_heading_error"] for r in out[1]}
        return out

    def _window(self, scenario, anchor, warp, done, rotation=None, skip=(), relaxed=False,
                refine=1, budgeted=True, exclude=()):
        """:func:`~drake_mon.replanning.solve_window`, once per window: a window is
        (the plan in force, each vehicle's next instant, the rotation, skip, relaxed,
        refine); one that failed raises its failure again without a solve (a window is
        never solved twice unchanged), and none once the replan's REPLAN_ITERATIONS × n are spent
        unless ``budgeted`` is False (the one skip retry after a failure or a fallback). Each
        solve is listed in the current record's ``solves`` ({plan, nexts, skip, relaxed,
        refine, outcome})."""
        key = (self._in_force_plan, tuple(int(x) for x in done),
               None if rotation is None else rotation.shifts, tuple(skip), bool(relaxed),
               int(refine), tuple(exclude))
        if key in self._failed:
            raise DrakeMonError("monitoring", f"the same window failed before: "
                                f"{self._failed[key]}")
        budget = REPLAN_ITERATIONS * self.n
        if budgeted and self._spent >= budget:
            raise DrakeMonError("monitoring", f"the replan's {budget} SQP iterations are "
                                f"spent ({self._spent})")
        entry = {"plan": key[0], "nexts": list(key[1]), "skip": list(key[3]),
                 "relaxed": key[4], "refine": key[5], "outcome": "solved"}
        self.records[-1].setdefault("solves", []).append(entry)
        try:
            out = solve_window(scenario, anchor, warp, done, skip=skip, relaxed=relaxed,
                               refine=refine, rotation=rotation, exclude=exclude,
                               **({"held": self._held} if self._held else {}))
        except DrakeMonError as e:
            self._spent += max(int(getattr(e, "iterations", 0)), 0)
            self._failed[key] = entry["outcome"] = _message(e)
            raise
        self._spent += max(int(out[0].report.iterations), 0)
        return out

    def _reassign_missed(self, anchor, warp, rotation, done, rows, record):
        """A relaxed window whose worst planned miss is beyond ε, on instant x of vehicle
        i: tried once more with x given to the best free vehicle of
        :meth:`~drake_mon.replanning.Assignment.candidates` (the bounds at i's own
        limits did not rule i out; the relaxed solve, at the window's, did). Returns
        ((plan, rows, wall, cpu), rotation, nexts) when that plan's worst planned miss is
        smaller (a hard plan: 0) — the move logged in the record's ``reassigned``
        (``decided_by`` "solve"), its ``relaxed``/``refined`` the new solve's — else None
        (at most one more solve ladder per replan)."""
        eps = float(self.scenario.planner.epsilon)
        worst = max(rows, key=lambda r: r.get("planned_miss", 0.0))
        missed = float(worst.get("planned_miss", 0.0))
        if missed <= eps:
            return None
        names = list(self.scenario.names)
        a = Assignment(self.scenario, anchor, warp, rotation)
        x, i = int(worst["instant"]), names.index(worst["vehicle"])
        found = a.candidates(rotation, done, x, i)
        if not found:
            return None
        sure, _, j, rot, nexts = found[0]
        trial = {"relaxed": None, "refined": None}
        try:
            out = self._solve(anchor, warp, nexts, trial, rot)
        except DrakeMonError:
            return None
        after = max(r.get("planned_miss", 0.0) for r in out[1])
        if after >= missed - 1e-6:
            return None
        record.update(relaxed=trial["relaxed"], refined=trial["refined"])
        move = a.move(rot, x, i, j, sure,
                      f"{names[i]}'s relaxed plan misses it by {missed:.2f} m; with it to "
                      f"{names[j]} the worst planned miss is {after:.2f} m", "solve")
        move.update(from_planned_miss=missed, planned_miss=after)
        record["reassigned"] = (record["reassigned"] or []) + [move]
        return out, rot, nexts

    def _aims(self, rows) -> np.ndarray:
        """(n,) the instant each vehicle's new plan aims at (GONE: out of the window)."""
        aims = np.full(self.n, float(GONE))
        names = list(self.scenario.names)
        for r in rows:
            aims[names.index(r["vehicle"])] = float(r["instant"])
        return aims

    def _fallback(self, plan_in_force, anchor):
        """The fallback of this window (:func:`drake_mon.planning.fallback.flyable_fallback`:
        the plan in force to its end, then a loiter), or (None, the reason none is
        flyable)."""
        sc = self.scenario
        tol = sc.planner.tolerance * max(1.0, float(np.abs(anchor.position).max()))
        try:
            return flyable_fallback(plan_in_force, anchor.gamma, planning_limits(sc),
                                    sc.limits, float(sc.d_safe), list(sc.names),
                                    samples=sc.planner.dense_samples, tolerance=tol), None
        except DrakeMonError as e:
            return None, _message(e)

    def _fallback_misses(self, fb, warp, rows) -> dict:
        """The fallback's miss [m] of each of the window's instants: its position at the
        instant's γ under the warp in force (the fallback keeps it) against the target's
        nominal position there."""
        from drake_mon.path import TargetModel
        model = TargetModel(self.scenario.target)
        names = list(self.scenario.names)
        out = {}
        for r in rows:
            i = names.index(r["vehicle"])
            g = float(warp.fleet_time(r["time"]))
            (x, y), _, _ = fb.plan.virtual_target(i, np.array([g]))
            tx, ty = np.asarray(model.nominal_position(r["time"]), float).reshape(2)
            out[f"{r['scheduled']}[{r['index']}]"] = float(np.hypot(x[0] - tx, y[0] - ty))
        return out

    def _solve_ladder(self, anchor, warp, done, record, rotation, book):
        """The window's solves (:meth:`_solve`, the post-solve reassignment and, after a
        failure or a fallback, the hard window alone and then the skip of the nearest
        vehicle's next intercept, tried once whatever the budget): (plan,
        rows, rotation, done, seconds) or raises DrakeMonError with the last failure;
        ``seconds`` (wall, CPU) of the solve when there was one, else None (retries: the
        caller counts all of their time)."""
        c = self.config
        again = book[LAST_FAILURE] > book[LAST_SWITCH] or self._streak > 0
        try:
            plan, rows, wall, cpu = self._solve(anchor, warp, done, record, rotation,
                                                hard_only=again and c.skip_after_failure)
            seconds = (wall, cpu)
            if c.reassign and record["relaxed"]:
                better = self._reassign_missed(anchor, warp, rotation, done, rows, record)
                if better is not None:
                    (plan, rows, _, _), rotation, done = better
            if record["refined"] or record["relaxed"]:
                seconds = None
            return plan, rows, rotation, done, seconds
        except DrakeMonError as e:
            # The cascade breaker: a window that fails again after a failed replan (or one
            # that flew the fallback) gives up the nearest vehicle's next intercept (the
            # vehicle that cannot make it in time is the one with the least time left).
            if not c.skip_after_failure or not again:
                raise
            record["relaxed"] = None
            skip = (self._nearest(warp, anchor.gamma, done, rotation),)
            record["skipped"] = {"vehicle": self.scenario.names[skip[0]],
                                 "index": rotation.scheduled(int(done[skip[0]]))[1],
                                 "first_failure": _message(e)}
            plan, rows, _, _ = self._window(
                self.scenario, anchor, warp, done, skip=skip, rotation=rotation,
                budgeted=False, exclude=tuple(int(i) for i in np.flatnonzero(
                    np.asarray(done) >= GONE)))
            return plan, rows, rotation, done, None

    def _replan(self, context, xd, t, trigger, gamma, done, book):
        c = self.config
        gamma_dot = np.array(self._gamma_dot.Eval(context))
        s = self._samples(context, t)
        plan_in_force = self._planned[int(book[PLAN_INDEX])]
        self._in_force_plan = int(book[PLAN_INDEX])

        def window_at(t_s):
            # The warp ties the fleet's mean virtual time to the target's; the new plans
            # start where the most advanced vehicle will be, so that every vehicle is still
            # on the plan in force at the switch (plan_regions' ``before``) and joins the new
            # one where it starts, to second order.
            predicted = gamma + gamma_dot * (t_s - t)
            gamma_a = float(np.mean(predicted))
            T0 = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t_s)))
            rate = float(np.clip(np.mean(s[:, 1]), c.min_rate, c.max_rate))
            return (anchor_on(plan_in_force, float(np.max(predicted))),
                    Warp(gamma_a, T0, rate))

        t_s = self._switch_time(t, c.latency)
        anchor, warp = window_at(t_s)
        if self._wind is not None:  # the mean of the vehicles' estimates (systems.wind)
            w = np.array(self._wind.Eval(context)).reshape(-1, 2).mean(axis=0)
            anchor = dataclasses.replace(anchor, wind=(float(w[0]), float(w[1])))
        record = {"time": float(t), "trigger": trigger, "plan": len(self._planned),
                  "switch_time": None, "latency": None, "solve_seconds": None,
                  "solve_cpu_seconds": None, "window": None, "target_window": None,
                  "rate": warp.rate, "intercepts": [], "outcome": "failed", "message": "",
                  "skipped": None, "relaxed": None, "refined": None, "reassigned": None,
                  "lost": None, "fallback": None,
                  **({} if anchor.wind is None else {"wind": list(anchor.wind)})}
        self.records.append(record)
        self._spent = 0  # SQP iterations of this replan (REPLAN_ITERATIONS × n)
        wall0, cpu0 = _time.perf_counter(), _time.process_time()
        # Before any solve: the fallback (flyable by construction) and who flies what.
        fallback, no_fallback = self._fallback(plan_in_force, anchor)
        # a vehicle whose radio is lost for good cannot be told a new plan: from the first
        # replan after the loss on it flies the plan in force then and its loiter (that
        # replan's fallback), whatever the others do
        for f in self._known(t, ("radio_lost",)):
            i = self.scenario.names.index(f["vehicle"])
            if f["until"] is None and i not in self._held and fallback is not None:
                self._held[i] = fallback.plan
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
            failure = _message(e)
        if failure is None and record["relaxed"] and fallback is not None:
            # a relaxed plan against the fallback: the smaller worst planned miss flies
            ours = max(record["relaxed"]["planned_miss"].values(), default=0.0)
            theirs = self._fallback_misses(fallback, warp_in_force, rows)
            if max(theirs.values(), default=np.inf) < ours - 1e-9:
                failure = (f"the relaxed plan misses by up to {ours:.2f} m, the fallback by "
                           f"{max(theirs.values()):.2f} m")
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

    def _fly_fallback(self, xd, t, t_s, book, record, fb, failure, plan_in_force, warp):
        """Switches to the fallback at t_s: the warp, the rotation and the intercepts aimed
        at stay those of the plan in force (the fallback is that plan continued), but for
        the losses of the record (``lost``), which take effect at the switch as after a
        planned window (the rotation of n − 1; the lost vehicles' aims GONE), so that a
        loss is answered once; the window ends where the first loiter begins; the next
        replan waits ``holdoff`` × 2^(k−1) (k fallbacks in a row, at most 4 × holdoff: it
        backs off)."""
        c = self.config
        self._streak += 1
        planned = np.array(xd.get_vector(self._planned_index).value())
        book[PENDING_ROTATION] = book[ROTATION]
        if record["lost"]:  # a loss is answered whatever plan flies: the rotation of n − 1
            rot, names = self._rotations[int(book[ROTATION])], list(self.scenario.names)
            for gone in record["lost"]:
                rot = rot.without(int(gone["instant"]), names.index(gone["vehicle"]))
                planned[names.index(gone["vehicle"])] = float(GONE)
            book[PENDING_ROTATION] = len(self._rotations)
            self._rotations.append(rot)
        xd.get_mutable_vector(self._pending).SetFromVector(np.concatenate(
            [warp.vector(), [fb.loiter_start], planned]))
        book[PENDING_TIME] = t_s
        book[PENDING_INDEX] = len(self._planned)
        book[LAST_FAILURE] = t + c.holdoff * (min(2 ** (self._streak - 1), 4) - 1)
        self._planned.append(fb.plan)
        self._regions.append(plan_regions(fb.plan, before=plan_in_force))
        record.update(
            switch_time=float(t_s), latency=float(t_s - t), outcome="planned",
            late=bool(record["solve_seconds"] > t_s - t),
            late_cpu=bool(record["solve_cpu_seconds"] > t_s - t), reassigned=None,
            relaxed=None, refined=None, message=failure,
            window=[float(fb.plan.segment_breaks[0]), float(fb.plan.segment_breaks[-1])],
            target_window=[float(warp.target_time(fb.plan.segment_breaks[0])),
                           float(warp.target_time(fb.plan.segment_breaks[-1]))],
            rate=warp.rate, intercepts=[], segments=int(fb.plan.segments),
            fallback={"reason": failure, "loiter_start": float(fb.loiter_start),
                      "radius": float(fb.radius), "turn": int(fb.turn),
                      "min_separation": float(fb.report.min_separation),
                      "in_a_row": int(self._streak)})

    # ----- a stop as a hold (drake_mon.replanning.hold) ----------------------------------------
    def _fly_hold(self, context, xd, t, gamma, done, book):
        """The ``stop`` trigger (a hold begins, or its loiter is renewed): switches at t_s to
        the fallback of the plan in force cut at the break after γ_a
        (:func:`~drake_mon.replanning.hold.cut_at`; uncut when the cut one has no flyable
        placement) under the warp T = T̂ + r(γ − γ_a) (γ_a the fleet's mean γ at t_s, T̂ the
        leaders' estimate there, r the warp in force's, at least ``min_rate``; it slides at
        every check of the hold, :func:`~drake_mon.replanning.hold.slide`); the intercepts aimed at and
        the rotation stay; the window ends where the loiter enters its last loop (the
        renewal). No fallback at all: the window is planned as any replan's (``_replan``)."""
        c = self.config
        gamma_dot = np.array(self._gamma_dot.Eval(context))
        s = self._samples(context, t)
        plan_in_force = self._planned[int(book[PLAN_INDEX])]
        t_s = self._switch_time(t, c.latency)
        predicted = gamma + gamma_dot * (t_s - t)
        anchor = anchor_on(plan_in_force, float(np.max(predicted)))
        T0 = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t_s)))
        rate = Warp.from_vector(xd.get_vector(self._warp_state).value()).rate
        warp = Warp(float(np.mean(predicted)), T0, max(rate, float(c.min_rate)))
        wall0, cpu0 = _time.perf_counter(), _time.process_time()
        fb, why = self._fallback(cut_at(plan_in_force, anchor.gamma), anchor)
        cut = fb is not None
        if fb is None:
            fb, _ = self._fallback(plan_in_force, anchor)
        if fb is None:
            self._replan(context, xd, t, "stop", gamma, done, book)
            self.records[-1]["hold"] = {"since": float(book[HOLD]), "cut": None,
                                        "renewal": None}
            self.records[-1]["message"] += f" (no fallback for the hold: {why})"
            return
        wall, cpu = _time.perf_counter() - wall0, _time.process_time() - cpu0
        planned = np.array(xd.get_vector(self._planned_index).value())
        renewal = loiter_renewal(fb.plan)
        xd.get_mutable_vector(self._pending).SetFromVector(np.concatenate(
            [warp.vector(), [renewal], planned]))
        book[PENDING_TIME] = t_s
        book[PENDING_INDEX] = len(self._planned)
        book[PENDING_ROTATION] = book[ROTATION]
        self._holds.add(len(self._planned))
        self._planned.append(fb.plan)
        self._regions.append(plan_regions(fb.plan, before=plan_in_force))
        b = fb.plan.segment_breaks
        self.records.append({
            "time": float(t), "trigger": "stop", "plan": len(self._planned) - 1,
            "switch_time": float(t_s), "latency": float(t_s - t), "solve_seconds": wall,
            "solve_cpu_seconds": cpu, "late": bool(wall > t_s - t),
            "late_cpu": bool(cpu > t_s - t), "window": [float(b[0]), float(b[-1])],
            "target_window": [float(warp.target_time(b[0])), float(warp.target_time(b[-1]))],
            "rate": warp.rate, "intercepts": [], "outcome": "planned",
            "message": "the target is stopped: the fleet holds", "skipped": None,
            "relaxed": None, "refined": None, "reassigned": None, "lost": None,
            "fallback": {"reason": "hold", "loiter_start": float(fb.loiter_start),
                         "radius": float(fb.radius), "turn": int(fb.turn),
                         "min_separation": float(fb.report.min_separation),
                         "in_a_row": 0},
            "hold": {"since": float(book[HOLD]), "cut": bool(cut), "renewal": renewal},
            "segments": int(fb.plan.segments)})
