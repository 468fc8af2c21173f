"""The mission diagram (Sections II.B–V) and its simulation.

``build_mission_diagram(scenario, plan)`` wires, in one ``DiagramBuilder``, the blocks of the
paper, each one Drake system for the whole fleet (Drake's cost per system and evaluation
grows with the number of systems in a Diagram, the cost of one vectorized law only with its
expressions: benchmarks/RESULTS.md, "Simulation"):

    target          Target (the true target; logged)
    target_timers   the leaders' sensors (TargetTimer's sample sequence, replayed)
    pace            PacePI of every leader (Eq. 23)
    network         NetworkDelivery: the Network's graph sequence, sampled or continuous
    coordination    TimeCoordination (Eq. 13/14) — or NominalTiming without coordination
    tracker         Tracker (Problem 2) of every vehicle
    uav             Uav: the fleet's Dubins cars

and a VectorLogSink per fleet-wide signal of the mission log. ``simulate(scenario, plan,
seed=...)`` runs it with Drake's Simulator (configured by ``scenario.simulator``) over the
horizon of :mod:`drake_mon.horizon` (t_final, or by default t_f and on until every γ_i has
passed its intercept) and returns a :class:`MissionLog`; :class:`Mission` holds the built
diagram, its simulator and context for callers that drive the simulation themselves (events
that change the mission, a tracker whose plan changes at an event).

Signals (all names are port names; n vehicles, n_l leaders):

    target_timers.gamma_t_sample (3 n_l) ─> pace.gamma_t_sample
    coordination.gamma ─> leaders (MatrixGain) ─> pace.gamma;  pace.gamma_dot_d ─> coordination
    coordination.{gamma, gamma_dot} ─> network ─ messages ─> coordination.messages
    coordination.{gamma, gamma_dot} ─> tracker ─ command ─> uav ─ pose ─> tracker.pose

Python runs while the diagram is built (the sequences of the sensors and of the network are
computed then, for the longest the run can last) and never during the simulation, except for
the default horizon's monitor past t_f (one port evaluation and one comparison per step).
"""

from __future__ import annotations

import dataclasses
import time as _time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, VectorLogSink

from drake_mon import horizon
from drake_mon.errors import StageError
from drake_mon.mission_log import MissionLog
from drake_mon.path import TargetModel
from drake_mon.scenario import Scenario, scenario_to_dict
from drake_mon.systems.coordination import NominalTiming, TimeCoordination
from drake_mon.systems.delivery import NetworkDelivery
from drake_mon.systems.network import GraphProcess
from drake_mon.systems.pace import PacePI
from drake_mon.systems.sequence import Sequence
from drake_mon.systems.target import Target
from drake_mon.systems.target_timer import TargetSensor
from drake_mon.systems.tracker import Tracker
from drake_mon.systems.uav import Uav

SENSOR_STREAM = 10  # noise stream of leader ℓ's sensor: SENSOR_STREAM + ℓ


@dataclasses.dataclass
class MissionHandles:
    """The blocks of a mission diagram, for setting initial conditions and reading logs."""

    target: Target
    coordination: object
    """TimeCoordination, or NominalTiming without coordination."""
    tracker: Tracker
    uav: Uav
    network: GraphProcess | None
    """The graph process (None without coordination); ``delivery`` replays it."""
    delivery: NetworkDelivery | None
    timers: list
    """The leaders' TargetSensors (their sample sequences are replayed by ``sensors``)."""
    sensors: Sequence | None
    pace: PacePI | None
    logs: dict
    coordinated: bool
    t_end: float
    replanner: object = None
    """The Replanner (drake_mon.systems.replanner) of a monitoring mission that replans."""
    target_time: object = None
    """The output port of every vehicle's target virtual time τ_i (monitoring missions)."""


def leader_sensors(scenario: Scenario, model: TargetModel, seed: int) -> list:
    """The TargetSensor of each leader (leader ℓ draws its noise from SENSOR_STREAM + ℓ)."""
    t = scenario.target
    return [TargetSensor(model, t.sensor_rate, t.sensor_noise, seed, SENSOR_STREAM + ell,
                        t.sensor_smoothing) for ell in range(len(scenario.leaders))]


