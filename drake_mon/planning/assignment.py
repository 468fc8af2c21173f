"""Who flies which instant, decided before any solve: a linear assignment on reachability
bounds.

For the free vehicles v and the next instants x, the reachability bounds of
:mod:`drake_mon.planning.reach` say how soon after the join each vehicle can be over each
instant's pose: ``earliest_own`` (the Dubins bound at the vehicle's own limits: no flight
arrives sooner), ``earliest`` (the same at the window's limits, with the pace margin) and
``flown`` (the Dubins path at the window's widest radius flown at v_max: it arrives then),
and ``sure`` (a flight arriving exactly at t'_x is known: :meth:`~drake_mon.planning.reach.
Window.decide` is True). Each pair (v, x) falls in a tier:

====  ===========================================================  ========================
tier  the instant t'_x after the join                              cost
====  ===========================================================  ========================
0     a flight is known (``sure``)                                 0
1     t'_x ≥ ``earliest``: the window's solve decides              :data:`TIER_COST` [1]
2     ``earliest_own`` ≤ t'_x < ``earliest``: only beyond the       :data:`TIER_COST` [2]
      window's limits (the pace margin)
3     t'_x < ``earliest_own``: no flight at all                     :data:`TIER_COST` [3]
====  ===========================================================  ========================

and the cost of giving x to v is the tier's, minus :data:`SLACK_WEIGHT` × the slack
t'_x − ``flown`` (clipped to ± :data:`SLACK_SCALE`, as a share of it), minus :data:`KEEP`
when v flies x already (the schedule stays unless a tier is gained). The assignment of
least total cost is one linear assignment (``scipy.optimize.linear_sum_assignment``, the
Hungarian method): each vehicle at most one instant, each instant at most one vehicle. With
fewer vehicles than instants (a vehicle lost, or ``exclude``) some instants stay unassigned,
the latest first (:data:`UNFLOWN_STEP`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import linear_sum_assignment

TIER_COST = (0.0, 1.0, 10.0, 1000.0)
"""The cost of each tier (above): a tier lost costs more than every slack and keep term."""

KEEP = 1.5
"""The bonus of the vehicle that flies the instant already: a move must gain a tier of 2."""

UNFLOWN_STEP = 10.0
"""With fewer vehicles than instants, leaving the q-th instant (in time order, of m) unflown
costs TIER_COST[3] + this × (m − q): the earliest are the last left (a later window may
still give the later ones to a vehicle)."""

SLACK_WEIGHT = 0.1
"""Weight of the slack term (ties within a tier go to the vehicle with the most time)."""

SLACK_SCALE = 10.0
"""[s] the slack that earns the whole slack term."""


@dataclasses.dataclass(frozen=True)
class Decision:
    """The assignment: ``owner[x]`` the row (vehicle) given instant x, or −1; ``tier[x]``
    its tier (−1 when unassigned); ``cost`` the total cost."""

    owner: np.ndarray
    tier: np.ndarray
    cost: float


def tiers(time_to_go, earliest_own, earliest, sure) -> np.ndarray:
    """(k, m) tier of each vehicle and instant (module docstring)."""
    t = np.asarray(time_to_go, float)[None, :]
    out = np.where(np.asarray(sure, bool), 0,
                   np.where(t >= np.asarray(earliest, float) - 1e-9, 1,
                            np.where(t >= np.asarray(earliest_own, float) - 1e-9, 2, 3)))
    return out.astype(int)


def assign_instants(time_to_go, earliest_own, earliest, flown, sure, current=None,
                    exclude=()) -> Decision:
    """The linear assignment of the module docstring.

    Args:
        time_to_go: (m,) t'_x of each instant after the join [s].
        earliest_own, earliest, flown: (k, m) the bounds per vehicle (row) and instant [s].
        sure: (k, m) bool, a flight of exactly t'_x is known.
        current: (m,) the row flying each instant now (−1: none), for the keep bonus.
        exclude: rows that get no instant (a vehicle lost).
    """
    t = np.asarray(time_to_go, float)
    tier = tiers(t, earliest_own, earliest, sure)
    k, m = tier.shape
    slack = np.clip((t[None, :] - np.asarray(flown, float)) / SLACK_SCALE, -1.0, 1.0)
    cost = np.asarray(TIER_COST)[tier] - SLACK_WEIGHT * slack
    if current is not None:
        cur = np.asarray(current, int)
        for x in range(m):
            if 0 <= cur[x] < k:
                cost[cur[x], x] -= KEEP
    rows = np.array([v for v in range(k) if v not in set(int(e) for e in exclude)], int)
    owner = np.full(m, -1)
    out_tier = np.full(m, -1)
    total = 0.0
    if len(rows) and m:
        C = cost[rows]
        if len(rows) < m:  # fewer vehicles: an instant left unflown, the later the better
            order = np.argsort(np.argsort(t))
            unflown = TIER_COST[3] + UNFLOWN_STEP * (m - order)
            C = np.vstack([C, np.tile(unflown, (m - len(rows), 1))])
        r, c = linear_sum_assignment(C)
        real = r < len(rows)
        r, c = r[real], c[real]
        owner[c] = rows[r]
        out_tier[c] = tier[rows[r], c]
        total = float(cost[rows[r], c].sum())
    return Decision(owner, out_tier, total)
