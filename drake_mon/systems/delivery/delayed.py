"""Delivery with a constant delay τ (:mod:`drake_mon.systems.delivery`): messages formed at
every sample of the delay line's period and delayed by τ; sampled, stamped t_k; continuous,
stamped s + τ so that dead reckoning predicts γ_j(t − τ). Times in s.
"""

from __future__ import annotations

from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (LinearTransformDensity, Multiplexer, SparseMatrixGain,
                                        TrajectorySource, ZeroOrderHold)

from drake_mon.systems.delivery.common import _clock, delay_line
from drake_mon.systems.sequence import Sequence, held_rows
from drake_mon.util.receive_grid import receive_grid


def build_delayed(block, name, values, to_adjacency, to_count) -> None:
    """The delayed delivery (package docstring): messages formed at every sample of the
    delay line's period, [A γ, A γ̇, d, stamp], delayed by τ; sets ``block``'s graphs (or
    links hold), sample period, delay line and system."""
    n, h = block.n, block.period
    builder = DiagramBuilder()
    continuous = block.delivery == "continuous"
    block.holds = {}
    if continuous:  # links held from t_k − δ/2 so that the sample at t_k sees A_k
        q = receive_grid(h)
        block.sample_period = h / q
        # row k held on [t_k − h/2, t_k + h/2) − δ/2: the hold's sample at t_k − δ/2
        # falls mid-piece, whatever the rounding of either time
        lookup = builder.AddSystem(TrajectorySource(
            held_rows(h, values, shift=-0.5 * block.sample_period)))
        lookup.set_name(name + "/graphs")
        hold = builder.AddSystem(ZeroOrderHold(h, values.shape[1],
                                               h - 0.5 * block.sample_period))
        hold.set_name(name + "/links_hold")
        builder.Connect(lookup.get_output_port(), hold.get_input_port())
        block.holds["links"] = hold
        links = hold.get_output_port()
    else:
        block.sample_period = h
        block.graphs = Sequence(name + "/graphs", h, values, "links", hold=False)
        block.graphs.add_to(builder)
        links = block.graphs.GetOutputPort("links")
    adjacency = builder.AddSystem(SparseMatrixGain(to_adjacency))
    adjacency.set_name(name + "/adjacency")
    count = builder.AddSystem(SparseMatrixGain(to_count[:n] if continuous else to_count))
    count.set_name(name + "/degree")
    for gain in (adjacency, count):
        builder.Connect(links, gain.get_input_port())
    sizes = [n, n, n, 1] if continuous else [n, n, n + 1]
    mux = builder.AddSystem(Multiplexer(sizes))
    mux.set_name(name + "/sample")
    for k, label in enumerate(("sum_gamma", "sum_gamma_dot")):
        ltd = builder.AddSystem(LinearTransformDensity(RandomDistribution.kGaussian, n, n))
        ltd.set_name(f"{name}/{label}")
        builder.Connect(adjacency.get_output_port(), ltd.get_input_port(1))
        builder.ExportInput(ltd.get_input_port(0), label[4:])
        builder.Connect(ltd.get_output_port(0), mux.get_input_port(k))
    builder.Connect(count.get_output_port(), mux.get_input_port(2))
    if continuous:  # the stamp s + τ: dead reckoning then predicts γ_j(t − τ)
        stamp = builder.AddSystem(_clock(block.times[-1] + h, block.delay))
        stamp.set_name(name + "/stamp")
        builder.Connect(stamp.get_output_port(), mux.get_input_port(3))
    block.line = delay_line(builder, mux.get_output_port(0), block.sample_period,
                           block.delay, name + "/messages")
    builder.ExportOutput(block.line[-1].get_output_port(), "messages")
    block.system = builder.Build()
    block.system.set_name(name)
