"""Graph tools of Section III: Q (Eq. 8), L̄ = QLQᵀ and the PE-like condition (9).

The connectivity assumption of the paper is

    (1/(nT)) ∫_t^{t+T} L̄(τ) dτ ≥ μ I_{n−1}   for all t ≥ 0,        (9)

and this module computes, for a piecewise-constant graph signal L(t),

    μ(T) = min_t λ_min( (1/(nT)) ∫_t^{t+T} L̄(τ) dτ ).

The integral is affine in t between the instants where t or t + T crosses a switching time,
and λ_min of an affine symmetric matrix function is concave, so the minimum over each such
interval is attained at one of its ends: μ(T) is exact when evaluated at the candidate window
starts {s_j} ∪ {s_j − T} (s_j the switching times) — no grid in t.

Three kinds of graph signals are handled, all as a :class:`GraphSignal` (start times, one
adjacency per piece, and whether it repeats):

* a scenario's schedule (:func:`schedule_signal`) — the graphs the mission's Network actually
  applies, i.e. the schedule sampled at the network's update instants (periodic);
* a random process or a schedule with dropouts (:func:`sampled_signals`) — seeded sample paths
  of the Network, the same pure function of (seed, update) that the simulation uses; and
  :func:`expected_signal`, the expected Laplacian E[L(t)] of that process;
* a recorded run (:func:`run_signal`), from a mission log's graph_times / graph_adjacency.

Vehicle indices are 0-based; times in seconds; μ is dimensionless, in [0, 1] (‖L̄‖ ≤ n).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from scipy.sparse import csgraph

from drake_mon.systems.network import GraphProcess
from drake_mon.util.graph import components


# ----------------------------------------------------------------------------------------
# Q, L, L̄
# ----------------------------------------------------------------------------------------
def helmert_q(n: int) -> np.ndarray:
    """Q ∈ R^{(n−1)×n} of Eq. 8 (the Helmert construction): Q1 = 0, QQᵀ = I, QᵀQ = I − 11ᵀ/n.

    Row i (1-based) is (1, …, 1, −i, 0, …, 0)/√(i(i+1)) with i ones. The paper's Eq. 8 writes
    1/N for 1/n in QᵀQ; N and n are the same number there.
    """
    if n < 2:
        raise ValueError(f"Q needs n ≥ 2, got {n}")
    Q = np.zeros((n - 1, n))
    for i in range(1, n):
        Q[i - 1, :i] = 1.0
        Q[i - 1, i] = -float(i)
        Q[i - 1] /= math.sqrt(i * (i + 1))
    return Q


def laplacian(adjacency) -> np.ndarray:
    """L = D − A of a symmetric 0/1 (or weighted) adjacency; the diagonal of A is ignored
    (``scipy.sparse.csgraph.laplacian``)."""
    return np.asarray(csgraph.laplacian(np.array(adjacency, float)), float) + 0.0


def reduced_laplacian(L, Q=None) -> np.ndarray:
    """L̄ = Q L Qᵀ ∈ R^{(n−1)×(n−1)}; λ_min(L̄) is the Fiedler value λ₂(L)."""
    L = np.asarray(L, float)
    Q = helmert_q(L.shape[0]) if Q is None else Q
    return Q @ L @ Q.T


# ----------------------------------------------------------------------------------------
# Graph signals
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass
class GraphSignal:
    """A piecewise-constant graph signal: ``adjacency[j]`` is in force on [times[j], times[j+1]).

    ``end`` closes the last piece. ``periodic``: the signal repeats with period end − times[0]
    (a schedule); otherwise it is known on [times[0], end] only (a sample path, a run).
    Adjacencies may be weighted (an expected Laplacian has weights in [0, 1]).
    """

    times: np.ndarray
    adjacency: np.ndarray
    end: float
    periodic: bool

    @property
    def n(self) -> int:
        return self.adjacency.shape[1]

    @property
    def durations(self) -> np.ndarray:
        return np.diff(np.append(self.times, self.end))

    @property
    def period(self) -> float:
        return float(self.end - self.times[0])

    def union(self) -> np.ndarray:
        """Adjacency of the union of all graphs of the signal (positive-duration pieces)."""
        keep = self.durations > 1e-12
        return (self.adjacency[keep].sum(axis=0) > 0).astype(float)

    def merged(self) -> "GraphSignal":
        """The same signal with consecutive identical graphs merged."""
        keep = np.ones(len(self.times), bool)
        keep[1:] = np.any(self.adjacency[1:] != self.adjacency[:-1], axis=(1, 2))
        return GraphSignal(self.times[keep], self.adjacency[keep], self.end, self.periodic)


def schedule_signal(network_config, names, seed: int = 0) -> GraphSignal:
    """The graphs the mission's Network applies for a ``topology: schedule`` without dropouts.

    One period of the schedule, sampled at the network's update instants k/rate as the
    Network block does (so an epoch that is not a multiple of the update period is rounded the
    way the simulation rounds it). An empty schedule is the complete graph (one piece).
    With dropouts this is the nominal topology (what :func:`expected_signal` scales).
    """
    net = GraphProcess(dataclasses.replace(network_config, dropout_probability=0.0), names, seed)
    period = sum(e.duration for e in network_config.schedule) or net.period
    k_end = max(1, int(round(period / net.period)))
    if abs(k_end * net.period - period) > 1e-9 * max(1.0, period):
        # The schedule does not repeat on the update grid; take the exact epochs instead.
        return _exact_schedule(network_config, names)
    A = net.adjacency_sequence(k_end)
    times = np.arange(k_end) * net.period
    return GraphSignal(times, A, k_end * net.period, True).merged()


def _exact_schedule(network_config, names) -> GraphSignal:
    index = {name: i for i, name in enumerate(names)}
    n = len(names)
    times, mats, t = [], [], 0.0
    for epoch in network_config.schedule:
        A = np.zeros((n, n))
        for a, b in epoch.edges:
            A[index[a], index[b]] = A[index[b], index[a]] = 1.0
        times.append(t)
        mats.append(A)
        t += epoch.duration
    return GraphSignal(np.array(times), np.array(mats), t, True).merged()


def expected_signal(network_config, names) -> GraphSignal:
    """E[A(t)] of the network's graph process (weights in [0, 1]).

    Random topology: every pair linked with probability p_edge·(1 − p_drop), constant in t.
    Schedule: the schedule's graphs scaled by (1 − p_drop), periodic.
    """
    n = len(names)
    keep = 1.0 - network_config.dropout_probability
    if network_config.topology == "random":
        A = (np.ones((n, n)) - np.eye(n)) * network_config.edge_probability * keep
        period = 1.0 / network_config.rate
        return GraphSignal(np.zeros(1), A[None], period, True)
    s = schedule_signal(network_config, names)
    return GraphSignal(s.times, s.adjacency * keep, s.end, True)


def is_deterministic(network_config) -> bool:
    """True when the network applies a fixed periodic schedule (no randomness)."""
    return network_config.topology == "schedule" and network_config.dropout_probability == 0.0


def sampled_signals(network_config, names, seeds, t_end: float) -> list[GraphSignal]:
    """Sample paths of the Network's graph process on [0, t_end], one per seed."""
    out = []
    for seed in seeds:
        net = GraphProcess(network_config, names, int(seed))
        times = net.update_times(t_end)
        times = times[times < t_end - 1e-12] if len(times) > 1 else times
        A = net.adjacency_sequence(len(times))
        out.append(GraphSignal(times, A, float(t_end), False).merged())
    return out


