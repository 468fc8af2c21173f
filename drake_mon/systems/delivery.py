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

``delay`` = τ > 0 (``network.delay``, beyond the paper's assumption 2): the message sent at t
over the links in force at t reaches the neighbours at t + τ and is used from then on, by a
delay line of C++ primitives (:func:`delay_line`: a ``DiscreteTimeDelay`` of m periods and,
when τ is not a multiple of the period, a ``ZeroOrderHold`` with offset τ − m·period).

* sampled: the message of update t_k, [A_k γ(t_k), A_k γ̇(t_k), d_k, t_k], stamped t_k, is in
  force over [t_k + τ, t_{k+1} + τ); the vehicles dead-reckon it from its stamp as without
  delay (coordination.py), so a constant pace is predicted exactly.
* continuous: the neighbours' delayed virtual times γ_j(t − τ) (Eq. 13 with delayed
  neighbour terms, the system of drake_mon.analysis.delay). Drake has no continuous
  transport delay; the messages [A γ(s), A γ̇(s), d, s + τ] are sampled every
  δ = period/q ≤ :data:`~drake_mon.util.receive_grid.FINE_PERIOD` and delayed by τ, and dead
  reckoning from the stamp s + τ gives γ_j(s) + γ̇_j(s)(t − τ − s): γ_j(t − τ) to within max|γ̈| δ²/2 (5e-6 s at the
  paper's bound (5)). The links of a sample are those in force when it is sent.

Before the first message arrives (t < τ) the vehicles use the message of t = 0, i.e. each
neighbour's history is taken as γ_j(0) + t (the coordinated start at unit pace, t < 0).

A **random delay per message** (``network.delay: {max: τ_max, distribution: uniform}``, or
``exponential`` with a ``mean``, truncated at τ_max):
message m from j to i has its own delay τ_m,ij ∈ [0, τ_max], drawn by :func:`delay_draws`
from ``default_rng([seed, DELAY_STREAM, block])`` (blocks of 256 messages, one draw per
ordered pair whether or not the link works, so the draws depend on neither the topology nor
the dropouts, and no other stream changes) and taken on the *receive grid* t = g·δ,
δ = h/q ≤ :data:`~drake_mon.util.receive_grid.FINE_PERIOD`
(:func:`~drake_mon.util.receive_grid.receive_grid`): τ = δ⌊τ̃/δ⌋ with τ̃ from the distribution,
so every arrival is a tick and exact. The messages: sampled, one per update k (sent at t_k,
stamped t_k); continuous, one per tick s = g·δ (the links of the update then in force),
dead-reckoned to t − τ_s, so that the neighbour term is γ_j(t − τ(t)), τ(t) the delay
of the sample in force (within max|γ̈|·(t − τ_s − s)²/2). Receiver i uses, from each sender j,
the freshest message that has reached it, κ_ij(t) = max{m : t_m + τ_m,ij ≤ t} (0 before any:
the message of t = 0), over the link of that message: one that arrives after a fresher one is
ignored, and a lost one (link down) takes j out of i's sum from its arrival on, as with a
constant delay, which τ_m,ij ≡ τ reproduces (to 1e-8 s, tested).

How, with C++ primitives only: the ages of the messages in use differ per pair, so each
sender's message is kept in intercept form, c_j = γ_j(s) − γ̇_j(s)·s and v_j = γ̇_j(s)
(γ̂_j(t) = c_j + v_j t), in a shift register of the last M + 1 messages (M = ⌈τ_max / message
period⌉; a ``ZeroOrderHold`` fed back through a ``SparseMatrixGain`` shift, c from a
``LinearTransformDensity`` of −t·I and an ``Adder``). Each ordered pair replays one code, the
age of its freshest message (−1: unheard), and for continuous delivery that message's τ, by
a ``TrajectorySource`` with pieces only where they change, held by a ``ZeroOrderHold`` at the
receive ticks 1 ns after them (:data:`ARRIVAL_LAG`: the register has shifted). The code's
one-hot over the M + 1 slots is sat(code − a + 1) − sat(code − a) (``Saturation`` onto [0, 1]
between ``SparseMatrixGain`` s); a ``LinearTransformDensity`` with the matrix formed from it
selects each pair's [c, v], fixed gains sum them per receiver (and, continuous, a second
product subtracts τ·v): the message [S'_i = Σ_j w_ij(c_j − τ_ij v_j), R_i = Σ_j w_ij v_j, d_i,
stamp 0], so the vehicles' d_i γ_i − S'_i − R_i t is Σ_j w_ij (γ_i − γ̂_j), exactly. The cost:
the integrator stops at every receive tick (q per update, 10 on the paper network), as with
continuous delivery and a constant delay.

