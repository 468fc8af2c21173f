"""The fleet's per-vehicle blocks as vectorized numpy LeafSystems: one Python call per
evaluation for the whole fleet.

A ``SymbolicVectorSystem`` interprets its expression trees in C++ at a cost per vehicle and
evaluation; a numpy LeafSystem pays a fixed Python crossing per evaluation and then numpy's
per-call cost, nearly independent of n (benchmarks/RESULTS.md, "Issue 22"). So large fleets
fly these blocks, small fleets the symbolic ones
(:data:`drake_mon.mission.ENGINES`). Both evaluate the *same* law functions —
:func:`~drake_mon.systems.tracker.kanayama_law`,
:func:`~drake_mon.systems.uav.dubins_dynamics`,
:func:`~drake_mon.systems.coordination.coordination_law` and
:func:`~drake_mon.systems.coordination.neighbour_disagreement` — here on numpy arrays with one
entry per vehicle (:mod:`drake_mon.systems.scalar`), there on symbolic scalars, which is what
the analysis reads.

What a run may change without rebuilding the diagram is a Context parameter here: the
coordination gains (a, b, k), the tracker gains and command limits, and the plan (its
power-basis table, any plan of the same vehicles, segments and degree). Each block has the
ports of its symbolic twin (a C++ ``Demultiplexer`` splits one Python output into them).

pydrake 1.51 never frees a Diagram holding a Python LeafSystem (drake#22515): a mission built
with these blocks is re-armed for its next run rather than rebuilt
(:class:`drake_mon.mission.Mission`, :func:`drake_mon.mission.simulate`'s reuse).
"""

from __future__ import annotations

import types

import numpy as np
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from drake_mon.planning.regions import WINDOW, horner, plan_regions
from drake_mon.systems import coordination as _coordination
from drake_mon.systems import tracker as _tracker
from drake_mon.systems import uav as _uav
from drake_mon.systems.block import Block

TRACKER_GAINS = ("k_x", "k_y", "k_theta", "v_min", "v_max", "omega_max")
COORDINATION_GAINS = ("a", "b", "k")


class _Named:
    """The gains a law reads by name (``gains.k_x``), from a parameter vector; rebuilt only
    when the vector changes (a run changes its parameters before it starts, never during)."""

    def __init__(self, names):
        self.names, self.key, self.value = names, None, None

    def __call__(self, values) -> types.SimpleNamespace:
        key = values.tobytes()
        if key != self.key:
            self.key = key
            self.value = types.SimpleNamespace(**{k: float(v) for k, v in zip(self.names,
                                                                             values)})
        return self.value


def reference_table(plan) -> np.ndarray:
    """The plan's power-basis table for :func:`reference_from_table`, flattened:
    [t_mid, 1/h, bounds (R − 1), coefficients (N + 1, 6, n, R)] with the regions of
    :func:`~drake_mon.planning.regions.plan_regions` (before | segments | after) in the
    scaled virtual time u = (γ − t_mid)/h: coefficient j of rows x, y, x', y', x'', y'' (the
    derivatives in virtual time: the power coefficients times j/h and j(j−1)/h²) of vehicle
    i in region r at [j, row, i, r]."""
    regions = plan_regions(plan)
    a = regions.coefficients  # (n, R, 2, N + 1) in u
    inv_h = regions.scale[1]
    j = np.arange(a.shape[-1], dtype=float)
    a1 = np.zeros_like(a)
    a1[..., :-1] = (j[1:] * a[..., 1:]) * inv_h
    a2 = np.zeros_like(a)
    a2[..., :-2] = (j[1:-1] * j[2:] * a[..., 2:]) * inv_h * inv_h
    rows = np.concatenate([a, a1, a2], axis=2)  # (n, R, 6, N + 1)
    return np.concatenate([regions.scale, regions.bounds,
                           np.transpose(rows, (3, 2, 0, 1)).reshape(-1)])


