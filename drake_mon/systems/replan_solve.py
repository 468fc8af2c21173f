"""The Replanner's solve ladder: a window hard, then on finer segments, then relaxed, each
window solved at most once and within the replan's SQP budget; a relaxed miss tried on
another vehicle; after a failure the skip of the nearest vehicle's next intercept."""

from __future__ import annotations

import numpy as np

from drake_mon.replanning.assignment import Assignment
from drake_mon.replanning.rotation import GONE
from drake_mon.replanning.solve import solve_window
from drake_mon.systems.replan_book import LAST_FAILURE, LAST_SWITCH
from drake_mon.util.errors import DrakeMonError

REFINE = 2
"""A window that fails with hard intercepts is retried with this many times the segments,
hard and then relaxed (a window that must lose time can stall on the first grid and
converge on a finer one)."""

REPLAN_ITERATIONS = 35
"""The SQP iterations one replan may spend over its retries, per vehicle (summed over the
clusters and the windows solved; counted, so the same seed gives the same log): once spent,
no further window is solved and a replan without a plan flies the fallback. A replan is
worth only what arrives within its latency; a window's work grows with its clusters, one per
vehicle at least."""


def message(e) -> str:
    """The text a replan record gives a failure: "where: message" of a DrakeMonError."""
    return f"{e.where}: {e.message}" if hasattr(e, "where") else str(e)


class SolveLadder:
    """The solves of one replan (a mixin of :class:`~drake_mon.systems.replanner.Replanner`:
    it reads the Replanner's scenario, config, records and solve bookkeeping)."""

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
            first = {"first_failure": message(e)}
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
            self._failed[key] = entry["outcome"] = message(e)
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
                                 "first_failure": message(e)}
            plan, rows, _, _ = self._window(
                self.scenario, anchor, warp, done, skip=skip, rotation=rotation,
                budgeted=False, exclude=tuple(int(i) for i in np.flatnonzero(
                    np.asarray(done) >= GONE)))
            return plan, rows, rotation, done, None