Inputs ``gamma``, ``gamma_dot`` (n); output ``messages`` (3n + 1). The graph history of a run
is the graph process's, reconstructed after the run (``mission.graph_history``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Adder, ConstantVectorSource, DiscreteTimeDelay,
                                        LinearTransformDensity, Multiplexer, PassThrough,
                                        Saturation, SparseMatrixGain, TrajectorySource,
                                        ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from drake_mon.systems.block import Block
from drake_mon.util.receive_grid import receive_grid
from drake_mon.util.tolerance import ceil_count, floor_count
from drake_mon.systems.sequence import Sequence, held_rows

DELIVERIES = ("sampled", "continuous")
DELAY_STREAM = 3
"""The random stream of the per-message delays: ``default_rng([seed, DELAY_STREAM, block])``
(the network's links draw from stream 2, the leaders' sensors from 10 + ℓ)."""
_DRAW_BLOCK = 256
ARRIVAL_LAG = 1e-9
"""[s] added to the offset of an arrival hold: Drake finds a periodic event's next time as
offset + (⌊(t − offset)/period⌋ + 1)·period from the end t of the last step, so an arrival
that falls within rounding after another event's time (a log sample at t_k + τ) would be
skipped; 1 ns later it never does."""


def delay_draws(seed: int, messages: int, n: int, tau_max: float, period: float,
                distribution: str = "uniform", mean: float | None = None) -> np.ndarray:
    """The delay of each message in receive ticks δ = period/q (:func:`receive_grid`,
    ``period`` the network's): (messages, n, n) int, [m, i, j] for message m (sampled: of
    update m; continuous: of tick m) from j to i, ⌊τ̃/δ⌋ with τ̃ from ``distribution`` on
    [0, ``tau_max``] (module docstring). A pure function of (seed, m): block b of 256
    messages is u = ``default_rng([seed, DELAY_STREAM, b]).random((256, n, n))``, and τ̃ its
    inverse CDF: uniform τ̃ = τ_max·u; exponential of mean μ truncated at τ_max
    τ̃ = −μ ln(1 − u(1 − e^{−τ_max/μ}))."""
    if distribution not in ("uniform", "exponential"):
        raise ValueError(f"unknown delay distribution {distribution!r}")
    if distribution == "exponential" and not (mean is not None and mean > 0):
        raise ValueError(f"an exponential delay needs a mean > 0, got {mean!r}")
    delta = period / receive_grid(period)
    top = floor_count(tau_max, delta)
    blocks = [np.random.default_rng([int(seed), DELAY_STREAM, b]).random((_DRAW_BLOCK, n, n))
              for b in range((messages + _DRAW_BLOCK - 1) // _DRAW_BLOCK)]
    u = np.concatenate(blocks)[:messages] if blocks else np.zeros((0, n, n))
    if distribution == "exponential":
        u = -mean * np.log1p(-u * -np.expm1(-tau_max / mean)) / tau_max if tau_max else u
    return np.minimum(np.floor(u * (tau_max / delta)), top).astype(np.int64)


def freshest(arrivals, ticks: int):
    """For one ordered pair: arrivals[m] = the tick at which message m arrives (its send
    tick + its delay in ticks). Returns κ (ticks,): at each tick g < ``ticks`` the freshest
    message that has arrived, max{m : arrivals[m] ≤ g}, 0 before any."""
    latest = np.full(ticks, -1, np.int64)
    inside = arrivals < ticks
    np.maximum.at(latest, arrivals[inside], np.flatnonzero(inside))
    return np.maximum(np.maximum.accumulate(latest), 0)


def delay_split(tau: float, period: float) -> tuple:
    """τ = m·period + r with 0 ≤ r < period (r = 0 within 1e-9·period): (m, r)."""
    m = floor_count(tau, period)
    r = tau - m * period
    return m, (0.0 if r <= 1e-9 * period else r)


def delay_line(builder, port, period: float, tau: float, name: str) -> list:
    """Systems that sample ``port`` at k·period and hold each sample from k·period + τ on,
    until the next one arrives: a ``ZeroOrderHold`` (m = 0) or a ``DiscreteTimeDelay`` of m
    periods, then, when r > 0, a ``ZeroOrderHold`` with offset r (τ = m·period + r; plus
    :data:`ARRIVAL_LAG`).

    Returns the systems in order (the last one's output port is the delayed signal); every
    one holds discrete state, set with :func:`set_delay_line`.
    """
    m, r = delay_split(tau, period)
    size = port.size()
    first = DiscreteTimeDelay(period, m, size) if m else ZeroOrderHold(period, size)
    chain = [builder.AddSystem(first)]
    chain[0].set_name(f"{name}/delay" if m else f"{name}/sample")
    if r > 0.0:
        chain.append(builder.AddSystem(ZeroOrderHold(period, size, r + ARRIVAL_LAG)))
        chain[-1].set_name(f"{name}/arrival")
    builder.Connect(port, chain[0].get_input_port())
    if len(chain) > 1:
        builder.Connect(chain[0].get_output_port(), chain[1].get_input_port())
    return chain


def set_delay_line(system, chain, context, value) -> None:
    """Every slot of a :func:`delay_line` (inside ``system``) holds ``value``."""
    value = np.asarray(value, float)
    for part in chain:
        sub = system.GetMutableSubsystemContext(part, context)
        slots = sub.get_discrete_state_vector().size() // len(value)
        sub.SetDiscreteState(np.tile(value, slots))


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
            self._build_random(name, values, network._seed if seed is None else seed, law,
                               delays)
            return
        if self.delay > 0.0:
            self._build_delayed(name, values, to_adjacency, to_count)
            return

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
        if self.delay > 0.0 or self.random:  # the delay tables are built for one sequence
            raise ValueError("a delayed delivery replays the sequence it was built with")
        used, values = self._table(network)
        if not np.array_equal(used, self.used):
            raise ValueError("the network links other pairs than the built one")
        self.graphs.set_values(values)
        self.network = network
        self._first = (self._maps[0] @ values[0], self._maps[1] @ values[0])
        self._first_links = values[0]

    def _build_delayed(self, name, values, to_adjacency, to_count):
        """The delayed delivery (module docstring): messages formed at every sample of the
        delay line's period, [A γ, A γ̇, d, stamp], delayed by τ."""
        n, h = self.n, self.period
        builder = DiagramBuilder()
        continuous = self.delivery == "continuous"
        self.holds = {}
        if continuous:  # links held from t_k − δ/2 so that the sample at t_k sees A_k
            q = receive_grid(h)
            self.sample_period = h / q
            # row k held on [t_k − h/2, t_k + h/2) − δ/2: the hold's sample at t_k − δ/2
            # falls mid-piece, whatever the rounding of either time
            lookup = builder.AddSystem(TrajectorySource(
                held_rows(h, values, shift=-0.5 * self.sample_period)))
            lookup.set_name(name + "/graphs")
            hold = builder.AddSystem(ZeroOrderHold(h, values.shape[1],
                                                   h - 0.5 * self.sample_period))
            hold.set_name(name + "/links_hold")
            builder.Connect(lookup.get_output_port(), hold.get_input_port())
            self.holds["links"] = hold
            links = hold.get_output_port()
        else:
            self.sample_period = h
            self.graphs = Sequence(name + "/graphs", h, values, "links", hold=False)
            self.graphs.add_to(builder)
            links = self.graphs.GetOutputPort("links")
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
            stamp = builder.AddSystem(_clock(self.times[-1] + h, self.delay))
            stamp.set_name(name + "/stamp")
            builder.Connect(stamp.get_output_port(), mux.get_input_port(3))
        self.line = delay_line(builder, mux.get_output_port(0), self.sample_period,
                               self.delay, name + "/messages")
        builder.ExportOutput(self.line[-1].get_output_port(), "messages")
        self.system = builder.Build()
        self.system.set_name(name)

    def _build_random(self, name, values, seed, law, delays):
        """The random delay per message (module docstring): a shift register of the last
        M + 1 messages' [c, v], each pair's replayed (code, τ) held at the receive ticks, its
        one-hot by ``Saturation``, two products."""
        n, h, K = self.n, self.period, len(values)
        q = receive_grid(h)
        self.sample_period = delta = h / q
        continuous = self.delivery == "continuous"
        step = 1 if continuous else q  # ticks between messages
        G = floor_count(self.t_end, delta) + 1  # ticks 0 … G − 1 cover [0, t_end]
        count = G if continuous else K  # messages 0 … count − 1, message m sent at tick m·step
        if delays is None:
            ticks = delay_draws(seed, count, n, self.delay, h, *law)
        else:
            ticks = np.rint(np.asarray(delays, float) / delta).astype(np.int64)
            if ticks.shape != (count, n, n) or not np.allclose(ticks * delta, delays,
                                                                atol=1e-12):
                raise ValueError(f"delays must be ({count}, {n}, {n}) multiples of {delta} s")
        self.delays = ticks * delta  # [s], [m, i, j]
        M = self.slots = ceil_count(self.delay, step * delta)
        width = 2 * n * (M + 1)
        adjacency = np.zeros((K, n, n))
        iu = self.network.pairs
        adjacency[:, iu[0][self.used], iu[1][self.used]] = values[:, :-1]
        adjacency += np.transpose(adjacency, (0, 2, 1))
        update_of = np.minimum(np.arange(count) * step // q, K - 1)  # links a message uses
        newest = np.minimum(np.arange(G) // step, count - 1)  # the register's slot 0
        builder = DiagramBuilder()
        pairs = [(i, j) for i in range(n) for j in range(n)
                 if i != j and adjacency[:, i, j].any()]
        P, entries = len(pairs), 2 if continuous else 1  # (code, τ) or code per pair
        self.pairs, first = pairs, np.zeros(P * entries)
        if not pairs:  # nobody ever hears anybody: no messages
            self._build_silent(builder, name)
            return
        gather = builder.AddSystem(Multiplexer([entries] * P))
        gather.set_name(name + "/selections")
        for p, (i, j) in enumerate(pairs):
            kappa = freshest(np.arange(count) * step + ticks[:, i, j], G)
            age = newest - kappa
            if not (age.min() >= 0 and age.max() <= M):
                raise AssertionError("a message in force beyond the shift register")
            rows = [np.where(adjacency[update_of[kappa], i, j] > 0, age, -1)]  # −1: unheard
            if continuous:
                rows.append(self.delays[kappa, i, j])
            row = np.array(rows, float)
            change = np.r_[0, np.flatnonzero(np.any(np.diff(row, axis=1), axis=0)) + 1]
            src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
                np.r_[change - 0.5, G - 0.5] * delta, row[:, np.r_[change, change[-1]]])))
            src.set_name(f"{name}/selection_{i}_{j}")
            builder.Connect(src.get_output_port(), gather.get_input_port(p))
            first[p * entries:(p + 1) * entries] = row[:, 0]
        self._selection0 = first
        # the intercept c = γ − γ̇·t: −t·I from a clock, applied to γ̇
        end = max(self.t_end, 1.0)
        clock = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
            [0.0, end], np.c_[np.zeros(n * n), -end * np.eye(n).ravel()])))
        clock.set_name(name + "/minus_t")
        product = builder.AddSystem(LinearTransformDensity(RandomDistribution.kGaussian, n, n))
        product.set_name(name + "/minus_t_gamma_dot")
        builder.Connect(clock.get_output_port(), product.get_input_port(1))
        pace = builder.AddSystem(PassThrough(n))
        pace.set_name(name + "/pace")
        builder.ExportInput(pace.get_input_port(), "gamma_dot")
        builder.Connect(pace.get_output_port(), product.get_input_port(0))
        intercept = builder.AddSystem(Adder(2, n))
        intercept.set_name(name + "/intercept")
        builder.Connect(product.get_output_port(0), intercept.get_input_port(1))
        builder.ExportInput(intercept.get_input_port(0), "gamma")
        # the shift register: slot a = [c (n), v (n)] of message newest − a
        register = builder.AddSystem(ZeroOrderHold(step * delta, width))
        register.set_name(name + "/register")
        mux = builder.AddSystem(Multiplexer([n, n] + ([2 * n * M] if M else [])))
        mux.set_name(name + "/register_input")
        builder.Connect(intercept.get_output_port(), mux.get_input_port(0))
        builder.Connect(pace.get_output_port(), mux.get_input_port(1))
        if M:
            shift = builder.AddSystem(SparseMatrixGain(scipy.sparse.eye(
                2 * n * M, width, format="csc")))
            shift.set_name(name + "/shift")
            builder.Connect(register.get_output_port(), shift.get_input_port())
            builder.Connect(shift.get_output_port(), mux.get_input_port(2))
        builder.Connect(mux.get_output_port(0), register.get_input_port())
        # (code, τ) held at the receive ticks, after the register's shift
        selection = builder.AddSystem(ZeroOrderHold(delta, P * entries, ARRIVAL_LAG))
        selection.set_name(name + "/selection")
        builder.Connect(gather.get_output_port(0), selection.get_input_port())
        self.holds = {"register": register, "selection": selection}
        # one-hot of the age: sat(code − a + 1) − sat(code − a) with sat onto [0, 1]
        S = M + 1
        hat_rows = np.arange(2 * P * S)
        spread = _gain(builder, f"{name}/ages", hat_rows,
                       np.repeat(np.arange(P) * entries, 2 * S), (2 * P * S, P * entries))
        builder.Connect(selection.get_output_port(), spread.get_input_port())
        offsets = np.tile(np.c_[1.0 - np.arange(S), -np.arange(S)].ravel(), P)
        shifted = builder.AddSystem(Adder(2, 2 * P * S))
        shifted.set_name(name + "/age_offsets")
        constant = builder.AddSystem(ConstantVectorSource(offsets))
        constant.set_name(name + "/offsets")
        builder.Connect(spread.get_output_port(), shifted.get_input_port(0))
        builder.Connect(constant.get_output_port(), shifted.get_input_port(1))
        clip = builder.AddSystem(Saturation(np.zeros(2 * P * S), np.ones(2 * P * S)))
        clip.set_name(name + "/clip")
        builder.Connect(shifted.get_output_port(), clip.get_input_port())
        onehot = _gain(builder, f"{name}/one_hot", np.repeat(np.arange(P * S), 2), hat_rows,
                       (P * S, 2 * P * S), np.tile([1.0, -1.0], P * S))
        builder.Connect(clip.get_output_port(), onehot.get_input_port())
        # [C_p, V_p] = the selected slot of sender j, by A1 (2P × width) from the one-hot
        rows, cols = [], []
        for p, (i, j) in enumerate(pairs):
            for a in range(S):
                for r, c in ((p, a * 2 * n + j), (P + p, a * 2 * n + n + j)):
                    rows.append(c * 2 * P + r)  # vec(A1), column-major
                    cols.append(p * S + a)
        to_matrix = _gain(builder, f"{name}/selection_matrix", rows, cols,
                          (2 * P * width, P * S))
        builder.Connect(onehot.get_output_port(), to_matrix.get_input_port())
        selected = builder.AddSystem(LinearTransformDensity(RandomDistribution.kGaussian,
                                                            width, 2 * P))
        selected.set_name(name + "/selected")
        builder.Connect(register.get_output_port(), selected.get_input_port(0))
        builder.Connect(to_matrix.get_output_port(), selected.get_input_port(1))
        receiver = np.array([i for i, _ in pairs], int)
        sums = _gain(builder, f"{name}/sums", np.r_[receiver, n + receiver], np.arange(2 * P),
                     (2 * n, 2 * P))  # [Σ_j C, Σ_j V] per receiver
        builder.Connect(selected.get_output_port(0), sums.get_input_port())
        degree = _gain(builder, f"{name}/degree", np.repeat(receiver, S), np.arange(P * S),
                       (n, P * S))
        builder.Connect(onehot.get_output_port(), degree.get_input_port())
        messages = sums.get_output_port()
        if continuous:  # minus Σ_j τ_p V_p: dead reckoning to t − τ_p
            minus_tau = _gain(builder, f"{name}/minus_tau", (P + np.arange(P)) * 2 * n + receiver,
                              np.arange(P) * entries + 1, (2 * n * 2 * P, P * entries),
                              -np.ones(P))
            builder.Connect(selection.get_output_port(), minus_tau.get_input_port())
            lag = builder.AddSystem(LinearTransformDensity(RandomDistribution.kGaussian,
                                                           2 * P, 2 * n))
            lag.set_name(name + "/tau_gamma_dot")
            builder.Connect(selected.get_output_port(0), lag.get_input_port(0))
            builder.Connect(minus_tau.get_output_port(), lag.get_input_port(1))
            total = builder.AddSystem(Adder(2, 2 * n))
            total.set_name(name + "/dead_reckoned")
            builder.Connect(messages, total.get_input_port(0))
            builder.Connect(lag.get_output_port(0), total.get_input_port(1))
            messages = total.get_output_port()
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(1)))
        zero.set_name(name + "/stamp")
        out = builder.AddSystem(Multiplexer([2 * n, n, 1]))
        out.set_name(name + "/messages")
        builder.Connect(messages, out.get_input_port(0))
        builder.Connect(degree.get_output_port(), out.get_input_port(1))
        builder.Connect(zero.get_output_port(), out.get_input_port(2))
        builder.ExportOutput(out.get_output_port(0), "messages")
        self.system = builder.Build()
        self.system.set_name(name)

    def _build_silent(self, builder, name):
        """The messages of a network that never links a pair: all zero (d = 0)."""
        for port in ("gamma", "gamma_dot"):
            sink = builder.AddSystem(PassThrough(self.n))
            sink.set_name(f"{name}/{port}_unused")
            builder.ExportInput(sink.get_input_port(), port)
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(3 * self.n + 1)))
        zero.set_name(name + "/messages")
        builder.ExportOutput(zero.get_output_port(), "messages")
        self.holds = {}
        self.system = builder.Build()
        self.system.set_name(name)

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


def _gain(builder, name, rows, cols, shape, data=None) -> SparseMatrixGain:
    """A ``SparseMatrixGain`` of the given entries (1 unless ``data``), added and named."""
    data = np.ones(len(rows)) if data is None else np.asarray(data, float)
    gain = builder.AddSystem(SparseMatrixGain(scipy.sparse.csc_matrix(
        (data, (np.asarray(rows), np.asarray(cols))), shape=shape)))
    gain.set_name(name)
    return gain


def _clock(t_end: float, offset: float) -> TrajectorySource:
    """A source of t + offset on [0, t_end] [s]."""
    t_end = max(float(t_end), 1.0)
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, t_end], [[offset, t_end + offset]]))


def _sink_for_unused(builder, name, n):
    """An input port for γ̇, which continuous delivery does not need (kept so that both
    deliveries have the same ports)."""
    sink = builder.AddSystem(PassThrough(n))
    sink.set_name(name + "/gamma_dot_unused")
    return sink.get_input_port()