def reference_from_table(table, gamma, n: int, regions: int, degree: int,
                         offsets=None) -> np.ndarray:
    """(6, n): rows x, y, x', y', x'', y'' of every vehicle at its γ_i from a
    :func:`reference_table`: the region by the comparisons u < bound of the symbolic law's
    tree, then Σ_j c_j u^j by Horner's rule (:func:`~drake_mon.planning.regions.horner`: one
    numpy operation per degree for the fleet).
    ``offsets`` = arange(n)·R (precomputed by the caller)."""
    bounds = table[2:regions + 1]
    coefficients = table[regions + 1:].reshape(degree + 1, 6, n * regions)
    u = (gamma - table[0]) * table[1]
    index = bounds.searchsorted(u, side="right")
    index += np.arange(n) * regions if offsets is None else offsets
    return horner(coefficients.take(index, axis=2), u)  # c: (N + 1, 6, n)


def tracker_gains(gains, limits) -> np.ndarray:
    """The tracker's parameter vector: k_x, k_y, k_θ (``scenario.tracker``) and v_min, v_max,
    ω_max (``scenario.limits``)."""
    return np.array([float(getattr(gains, k)) for k in TRACKER_GAINS[:3]]
                    + [float(getattr(limits, k)) for k in TRACKER_GAINS[3:]])


class _TrackerLaw(LeafSystem):
    """The Tracker's reference and Kanayama law for n vehicles, one output [command (2n),
    reference (6n)]."""

    def __init__(self, n, segments, degree, switchable, gains, table):
        LeafSystem.__init__(self)
        self.n, self.degree = n, degree
        self.regions = max(segments + 2, WINDOW)
        self.switchable = switchable
        self.pose = self.DeclareVectorInputPort("pose", 3 * n)
        self.gamma = self.DeclareVectorInputPort("gamma", n)
        self.gamma_dot = self.DeclareVectorInputPort("gamma_dot", n)
        self.gains = self.DeclareNumericParameter(BasicVector(gains))
        if switchable:
            from drake_mon.systems.plan_switch import plan_vector_size
            self.plan_scale = self.DeclareVectorInputPort("plan_scale", 2)
            self.plan = self.DeclareVectorInputPort("plan", plan_vector_size(n, degree))
        else:
            self.table = self.DeclareNumericParameter(BasicVector(table))
        self.offsets = np.arange(n) * self.regions
        self.named = _Named(TRACKER_GAINS)
        self.DeclareVectorOutputPort(
            "out", 8 * n, self._calc,
            prerequisites_of_calc={self.all_input_ports_ticket(),
                                   self.all_parameters_ticket()})

    def _calc(self, context, output):
        n = self.n
        pose = self.pose.Eval(context).reshape(n, 3).T.copy()  # rows x, y, ψ
        gamma = self.gamma.Eval(context)
        gamma_dot = self.gamma_dot.Eval(context)
        gains = self.named(context.get_numeric_parameter(self.gains).value())
        if self.switchable:  # the symbolic engine's law (drake_mon.systems.plan_switch)
            from drake_mon.systems.plan_switch import reference_from_window
            ref = reference_from_window(self.plan_scale.Eval(context), self.plan.Eval(context),
                                        gamma, n, self.degree)
        else:
            ref = reference_from_table(context.get_numeric_parameter(self.table).value(),
                                       gamma, n, self.regions, self.degree, self.offsets)
        v, omega = _tracker.kanayama_law(pose, ref, gamma_dot, gains, gains)
        out = output.get_mutable_value()
        out[0:2 * n:2] = v
        out[1:2 * n:2] = omega
        out[2 * n:] = ref.T.reshape(-1)