def build_mission_diagram(scenario: Scenario, plan, *, seed: int | None = None,
                          coordination: bool = True, t_end: float | None = None,
                          vehicles: bool = True):
    """The mission Diagram and the handles of its blocks.

    With ``coordination=False`` every vehicle flies its plan's nominal timing γ_i(t) = t
    (no network, no pace law): the ablation of the paper's Fig. 6. With ``vehicles=False``
    the diagram holds the time-coordination loop only — sensors, pace law, network,
    coordination — without the target, trackers and UAVs, which do not feed back into it
    (the sensors replay the target's exogenous trajectory): what ``drake-mon verify`` needs
    of a run, at a fraction of the cost for large fleets (the trackers dominate it).

    Args:
        scenario: the Scenario.
        plan: the Plan the Tracker follows.
        seed: the seed of the network and the sensors (default: ``scenario.random_seed``).
        coordination: False flies the nominal timing.
        t_end: the sensor and network sequences cover [0, t_end] [s] (default: the longest
            the scenario's run can last, ``scenario.longest_duration()``: its t_final, or
            without one the longest default run of :func:`drake_mon.horizon.longest`).
        vehicles: False leaves out the target, the trackers and the UAVs.

    Returns:
        tuple: (Diagram, MissionHandles).
    """
    seed = scenario.random_seed if seed is None else int(seed)
    t_end = scenario.longest_duration() if t_end is None else float(t_end)
    n, leaders = scenario.n, scenario.leaders
    c = scenario.coordination
    model = TargetModel(scenario.target)
    builder = DiagramBuilder()

    # Add the target, the tracker, the UAVs and the fleet's timing (Eq. 13, or γ_i(t) = t).
    monitoring = scenario.monitoring
    replans = coordination and monitoring is not None and monitoring.replan
    if replans and not vehicles:
        raise ValueError("a replanning mission needs its vehicles (vehicles=False)")
    if coordination:
        timing = TimeCoordination("coordination", n, leaders, c).add_to(builder)
    else:
        timing = NominalTiming("coordination", n).add_to(builder)
    target = tracker = uav = None
    if vehicles:
        target = Target("target", model).add_to(builder)
        # With replanning the trackers read the plan from the Replanner (drake_mon.replanning).
        tracker = Tracker("tracker", plan, scenario.tracker, scenario.limits,
                          vehicles=range(n), switchable=replans).add_to(builder)
        uav = Uav("uav", n).add_to(builder)
        builder.Connect(timing.GetOutputPort("gamma"), tracker.GetInputPort("gamma"))
        builder.Connect(timing.GetOutputPort("gamma_dot"), tracker.GetInputPort("gamma_dot"))
        builder.Connect(tracker.GetOutputPort("command"), uav.GetInputPort("command"))
        builder.Connect(uav.GetOutputPort("pose"), tracker.GetInputPort("pose"))

    # Add the network and the leaders' sensors and pace law.
    network = delivery = sensors = pace = replanner = target_time = None
    timers = []
    if coordination:
        network, delivery, timers, sensors, pace = _add_network_and_pace(
            builder, scenario, model, timing, seed, t_end, connect_sensors=not replans)
    if replans:  # the Replanner and the warp between the sensors and the pace law
        replanner, target_time = _add_replanner(builder, scenario, plan, timing, sensors,
                                                pace, tracker)

    # Add the logs.
    logs = _add_logs(builder, scenario, timing, uav, tracker, target, pace, sensors,
                     replanner, target_time)

    diagram = builder.Build()
    diagram.set_name(f"mission:{scenario.name}")
    handles = MissionHandles(target, timing, tracker, uav, network, delivery, timers, sensors,
                             pace, logs, coordination, t_end, replanner, target_time)
    return diagram, handles


def _add_network_and_pace(builder, scenario: Scenario, model, timing, seed: int, t_end: float,
                          connect_sensors: bool = True):
    """The NetworkDelivery of the graph process between the timing's outputs and its
    ``messages``, and the leaders' sensor samples feeding their PacePI, whose γ̇_d drives the
    timing. Returns (network, delivery, timers, sensors, pace)."""
    n, leaders = scenario.n, scenario.leaders
    network = GraphProcess(scenario.network, scenario.names, seed)
    delivery = NetworkDelivery("network", network, t_end, scenario.network.delivery,
                               scenario.network.delay.seconds).add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), delivery.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), delivery.GetInputPort("gamma_dot"))
    builder.Connect(delivery.GetOutputPort("messages"), timing.GetInputPort("messages"))

    timers = leader_sensors(scenario, model, seed)
    samples = np.hstack([timer.sample_sequence(t_end) for timer in timers])
    sensors = Sequence("target_timers", 1.0 / scenario.target.sensor_rate, samples,
                       "gamma_t_sample").add_to(builder)
    pace = PacePI("pace", scenario.coordination, len(leaders)).add_to(builder)
    pick = builder.AddSystem(MatrixGain(np.eye(n)[leaders]))
    pick.set_name("leaders")
    builder.Connect(timing.GetOutputPort("gamma"), pick.get_input_port())
    builder.Connect(pick.get_output_port(), pace.GetInputPort("gamma"))
    if connect_sensors:  # (with replanning, through the warp: _add_replanner)
        builder.Connect(sensors.GetOutputPort("gamma_t_sample"),
                        pace.GetInputPort("gamma_t_sample"))
    builder.Connect(pace.GetOutputPort("gamma_dot_d"), timing.GetInputPort("gamma_dot_d"))
    return network, delivery, timers, sensors, pace


