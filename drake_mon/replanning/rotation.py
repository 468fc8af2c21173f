"""The rotation: which vehicle flies over the target at each scheduled instant.

The monitoring schedule (:func:`drake_mon.replanning.schedule`) is a set of instants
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

A **loss** (a vehicle lost, :mod:`drake_mon.scenario.faults`) takes vehicle v out
of the rotation from instant m on (:meth:`Rotation.without`): the instants from m on go round
the vehicles left, in the same order (the rotation of n − 1), instant x then flown by
``active[(x + s(x)) mod k]``, ``active`` the k vehicles left in the order of their first
intercepts (with none lost, ``order[(q + s) mod n]`` as above). The owner of instant m stays
(the next vehicle in the order when it was v's), so every vehicle left flies n/(n − 1)
instants per period from then on. A lost vehicle's next instant is :data:`GONE`.

The Replanner keeps, per vehicle, the number m of its next instant (not yet passed);
:meth:`Rotation.next_owned` gives the one after. The verdict (:func:`drake_mon.metrics.
monitoring.intercepts`) replays the reassignments logged in the replans that switched
(:meth:`Rotation.replay`), so it judges each instant on the vehicle that was assigned it.
"""

from __future__ import annotations

import numpy as np

from drake_mon.util.tolerance import REL_TOL

GONE = 2 ** 40
"""The "next instant" of a vehicle out of the rotation (lost): after every instant of any
mission (T(GONE) is beyond ``MAX_TIME``), so it is never passed nor planned."""


class Rotation:
    """Which vehicle flies each scheduled instant (see the module docstring). Immutable:
    :meth:`reassign` returns a new rotation."""

    def __init__(self, first_times, period: float, shifts=((0, 0),), removed=()):
        first = np.asarray(first_times, float)
        self.n = len(first)
        self.order = np.argsort(first, kind="stable")  # slot q -> vehicle
        self.slot = np.empty(self.n, int)
        self.slot[self.order] = np.arange(self.n)
        self._first = first[self.order]  # T of the slots' first instants [s]
        self.period = float(period)
        self.shifts = tuple((int(a), int(s)) for a, s in shifts)
        self.removed = tuple((int(a), int(v)) for a, v in removed)
        """(m_from, vehicle): the vehicle is out of the rotation from instant m_from on."""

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

    def active(self, m: int) -> list:
        """The vehicles in the rotation at instant m, in the order of their first intercepts."""
        if not self.removed:
            return self.order
        out = [int(v) for v in self.order
               if not any(start <= m and v == gone for start, gone in self.removed)]
        return out

    def flies(self, vehicle: int, m: int) -> bool:
        """Whether ``vehicle`` is in the rotation at instant m (not lost by then)."""
        return not any(start <= m and vehicle == gone for start, gone in self.removed)

    def owner(self, m: int) -> int:
        """The vehicle that flies instant m."""
        if not self.removed:
            return int(self.order[(m % self.n + self.shift(m)) % self.n])
        act = self.active(m)
        return int(act[(m + self.shift(m)) % len(act)])

    def next_owned(self, vehicle: int, m: int) -> int:
        """The first instant ≥ m that ``vehicle`` flies (:data:`GONE` when it is out of the
        rotation by then)."""
        m = int(m)
        if m >= GONE:
            return GONE
        last = max([self.shifts[-1][0]] + [a for a, _ in self.removed])
        stop = max(m, last) + self.n  # the last shift holds forever
        for x in range(m, stop + 1):
            if self.owner(x) == vehicle:
                return x
        if not self.flies(vehicle, stop):
            return GONE
        raise AssertionError("a shift leaves a vehicle without instants")  # never: see above

    def _with(self, shifts, removed=None) -> "Rotation":
        out = Rotation.__new__(Rotation)
        out.__dict__.update(self.__dict__)
        out.shifts = tuple(shifts)
        if removed is not None:
            out.removed = tuple(removed)
        return out

    def _shift_for(self, m: int, vehicle: int, active) -> int:
        """The shift that has ``vehicle`` fly instant m among ``active``."""
        active = [int(v) for v in active]
        return int((active.index(int(vehicle)) - m) % len(active))

    def reassign(self, m: int, vehicle: int) -> "Rotation":
        """The rotation with instant m flown by ``vehicle`` and each following instant by
        the next vehicle in the order (the shifts from m on replaced)."""
        if self.removed:
            s = self._shift_for(m, vehicle, self.active(m))
        else:
            s = int((self.slot[vehicle] - m % self.n) % self.n)
        kept = [x for x in self.shifts if x[0] < m]
        return self._with(kept + [(int(m), s)])

    def without(self, m: int, vehicle: int) -> "Rotation":
        """The rotation with ``vehicle`` out from instant m on (lost): instant m keeps its
        owner (the next vehicle in the order when it was ``vehicle``'s) and the instants
        from m on go round the vehicles left (module docstring)."""
        m, vehicle = int(m), int(vehicle)
        act = [int(v) for v in self.active(m)]
        if vehicle not in act:
            return self
        owner = self.owner(m)
        if owner == vehicle:
            owner = act[(act.index(vehicle) + 1) % len(act)]
        left = [v for v in act if v != vehicle]
        if not left:
            raise ValueError("a loss would leave the rotation without a vehicle")
        out = self._with(self.shifts, self.removed + ((m, vehicle),))
        kept = [x for x in self.shifts if x[0] < m]
        return out._with(kept + [(m, out._shift_for(m, owner, left))])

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
        """The rotation a run ended with: the scenario's, with the losses and reassignments
        of every replan that switched applied in order (``records``: the Replanner's records)."""
        rot = Rotation.of(scenario)
        names = list(scenario.names)
        for r in records or ():
            if r.get("outcome") != "switched":
                continue
            for gone in r.get("lost") or ():  # the losses first, then the moves
                rot = rot.without(int(gone["instant"]), names.index(gone["vehicle"]))
            for move in r.get("reassigned") or ():
                rot = rot.reassign(int(move["instant"]), names.index(move["to"]))
        return rot