class VectorizedTracker(Block):
    """The Tracker (Problem 2) of a fleet as one numpy LeafSystem, the ports of
    :class:`~drake_mon.systems.tracker.Tracker`: in ``pose``, ``gamma``, ``gamma_dot`` (and
    ``plan_scale``, ``plan`` with ``switchable``); out ``command`` (2n), ``reference`` (6n).
    Parameters: the gains and limits (:meth:`set_gains`) and the plan (:meth:`set_plan`)."""

    def __init__(self, name: str, plan, gains, limits, switchable: bool = False):
        self.n, self.segments, self.degree = plan.n, plan.segments, plan.degree
        self.switchable = switchable
        builder = DiagramBuilder()
        law = builder.AddSystem(_TrackerLaw(self.n, self.segments, self.degree, switchable,
                                            tracker_gains(gains, limits),
                                            None if switchable else reference_table(plan)))
        law.set_name(name + "/law")
        split = builder.AddSystem(Demultiplexer([2 * self.n, 6 * self.n]))
        split.set_name(name + "/outputs")
        builder.Connect(law.get_output_port(), split.get_input_port())
        for port in ("pose", "gamma", "gamma_dot") + (("plan_scale", "plan") if switchable
                                                      else ()):
            builder.ExportInput(law.GetInputPort(port), port)
        builder.ExportOutput(split.get_output_port(0), "command")
        builder.ExportOutput(split.get_output_port(1), "reference")
        self.system = builder.Build()
        self.system.set_name(name)
        self.law = law

    def set_gains(self, context, gains, limits):
        """The tracker gains (k_x, k_y, k_θ) and command limits (``context``: this block's)."""
        self._law_context(context).get_mutable_numeric_parameter(self.law.gains).SetFromVector(
            tracker_gains(gains, limits))

    def set_plan(self, context, plan):
        """The plan flown (same vehicles, segments and degree as the plan built with)."""
        if self.switchable:
            return
        if (plan.n, plan.segments, plan.degree) != (self.n, self.segments, self.degree):
            raise ValueError("the plan's shape differs from the tracker's")
        self._law_context(context).get_mutable_numeric_parameter(self.law.table).SetFromVector(
            reference_table(plan))

    def _law_context(self, context):
        return self.system.GetMutableSubsystemContext(self.law, context)


class _UavLaw(LeafSystem):
    def __init__(self, n):
        LeafSystem.__init__(self)
        self.n = n
        self.DeclareContinuousState(3 * n)
        self.command = self.DeclareVectorInputPort("command", 2 * n)
        self.DeclareStateOutputPort("pose", ContinuousStateIndex(0))

    def DoCalcTimeDerivatives(self, context, derivatives):
        pose = context.get_continuous_state_vector().value()
        command = self.command.Eval(context)
        xdot, ydot, psidot = _uav.dubins_dynamics((pose[0::3], pose[1::3], pose[2::3]),
                                                  (command[0::2], command[1::2]))
        out = derivatives.get_mutable_vector().get_mutable_value()
        out[0::3], out[1::3], out[2::3] = xdot, ydot, psidot


class VectorizedUav(Block):
    """The fleet's Dubins cars as one numpy LeafSystem; the ports of
    :class:`~drake_mon.systems.uav.Uav` (in ``command`` 2n, out ``pose`` 3n)."""

    def __init__(self, name: str, count: int):
        self.count = int(count)
        builder = DiagramBuilder()
        law = builder.AddSystem(_UavLaw(self.count))
        law.set_name(name + "/law")
        builder.ExportInput(law.get_input_port(), "command")
        builder.ExportOutput(law.get_output_port(), "pose")
        self.system = builder.Build()
        self.system.set_name(name)
        self.law = law

    def set_poses(self, context, poses):
        """Sets the poses, an (n, 3) array of [x, y, ψ]."""
        self.system.GetMutableSubsystemContext(self.law, context).SetContinuousState(
            np.asarray(poses, float).reshape(-1))


