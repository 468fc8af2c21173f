"""The rotation: which vehicle flies over the target at each scheduled instant (issue 20).

The monitoring schedule (:func:`drake_mon.mission.replanning.schedule`) is a set of instants
of the target's virtual time: vehicle i's first intercept T_i0 and then every ``period``. Put
the vehicles in the order of their first intercepts (slot q = 0 … n−1, vehicle ``order[q]``);
instant m = c·n + q (cycle c, slot q) is then at

    T(m) = T_{order[q],0} + c · period,

in time order (``period`` ≥ the spread of the first intercepts, a validated rule), and by the
schedule it is vehicle ``order[q]``'s intercept c (its *scheduled* vehicle and index).

Who flies it is the **rotation**: a list of shifts (m_from, s), the shift s in force from
instant m_from on, and instant m is flown by ``order[(q + s(m)) mod n]``. Shift 0 everywhere
is the schedule. A **reassignment** of instant m to vehicle j (:meth:`Rotation.reassign`)
sets the shift from m on so that j flies m and each following instant goes to the next
vehicle in the order: every vehicle keeps one instant per period, only the phase moves.
Instants before m keep their vehicles.

The Replanner keeps, per vehicle, the number m of its next instant (not yet passed);
:meth:`Rotation.next_owned` gives the one after. The verdict (:func:`drake_mon.mission.
replanning.intercepts`) replays the reassignments logged in the replans that switched
(:meth:`Rotation.replay`), so it judges each instant on the vehicle that was assigned it.
"""

from __future__ import annotations

import numpy as np

from drake_mon.util.tolerance import REL_TOL


class Rotation:
    """Which vehicle flies each scheduled instant (see the module docstring). Immutable:
    :meth:`reassign` returns a new rotation."""

    def __init__(self, first_times, period: float, shifts=((0, 0),)):
        first = np.asarray(first_times, float)
        self.n = len(first)
        self.order = np.argsort(first, kind="stable")  # slot q -> vehicle
        self.slot = np.empty(self.n, int)
        self.slot[self.order] = np.arange(self.n)
        self._first = first[self.order]  # T of the slots' first instants [s]
        self.period = float(period)
        self.shifts = tuple((int(a), int(s)) for a, s in shifts)

    @classmethod
    def of(cls, scenario) -> "Rotation":
        """The scenario's schedule (no shift)."""
        return cls(scenario.intercept_times(), scenario.monitoring_period())

    # ----- instants ------------------------------------------------------------------------
    def time(self, m):
        """T(m) [s of the target's virtual time] (ints or an int array)."""
        m = np.asarray(m, int)
        return self._first[m % self.n] + (m // self.n) * self.period

    def instant(self, vehicle: int, k: int) -> int:
        """The instant of the schedule's intercept k of ``vehicle``."""
        return int(k) * self.n + int(self.slot[vehicle])

    def scheduled(self, m: int) -> tuple[int, int]:
        """(vehicle, k): whose intercept k instant m is by the schedule."""
        return int(self.order[m % self.n]), int(m // self.n)

    def count(self, until: float) -> int:
        """How many instants have T(m) ≤ ``until`` (the instants 0 … count − 1)."""
        per = np.floor((until - self._first) / self.period + REL_TOL).astype(int) + 1
        per = np.maximum(per, 1)  # every vehicle has its first intercept
        return int(max((c - 1) * self.n + q for q, c in enumerate(per)) + 1) if self.n else 0

    # ----- owners ---------------------------------------------------------------------------
    def shift(self, m: int) -> int:
        s = 0
        for start, value in self.shifts:
            if start > m:
                break
            s = value
        return s

    def owner(self, m: int) -> int:
        """The vehicle that flies instant m."""
        return int(self.order[(m % self.n + self.shift(m)) % self.n])

    def next_owned(self, vehicle: int, m: int) -> int:
        """The first instant ≥ m that ``vehicle`` flies."""
        m = int(m)
        stop = max(m, self.shifts[-1][0]) + self.n  # the last shift holds forever
        for x in range(m, stop + 1):
            if self.owner(x) == vehicle:
                return x
        raise AssertionError("a shift leaves a vehicle without instants")  # never: see above

    def reassign(self, m: int, vehicle: int) -> "Rotation":
        """The rotation with instant m flown by ``vehicle`` and each following instant by
        the next vehicle in the order (the shifts from m on replaced)."""
        s = int((self.slot[vehicle] - m % self.n) % self.n)
        kept = [x for x in self.shifts if x[0] < m]
        out = Rotation.__new__(Rotation)
        out.__dict__.update(self.__dict__)
        out.shifts = tuple(kept + [(int(m), s)])
        return out

    def owned(self, vehicle: int, until: float) -> list[int]:
        """The instants ``vehicle`` flies with T(m) ≤ ``until``, in order."""
        return [m for m in range(self.count(until)) if self.owner(m) == vehicle]

    def renumber(self, nexts, since: int) -> np.ndarray:
        """Each vehicle's next instant under this rotation, from its next instant ``nexts``
        under the rotation it replaces, whose owners differ from instant ``since`` on:
        the first instant ≥ min(next, since) it flies (instants already passed are then
        passed again at once by the Replanner's count)."""
        return np.array([self.next_owned(i, min(int(x), int(since)))
                         for i, x in enumerate(nexts)], float)

    @staticmethod
    def replay(scenario, records) -> "Rotation":
        """The rotation a run ended with: the scenario's, with the reassignments of every
        replan that switched applied in order (``records``: the Replanner's records)."""
        rot = Rotation.of(scenario)
        names = list(scenario.names)
        for r in records or ():
            if r.get("outcome") != "switched":
                continue
            for move in r.get("reassigned") or ():
                rot = rot.reassign(int(move["instant"]), names.index(move["to"]))
        return rot