def run_signal(graph_times, graph_adjacency, t_end: float) -> GraphSignal:
    """A recorded run's graph signal (mission log ``graph_times``, ``graph_adjacency``)."""
    times = np.asarray(graph_times, float)
    A = np.asarray(graph_adjacency, float)
    return GraphSignal(times, A, float(t_end), False).merged()


# ----------------------------------------------------------------------------------------
# μ(T)
# ----------------------------------------------------------------------------------------
def _lbar_batch(adjacency, Q) -> np.ndarray:
    """Q L_j Qᵀ for a stack of adjacencies (m, n, n), vectorized (:func:`laplacian` of each,
    written over the stack: csgraph.laplacian takes one graph at a time, and a sampled signal
    has thousands of pieces)."""
    A = np.array(adjacency, float)
    idx = np.arange(A.shape[1])
    A[:, idx, idx] = 0.0
    L = -A
    L[:, idx, idx] = A.sum(axis=2)
    return np.einsum("ij,mjk,lk->mil", Q, L, Q, optimize=True)


def _cumulative(signal: GraphSignal, Lbar):
    """Breakpoints and ∫_{t0}^{b_j} L̄ at each breakpoint (for window integrals)."""
    b = np.append(signal.times, signal.end)
    d = np.diff(b)
    F = np.zeros((len(b),) + Lbar.shape[1:])
    F[1:] = np.cumsum(d[:, None, None] * Lbar, axis=0)
    return b, F


def _integral(b, F, Lbar, t):
    """∫_{b_0}^{t} L̄ for each t of an array in [b_0, b_end] (piecewise linear in t)."""
    t = np.asarray(t, float)
    j = np.clip(np.searchsorted(b, t, side="right") - 1, 0, len(b) - 2)
    return F[j] + (t - b[j])[:, None, None] * Lbar[j]


def mu(signal: GraphSignal, T: float) -> float:
    """μ(T) of condition (9): min over window starts t of λ_min((1/(nT))∫_t^{t+T} L̄ dτ).

    Periodic signals: t over one period (the signal is unrolled far enough to cover every
    window). Finite signals: t ∈ [t_0, end − T]; returns NaN when T exceeds the record.
    Exact (see the module docstring), not sampled in t.
    """
    return mu_details(signal, T)[0]


