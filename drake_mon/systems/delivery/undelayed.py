"""Delivery without delay (:mod:`drake_mon.systems.delivery`): sampled, a
``ZeroOrderHold`` of [A_k γ(t_k), A_k γ̇(t_k), d_k, t_k] at the updates; continuous, A_k and
[d_k, t_k] held and S = A_k γ(t) formed at every evaluation (R = 0). Times in s.
"""

from __future__ import annotations

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, LinearTransformDensity,
                                        Multiplexer, SparseMatrixGain, ZeroOrderHold)

from drake_mon.systems.delivery.common import _sink_for_unused
from drake_mon.systems.sequence import Sequence


def build_undelayed(block, name, values, to_adjacency, to_count) -> None:
    """The undelayed diagram of ``block`` (a NetworkDelivery) over the graph table ``values``
    (K, L + 1) with the gains [links; t_k] → vec(A) and → [d; t_k]; sets its graphs, holds
    and system."""
    n = block.n
    delivery = block.delivery
    builder = DiagramBuilder()
    hold = delivery == "continuous"
    block.graphs = Sequence(name + "/graphs", block.period, values, "links", hold=False)
    block.graphs.add_to(builder)
    adjacency = builder.AddSystem(SparseMatrixGain(to_adjacency))
    adjacency.set_name(name + "/adjacency")
    count = builder.AddSystem(SparseMatrixGain(to_count))
    count.set_name(name + "/degree")
    for gain in (adjacency, count):
        builder.Connect(block.graphs.GetOutputPort("links"), gain.get_input_port())
    adjacency_out, count_out = adjacency.get_output_port(), count.get_output_port()
    block.holds = {}
    if hold:
        for key, port in (("adjacency", adjacency_out), ("count", count_out)):
            zoh = builder.AddSystem(ZeroOrderHold(block.period, port.size()))
            zoh.set_name(f"{name}/{key}_hold")
            builder.Connect(port, zoh.get_input_port())
            block.holds[key] = zoh
        adjacency_out = block.holds["adjacency"].get_output_port()
        count_out = block.holds["count"].get_output_port()

    def product(label):
        ltd = builder.AddSystem(LinearTransformDensity(RandomDistribution.kGaussian, n, n))
        ltd.set_name(f"{name}/{label}")
        builder.Connect(adjacency_out, ltd.get_input_port(1))  # A (symmetric)
        return ltd

    sum_gamma = product("sum_gamma")
    builder.ExportInput(sum_gamma.get_input_port(0), "gamma")
    mux = builder.AddSystem(Multiplexer([n, n, n + 1]))
    mux.set_name(name + "/messages" if hold else name + "/sample")
    builder.Connect(sum_gamma.get_output_port(0), mux.get_input_port(0))
    if hold:
        zeros = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
        zeros.set_name(name + "/no_dead_reckoning")
        builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
        builder.ExportInput(_sink_for_unused(builder, name, n), "gamma_dot")
        builder.Connect(count_out, mux.get_input_port(2))
        builder.ExportOutput(mux.get_output_port(0), "messages")
    else:
        sum_gamma_dot = product("sum_gamma_dot")
        builder.ExportInput(sum_gamma_dot.get_input_port(0), "gamma_dot")
        builder.Connect(sum_gamma_dot.get_output_port(0), mux.get_input_port(1))
        builder.Connect(count_out, mux.get_input_port(2))
        block.holds["messages"] = builder.AddSystem(ZeroOrderHold(block.period, 3 * n + 1))
        block.holds["messages"].set_name(name + "/messages")
        builder.Connect(mux.get_output_port(0), block.holds["messages"].get_input_port())
        builder.ExportOutput(block.holds["messages"].get_output_port(), "messages")
    block.system = builder.Build()
    block.system.set_name(name)