def _add_replanner(builder, scenario, plan, timing, sensors, pace, tracker):
    """The Replanner and the warp (drake_mon.replanning) between the sensors and the pace
    law; returns (replanner, the ``target_time`` port)."""
    from drake_mon.replanning import warp_law_block
    from drake_mon.systems.replanner import Replanner

    replanner = builder.AddSystem(Replanner(scenario, plan))
    replanner.set_name("replanner")
    blend = float(scenario.monitoring.pace_blend)
    warp = warp_law_block("warp", scenario.n, len(scenario.leaders), blend).add_to(builder)
    if blend > 0:
        builder.Connect(replanner.GetOutputPort("pace_offset"),
                        warp.GetInputPort("pace_offset"))
    builder.Connect(replanner.GetOutputPort("plan_scale"), tracker.GetInputPort("plan_scale"))
    builder.Connect(replanner.GetOutputPort("plan"), tracker.GetInputPort("plan"))
    builder.Connect(replanner.GetOutputPort("warp"), warp.GetInputPort("warp"))
    builder.Connect(sensors.GetOutputPort("gamma_t_sample"), warp.GetInputPort("gamma_t_sample"))
    builder.Connect(timing.GetOutputPort("gamma"), warp.GetInputPort("gamma"))
    builder.Connect(warp.GetOutputPort("gamma_t_sample"), pace.GetInputPort("gamma_t_sample"))
    builder.Connect(timing.GetOutputPort("gamma"), replanner.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), replanner.GetInputPort("gamma_dot"))
    builder.Connect(sensors.GetOutputPort("gamma_t_sample"),
                    replanner.GetInputPort("gamma_t_sample"))
    builder.Connect(pace.GetOutputPort("saturated"), replanner.GetInputPort("saturated"))
    return replanner, warp.GetOutputPort("target_time")


def _add_logs(builder, scenario: Scenario, timing, uav, tracker, target, pace, sensors,
              replanner=None, target_time=None) -> dict:
    """One VectorLogSink per fleet-wide signal at ``scenario.log_rate``; name -> sink."""
    period = 1.0 / scenario.log_rate
    logs = {}

    def log(name, port):
        sink = builder.AddSystem(VectorLogSink(port.size(), period))
        sink.set_name(f"log/{name}")
        builder.Connect(port, sink.get_input_port())
        logs[name] = sink

    log("gamma", timing.GetOutputPort("gamma"))
    log("gamma_dot", timing.GetOutputPort("gamma_dot"))
    if uav is not None:
        log("uav_state", uav.GetOutputPort("pose"))
        log("uav_command", tracker.GetOutputPort("command"))
        log("target_position", target.GetOutputPort("target_position"))
    if pace is not None:
        if scenario.followers:
            log("chi_I", timing.GetOutputPort("chi_I"))
        log("gamma_dot_d", pace.GetOutputPort("gamma_dot_d"))
        log("saturated", pace.GetOutputPort("saturated"))
        log("pace_state", pace.GetOutputPort("state"))
        log("gamma_t_sample", sensors.GetOutputPort("gamma_t_sample"))
    if scenario.monitoring is not None:
        log("reference", tracker.GetOutputPort("reference"))
        if replanner is not None:
            log("target_time", target_time)
            log("warp", replanner.GetOutputPort("warp"))
    return logs


def initial_poses(scenario: Scenario, plan) -> np.ndarray:
    """(n, 3): each UAV's planned start pose plus the scenario's offset."""
    p0 = plan.evaluate([0.0], 0)[:, 0]
    d0 = plan.evaluate([0.0], 1)[:, 0]
    offsets = np.array([v.initial_pose_offset for v in scenario.vehicles], float)
    return np.column_stack([p0[:, 0], p0[:, 1], np.arctan2(d0[:, 1], d0[:, 0])]) + offsets


