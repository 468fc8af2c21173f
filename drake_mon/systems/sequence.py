"""A precomputed sequence replayed by Drake primitives: v_k in force from t_k = k·period.

The network's graphs and the leaders' sensor samples are pure functions of (seed, update
index) and of the exogenous target, so they are computed before a run. :class:`Sequence`
turns the table (K, m) into a signal with C++ systems only: a clock (``TrajectorySource`` of
the line t ↦ t) read by a lookup table over time (``BarycentricMeshSystem`` with its mesh
points at the update times t_k, where it returns the stored column exactly: the
interpolation weights are 1 and 0), optionally sampled and held by a ``ZeroOrderHold`` at the
update times (the held value is then exactly what a discrete update at t_k would have set,
through t_{k+1}). Nothing here runs Python during a simulation.

Why not a zero-order-hold ``PiecewisePolynomial`` through a ``TrajectorySource``: it stores a
``Polynomial`` object per entry and per segment, ~180 bytes and ~0.2 µs to build each
(measured: 300 links × 1501 updates cost 82 MB and 0.34 s; the complete graph of 100
vehicles 1.2 GB and 5 s), while the table stores 8 bytes per entry.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import BarycentricMesh
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import BarycentricMeshSystem, TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from drake_mon.systems.block import Block


def clock(t_end: float) -> TrajectorySource:
    """A source whose output is the time t on [0, t_end] (held at t_end beyond)."""
    t_end = max(float(t_end), 1.0)
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, t_end], [[0.0, t_end]]))


def table(times, values) -> BarycentricMeshSystem:
    """A lookup table over its input (the time): column k of ``values.T`` at ``times[k]``."""
    times = np.asarray(times, float)
    values = np.asarray(values, float)
    if len(times) == 1:  # a mesh needs two points
        times, values = np.r_[times, times[0] + 1.0], np.vstack([values, values])
    return BarycentricMeshSystem(BarycentricMesh([set(times.tolist())]),
                                 np.asfortranarray(values.T))


class Sequence(Block):
    """The rows of ``values`` (K, m), row k in force from t_k = k·``period``.

    Output ``port_name`` (m). With ``hold=True`` it is the state of a ZeroOrderHold that
    samples the table at each t_k (set :meth:`set_initial` for the instant before t = 0);
    with ``hold=False`` it is the table itself, exact when read at the update times (by a
    downstream ZeroOrderHold).
    """

    def __init__(self, name: str, period: float, values, port_name: str, hold: bool = True):
        values = np.atleast_2d(np.asarray(values, float))
        self.period, self.size = float(period), values.shape[1]
        times = np.arange(len(values)) * self.period
        builder = DiagramBuilder()
        time_source = builder.AddSystem(clock(times[-1] + self.period))
        time_source.set_name(name + "/clock")
        lookup = builder.AddSystem(table(times, values))
        lookup.set_name(name + "/table")
        builder.Connect(time_source.get_output_port(), lookup.get_input_port())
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

    def set_initial(self, context, value):
        """The held value before the first update at t = 0 (``context``: this block's)."""
        self.system.GetMutableSubsystemContext(self.hold, context).SetDiscreteState(
            np.asarray(value, float))