class _CoordinationLaw(LeafSystem):
    def __init__(self, n, leaders, followers, gains, feedforward=False):
        LeafSystem.__init__(self)
        self.n, self.leaders, self.followers = n, np.array(leaders, int), np.array(followers,
                                                                                   int)
        self.DeclareContinuousState(2 * n + len(followers))
        self.messages = self.DeclareVectorInputPort("messages", 3 * n + 1)
        self.pace = (self.DeclareVectorInputPort("gamma_dot_d", len(leaders))
                     if len(leaders) else None)
        self.offset = (self.DeclareVectorInputPort("rate_offset", 1) if feedforward else None)
        self.gains = self.DeclareNumericParameter(BasicVector(gains))
        self.named = _Named(COORDINATION_GAINS)
        self.DeclareStateOutputPort("state", ContinuousStateIndex(0))

    def DoCalcTimeDerivatives(self, context, derivatives):
        n = self.n
        x = context.get_continuous_state_vector().value()
        m = self.messages.Eval(context)
        gamma, gamma_dot, chi = x[:n], x[n:2 * n], x[2 * n:]
        e = _coordination.neighbour_disagreement(gamma, m[:n], m[n:2 * n], m[2 * n:3 * n],
                                                 m[3 * n], context.get_time())
        pace = np.empty(n)
        if self.pace is not None:
            pace[self.leaders] = self.pace.Eval(context)
        pace[self.followers] = chi
        if self.offset is not None:
            pace[self.followers] += self.offset.Eval(context)[0]
        gains = self.named(context.get_numeric_parameter(self.gains).value())
        gamma_ddot, chi_dot = _coordination.coordination_law(gamma, gamma_dot, pace, e, gains)
        out = derivatives.get_mutable_vector().get_mutable_value()
        out[:n] = gamma_dot
        out[n:2 * n] = gamma_ddot
        out[2 * n:] = chi_dot[self.followers]


class VectorizedTimeCoordination(Block):
    """Eq. 13/14 for the fleet as one numpy LeafSystem; the ports, state layout and
    :meth:`initial_state` of :class:`~drake_mon.systems.coordination.TimeCoordination`.
    Parameters: the gains a, b, k (:meth:`set_gains`)."""

    def __init__(self, name: str, n: int, leaders, config):
        self.config = config
        self.n = int(n)
        self.leaders = sorted(int(i) for i in leaders)
        self.followers = [i for i in range(self.n) if i not in self.leaders]
        builder = DiagramBuilder()
        self.feedforward = (config.pace_law == "feedforward"
                            and bool(self.followers) and bool(self.leaders))
        law = builder.AddSystem(_CoordinationLaw(self.n, self.leaders, self.followers,
                                                 coordination_gains(config), self.feedforward))
        law.set_name(name + "/law")
        sizes = [self.n, self.n] + ([len(self.followers)] if self.followers else [])
        split = builder.AddSystem(Demultiplexer(sizes))
        split.set_name(name + "/outputs")
        builder.Connect(law.get_output_port(), split.get_input_port())
        builder.ExportInput(law.GetInputPort("messages"), "messages")
        if self.leaders:
            builder.ExportInput(law.GetInputPort("gamma_dot_d"), "gamma_dot_d")
        if self.feedforward:
            builder.ExportInput(law.GetInputPort("rate_offset"), "rate_offset")
        for k, port in enumerate(("gamma", "gamma_dot", "chi_I")[:len(sizes)]):
            builder.ExportOutput(split.get_output_port(k), port)
        self.system = builder.Build()
        self.system.set_name(name)
        self.law = law

    initial_state = _coordination.TimeCoordination.initial_state

    def _law_context(self, context):
        return self.system.GetMutableSubsystemContext(self.law, context)

    def set_state(self, context, x):
        self._law_context(context).SetContinuousState(np.asarray(x, float))

    def set_gains(self, context, config):
        """The coordination gains a, b, k (``scenario.coordination``)."""
        self._law_context(context).get_mutable_numeric_parameter(self.law.gains).SetFromVector(
            coordination_gains(config))


def coordination_gains(config) -> np.ndarray:
    """The coordination's parameter vector a, b, k (``scenario.coordination``)."""
    return np.array([float(getattr(config, k)) for k in COORDINATION_GAINS])