def set_initial_conditions(scenario: Scenario, plan, diagram, handles, context):
    """γ_i(0), γ̇_i(0) = 1, χ_I(0) = 1; UAV poses = planned start + offsets; target at s = 0;
    the held sensor samples and messages as if their updates at t = 0 had just happened."""

    def sub(block):
        return diagram.GetMutableSubsystemContext(block.system, context)

    gamma0 = np.array([v.initial_gamma for v in scenario.vehicles], float)
    handles.coordination.set_state(sub(handles.coordination),
                                   handles.coordination.initial_state(gamma0))
    if handles.uav is not None:
        handles.uav.set_poses(sub(handles.uav), initial_poses(scenario, plan))
        handles.target.set_state(sub(handles.target), [0.0])
    if handles.pace is not None:
        handles.pace.set_state(sub(handles.pace), handles.pace.initial_state())
    if handles.sensors is not None:
        handles.sensors.set_initial(sub(handles.sensors), np.concatenate(
            [timer.initial_sample(0.0)[0] for timer in handles.timers]))
    if handles.delivery is not None:
        handles.delivery.set_initial(sub(handles.delivery), gamma0, np.ones(scenario.n))


def graph_history(network: GraphProcess | None, n: int, t_end: float):
    """(graph_times, graph_adjacency): the adjacency in force from each change, the first at 0.

    Reconstructed from the network's pure function of (seed, update index), so nothing is
    recorded during the simulation.
    """
    if network is None:
        return np.zeros(1), np.zeros((1, n, n))
    times = network.update_times(t_end)
    links = network.link_sequence(len(times))
    changed = np.ones(len(times), bool)
    changed[1:] = np.any(links[1:] != links[:-1], axis=1)
    A = np.zeros((int(changed.sum()), n, n))
    i, j = network.pairs
    A[:, i, j] = links[changed]
    return times[changed], A + np.transpose(A, (0, 2, 1))


class Mission:
    """A built mission: its Diagram, handles, Simulator and Context, initial conditions set.

    ``run()`` flies the run (:func:`drake_mon.horizon.fly`) and returns its log. ``t_final``
    (default: the scenario's) ends the run there; None flies the default horizon: t_f, then
    on until every γ_i has passed its intercept by Δ/4, watched by a Simulator monitor on the
    fleet's γ (the ``gamma`` output of ``coordination``), at most until
    :func:`drake_mon.horizon.longest`. The sensor and network sequences are computed for the
    longest the run can last. Callers that need more (events that change the mission, a
    termination condition of their own) can use ``simulator`` directly before ``run``; a
    monitor of their own needs an explicit ``t_final`` (the default horizon sets its own past
    t_f and clears it at the end).
    """

    def __init__(self, scenario: Scenario, plan, *, seed: int | None = None,
                 coordination: bool = True, t_final: float | None = None,
                 vehicles: bool = True):
        self.scenario, self.plan = scenario, plan
        self.seed = scenario.random_seed if seed is None else int(seed)
        self.t_final = scenario.t_final if t_final is None else float(t_final)
        t_end = scenario.longest_duration() if self.t_final is None else self.t_final
        self.diagram, self.handles = build_mission_diagram(
            scenario, plan, seed=self.seed, coordination=coordination, t_end=t_end,
            vehicles=vehicles)
        self.simulator = Simulator(self.diagram)
        ApplySimulatorConfig(scenario.simulator, self.simulator)
        self.context = self.simulator.get_mutable_context()
        set_initial_conditions(scenario, plan, self.diagram, self.handles, self.context)

    def run(self) -> MissionLog:
        """Flies the run and returns its log; ``log.ending`` says when and why it ended.
        Raises StageError when the state left the reals."""
        start = _time.perf_counter()
        self.simulator.Initialize()
        gamma = self.handles.coordination.GetOutputPort("gamma")
        if self.scenario.monitoring is not None:
            from drake_mon import replanning
            ending = replanning.fly(self.simulator, self.scenario,
                                    self.handles.target_time or gamma, self.t_final)
        else:
            ending = horizon.fly(self.simulator, self.scenario, self.plan, gamma, self.t_final)
        wall = _time.perf_counter() - start
        log = collect_log(self.scenario, self.handles, self.context, self.seed, ending.t_end,
                          wall)
        log.ending = ending
        _check_finite(log, vehicles=self.handles.uav is not None)
        return log


