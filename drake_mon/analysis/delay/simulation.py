"""The coordination loop alone, delayed: TimeCoordination and the network's delivery
simulated by Drake, for the checks of the delay analysis against simulation. Times in s.
"""

from __future__ import annotations

import numpy as np


def simulate_coordination(scenario, *, delay, delivery: str = "continuous",
                          t_end: float = 60.0, pace: float = 1.0, gamma0=None,
                          accuracy: float = 1e-9, log_period: float = 0.05, delays=None):
    """The mission's coordination loop on its own: TimeCoordination and the NetworkDelivery
    of the scenario's network (its schedule and dropouts, ``delivery``, the given ``delay``),
    with the leaders' γ̇_d held at ``pace`` (no sensor, no PacePI, no UAVs), simulated by
    Drake's error-controlled RK3 at ``accuracy``. ``delay``: τ [s] or a ``DelayConfig``
    (a random delay drawn with the scenario's seed); ``delays``: the messages' delays
    instead of the draws (:class:`~drake_mon.systems.delivery.NetworkDelivery`).

    Returns:
        tuple: (t (K,), x (K, nx) the block's state [γ, γ̇, χ_I], e (K, n_error) the error
        coordinates, the CoordinationModel).
    """
    from pydrake.systems.analysis import (ApplySimulatorConfig, Simulator,
                                          SimulatorConfig)
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

    from drake_mon.analysis.error_dynamics import model_for
    from drake_mon.systems.coordination import TimeCoordination
    from drake_mon.systems.delivery import NetworkDelivery
    from drake_mon.systems.network import GraphProcess

    model = model_for(scenario)
    n = scenario.n
    builder = DiagramBuilder()
    timing = TimeCoordination("coordination", n, scenario.leaders,
                              scenario.coordination).add_to(builder)
    network = GraphProcess(scenario.network, scenario.names, scenario.random_seed)
    net = NetworkDelivery("network", network, t_end, delivery, delay,
                          seed=scenario.random_seed, delays=delays).add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), net.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), net.GetInputPort("gamma_dot"))
    builder.Connect(net.GetOutputPort("messages"), timing.GetInputPort("messages"))
    if scenario.leaders:
        source = builder.AddSystem(ConstantVectorSource(np.full(len(scenario.leaders), pace)))
        builder.Connect(source.get_output_port(), timing.GetInputPort("gamma_dot_d"))
    sink = builder.AddSystem(VectorLogSink(len(model.state), log_period))
    state = timing.GetOutputPort("gamma"), timing.GetOutputPort("gamma_dot")
    from pydrake.systems.primitives import Multiplexer
    sizes = [n, n] + ([len(model.followers)] if model.followers else [])
    mux = builder.AddSystem(Multiplexer(sizes))
    builder.Connect(state[0], mux.get_input_port(0))
    builder.Connect(state[1], mux.get_input_port(1))
    if model.followers:
        builder.Connect(timing.GetOutputPort("chi_I"), mux.get_input_port(2))
    builder.Connect(mux.get_output_port(0), sink.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta3",
                                         accuracy=accuracy, max_step_size=0.05,
                                         use_error_control=True), simulator)
    context = simulator.get_mutable_context()
    g0 = np.array([v.initial_gamma for v in scenario.vehicles], float) if gamma0 is None \
        else np.asarray(gamma0, float)
    timing.set_state(diagram.GetMutableSubsystemContext(timing.system, context),
                     timing.initial_state(g0))
    net.set_initial(diagram.GetMutableSubsystemContext(net.system, context), g0, np.ones(n))
    simulator.AdvanceTo(t_end)
    log = sink.FindLog(context)
    t, x = log.sample_times().copy(), log.data().T.copy()
    Te, _, g, _ = model.transforms
    e = x @ Te.T - pace * g
    return t, x, e, model
