"""The Replanner's fallbacks: the plan in force continued into a flyable loiter
(:func:`drake_mon.planning.fallback.flyable_fallback`), flown when a replan fails or its
relaxed plan misses by more, and as a hold while the target is stopped
(:mod:`drake_mon.replanning.hold`)."""

from __future__ import annotations

import time as _time

import numpy as np

from drake_mon.path import TargetModel
from drake_mon.planning.fallback import flyable_fallback
from drake_mon.planning.problem import planning_limits
from drake_mon.replanning.hold import cut_at, loiter_renewal
from drake_mon.replanning.rotation import GONE
from drake_mon.replanning.warp import Warp
from drake_mon.replanning.window import anchor_on
from drake_mon.systems.pace import measured_target_time
from drake_mon.planning.regions import plan_regions
from drake_mon.systems.replan_book import (HOLD, LAST_FAILURE, PENDING_INDEX, PENDING_ROTATION,
                                           PENDING_TIME, PLAN_INDEX, ROTATION)
from drake_mon.systems.replan_solve import message
from drake_mon.util.errors import DrakeMonError


class Fallbacks:
    """The fallback flights of :class:`~drake_mon.systems.replanner.Replanner` (a mixin)."""

    def _fallback(self, plan_in_force, anchor):
        """The fallback of this window (:func:`drake_mon.planning.fallback.flyable_fallback`:
        the plan in force to its end, then a loiter; the vehicles learned lost are out of
        its check), or (None, the reason none is flyable)."""
        sc = self.scenario
        tol = sc.planner.tolerance * max(1.0, float(np.abs(anchor.position).max()))
        gone = sorted({sc.names.index(f["vehicle"]) for f in self.faults if f["kind"] == "lost"})
        try:
            return flyable_fallback(plan_in_force, anchor.gamma, planning_limits(sc),
                                    sc.limits, float(sc.d_safe), list(sc.names),
                                    samples=sc.planner.dense_samples, tolerance=tol,
                                    absent=gone), None
        except DrakeMonError as e:
            return None, message(e)

    def _fallback_misses(self, fb, warp, rows) -> dict:
        """The fallback's miss [m] of each of the window's instants: its position at the
        instant's γ under the warp in force (the fallback keeps it) against the target's
        nominal position there."""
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

    def _fallback_flies(self, record, fallback, warp_in_force, rows):
        """A relaxed plan against the fallback: the reason the fallback flies instead (its
        worst miss of the window's instants smaller than the relaxed plan's worst planned
        miss), or None."""
        ours = max(record["relaxed"]["planned_miss"].values(), default=0.0)
        theirs = self._fallback_misses(fallback, warp_in_force, rows)
        if max(theirs.values(), default=np.inf) < ours - 1e-9:
            return (f"the relaxed plan misses by up to {ours:.2f} m, the fallback by "
                    f"{max(theirs.values()):.2f} m")
        return None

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
