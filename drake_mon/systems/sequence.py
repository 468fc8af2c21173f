"""A precomputed sequence replayed by Drake primitives: v_k in force from t_k = k·period.

The network's graphs and the leaders' sensor samples are pure functions of (seed, update
index) and of the exogenous target, so they are computed before a run. :class:`Sequence`
turns the table (K, m) into a signal with C++ systems only: a ``TrajectorySource`` of a
zero-order-hold ``PiecewisePolynomial`` whose pieces are centred on the update times (row k
holds on [(k − ½)·period, (k + ½)·period), so the value read at t_k is row k whatever the
rounding of t_k), optionally sampled and held by a ``ZeroOrderHold`` at the update times (the
held value is then exactly what a discrete update at t_k would have set, through t_{k+1}).
Nothing here runs Python during a simulation.

A run with another seed replays another table through the same diagram:
:meth:`Sequence.set_values` hands the source a new trajectory
(``TrajectorySource.UpdateTrajectory``; the width m must stay, the length may change), so a
built mission is re-run rather than rebuilt (:meth:`drake_mon.mission.Mission.reset`). The
trajectory stores a ``Polynomial`` per entry and piece (~180 bytes, ~0.2 µs to build each:
the paper mission's 7 × 2321 entries 3 MB and 4 ms; 201 × 2321 for the benchmark's 100-vehicle
ring 84 MB and 0.1 s). The ``BarycentricMeshSystem`` table it replaces stored 8 bytes per
entry but cannot be given new values after the build.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from drake_mon.systems.block import Block


def held_rows(period: float, values, shift: float = 0.0) -> PiecewisePolynomial:
    """Row k of ``values`` (K, m) held on [(k − ½)·period, (k + ½)·period) + ``shift`` (the
    last row on to +∞ in effect: a trajectory holds its end value beyond its end)."""
    values = np.atleast_2d(np.asarray(values, float))
    breaks = (np.arange(len(values) + 1) - 0.5) * float(period) + float(shift)
    return PiecewisePolynomial.ZeroOrderHold(breaks, np.vstack([values, values[-1:]]).T)


class Sequence(Block):
    """The rows of ``values`` (K, m), row k in force from t_k = k·``period``.

    Output ``port_name`` (m). With ``hold=True`` it is the state of a ZeroOrderHold that
    samples the table at each t_k (set :meth:`set_initial` for the instant before t = 0);
    with ``hold=False`` it is the table itself, exact when read at the update times (by a
    downstream ZeroOrderHold). :meth:`set_values` replaces the table for the next run.
    """

    def __init__(self, name: str, period: float, values, port_name: str, hold: bool = True):
        values = np.atleast_2d(np.asarray(values, float))
        self.period, self.size = float(period), values.shape[1]
        builder = DiagramBuilder()
        lookup = builder.AddSystem(TrajectorySource(held_rows(self.period, values)))
        lookup.set_name(name + "/table")
        self.source = lookup
        self.hold = None
        if hold:
            self.hold = builder.AddSystem(ZeroOrderHold(self.period, self.size))
            self.hold.set_name(name + "/hold")
            builder.Connect(lookup.get_output_port(), self.hold.get_input_port())
            builder.ExportOutput(self.hold.get_output_port(), port_name)
        else:
            builder.ExportOutput(lookup.get_output_port(), port_name)
        self.system = builder.Build()
        self.system.set_name(name)

    def set_values(self, values):
        """Replays ``values`` (K', m: the same width) from the next run on."""
        values = np.atleast_2d(np.asarray(values, float))
        if values.shape[1] != self.size:
            raise ValueError(f"a sequence of width {self.size} cannot replay {values.shape[1]}")
        self.source.UpdateTrajectory(held_rows(self.period, values))

    def set_initial(self, context, value):
        """The held value before the first update at t = 0 (``context``: this block's)."""
        self.system.GetMutableSubsystemContext(self.hold, context).SetDiscreteState(
            np.asarray(value, float))
