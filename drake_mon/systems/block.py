"""A block of the mission diagram whose law is a ``SymbolicVectorSystem`` with named ports.

Drake evaluates a ``SymbolicVectorSystem`` (a LeafSystem) in C++, for double, AutoDiffXd and
Expression, so a law written once as symbolic expressions is both cheap to simulate and
readable by the verification code (its dynamics are there to linearize or to inspect). What a
``SymbolicVectorSystem`` lacks is port names: it has one vector input and one vector output.
:class:`SymbolicBlock` wraps it in a small Diagram with a ``Multiplexer`` in front and a
``Demultiplexer`` behind (both C++ primitives), so the block's ports carry the names of the
paper's signals (``gamma``, ``gamma_dot_d``, ``target_position``, ...).

The law itself is reachable as ``block.law`` (the LeafSystem), and the expressions it was made
from as ``block.state_variables``, ``block.input_variables``, ``block.dynamics``,
``block.outputs`` (a dict of output name → expressions).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, Variable
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem


def variables(name: str, size: int) -> np.ndarray:
    """A vector of fresh symbolic variables ``name[0] …``."""
    return np.array([Variable(f"{name}[{i}]") for i in range(size)], dtype=object)


def _as_expressions(values) -> np.ndarray:
    return np.array([v if isinstance(v, Expression) else Expression(v)
                     for v in np.atleast_1d(np.asarray(values, dtype=object))], dtype=object)


class SymbolicLaw:
    """One SymbolicVectorSystem with named input slots and output slices.

    :meth:`add_to` puts the law (and the Multiplexer/Demultiplexer it needs for more than one
    input or output) into a builder and returns dicts of its named input and output ports, so
    that several laws can share one Diagram level (each level of Diagram nesting costs an
    exported-port hop at every evaluation).

    All outputs come from the law's one output port: if any of them depends on an input
    (direct feedthrough), Drake treats all of them as depending on it. Keep feedthrough
    outputs in laws of their own where that would close a loop.

    A law without state gets one dummy state with zero derivative: a stateless
    SymbolicVectorSystem aborts in ``DoCalcTimeDerivatives`` inside a simulated diagram.
    """

    def __init__(self, name: str, *, inputs: dict, outputs: dict, state=(), dynamics=(),
                 time: Variable | None = None):
        self.name = name
        self.input_variables = {k: np.asarray(v, dtype=object) for k, v in inputs.items()}
        self.outputs = {k: _as_expressions(v) for k, v in outputs.items()}
        state = np.asarray(state, dtype=object)
        self.state_variables = state
        self.dynamics = _as_expressions(dynamics) if len(state) else np.array([], dtype=object)
        self.time_variable = time
        self.system = None

    def add_to(self, builder):
        """Adds the law to ``builder``; returns ({input name: port}, {output name: port})."""
        state, dynamics = self.state_variables, self.dynamics
        if len(state) == 0:
            state = variables(self.name + "/unused_state", 1)
            dynamics = _as_expressions([0.0])
        u = (np.concatenate(list(self.input_variables.values()))
             if self.input_variables else np.array([], dtype=object))
        y = np.concatenate(list(self.outputs.values()))
        law = builder.AddSystem(SymbolicVectorSystem(
            time=self.time_variable, state=state, input=u, dynamics=dynamics, output=y))
        law.set_name(self.name)
        self.system = law
        inputs, outputs = {}, {}
        in_sizes = [len(v) for v in self.input_variables.values()]
        if len(in_sizes) == 1:
            inputs[next(iter(self.input_variables))] = law.get_input_port(0)
        elif len(in_sizes) > 1:
            mux = builder.AddSystem(Multiplexer(in_sizes))
            mux.set_name(self.name + "/inputs")
            builder.Connect(mux.get_output_port(0), law.get_input_port(0))
            for k, port_name in enumerate(self.input_variables):
                inputs[port_name] = mux.get_input_port(k)
        out_sizes = [len(v) for v in self.outputs.values()]
        if len(out_sizes) == 1:
            outputs[next(iter(self.outputs))] = law.get_output_port(0)
        else:
            demux = builder.AddSystem(Demultiplexer(out_sizes))
            demux.set_name(self.name + "/outputs")
            builder.Connect(law.get_output_port(0), demux.get_input_port(0))
            for k, port_name in enumerate(self.outputs):
                outputs[port_name] = demux.get_output_port(k)
        return inputs, outputs


class Block:
    """A block of the mission diagram: a plain Drake ``Diagram`` (``self.system``, made by
    ``DiagramBuilder.Build()``) plus what the block knows about itself.

    Not a Python subclass of Diagram on purpose: pydrake 1.51 never frees Python-subclassed
    systems (drake#22515, #23930), while a Diagram built by
    ``Build()`` from C++ systems is freed normally. A mission diagram has no Python-subclassed
    system at all (its sensor and network sequences are replayed by C++ primitives), so
    nothing of it stays behind (tests/test_mission.py measures 200 missions). The
    System API (``GetInputPort``, ``CreateDefaultContext``, ``EvalTimeDerivatives``, …) is
    delegated to ``self.system``; add a block to a builder with :meth:`add_to`, and use
    ``block.system`` where Drake wants the System itself (``GetMutableSubsystemContext``,
    ``Simulator``).
    """

    def add_to(self, builder):
        """Adds the block's Diagram to ``builder``; returns the block."""
        builder.AddSystem(self.system)
        return self

    def __getattr__(self, name):
        if name == "system":
            raise AttributeError(name)
        return getattr(self.system, name)


class SymbolicBlock(Block):
    """A named Diagram around one SymbolicVectorSystem law (see :class:`SymbolicLaw`).

    Args:
      name: the block's name (the law is named ``name + "/law"``).
      inputs: ordered dict input name → vector of Variables.
      outputs: ordered dict output name → vector of Expressions (of state, inputs and time).
      state: the state Variables (may be empty).
      dynamics: their time derivatives (continuous), same length as ``state``.
      time: the Variable standing for time in any expression, or None.
      law: instead of the above, an existing :class:`SymbolicLaw` (to test one on its own).
    """

    def __init__(self, name: str, *, inputs: dict = None, outputs: dict = None, state=(),
                 dynamics=(), time: Variable | None = None, law: SymbolicLaw | None = None):
        if law is None:
            law = SymbolicLaw(name + "/law", inputs=inputs, outputs=outputs, state=state,
                              dynamics=dynamics, time=time)
        self.input_variables = law.input_variables
        self.outputs = law.outputs
        self.state_variables = law.state_variables
        self.dynamics = law.dynamics
        self.time_variable = law.time_variable
        builder = DiagramBuilder()
        in_ports, out_ports = law.add_to(builder)
        for port_name, port in in_ports.items():
            builder.ExportInput(port, port_name)
        for port_name, port in out_ports.items():
            builder.ExportOutput(port, port_name)
        self.system = builder.Build()
        self.system.set_name(name)
        self.law = law.system

    def law_context(self, context):
        """The law's (sub)context inside a context of this block."""
        return self.system.GetMutableSubsystemContext(self.law, context)

    def set_state(self, context, x):
        """Sets the block's continuous state (no-op for a stateless block)."""
        if len(self.state_variables):
            self.law_context(context).SetContinuousState(np.asarray(x, float))