def simulate(scenario: Scenario, plan, *, seed: int | None = None, coordination: bool = True,
             t_final: float | None = None, vehicles: bool = True) -> MissionLog:
    """Builds the mission diagram, simulates it with Drake's Simulator and returns its log.

    ``seed`` (default: the scenario's) seeds the sensor noise and the network; the same seed
    gives the same log bit for bit. ``coordination=False`` flies the nominal timing.
    ``t_final`` (default: the scenario's) ends the run at that time; None flies the default
    horizon of :mod:`drake_mon.horizon` (at least t_f, then on until every vehicle's virtual
    time has passed its intercept). The log's ``ending`` says when and why the run ended.
    ``vehicles=False`` flies the time-coordination loop alone (:func:`build_mission_diagram`):
    the log's ``uav_state``, ``uav_command`` and ``target_position`` are then NaN.
    """
    return Mission(scenario, plan, seed=seed, coordination=coordination,
                   t_final=t_final, vehicles=vehicles).run()


def _check_finite(log: MissionLog, vehicles: bool = True) -> None:
    """A run whose state left the reals (a step too large for the gains: the validated
    inputs are all finite) is an error, not a mission; raises StageError naming when."""
    bad = ~np.isfinite(log.gamma).all(axis=1)
    if vehicles:
        bad |= ~np.isfinite(log.uav_state).all(axis=(1, 2))
    if bad.any():
        raise StageError("simulation", f"the state became NaN or infinite at t = "
                         f"{log.t[np.argmax(bad)]:.3g} s (most likely at fault: "
                         "simulator.max_step_size, simulator.integration_scheme, the "
                         "coordination and tracker gains)")


def collect_log(scenario, handles, context, seed, t_end, wall) -> MissionLog:
    """The MissionLog of a simulated mission from its sinks (and the network's sequence);
    ``t_end`` [s] is when the run ended (the graph history covers [0, t_end])."""
    n = scenario.n

    def data(name):
        return handles.logs[name].FindLog(context).data().T

    t = handles.logs["gamma"].FindLog(context).sample_times().copy()
    K = len(t)
    chi = np.full((K, n), np.nan)
    coordination = handles.coordinated
    if coordination and scenario.followers:
        chi[:, scenario.followers] = data("chi_I")
    if coordination:
        gamma_dot_d = data("gamma_dot_d").mean(axis=1)
        gamma_t = data("gamma_t_sample")[:, 0::3].mean(axis=1)
        saturation = data("saturated")
        pace_state = data("pace_state")
    else:
        model = TargetModel(scenario.target)
        gamma_dot_d = np.ones(K)
        s = model.true.distance(t)  # the truth, as a perfect sensor would see it
        gamma_t = model.eta_t(model.normalized_abscissa(s))
        saturation = pace_state = None
    graph_times, graph_adjacency = graph_history(handles.network, n, t_end)
    flown = "uav_state" in handles.logs  # (False: the coordination loop alone)
    return MissionLog(
        t=t, gamma=data("gamma"), gamma_dot=data("gamma_dot"), chi_I=chi,
        gamma_dot_d=gamma_dot_d, gamma_t=gamma_t,
        uav_state=data("uav_state").reshape(K, n, 3) if flown else np.full((K, n, 3), np.nan),
        uav_command=(data("uav_command").reshape(K, n, 2) if flown
                     else np.full((K, n, 2), np.nan)),
        target_position=data("target_position") if flown else np.full((K, 2), np.nan),
        graph_times=graph_times,
        graph_adjacency=graph_adjacency, leaders=np.array(scenario.leaders, int),
        seed=seed, scenario=scenario_to_dict(scenario), coordination=coordination,
        saturation=saturation, pace_state=pace_state, wall_seconds=wall, **_monitoring_log(scenario, handles, data))


def _monitoring_log(scenario, handles, data) -> dict:
    """The monitoring arrays and the replans of a monitoring mission (nothing otherwise)."""
    if scenario.monitoring is None:
        return {}
    gamma = data("gamma")
    out = {"reference": data("reference")}
    if handles.replanner is not None:
        out.update(target_time=data("target_time"), warp=data("warp"),
                   replans=list(handles.replanner.records),
                   plans_flown=list(handles.replanner.plans))
    else:  # no replanning: the first plan's identity warp, τ_i = γ_i
        K = len(gamma)
        out.update(target_time=gamma.copy(), warp=np.tile([0.0, 0.0, 1.0], (K, 1)),
                   replans=[])
    return out

