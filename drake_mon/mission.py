"""The mission diagram (Sections II.B–V) and its simulation.

``build_mission_diagram(scenario, plan)`` wires, in one ``DiagramBuilder``: the Target; per
leader a TargetTimer (its sensor) and a PacePI (Eq. 23); the Network; per vehicle a
CoordinationAgent (Eq. 13), a Tracker (Problem 2) and a Uav (Dubins car); and VectorLogSinks
for every signal of the mission log. ``simulate(scenario, plan, seed=...)`` runs it with
Drake's Simulator (configured by ``scenario.simulator``) and returns a :class:`MissionLog`.

Signals (all names are port names):

    Target.target_position ─> TargetTimer_ℓ.target_position ─ gamma_t_sample ─> PacePI_ℓ
    Agent_i.{gamma, gamma_dot} ─> buses (Multiplexers) ─> Network.{gamma, gamma_dot}
    Network.messages ─> inbox (Demultiplexer) ─> Agent_i.messages
    PacePI_ℓ.gamma_dot_d ─> Agent_ℓ.gamma_dot_d                          (leaders)
    Agent_i.{gamma, gamma_dot} ─> Tracker_i ─ command ─> Uav_i ─ pose ─> Tracker_i.pose
"""

from __future__ import annotations

import dataclasses
import time as _time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain, Multiplexer, VectorLogSink

from drake_mon import horizon
from drake_mon.errors import StageError
from drake_mon.mission_log import MissionLog
from drake_mon.path import TargetModel
from drake_mon.scenario import Scenario
from drake_mon.systems.coordination import CoordinationAgent, NominalTiming
from drake_mon.systems.network import Network
from drake_mon.systems.pace import PacePI
from drake_mon.systems.target import Target
from drake_mon.systems.target_timer import TargetTimer
from drake_mon.systems.tracker import Tracker
from drake_mon.systems.uav import Uav

SENSOR_STREAM = 10  # noise stream of leader ℓ's sensor: SENSOR_STREAM + ℓ


@dataclasses.dataclass
class MissionHandles:
    """The systems of a mission diagram, for setting initial conditions and reading logs."""

    target: Target
    timers: list
    paces: list
    network: Network
    agents: list
    trackers: list
    uavs: list
    logs: dict
    coordination: bool