def mu_details(signal: GraphSignal, T: float):
    """(μ(T), the window start t* attaining it)."""
    if T <= 0:
        raise ValueError("T must be > 0")
    n = signal.n
    Q = helmert_q(n)
    if signal.periodic:
        reps = int(math.ceil(T / signal.period)) + 1
        times = np.concatenate([signal.times + r * signal.period for r in range(reps + 1)])
        A = np.concatenate([signal.adjacency] * (reps + 1))
        sig = GraphSignal(times, A, signal.times[0] + (reps + 1) * signal.period, False)
        t_lo, t_hi = signal.times[0], signal.times[0] + signal.period
    else:
        sig = signal
        t_lo, t_hi = signal.times[0], signal.end - T
        if t_hi < t_lo - 1e-12:
            return math.nan, math.nan
    Lbar = _lbar_batch(sig.adjacency, Q)
    b, F = _cumulative(sig, Lbar)
    cand = np.concatenate([b, b - T, [t_lo, t_hi]])
    cand = np.unique(cand[(cand >= t_lo - 1e-12) & (cand <= t_hi + 1e-12)])
    cand = np.clip(cand, t_lo, t_hi)
    G = (_integral(b, F, Lbar, cand + T) - _integral(b, F, Lbar, cand)) / (n * T)
    lam = np.linalg.eigvalsh(G)[:, 0]
    j = int(np.argmin(lam))
    best = float(lam[j])
    # Round-off of a singular window (a disconnected union) to exactly 0.
    return (0.0 if abs(best) < 1e-12 else best), float(cand[j])


def mu_curve(signal: GraphSignal, Ts) -> np.ndarray:
    """μ(T) for each T of ``Ts``."""
    return np.array([mu(signal, float(T)) for T in Ts])


def window_grid(period: float, T_lo: float, T_hi: float, count: int = 16) -> np.ndarray:
    """Candidate window lengths T [s] for (9): multiples of the network period ``period`` in
    (T_lo, T_hi], geometrically spaced (at most ``count``)."""
    k_lo = max(1, int(math.floor(T_lo / period)) + 1)
    k_hi = max(k_lo, int(math.ceil(T_hi / period)))
    ks = np.unique(np.round(np.geomspace(k_lo, k_hi, count)).astype(int))
    return ks * period


def smallest_T(signal: GraphSignal, tol: float = 1e-3, T_max: float | None = None):
    """inf{T : μ(T) > 0}: the shortest window every one of which sees a connected union.

    Positivity of μ(T) is monotone in T (a longer window contains a shorter one), so this is a
    bisection on the predicate μ(T) > 1e-9. The infimum itself may have μ = 0 (a window that
    meets an epoch only on a set of measure zero): μ > 0 for every T > the returned value (to
    ``tol`` seconds). Returns (T_min, None) or (None, reason) when no window connects the graph.
    """
    n = signal.n
    union = signal.union()
    comps = components(union)
    if len(comps) > 1:
        return None, ("the union of all graphs is disconnected: components (0-based) "
                      + ", ".join("{" + ", ".join(str(i) for i in c) + "}" for c in comps)
                      + " never exchange information, so μ(T) = 0 for every T")
    T_max = (2.0 * signal.period + 1e-9 if signal.periodic else
             signal.end - signal.times[0]) if T_max is None else T_max
    positive = lambda T: mu(signal, T) > 1e-9  # noqa: E731
    if not positive(T_max):
        return None, (f"no window of length ≤ {T_max:.4g} s has a connected union graph "
                      "(in the record)")
    lo, hi = 0.0, T_max
    # A window shorter than the shortest piece sees one graph: if every graph is connected any
    # T > 0 works.
    if all(len(components(A)) == 1 for A in signal.adjacency):
        return 0.0, None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if positive(mid):
            hi = mid
        else:
            lo = mid
    del n
    return hi, None


def enumerate_graphs(base_adjacency, p_keep):
    """All subgraphs of a graph with their probabilities when each edge is kept independently.

    Args:
        base_adjacency: (n, n) symmetric adjacency; its nonzero entries are the edges.
        p_keep: the probability that an edge works.

    Returns:
        list: (adjacency (n, n) of 0/1, probability) of each of the 2^edges subgraphs.
    """
    A0 = np.asarray(base_adjacency) > 0
    n = A0.shape[0]
    edges = [(i, j) for i in range(n) for j in range(i + 1, n) if A0[i, j]]
    out = []
    for keep in itertools.product([0, 1], repeat=len(edges)):
        A = np.zeros((n, n))
        k = 0
        for (i, j), on in zip(edges, keep):
            if on:
                A[i, j] = A[j, i] = 1.0
                k += 1
        out.append((A, p_keep ** k * (1 - p_keep) ** (len(edges) - k)))
    return out
