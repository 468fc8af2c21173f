"""Delivery with a random delay per message (:mod:`drake_mon.systems.delivery`): a shift
register of the last M + 1 messages' [c, v] (c = γ − γ̇·t, v = γ̇), each ordered pair's
replayed (code, τ) held at the receive ticks, its one-hot by ``Saturation``, two products that
select and sum each receiver's messages. Times in s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Adder, ConstantVectorSource, LinearTransformDensity,
                                        Multiplexer, PassThrough, Saturation, SparseMatrixGain,
                                        TrajectorySource, ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from drake_mon.systems.delivery.common import (ARRIVAL_LAG, _gain, build_silent, delay_draws,
                                               freshest)
from drake_mon.util.receive_grid import receive_grid
from drake_mon.util.tolerance import ceil_count, floor_count


@dataclasses.dataclass
class _Layout:
    """The sizes of the random-delay diagram: n vehicles, receive tick ``delta`` [s],
    ``step`` ticks between messages, M + 1 register slots of width 2n each, P ordered pairs
    with ``entries`` replayed values each ((code, τ) continuous, code sampled)."""

    n: int
    delta: float
    step: int
    M: int
    P: int
    entries: int
    continuous: bool

    @property
    def S(self) -> int:
        return self.M + 1

    @property
    def width(self) -> int:
        return 2 * self.n * (self.M + 1)


def build_random(block, name, values, seed, law, delays) -> None:
    """The random delay per message (:mod:`drake_mon.systems.delivery`) of ``block`` (a
    NetworkDelivery) over the graph table ``values``; sets its sample period, delays [s]
    [m, i, j], slots, pairs, first selection, holds and system."""
    n, h, K = block.n, block.period, len(values)
    q = receive_grid(h)
    block.sample_period = delta = h / q
    continuous = block.delivery == "continuous"
    step = 1 if continuous else q  # ticks between messages
    G = floor_count(block.t_end, delta) + 1  # ticks 0 … G − 1 cover [0, t_end]
    count = G if continuous else K  # messages 0 … count − 1, message m sent at tick m·step
    if delays is None:
        ticks = delay_draws(seed, count, n, block.delay, h, *law)
    else:
        ticks = np.rint(np.asarray(delays, float) / delta).astype(np.int64)
        if ticks.shape != (count, n, n) or not np.allclose(ticks * delta, delays,
                                                            atol=1e-12):
            raise ValueError(f"delays must be ({count}, {n}, {n}) multiples of {delta} s")
    block.delays = ticks * delta  # [s], [m, i, j]
    M = block.slots = ceil_count(block.delay, step * delta)
    adjacency = np.zeros((K, n, n))
    iu = block.network.pairs
    adjacency[:, iu[0][block.used], iu[1][block.used]] = values[:, :-1]
    adjacency += np.transpose(adjacency, (0, 2, 1))
    builder = DiagramBuilder()
    pairs = [(i, j) for i in range(n) for j in range(n)
             if i != j and adjacency[:, i, j].any()]
    lay = _Layout(n, delta, step, M, len(pairs), 2 if continuous else 1, continuous)
    block.pairs = pairs
    if not pairs:  # nobody ever hears anybody: no messages
        build_silent(block, builder, name)
        return
    gather, block._selection0 = _selections(builder, name, block, lay, pairs, ticks,
                                            adjacency, q, K, G, count)
    pace, intercept = _intercept(builder, name, n, block.t_end)
    register = _register(builder, name, lay, intercept, pace)
    # (code, τ) held at the receive ticks, after the register's shift
    selection = builder.AddSystem(ZeroOrderHold(delta, lay.P * lay.entries, ARRIVAL_LAG))
    selection.set_name(name + "/selection")
    builder.Connect(gather.get_output_port(0), selection.get_input_port())
    block.holds = {"register": register, "selection": selection}
    onehot = _one_hot(builder, name, lay, selection)
    messages, degree = _selected_sums(builder, name, lay, pairs, register, onehot, selection)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(1)))
    zero.set_name(name + "/stamp")
    out = builder.AddSystem(Multiplexer([2 * n, n, 1]))
    out.set_name(name + "/messages")
    builder.Connect(messages, out.get_input_port(0))
    builder.Connect(degree.get_output_port(), out.get_input_port(1))
    builder.Connect(zero.get_output_port(), out.get_input_port(2))
    builder.ExportOutput(out.get_output_port(0), "messages")
    block.system = builder.Build()
    block.system.set_name(name)


def _selections(builder, name, block, lay, pairs, ticks, adjacency, q, K, G, count):
    """Each pair's replayed code (the age of its freshest message, −1: unheard) and, for
    continuous delivery, that message's τ, by a ``TrajectorySource`` with pieces only where
    they change; gathered in one ``Multiplexer``. Returns (it, the values at t = 0)."""
    step, M, entries, delta = lay.step, lay.M, lay.entries, lay.delta
    update_of = np.minimum(np.arange(count) * step // q, K - 1)  # links a message uses
    newest = np.minimum(np.arange(G) // step, count - 1)  # the register's slot 0
    first = np.zeros(lay.P * entries)
    gather = builder.AddSystem(Multiplexer([entries] * lay.P))
    gather.set_name(name + "/selections")
    for p, (i, j) in enumerate(pairs):
        kappa = freshest(np.arange(count) * step + ticks[:, i, j], G)
        age = newest - kappa
        if not (age.min() >= 0 and age.max() <= M):
            raise AssertionError("a message in force beyond the shift register")
        rows = [np.where(adjacency[update_of[kappa], i, j] > 0, age, -1)]  # −1: unheard
        if lay.continuous:
            rows.append(block.delays[kappa, i, j])
        row = np.array(rows, float)
        change = np.r_[0, np.flatnonzero(np.any(np.diff(row, axis=1), axis=0)) + 1]
        src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
            np.r_[change - 0.5, G - 0.5] * delta, row[:, np.r_[change, change[-1]]])))
        src.set_name(f"{name}/selection_{i}_{j}")
        builder.Connect(src.get_output_port(), gather.get_input_port(p))
        first[p * entries:(p + 1) * entries] = row[:, 0]
    return gather, first


def _intercept(builder, name, n, t_end):
    """The intercept c = γ − γ̇·t: −t·I from a clock, applied to γ̇. Returns (the γ̇
    pass-through, the adder of c), with the inputs ``gamma_dot`` and ``gamma`` exported."""
    end = max(t_end, 1.0)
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
    return pace, intercept


def _register(builder, name, lay, intercept, pace):
    """The shift register: slot a = [c (n), v (n)] of message newest − a, a ``ZeroOrderHold``
    fed back through a ``SparseMatrixGain`` shift."""
    n, M, width = lay.n, lay.M, lay.width
    register = builder.AddSystem(ZeroOrderHold(lay.step * lay.delta, width))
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
    return register


def _one_hot(builder, name, lay, selection):
    """The one-hot of each pair's age over the S = M + 1 slots: sat(code − a + 1) −
    sat(code − a) with sat onto [0, 1]."""
    P, S, entries = lay.P, lay.S, lay.entries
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
    return onehot


def _selected_sums(builder, name, lay, pairs, register, onehot, selection):
    """[C_p, V_p] = the selected slot of sender j, by A1 (2P × width) from the one-hot, summed
    per receiver into [Σ_j C, Σ_j V] (continuous: minus Σ_j τ_p V_p, dead reckoning to
    t − τ_p), and each receiver's degree. Returns (the sums' port, the degree gain)."""
    n, P, S, width, entries = lay.n, lay.P, lay.S, lay.width, lay.entries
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
    if lay.continuous:  # minus Σ_j τ_p V_p: dead reckoning to t − τ_p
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
    return messages, degree
