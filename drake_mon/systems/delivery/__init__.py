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

The package, by delivery kind: :mod:`~drake_mon.systems.delivery.block` (the
:class:`NetworkDelivery` block: the graph table, the initial state, a new network),
:mod:`~drake_mon.systems.delivery.undelayed` (sampled and continuous without delay),
:mod:`~drake_mon.systems.delivery.delayed` (a constant delay),
:mod:`~drake_mon.systems.delivery.random_delay` (a random delay per message) and
:mod:`~drake_mon.systems.delivery.common` (what they share: the delay line, the draws, the
named gains).
"""

from __future__ import annotations

from drake_mon.systems.delivery.block import NetworkDelivery
from drake_mon.systems.delivery.common import (_DRAW_BLOCK, ARRIVAL_LAG, DELAY_STREAM,
                                               DELIVERIES, _clock, _gain, _sink_for_unused,
                                               delay_draws, delay_line, delay_split,
                                               freshest, set_delay_line)

__all__ = ["NetworkDelivery", "DELIVERIES", "DELAY_STREAM", "ARRIVAL_LAG", "delay_draws",
           "freshest", "delay_split", "delay_line", "set_delay_line"]
