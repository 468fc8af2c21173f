"""The :class:`NetworkDelivery` block (:mod:`drake_mon.systems.delivery`): the messages of a
network's graph sequence over [0, t_end], its diagram built by the delivery kind's module, its
initial state, and a new sequence replayed by the built diagram. Times in s.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse

from drake_mon.systems.block import Block
from drake_mon.systems.delivery.common import DELIVERIES, set_delay_line
from drake_mon.systems.delivery.delayed import build_delayed
from drake_mon.systems.delivery.random_delay import build_random
from drake_mon.systems.delivery.undelayed import build_undelayed


class NetworkDelivery(Block):
    """The messages of ``network`` (a GraphProcess, or a Network) over [0, t_end], sampled or
    continuous."""

    def __init__(self, name: str, network, t_end: float, delivery: str = "sampled",
                 delay=0.0, *, seed: int | None = None, delays=None):
        """``delay``: τ [s], or a ``DelayConfig`` (``network.delay``: constant or random);
        ``seed``: the random delay's (default: the graph process's); ``delays``: the
        messages' delays [s] [m, i, j] on the receive grid instead of the draws (tests;
        sampled (K, n, n), a message per update; continuous (G, n, n), one per tick)."""
        if delivery not in DELIVERIES:
            raise ValueError(f"delivery must be one of {DELIVERIES}, got {delivery!r}")
        config = None if isinstance(delay, (int, float)) else delay
        self.random = delays is not None or (config is not None and config.random)
        delay = float(delay if config is None else config.bound)
        if delays is not None:
            delay = float(np.max(delays, initial=0.0))
        if not delay >= 0.0:
            raise ValueError(f"delay must be ≥ 0, got {delay!r}")
        n, self.n, self.delivery, self.network = network.n, network.n, delivery, network
        self.delay = delay
        self.period, self.t_end = network.period, float(t_end)
        used, values = self._table(network)
        self.used = used
        self.times = values[:, -1].copy()  # t_k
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
        self._first_links = values[0]
        if self.random:
            law = (config.law, config.mean) if config is not None else ("uniform", None)
            build_random(self, name, values, network._seed if seed is None else seed, law,
                         delays)
        elif self.delay > 0.0:
            build_delayed(self, name, values, to_adjacency, to_count)
        else:
            build_undelayed(self, name, values, to_adjacency, to_count)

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
        if self.delay > 0.0 or self.random:  # the delay tables are built for one sequence
            raise ValueError("a delayed delivery replays the sequence it was built with")
        used, values = self._table(network)
        if not np.array_equal(used, self.used):
            raise ValueError("the network links other pairs than the built one")
        self.graphs.set_values(values)
        self.network = network
        self._first = (self._maps[0] @ values[0], self._maps[1] @ values[0])
        self._first_links = values[0]

    def set_initial(self, context, gamma0, gamma_dot0):
        """State as if update 0 had just happened at t = 0 (it happens again at t = 0)."""
        if self.random and not self.holds:
            return
        if self.random:  # every slot the message of t = 0: c = γ(0), v = γ̇(0)
            slot = np.concatenate([np.asarray(gamma0, float), np.asarray(gamma_dot0, float)])
            self._set(context, "register", np.tile(slot, self.slots + 1))
            self._set(context, "selection", self._selection0)
            return
        A0, count0 = self._first
        if self.delay > 0.0:
            A0 = A0.reshape(self.n, self.n)
            first = np.concatenate([A0 @ np.asarray(gamma0, float),
                                    A0 @ np.asarray(gamma_dot0, float), count0])
            if self.delivery == "continuous":
                first[-1] = self.delay  # γ_j(0) + (t − τ) before the first arrival
                self._set(context, "links", self._first_links)
            set_delay_line(self.system, self.line, context, first)
            return
        if self.delivery == "continuous":
            self._set(context, "adjacency", A0)
            self._set(context, "count", count0)
        else:
            A0 = A0.reshape(self.n, self.n)
            self._set(context, "messages", np.concatenate(
                [A0 @ np.asarray(gamma0, float), A0 @ np.asarray(gamma_dot0, float), count0]))

    def _set(self, context, key, value):
        self.system.GetMutableSubsystemContext(self.holds[key], context).SetDiscreteState(value)
