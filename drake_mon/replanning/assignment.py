"""Who flies which instant of a replan's window: the fleet, not the vehicle, watches the target.

Before a window is solved, an instant its vehicle cannot reach in time (the Dubins bound of
:mod:`drake_mon.planning.reach` from the join's pose) goes to a free vehicle that can, and the
rotation shifts from then on (:func:`assign`); a lost vehicle is taken out of the rotation
(:func:`fleet_assignment`).
"""

from __future__ import annotations

import numpy as np

from drake_mon.replanning.rotation import GONE
from drake_mon.replanning.schedule import MIN_INTERCEPT_LEAD
from drake_mon.replanning.warp import Warp
from drake_mon.replanning.window import Anchor, instant_window, window_instant


class Assignment:
    """The reachability figures of one window's join (:func:`instant_window`, cached) and
    the shifted rotations that give an instant to another vehicle (:meth:`candidates`)."""

    def __init__(self, scenario, anchor: Anchor, warp: Warp, rotation):
        self.scenario, self.anchor, self.warp = scenario, anchor, warp
        self._base = rotation  # an instant's time, place and heading do not depend on shifts
        self._cache = {}

    def window(self, j: int, x: int, own: bool = False):
        """(t', Window) of vehicle j and instant x (:func:`instant_window`) under the
        window's limits, or with ``own`` the vehicle's own (no pace margin)."""
        if (j, x, own) not in self._cache:
            self._cache[(j, x, own)] = instant_window(
                self.scenario, self.anchor, self.warp, self._base, j, x,
                self.scenario.limits if own else None)
        return self._cache[(j, x, own)]

    def bounds(self, xs) -> dict:
        """The reachability bounds of every vehicle (rows) at the instants ``xs``
        (columns), for :func:`drake_mon.planning.assignment.assign_instants`: time_to_go
        (m,), earliest_own, earliest, flown (k, m) [s], sure (k, m) and tier (k, m)."""
        from drake_mon.planning.assignment import tiers

        n = self.scenario.n
        out = {"time_to_go": np.array([self.window(0, x)[0] for x in xs])}
        own = [[self.window(v, x, own=True)[1] for x in xs] for v in range(n)]
        win = [[self.window(v, x)[1] for x in xs] for v in range(n)]
        out["earliest_own"] = np.array([[w.earliest_bound for w in r] for r in own])
        out["earliest"] = np.array([[w.earliest_bound for w in r] for r in win])
        out["flown"] = np.array([[w.earliest_flown for w in r] for r in win])
        out["sure"] = np.array([[win[v][q].decide(out["time_to_go"][q]) is True
                                 for q in range(len(xs))] for v in range(n)])
        out["tier"] = tiers(out["time_to_go"], out["earliest_own"], out["earliest"],
                            out["sure"])
        return out

    def instants(self, rotation, nexts) -> list:
        """Each vehicle's first instant of the window (:func:`window_instant`)."""
        return [window_instant(rotation, self.warp, self.anchor.gamma, i, int(x))
                for i, x in enumerate(nexts)]

    def late(self, i: int, x: int) -> bool:
        """Whether vehicle i cannot make instant x even at its own limits: it comes sooner
        after the join than the Dubins bound of the earliest possible arrival at the
        vehicle's v_max and tightest turn (and not within MIN_INTERCEPT_LEAD). Late only
        under the window's limits (the pace margin) is left to the relaxed solve, which the
        Replanner may then reassign (the plan in force, re-timed by later replans and flown
        up to the vehicle's own limits, often still makes it)."""
        t, w = self.window(i, x, own=True)
        return MIN_INTERCEPT_LEAD <= t < w.earliest_bound - 1e-9

    def candidates(self, rotation, nexts, x: int, i: int) -> list:
        """The shifted rotations that give vehicle i's instant x to a free vehicle j that
        may make it, each leaving every vehicle's first instant of the window at or above
        its Dubins bound: [(sure, slack, j, rotation, nexts)], best first (see
        :func:`assign`)."""
        current = self.instants(rotation, nexts)
        out = []
        for j in (int(v) for v in np.roll(rotation.order, -int(rotation.slot[i]))[1:]):
            if not rotation.flies(j, x):  # lost
                continue
            t, w = self.window(j, x)
            sure = w.decide(t)
            if current[j] <= x or sure is False:
                continue
            rot = rotation.reassign(x, j)
            nx = rot.renumber(nexts, x)
            checks = [self.window(v, y) for v, y in enumerate(self.instants(rot, nx))
                      if y < GONE]
            if any(tt < ww.earliest_bound - 1e-9 for tt, ww in checks):
                continue
            out.append((sure is True, min(tt - ww.earliest_flown for tt, ww in checks), j,
                        rot, nx))
        # a sure one first, then the most slack, then the order after i (stable sort)
        out.sort(key=lambda c: (not c[0], -round(c[1], 9)))
        return out

    def move(self, rotation, x: int, i: int, j: int, sure: bool, why: str,
             decided_by: str = "bound") -> dict:
        """The log of giving instant x from vehicle i to j (see :func:`assign`):
        ``decided_by`` "bound" (i's own limits, ``from_earliest`` at those) or "solve"
        (the relaxed window's planned miss; ``from_earliest`` under the window's)."""
        names = list(self.scenario.names)
        (t_i, w_i), (_, w_j) = self.window(i, x, own=decided_by == "bound"), self.window(j, x)
        owner, k = rotation.scheduled(x)
        return {"instant": int(x), "index": k, "scheduled": names[owner],
                "time": float(rotation.time(x)), "from": names[i], "to": names[j],
                "decided_by": decided_by,
                "time_to_go": t_i, "from_earliest": float(w_i.earliest_bound),
                "to_earliest": float(w_j.earliest_bound), "to_sure": bool(sure),
                "reason": why + f"; {names[j]}, free, " + (
                    f"can (it needs ≥ {w_j.earliest_bound:.2f} s and a flight exists)" if sure
                    else f"may (it needs ≥ {w_j.earliest_bound:.2f} s; the bounds leave it "
                         "to the solve)")}


