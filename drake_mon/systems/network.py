"""The Network block: which links carry a message (switching topology × packet dropouts).

At ``rate`` Hz (update k at t_k = k/rate) the network takes the topology's graph in force —
a schedule of graphs repeated periodically, or a random graph process (each pair linked with
probability p_edge) — and drops each of its links independently with probability p_drop.
Links are undirected and carry no delay (assumptions 1–2 of the paper): a message sent at t_k
arrives at t_k. Each vehicle sends its virtual time and pace (γ_j, γ̇_j); at every update the
network delivers to each vehicle what it heard, summed over its neighbours:

    messages = [A_k γ(t_k) (n), A_k γ̇(t_k) (n), d (n), t_k]        (S_i, R_i, d_i = |N_i|)

(see ``coordination.py`` for how TimeCoordination uses it). Inputs ``gamma``, ``gamma_dot``
(n each); outputs ``messages`` (3n + 1) and ``adjacency`` (n·n, row-major, symmetric, 0/1:
row i is N_i(t)). Both outputs are discrete state exposed without a Python callback: Python
runs once per update, never inside the integrator's derivative evaluations. The mission
diagram does not use this LeafSystem: it replays the same graph sequence with C++ primitives
(:class:`~drake_mon.systems.delivery.NetworkDelivery`, which the tests check against it), so
that no Python runs during a mission and no Python-subclassed system (which pydrake never
frees) is built per mission.

The randomness of update k is a pure function of (seed, k): drawn in blocks from
``numpy.random.default_rng([seed, 2, block])``, with k held in the Context's discrete state. So
:meth:`adjacency_at` reproduces any update without simulating, which is how the mission log
records the graph sequence (``graph_times``, ``graph_adjacency``).

A delay τ would deliver the same messages at t_k + τ (with t_k still stamped in them), which
the agents' dead reckoning already accounts for: the ports need not change.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mon.util.tolerance import floor_count

_BLOCK = 256


class GraphProcess:
    """The network's graph process of ``n`` vehicles (a ``NetworkConfig``): which links work
    at each update, a pure function of (seed, update index). Plain Python (no Drake system),
    so that a mission can draw its graph sequence without building a Python LeafSystem."""

    def __init__(self, config, names, seed: int, cuts=()):
        self.n = len(names)
        self.period = 1.0 / config.rate
        self._cuts = tuple((int(i), float(a), float(b)) for i, a, b in cuts)
        self._config = config
        self._seed = int(seed)
        self._iu = np.triu_indices(self.n, 1)
        index = {name: i for i, name in enumerate(names)}
        self._epochs = []  # (start time within the period, upper-triangle mask)
        start = 0.0
        for epoch in config.schedule:
            m = np.zeros((self.n, self.n), bool)
            for a, b in epoch.edges:
                m[index[a], index[b]] = m[index[b], index[a]] = True
            self._epochs.append((start, m[self._iu]))
            start += epoch.duration
        self._schedule_period = start
        self._draws = {}

    @classmethod
    def of(cls, scenario, seed: int) -> "GraphProcess":
        """The graph process of a scenario's run: its network with the links its faults cut
        (:func:`drake_mon.scenario.faults.cuts`)."""
        from drake_mon.scenario.faults import cuts
        return cls(scenario.network, scenario.names, seed, cuts(scenario))

    # ----- the graph process, as a pure function of the update index -----
    def _block_links(self, block: int) -> np.ndarray:
        """(_BLOCK, n_pairs) bool: the working links of updates block·_BLOCK … in one draw."""
        links = self._draws.get(block)
        if links is None:
            rng = np.random.default_rng([self._seed, 2, block])
            u = rng.random((2, _BLOCK, len(self._iu[0])))
            if self._config.topology == "random":
                up = u[0] < self._config.edge_probability
            else:
                k = np.arange(block * _BLOCK, (block + 1) * _BLOCK)
                up = self._topology_of_times(k * self.period)
            links = self._draws[block] = (up & (u[1] >= self._config.dropout_probability)
                                          & self._uncut(block))
            if len(self._draws) > 8:
                self._draws.pop(min(self._draws))
        return links

    def _uncut(self, block: int) -> np.ndarray:
        """(_BLOCK, n_pairs) bool: False where a fault (``cuts``: vehicle, from, until [s],
        drake_mon.scenario.faults) cuts the pair's link — at the updates t_k with
        from ≤ t_k < until, the first update at or after the fault on."""
        keep = np.ones((_BLOCK, len(self._iu[0])), bool)
        t = np.arange(block * _BLOCK, (block + 1) * _BLOCK) * self.period
        for i, start, until in self._cuts:
            during = (t >= start - 1e-9) & (t < until - 1e-9)
            touches = (self._iu[0] == i) | (self._iu[1] == i)
            keep[np.ix_(during, touches)] = False
        return keep

    def _topology_of_times(self, t) -> np.ndarray:
        """Upper-triangle masks (len(t), n_pairs) of the schedule's graph in force at times t."""
        t = np.atleast_1d(np.asarray(t, float))
        if not self._epochs:
            return np.ones((len(t), len(self._iu[0])), bool)
        starts = np.array([start for start, _ in self._epochs])
        masks = np.array([m for _, m in self._epochs])
        tau = np.mod(t, self._schedule_period)
        index = np.searchsorted(starts, tau + 1e-9, side="right") - 1
        return masks[np.clip(index, 0, len(starts) - 1)]

    def links_at(self, k: int) -> np.ndarray:
        """Upper-triangle bool mask of the links that carry a message at update k."""
        block, row = divmod(int(k), _BLOCK)
        return self._block_links(block)[row]

    @property
    def pairs(self):
        """(i, j) index arrays of the vehicle pairs i < j, the columns of :meth:`link_sequence`."""
        return self._iu

    def link_sequence(self, k_end: int) -> np.ndarray:
        """(k_end, n(n−1)/2) bool: the working links of updates 0 … k_end − 1."""
        blocks = [self._block_links(b) for b in range((k_end + _BLOCK - 1) // _BLOCK)]
        if not blocks:
            return np.zeros((0, len(self._iu[0])), bool)
        return np.concatenate(blocks)[:k_end]

    def adjacency_sequence(self, k_end: int) -> np.ndarray:
        """Adjacencies (k_end, n, n) of updates 0 … k_end − 1, vectorized."""
        links = self.link_sequence(k_end)
        A = np.zeros((k_end, self.n, self.n))
        A[:, self._iu[0], self._iu[1]] = links
        return A + np.transpose(A, (0, 2, 1))

    def adjacency_at(self, k: int) -> np.ndarray:
        """The symmetric 0/1 adjacency (n × n) in force from update k."""
        A = np.zeros((self.n, self.n))
        A[self._iu] = self.links_at(k)
        return A + A.T

    def update_times(self, t_end: float) -> np.ndarray:
        """Times of the updates in [0, t_end]."""
        return np.arange(floor_count(t_end, self.period) + 1) * self.period

    @staticmethod
    def messages(adjacency, gamma, gamma_dot, t_k) -> np.ndarray:
        """The message vector of an update: [A γ, A γ̇, d, t_k] (3n + 1)."""
        return np.concatenate([adjacency @ gamma, adjacency @ gamma_dot,
                               adjacency.sum(axis=1), [t_k]])


class Network(LeafSystem):
    """The communication network of ``n`` vehicles (a ``NetworkConfig``) as a Drake system:
    at each update it applies its :class:`GraphProcess` (``self.graphs``) to the virtual
    times it receives. The graph-process methods are available on it directly."""

    def __init__(self, config, names, seed: int):
        LeafSystem.__init__(self)
        self.graphs = GraphProcess(config, names, seed)
        self.n, self.period = self.graphs.n, self.graphs.period
        self._gamma = self.DeclareVectorInputPort("gamma", self.n)
        self._gamma_dot = self.DeclareVectorInputPort("gamma_dot", self.n)
        self._adjacency = self.DeclareDiscreteState(self.n * self.n)
        self._messages = self.DeclareDiscreteState(3 * self.n + 1)
        self._k = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("messages", self._messages)
        self.DeclareStateOutputPort("adjacency", self._adjacency)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def __getattr__(self, name):
        if name == "graphs":
            raise AttributeError(name)
        return getattr(self.graphs, name)

    messages = staticmethod(GraphProcess.messages)

    def set_initial(self, context, gamma0, gamma_dot0):
        """State as if update 0 had just happened at t = 0 (it happens again at t = 0)."""
        A = self.adjacency_at(0)
        context.SetDiscreteState(self._adjacency, A.ravel())
        context.SetDiscreteState(self._messages, self.messages(A, np.asarray(gamma0, float),
                                                               np.asarray(gamma_dot0, float),
                                                               0.0))
        context.SetDiscreteState(self._k, [0.0])

    def _update(self, context, discrete_state):
        k = int(context.get_discrete_state(self._k).GetAtIndex(0))
        A = self.adjacency_at(k)
        discrete_state.set_value(self._adjacency, A.ravel())
        discrete_state.set_value(self._messages, self.messages(
            A, self._gamma.Eval(context), self._gamma_dot.Eval(context), context.get_time()))
        discrete_state.set_value(self._k, [k + 1])
