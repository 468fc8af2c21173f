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
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem


def variables(name: str, size: int) -> np.ndarray:
    """A vector of fresh symbolic variables ``name[0] …``."""
    return np.array([Variable(f"{name}[{i}]") for i in range(size)], dtype=object)


def _as_expressions(values) -> np.ndarray:
    return np.array([v if isinstance(v, Expression) else Expression(v)
                     for v in np.atleast_1d(np.asarray(values, dtype=object))], dtype=object)


class SymbolicBlock(Diagram):
    """A named Diagram around one SymbolicVectorSystem law.

    Args:
      name: the block's name (the law is named ``name + "/law"``).
      inputs: ordered dict input name → vector of Variables.
      outputs: ordered dict output name → vector of Expressions (of state, inputs and time).
      state: the state Variables (may be empty).
      dynamics: their time derivatives (continuous), same length as ``state``.
      time: the Variable standing for time in any expression, or None.

    All outputs come from the law's one output port: if any of them depends on an input
    (direct feedthrough), Drake treats all of them as depending on it. Keep feedthrough
    outputs in blocks of their own where that would close a loop.

    A law without state gets one dummy state with zero derivative: a stateless
    SymbolicVectorSystem aborts in ``DoCalcTimeDerivatives`` inside a simulated diagram.
    """

    def __init__(self, name: str, *, inputs: dict, outputs: dict, state=(), dynamics=(),
                 time: Variable | None = None):
        Diagram.__init__(self)
        self.input_variables = {k: np.asarray(v, dtype=object) for k, v in inputs.items()}
        self.outputs = {k: _as_expressions(v) for k, v in outputs.items()}
        state = np.asarray(state, dtype=object)
        dynamics = _as_expressions(dynamics) if len(state) else np.array([], dtype=object)
        self.state_variables = state
        self.dynamics = dynamics
        self.time_variable = time
        if len(state) == 0:
            state = variables(name + "/unused_state", 1)
            dynamics = _as_expressions([0.0])
        u = (np.concatenate(list(self.input_variables.values()))
             if self.input_variables else np.array([], dtype=object))
        y = np.concatenate(list(self.outputs.values()))

        builder = DiagramBuilder()
        law = builder.AddSystem(SymbolicVectorSystem(
            time=time, state=state, input=u, dynamics=dynamics, output=y))
        law.set_name(name + "/law")
        self.law = law

        in_sizes = [len(v) for v in self.input_variables.values()]
        if len(in_sizes) == 1:
            builder.ExportInput(law.get_input_port(0), next(iter(self.input_variables)))
        elif len(in_sizes) > 1:
            mux = builder.AddSystem(Multiplexer(in_sizes))
            mux.set_name(name + "/inputs")
            builder.Connect(mux.get_output_port(0), law.get_input_port(0))
            for k, port_name in enumerate(self.input_variables):
                builder.ExportInput(mux.get_input_port(k), port_name)

        out_sizes = [len(v) for v in self.outputs.values()]
        if len(out_sizes) == 1:
            builder.ExportOutput(law.get_output_port(0), next(iter(self.outputs)))
        else:
            demux = builder.AddSystem(Demultiplexer(out_sizes))
            demux.set_name(name + "/outputs")
            builder.Connect(law.get_output_port(0), demux.get_input_port(0))
            for k, port_name in enumerate(self.outputs):
                builder.ExportOutput(demux.get_output_port(k), port_name)
        builder.BuildInto(self)
        self.set_name(name)

    def law_context(self, context):
        """The law's (sub)context inside a context of this block."""
        return self.GetMutableSubsystemContext(self.law, context)

    def set_state(self, context, x):
        """Sets the block's continuous state (no-op for a stateless block)."""
        if len(self.state_variables):
            self.law_context(context).SetContinuousState(np.asarray(x, float))