def build_mission_diagram(scenario: Scenario, plan, *, seed: int | None = None,
                          coordination: bool = True):
    """The mission Diagram and the handles of its systems.

    With ``coordination=False`` every vehicle flies its plan's nominal timing γ_i(t) = t
    (no network, no pace law): the ablation of the paper's Fig. 6.
    """
    seed = scenario.random_seed if seed is None else int(seed)
    n, names, leaders = scenario.n, scenario.names, scenario.leaders
    c = scenario.coordination
    model = TargetModel(scenario.target)
    builder = DiagramBuilder()

    target = Target("target", model).add_to(builder)

    agents, trackers, uavs = [], [], []
    for i, name in enumerate(names):
        if coordination:
            agent = CoordinationAgent(f"{name}/coordination", i, i in leaders, c.a, c.b, c.k)
        else:
            agent = NominalTiming(f"{name}/coordination")
        agents.append(agent.add_to(builder))
        trackers.append(
            Tracker(f"{name}/tracker", plan, i, scenario.tracker, scenario.limits).add_to(builder))
        uavs.append(Uav(f"{name}/uav").add_to(builder))
        builder.Connect(agents[i].GetOutputPort("gamma"), trackers[i].GetInputPort("gamma"))
        builder.Connect(agents[i].GetOutputPort("gamma_dot"),
                        trackers[i].GetInputPort("gamma_dot"))
        builder.Connect(trackers[i].GetOutputPort("command"), uavs[i].GetInputPort("command"))
        builder.Connect(uavs[i].GetOutputPort("pose"), trackers[i].GetInputPort("pose"))

    def bus(name, systems, port, size=1):
        mux = builder.AddSystem(Multiplexer([size] * len(systems)))
        mux.set_name(name)
        for j, system in enumerate(systems):
            builder.Connect(system.GetOutputPort(port), mux.get_input_port(j))
        return mux.get_output_port(0)

    gamma_bus = bus("gamma_bus", agents, "gamma")
    gamma_dot_bus = bus("gamma_dot_bus", agents, "gamma_dot")
    timers, paces, network = [], [], None
    if coordination:
        network = builder.AddSystem(Network(scenario.network, names, seed))
        network.set_name("network")
        builder.Connect(gamma_bus, network.GetInputPort("gamma"))
        builder.Connect(gamma_dot_bus, network.GetInputPort("gamma_dot"))
        inbox = builder.AddSystem(Demultiplexer(4 * n, 4))
        inbox.set_name("network/inbox")
        builder.Connect(network.GetOutputPort("messages"), inbox.get_input_port(0))
        for i in range(n):
            builder.Connect(inbox.get_output_port(i), agents[i].GetInputPort("messages"))
        for ell, i in enumerate(leaders):
            timer = builder.AddSystem(TargetTimer(
                model, scenario.target.sensor_rate, scenario.target.sensor_noise, seed,
                SENSOR_STREAM + ell, scenario.target.sensor_smoothing))
            timer.set_name(f"{names[i]}/target_timer")
            pace = PacePI(f"{names[i]}/pace", c.kp, c.ki, c.gamma_dot_d_max).add_to(builder)
            builder.Connect(target.GetOutputPort("target_position"),
                            timer.GetInputPort("target_position"))
            builder.Connect(timer.GetOutputPort("gamma_t_sample"),
                            pace.GetInputPort("gamma_t_sample"))
            builder.Connect(agents[i].GetOutputPort("gamma"), pace.GetInputPort("gamma"))
            builder.Connect(pace.GetOutputPort("gamma_dot_d"),
                            agents[i].GetInputPort("gamma_dot_d"))
            timers.append(timer)
            paces.append(pace)

    # ----- logging -----
    period = 1.0 / scenario.log_rate
    logs = {}

    def log(name, port):
        sink = builder.AddSystem(VectorLogSink(port.size(), period))
        sink.set_name(f"log/{name}")
        builder.Connect(port, sink.get_input_port())
        logs[name] = sink

    log("gamma", gamma_bus)
    log("gamma_dot", gamma_dot_bus)
    log("uav_state", bus("pose_bus", uavs, "pose", 3))
    log("uav_command", bus("command_bus", trackers, "command", 2))
    log("target_position", target.GetOutputPort("target_position"))
    followers = [agents[i] for i in scenario.followers]
    if coordination and followers:
        log("chi_I", bus("chi_bus", followers, "chi_I"))
    if coordination:
        log("gamma_dot_d", bus("gamma_dot_d_bus", paces, "gamma_dot_d"))
        log("saturated", bus("saturation_bus", paces, "saturated"))
        samples = bus("gamma_t_bus", timers, "gamma_t_sample", 3)
        pick = builder.AddSystem(MatrixGain(np.kron(np.eye(len(timers)), [[1.0, 0.0, 0.0]])))
        pick.set_name("gamma_t_pick")
        builder.Connect(samples, pick.get_input_port())
        log("gamma_t", pick.get_output_port())

    diagram = builder.Build()
    diagram.set_name(f"mission:{scenario.name}")
    handles = MissionHandles(target, timers, paces, network, agents, trackers, uavs, logs,
                             coordination)
    return diagram, handles


def set_initial_conditions(scenario: Scenario, plan, diagram, handles, context):
    """γ_i(0), γ̇_i(0) = 1, χ_I(0) = 1; UAV poses = planned start + offsets; target at s = 0."""
    for i, v in enumerate(scenario.vehicles):
        agent = handles.agents[i]
        agent.set_state(diagram.GetMutableSubsystemContext(agent.system, context),
                        agent.initial_state(v.initial_gamma))
        p0 = plan.evaluate([0.0], 0, vehicles=[i])[0, 0]
        d0 = plan.evaluate([0.0], 1, vehicles=[i])[0, 0]
        psi0 = np.arctan2(d0[1], d0[0])
        dx, dy, dpsi = v.initial_pose_offset
        uav = handles.uavs[i]
        uav.set_state(diagram.GetMutableSubsystemContext(uav.system, context),
                      [p0[0] + dx, p0[1] + dy, psi0 + dpsi])
    handles.target.set_state(
        diagram.GetMutableSubsystemContext(handles.target.system, context), [0.0])
    for timer in handles.timers:
        timer.set_initial(diagram.GetMutableSubsystemContext(timer, context), 0.0)
    if handles.network is not None:
        handles.network.set_initial(
            diagram.GetMutableSubsystemContext(handles.network, context),
            [v.initial_gamma for v in scenario.vehicles], np.ones(scenario.n))


