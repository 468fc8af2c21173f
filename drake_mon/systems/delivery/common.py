"""What the deliveries of :mod:`drake_mon.systems.delivery` share: the random delay draws
and the freshest message of a pair, the delay line of C++ primitives, the named gains and
clocks, and the diagram of a network that never links a pair. Times in s.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from pydrake.systems.primitives import (ConstantVectorSource, DiscreteTimeDelay, PassThrough,
                                        SparseMatrixGain, TrajectorySource, ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from drake_mon.util.receive_grid import receive_grid
from drake_mon.util.tolerance import floor_count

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
    [0, ``tau_max``] (package docstring). A pure function of (seed, m): block b of 256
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


def build_silent(block, builder, name):
    """The messages of a network that never links a pair: all zero (d = 0); sets
    ``block``'s holds (none) and system."""
    for port in ("gamma", "gamma_dot"):
        sink = builder.AddSystem(PassThrough(block.n))
        sink.set_name(f"{name}/{port}_unused")
        builder.ExportInput(sink.get_input_port(), port)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3 * block.n + 1)))
    zero.set_name(name + "/messages")
    builder.ExportOutput(zero.get_output_port(), "messages")
    block.holds = {}
    block.system = builder.Build()
    block.system.set_name(name)
