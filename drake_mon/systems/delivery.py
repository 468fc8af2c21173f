"""The network of the mission diagram: a Network's graph sequence delivered by C++ primitives.

The :class:`~drake_mon.systems.network.GraphProcess` draws its links as a pure function of (seed,
update index), so the whole sequence of graphs A_0, A_1, … is known before a run. This block
replays it (:class:`~drake_mon.systems.sequence.Sequence`) and forms the messages of
:class:`~drake_mon.systems.coordination.TimeCoordination`, ``messages`` = [S (n), R (n),
d (n), t_k], without Python during the simulation:

* links → adjacency and degrees by one ``SparseMatrixGain`` (a link (i, j) puts a 1 at A_ij
  and A_ji and counts for d_i and d_j);
* S = A γ, R = A γ̇ by ``LinearTransformDensity`` (the primitive that computes A·w with A
  read from an input port; the density it can also report is not used).

``delivery="sampled"`` (the paper's network, the default): at each update t_k a
``ZeroOrderHold`` samples [A_k γ(t_k), A_k γ̇(t_k), d_k, t_k] and holds it until t_{k+1}; the
vehicles dead-reckon their neighbours in between (see coordination.py). The gain and the
products are evaluated at the updates only.

``delivery="continuous"``: A_k and [d_k, t_k] are held from t_k, and S = A_k γ(t) is formed
at every evaluation from the current virtual times (R = 0): Eq. 13/14 exactly, with L(t)
piecewise constant between updates (an O(n²) product per evaluation, in C++).

Inputs ``gamma``, ``gamma_dot`` (n); output ``messages`` (3n + 1). The graph history of a run
is the graph process's, reconstructed after the run (``mission.graph_history``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, LinearTransformDensity,
                                        Multiplexer, SparseMatrixGain, ZeroOrderHold)

from drake_mon.systems.block import Block
from drake_mon.systems.sequence import Sequence

DELIVERIES = ("sampled", "continuous")


class NetworkDelivery(Block):
    """The messages of ``network`` (a GraphProcess, or a Network) over [0, t_end], sampled or
    continuous."""

    def __init__(self, name: str, network, t_end: float, delivery: str = "sampled"):
        if delivery not in DELIVERIES:
            raise ValueError(f"delivery must be one of {DELIVERIES}, got {delivery!r}")
        n, self.n, self.delivery, self.network = network.n, network.n, delivery, network
        self.period, self.t_end = network.period, float(t_end)
        used, values = self._table(network)
        self.used = used
        iu = network.pairs
        rows_i, rows_j = iu[0][used], iu[1][used]
        L = len(used)
        # [links; t_k] → vec(A) (row-major n²) and [d; t_k].
        e = np.arange(L)
        to_adjacency = scipy.sparse.csc_matrix(
            (np.ones(2 * L), (np.r_[rows_i * n + rows_j, rows_j * n + rows_i], np.r_[e, e])),
            shape=(n * n, L + 1))
        to_count = scipy.sparse.csc_matrix(
            (np.r_[np.ones(2 * L), 1.0], (np.r_[rows_i, rows_j, n], np.r_[e, e, L])),
            shape=(n + 1, L + 1))
        self._maps = (to_adjacency, to_count)
        self._first = (to_adjacency @ values[0], to_count @ values[0])

        builder = DiagramBuilder()
        hold = delivery == "continuous"
        self.graphs = Sequence(name + "/graphs", self.period, values, "links", hold=False)
        self.graphs.add_to(builder)
        adjacency = builder.AddSystem(SparseMatrixGain(to_adjacency))
        adjacency.set_name(name + "/adjacency")
        count = builder.AddSystem(SparseMatrixGain(to_count))
        count.set_name(name + "/degree")
        for gain in (adjacency, count):
            builder.Connect(self.graphs.GetOutputPort("links"), gain.get_input_port())
        adjacency_out, count_out = adjacency.get_output_port(), count.get_output_port()
        self.holds = {}
        if hold:
            for key, port in (("adjacency", adjacency_out), ("count", count_out)):
                zoh = builder.AddSystem(ZeroOrderHold(self.period, port.size()))
                zoh.set_name(f"{name}/{key}_hold")
                builder.Connect(port, zoh.get_input_port())
                self.holds[key] = zoh
            adjacency_out = self.holds["adjacency"].get_output_port()
            count_out = self.holds["count"].get_output_port()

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
            self.holds["messages"] = builder.AddSystem(ZeroOrderHold(self.period, 3 * n + 1))
            self.holds["messages"].set_name(name + "/messages")
            builder.Connect(mux.get_output_port(0), self.holds["messages"].get_input_port())
            builder.ExportOutput(self.holds["messages"].get_output_port(), "messages")
        self.system = builder.Build()
        self.system.set_name(name)

    def _table(self, network):
        """(used pairs, values (K, L + 1)): the links of the pairs ever linked over
        [0, t_end], then t_k."""
        K = len(network.update_times(self.t_end))
        links = network.link_sequence(K)  # (K, n(n−1)/2) bool over all pairs
        used = np.flatnonzero(links.any(axis=0))  # pairs that are ever linked
        times = np.arange(K) * self.period
        return used, np.column_stack([links[:, used].astype(float), times])  # (K, L + 1)

    def set_network(self, network):
        """Replays ``network``'s graph sequence (another seed or dropout probability of the
        same vehicles and rate) from the next run on. Raises ValueError when it links other
        pairs than the built one (the gains that form A and d are the diagram's)."""
        if network.n != self.n or network.period != self.period:
            raise ValueError("the network's vehicles or rate differ from the built one's")
        used, values = self._table(network)
        if not np.array_equal(used, self.used):
            raise ValueError("the network links other pairs than the built one")
        self.graphs.set_values(values)
        self.network = network
        self._first = (self._maps[0] @ values[0], self._maps[1] @ values[0])

    def set_initial(self, context, gamma0, gamma_dot0):
        """State as if update 0 had just happened at t = 0 (it happens again at t = 0)."""
        A0, count0 = self._first
        if self.delivery == "continuous":
            self._set(context, "adjacency", A0)
            self._set(context, "count", count0)
        else:
            A0 = A0.reshape(self.n, self.n)
            self._set(context, "messages", np.concatenate(
                [A0 @ np.asarray(gamma0, float), A0 @ np.asarray(gamma_dot0, float), count0]))

    def _set(self, context, key, value):
        self.system.GetMutableSubsystemContext(self.holds[key], context).SetDiscreteState(value)


def _sink_for_unused(builder, name, n):
    """An input port for γ̇, which continuous delivery does not need (kept so that both
    deliveries have the same ports)."""
    from pydrake.systems.primitives import PassThrough
    sink = builder.AddSystem(PassThrough(n))
    sink.set_name(name + "/gamma_dot_unused")
    return sink.get_input_port()