def graph_history(network: Network | None, n: int, t_end: float):
    """(graph_times, graph_adjacency): the adjacency in force from each change, the first at 0.

    Reconstructed from the network's pure function of (seed, update index), so nothing is
    recorded during the simulation.
    """
    if network is None:
        return np.zeros(1), np.zeros((1, n, n))
    times = network.update_times(t_end)
    A = network.adjacency_sequence(len(times))
    changed = np.ones(len(times), bool)
    changed[1:] = np.any(A[1:] != A[:-1], axis=(1, 2))
    return times[changed], A[changed]


def simulate(scenario: Scenario, plan, *, seed: int | None = None, coordination: bool = True,
             t_final: float | None = None) -> MissionLog:
    """Builds the mission diagram, simulates it with Drake's Simulator and returns its log.

    ``seed`` (default: the scenario's) seeds the sensor noise and the network; the same seed
    gives the same log bit for bit. ``coordination=False`` flies the nominal timing.
    ``t_final`` (default: the scenario's) ends the run at that time; None flies the default
    horizon of :mod:`drake_mon.horizon` (at least t_f, then on until every vehicle's virtual
    time has passed its intercept). The log's ``ending`` says when and why the run ended.
    """
    seed = scenario.random_seed if seed is None else int(seed)
    t_final = scenario.t_final if t_final is None else float(t_final)
    diagram, handles = build_mission_diagram(scenario, plan, seed=seed,
                                             coordination=coordination)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    set_initial_conditions(scenario, plan, diagram, handles, context)
    start = _time.perf_counter()
    simulator.Initialize()
    # The horizon (issue 16): drake_mon.horizon advances the simulator to t_final, or by
    # default to t_f and on, watching γ through any port that carries it.
    ending = horizon.fly(simulator, scenario, plan, handles.logs["gamma"].get_input_port(),
                         t_final)
    wall = _time.perf_counter() - start
    log = _collect_log(scenario, handles, context, seed, coordination, ending.t_end, wall)
    log.ending = ending
    _check_finite(log)
    return log


def _check_finite(log: MissionLog) -> None:
    """A run whose state left the reals (a step too large for the gains: the validated
    inputs are all finite) is an error, not a mission; raises StageError naming when."""
    bad = ~(np.isfinite(log.uav_state).all(axis=(1, 2)) & np.isfinite(log.gamma).all(axis=1))
    if bad.any():
        raise StageError("simulation", f"the state became NaN or infinite at t = "
                         f"{log.t[np.argmax(bad)]:.3g} s (most likely at fault: "
                         "simulator.max_step_size, simulator.integration_scheme, the "
                         "coordination and tracker gains)")


def _collect_log(scenario, handles, context, seed, coordination, t_end, wall):
    n = scenario.n

    def data(name):
        return handles.logs[name].FindLog(context).data().T

    t = handles.logs["gamma"].FindLog(context).sample_times().copy()
    K = len(t)
    chi = np.full((K, n), np.nan)
    if coordination and scenario.followers:
        chi[:, scenario.followers] = data("chi_I")
    target_position = data("target_position")
    if coordination:
        gamma_dot_d = data("gamma_dot_d").mean(axis=1)
        gamma_t = data("gamma_t").mean(axis=1)
        saturation = data("saturated")
    else:
        model = TargetModel(scenario.target)
        gamma_dot_d = np.ones(K)
        s = model.true.distance(t)  # the truth, as a perfect sensor would see it
        gamma_t = model.eta_t(model.normalized_abscissa(s))
        saturation = None
    graph_times, graph_adjacency = graph_history(handles.network, n, t_end)
    c = scenario.coordination
    return MissionLog(
        t=t, gamma=data("gamma"), gamma_dot=data("gamma_dot"), chi_I=chi,
        gamma_dot_d=gamma_dot_d, gamma_t=gamma_t,
        uav_state=data("uav_state").reshape(K, n, 3),
        uav_command=data("uav_command").reshape(K, n, 2),
        target_position=target_position, graph_times=graph_times,
        graph_adjacency=graph_adjacency, leaders=np.array(scenario.leaders, int),
        a=c.a, b=c.b, k=c.k, kp=c.kp, ki=c.ki, seed=seed, coordination=coordination,
        saturation=saturation, wall_seconds=wall)