def assign(scenario, anchor: Anchor, warp: Warp, rotation, nexts, exclude=()):
    """The fleet, not the vehicle, watches the target: who flies which of the window's
    instants, decided before the window is solved. Returns (rotation, nexts, moves).

    ``nexts``: each vehicle's next instant under ``rotation``. The window holds each
    vehicle's first instant not in the past under ``warp`` (:func:`window_instant`); these
    instants (a lost vehicle's :data:`GONE` is none) are assigned to the vehicles by
    :func:`drake_mon.planning.assignment.assign_instants` on the reachability bounds from
    each vehicle's pose at the join (:meth:`Assignment.bounds`): a vehicle keeps its instant
    unless another can make it in a better tier (a known flight, or within the window's
    limits, where it could make it only beyond them or not at all). ``exclude``: vehicles
    that get none of these instants (their owners' next free vehicle in the order flies
    them). The rotation is shifted at each
    instant, in time order, whose vehicle changes (:meth:`~drake_mon.replanning.rotation.
    Rotation.reassign`: the following instants go round the order from there). Each change
    is a move {instant, index, scheduled, time, from (its vehicle under ``rotation``), to,
    decided_by "assignment", time_to_go, from_earliest, to_earliest, to_sure, reason} (s)
    (:meth:`Assignment.move`); a move with from = to sets an instant back after a shift
    before it (every shift is logged, so that :meth:`~drake_mon.replanning.rotation.Rotation.
    replay` rebuilds the rotation; :func:`summary` counts the others)."""
    from drake_mon.planning.assignment import assign_instants

    a = Assignment(scenario, anchor, warp, rotation)
    names = list(scenario.names)
    nexts = np.array(nexts, float)
    current = a.instants(rotation, nexts)
    xs = sorted(set(x for x in current if x < GONE))  # a lost vehicle has no instant
    bounds = a.bounds(xs)
    owner_now = np.array([current.index(x) if x in current else -1 for x in xs])
    decision = assign_instants(bounds["time_to_go"], bounds["earliest_own"],
                               bounds["earliest"], bounds["flown"], bounds["sure"],
                               owner_now, exclude)
    rot, moves = rotation, []
    tier_words = ("a flight is known", "the window's solve decides",
                  "only beyond the window's limits", "not at all")
    for q, x in enumerate(xs):
        j, i = int(decision.owner[q]), int(rotation.owner(x))
        if j < 0 or j == int(rot.owner(x)):
            continue
        rot = rot.reassign(x, j)
        t_i, w_i = a.window(i, x)
        tier_i, tier_j = int(bounds["tier"][i, q]), int(bounds["tier"][j, q])
        if i == j:  # a shift before it moved the order round: it is set back
            why = f"{names[j]} keeps it"
        else:
            why = (f"{names[i]} can be over it {t_i:.2f} s after the switch: "
                   f"{tier_words[tier_i]} (it needs ≥ {w_i.earliest_bound:.2f} s at the "
                   f"window's limits); {names[j]}: {tier_words[tier_j]}")
        move = a.move(rot, x, i, j, bool(bounds["sure"][j, q]), why, "assignment")
        move["reason"] = why
        moves.append(move)
    if moves:
        shifted_nexts = rot.renumber(nexts, min(m["instant"] for m in moves))
        kept = sorted(x for x in a.instants(rot, shifted_nexts) if x < GONE)
        if kept != xs:  # never for one block of instants
            return rotation, nexts, []
        nexts = shifted_nexts
    return rot, nexts, moves


def fleet_assignment(scenario, anchor: Anchor, warp: Warp, rotation, nexts, lost=()):
    """Who flies which instant of a replan's window: the one place the Replanner decides
    it. Each vehicle of ``lost`` (learned lost since the rotation in force was made) is
    taken out of the rotation from its next instant on (:meth:`~drake_mon.replanning.
    rotation.Rotation.without`: the rotation of n − 1), then, with ``monitoring.reassign``,
    the window's instants that their vehicle cannot make are reassigned (:func:`assign`).
    Returns (rotation, nexts, moves, losses): losses [{vehicle, instant, time}] in the
    order applied (Rotation.replay applies them before the moves)."""
    names = list(scenario.names)
    nexts = np.array(nexts, float)
    losses = []
    for v in lost:
        m = int(nexts[v])
        if m >= GONE:
            continue
        losses.append({"vehicle": names[v], "instant": m, "time": float(rotation.time(m))})
        rotation = rotation.without(m, v)
        nexts = rotation.renumber(nexts, m)
    moves = []
    if scenario.monitoring.reassign:
        gone = tuple(int(i) for i in np.flatnonzero(nexts >= GONE))
        rotation, nexts, moves = assign(scenario, anchor, warp, rotation, nexts, exclude=gone)
    return rotation, nexts, moves, losses
