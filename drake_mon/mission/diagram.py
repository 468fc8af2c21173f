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
horizon of :mod:`drake_mon.mission.horizon` (t_final, or by default t_f and on until every γ_i has
passed its intercept) and returns a :class:`MissionLog`; :class:`Mission` holds the built
diagram, its simulator and context for callers that drive the simulation themselves (events
that change the mission, a tracker whose plan changes at an event).

Signals (all names are port names; n vehicles, n_l leaders):

    target_timers.gamma_t_sample (3 n_l) ─> pace.gamma_t_sample
    coordination.gamma ─> leaders (MatrixGain) ─> pace.gamma;  pace.gamma_dot_d ─> coordination
    coordination.{gamma, gamma_dot} ─> network ─ messages ─> coordination.messages
    coordination.{gamma, gamma_dot} ─> tracker ─ command ─> uav ─ pose ─> tracker.pose

Python runs while the diagram is built (the sequences of the sensors and of the network are
computed then, for the longest the run can last) and, during the simulation, only in the
vectorized blocks (``engine``: from :data:`VECTORIZED_FROM` vehicles on, one numpy call per
block and evaluation for the whole fleet) and the default horizon's monitor past t_f (one
port evaluation and one comparison per step).

A built :class:`Mission` is re-run with :meth:`Mission.reset` (another seed, sequences,
initial conditions; with the vectorized blocks other gains, limits and plan of the same
shape) and gives a fresh build's log bit for bit; :func:`simulate` reuses the diagrams of
earlier calls by their :func:`shape_key`.
"""

from __future__ import annotations

import dataclasses
import time as _time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, VectorLogSink

from drake_mon.mission import horizon
from drake_mon.mission.flight import add_flight, replay as replay_wind
from drake_mon.mission.flight import set_initial as set_flight_initial
from drake_mon.util.errors import StageError
from drake_mon.mission.log import MissionLog
from drake_mon.path import TargetModel
from drake_mon.util.progress import SimulationBar
from drake_mon.scenario import Scenario, scenario_to_dict
from drake_mon.scenario.flight import flies_paper_model
from drake_mon.systems.coordination import NominalTiming, TimeCoordination
from drake_mon.systems.delivery import NetworkDelivery
from drake_mon.systems.network import GraphProcess
from drake_mon.systems.pace import PacePI
from drake_mon.systems.sequence import Sequence
from drake_mon.systems.target import Target
from drake_mon.systems.target_estimator import timing_samples
from drake_mon.systems.target_timer import TargetSensor, measurement_track
from drake_mon.systems.tracker import Tracker
from drake_mon.systems.uav import Uav
from drake_mon.systems.vectorized import (VectorizedTimeCoordination, VectorizedTracker,
                                          VectorizedUav)

SENSOR_STREAM = 10  # noise stream of leader ℓ's sensor: SENSOR_STREAM + ℓ
HANDOVER_STREAM = 1000  # noise stream of vehicle i's sensor when it takes over: + i

ENGINES = ("auto", "symbolic", "vectorized")
"""How the per-vehicle blocks (tracker, UAVs, time coordination) are evaluated: "symbolic"
(SymbolicVectorSystems, Drake's C++ expression interpreter), "vectorized" (one numpy
LeafSystem per block for the whole fleet, :mod:`drake_mon.systems.vectorized`) or "auto":
vectorized from :data:`VECTORIZED_FROM` vehicles on. Both evaluate the same law functions."""

VECTORIZED_FROM = 10
"""The fleet size from which "auto" flies the vectorized blocks (benchmarks/RESULTS.md,
"Issue 22": the 150 s formation mission in one process at load 4–5, symbolic vs vectorized,
n = 3 0.90 vs 2.35 s, n = 10 2.20 vs 2.36 s, n = 30 7.85 vs 3.67 s)."""


def resolve_engine(engine: str, n: int) -> str:
    """"symbolic" or "vectorized" for ``engine`` (one of :data:`ENGINES`) and n vehicles."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine == "auto":
        return "vectorized" if n >= VECTORIZED_FROM else "symbolic"
    return engine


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
    roles: object = None
    """The replayed roles of the hand-overs (a Sequence; None without a hand-over)."""
    flight: object = None
    """The flight blocks (drake_mon.mission.flight) of a scenario with wind or a fixed-wing
    model; None for the paper's Dubins car in still air."""


def leader_sensors(scenario: Scenario, model: TargetModel, seed: int) -> list:
    """The TargetSensor of each leader (leader ℓ draws its noise from SENSOR_STREAM + ℓ)."""
    from drake_mon.scenario.faults import blind
    t = scenario.target
    return [TargetSensor(model, t.sensor_rate, t.sensor_noise, seed, SENSOR_STREAM + ell,
                         t.sensor_smoothing, blind(scenario, i))
            for ell, i in enumerate(scenario.leaders)]


def sensor_samples(scenario: Scenario, model: TargetModel, seed: int, t_end: float,
                   timers=None, estimate: bool = False):
    """(K, 3 n_l) what the leaders' channels read of the target over [0, t_end]
    (:func:`~drake_mon.systems.target_estimator.timing_samples` of ``target.estimator``) from
    the measured γ_t of leader ℓ's sensor (``timers``: :func:`leader_sensors`; NaN while it
    is lost) and, from a hand-over on (:func:`drake_mon.scenario.faults.handover_plan`), of
    the sensor of the follower that took leader ℓ's role in channel ℓ (its own noise stream
    HANDOVER_STREAM + i). ``estimate``: return (samples, the Kalman estimate (K, 6) or None
    for "alpha_beta") instead."""
    from drake_mon.scenario.faults import blind, handover_plan
    timers = leader_sensors(scenario, model, seed) if timers is None else timers
    measurements = measurement_track(timers, t_end)
    t = scenario.target
    for h in handover_plan(scenario):
        own = TargetSensor(model, t.sensor_rate, t.sensor_noise, seed,
                           HANDOVER_STREAM + h["to"], t.sensor_smoothing,
                           blind(scenario, h["to"])).measurement_sequence(t_end)
        k = timers[0].sample_times(t_end) >= h["at"] - 1e-9
        measurements[k, h["channel"]] = own[k]
    out = timing_samples(t, timers, t_end, measurements)
    return out if estimate else out[0]


def handover_roles(scenario: Scenario, t_end: float):
    """(period, (K, n_h) role values 0 → 1 at each hand-over's time) on the sensor grid."""
    from drake_mon.scenario.faults import handover_plan
    period = 1.0 / scenario.target.sensor_rate
    times = np.arange(int(np.floor(t_end / period + 1e-9)) + 1) * period
    plan = handover_plan(scenario)
    return period, np.column_stack([(times >= h["at"] - 1e-9).astype(float) for h in plan])


def _leader_pick(builder, scenario: Scenario, handovers):
    """The leaders' γ_i for their pace laws: a MatrixGain, or with a hand-over (ℓ, a, b) a
    law γ_ℓ = (1 − r) γ_a + r γ_b of the ``role`` r (a later hand-over of channel ℓ blends
    the law so far into its own b's γ). Returns (input port gamma, output port,
    role input port or None)."""
    n, leaders = scenario.n, scenario.leaders
    if not handovers:
        pick = builder.AddSystem(MatrixGain(np.eye(n)[leaders]))
        pick.set_name("leaders")
        return pick.get_input_port(), pick.get_output_port(), None
    from drake_mon.systems.block import SymbolicBlock, variables
    gamma = variables("leaders/gamma", n)
    role = variables("leaders/role", len(handovers))
    out = [gamma[i] + 0.0 for i in leaders]
    held = list(leaders)  # a chain of hand-overs: each blends from the channel's holder
    for h, (c, a, b) in enumerate(handovers):
        out[c] = (1.0 - role[h]) * (gamma[a] if held[c] == leaders[c] else out[c]) \
            + role[h] * gamma[b]
        held[c] = b
    block = SymbolicBlock("leaders", inputs={"gamma": gamma, "role": role},
                          outputs={"gamma": out}).add_to(builder)
    return (block.GetInputPort("gamma"), block.GetOutputPort("gamma"),
            block.GetInputPort("role"))


def build_mission_diagram(scenario: Scenario, plan, *, seed: int | None = None,
                          coordination: bool = True, t_end: float | None = None,
                          engine: str = "auto"):
    """The mission Diagram and the handles of its blocks.

    With ``coordination=False`` every vehicle flies its plan's nominal timing γ_i(t) = t
    (no network, no pace law): the ablation of the paper's Fig. 6.

    Args:
        scenario: the Scenario.
        plan: the Plan the Tracker follows.
        seed: the seed of the network and the sensors (default: ``scenario.random_seed``).
        coordination: False flies the nominal timing.
        t_end: the sensor and network sequences cover [0, t_end] [s] (default: the longest
            the scenario's run can last, ``scenario.longest_duration()``: its t_final, or
            without one the longest default run of :func:`drake_mon.scenario.horizon.longest`).
        engine: how the tracker, UAVs and time coordination are evaluated (:data:`ENGINES`).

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
    target = Target("target", model).add_to(builder)
    monitoring = scenario.monitoring
    replans = coordination and monitoring is not None and monitoring.replan
    # With replanning the trackers read the plan from the Replanner (drake_mon.replanning).
    from drake_mon.scenario.faults import handover_plan
    handovers = [(h["channel"], h["from"], h["to"]) for h in handover_plan(scenario)] \
        if coordination else []
    if handovers and engine == "vectorized":
        raise ValueError("a hand-over of the leader's role needs engine 'symbolic' or 'auto'")
    # Wind or a fixed-wing model: the vehicles of drake_mon.mission.flight (built below).
    paper_model = flies_paper_model(scenario)
    if resolve_engine(engine, n) == "vectorized" and not handovers:
        tracker = VectorizedTracker("tracker", plan, scenario.tracker, scenario.limits,
                                    switchable=replans).add_to(builder)
        if paper_model:
            uav = VectorizedUav("uav", n).add_to(builder)
        coordination_block = VectorizedTimeCoordination
    else:
        tracker = Tracker("tracker", plan, scenario.tracker, scenario.limits,
                          vehicles=range(n), switchable=replans).add_to(builder)
        if paper_model:
            uav = Uav("uav", n).add_to(builder)
        coordination_block = TimeCoordination
    if coordination and handovers:
        timing = TimeCoordination("coordination", n, leaders, c, handovers).add_to(builder)
    elif coordination:
        timing = coordination_block("coordination", n, leaders, c).add_to(builder)
    else:
        timing = NominalTiming("coordination", n).add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), tracker.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), tracker.GetInputPort("gamma_dot"))
    flight = None
    if paper_model:
        builder.Connect(tracker.GetOutputPort("command"), uav.GetInputPort("command"))
        builder.Connect(uav.GetOutputPort("pose"), tracker.GetInputPort("pose"))
        command = tracker.GetOutputPort("command")
    else:
        flight = add_flight(builder, scenario, tracker, timing.GetOutputPort("gamma_dot"),
                            seed, t_end)
        uav, command = flight.uav, flight.command

    # Add the network and the leaders' sensors and pace law.
    network = delivery = sensors = pace = replanner = target_time = roles = None
    timers = []
    if coordination:
        network, delivery, timers, sensors, pace, roles = _add_network_and_pace(
            builder, scenario, model, timing, seed, t_end, connect_sensors=not replans,
            handovers=handovers)
    if replans:  # the Replanner and the warp between the sensors and the pace law
        replanner, target_time = _add_replanner(builder, scenario, plan, timing, sensors,
                                                pace, tracker, uav)

    if flight is not None and replanner is not None and flight.estimator is not None \
            and replanner.HasInputPort("wind_estimate"):  # windows planned for the estimate
        builder.Connect(flight.estimator.GetOutputPort("wind_estimate"),
                        replanner.GetInputPort("wind_estimate"))

    # Add the logs.
    logs = _add_logs(builder, scenario, timing, uav, command, target, pace, sensors,
                     replanner, target_time, tracker, flight)

    diagram = builder.Build()
    diagram.set_name(f"mission:{scenario.name}")
    handles = MissionHandles(target, timing, tracker, uav, network, delivery, timers, sensors,
                             pace, logs, coordination, t_end, replanner, target_time, roles,
                             flight)
    return diagram, handles


def _add_network_and_pace(builder, scenario: Scenario, model, timing, seed: int, t_end: float,
                          connect_sensors: bool = True, handovers=()):
    """The NetworkDelivery of the graph process between the timing's outputs and its
    ``messages``, and the leaders' sensor samples feeding their PacePI, whose γ̇_d drives the
    timing (and the roles of the ``handovers``). Returns (network, delivery, timers,
    sensors, pace, roles)."""
    n, leaders = scenario.n, scenario.leaders
    network = GraphProcess.of(scenario, seed)
    delivery = NetworkDelivery("network", network, t_end, scenario.network.delivery,
                               scenario.network.delay, seed=seed).add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), delivery.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), delivery.GetInputPort("gamma_dot"))
    builder.Connect(delivery.GetOutputPort("messages"), timing.GetInputPort("messages"))

    timers = leader_sensors(scenario, model, seed)
    samples, estimate = sensor_samples(scenario, model, seed, t_end, timers, estimate=True)
    sensors = Sequence("target_timers", 1.0 / scenario.target.sensor_rate, samples,
                       "gamma_t_sample").add_to(builder)
    monitoring = scenario.monitoring
    if estimate is not None and monitoring is not None and monitoring.miss_share is not None:
        # the Kalman covariance (P_γγ, P_γr, P_rr) for the Replanner's predicted_miss trigger
        sensors.covariance = Sequence("target_covariance", 1.0 / scenario.target.sensor_rate,
                                      np.ascontiguousarray(estimate[:, 3:]),
                                      "gamma_t_covariance").add_to(builder)
    pace = PacePI("pace", scenario.coordination, len(leaders)).add_to(builder)
    pick_in, pick_out, role_in = _leader_pick(builder, scenario, handovers)
    builder.Connect(timing.GetOutputPort("gamma"), pick_in)
    builder.Connect(pick_out, pace.GetInputPort("gamma"))
    role = None
    if handovers:  # the role of each hand-over, replayed (0 → 1 at its time)
        period, roles = handover_roles(scenario, t_end)
        role = Sequence("handover", period, roles, "role").add_to(builder)
        builder.Connect(role.GetOutputPort("role"), role_in)
        builder.Connect(role.GetOutputPort("role"), timing.GetInputPort("role"))
    if connect_sensors:  # (with replanning, through the warp: _add_replanner)
        builder.Connect(sensors.GetOutputPort("gamma_t_sample"),
                        pace.GetInputPort("gamma_t_sample"))
    builder.Connect(pace.GetOutputPort("gamma_dot_d"), timing.GetInputPort("gamma_dot_d"))
    if getattr(timing, "feedforward", False):
        builder.Connect(pace.GetOutputPort("rate_offset"), timing.GetInputPort("rate_offset"))
    return network, delivery, timers, sensors, pace, role


def _add_replanner(builder, scenario, plan, timing, sensors, pace, tracker, uav):
    """The Replanner and the warp (drake_mon.replanning) between the sensors and the pace
    law; returns (replanner, the ``target_time`` port)."""
    from drake_mon.systems.warp_law import warp_law_block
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
    if scenario.monitoring.miss_share is not None:
        builder.Connect(uav.GetOutputPort("pose"), replanner.GetInputPort("pose"))
        builder.Connect(tracker.GetOutputPort("reference"), replanner.GetInputPort("reference"))
        if getattr(sensors, "covariance", None) is not None:
            builder.Connect(sensors.covariance.GetOutputPort("gamma_t_covariance"),
                            replanner.GetInputPort("gamma_t_covariance"))
    return replanner, warp.GetOutputPort("target_time")


def _add_logs(builder, scenario: Scenario, timing, uav, command, target, pace, sensors,
              replanner=None, target_time=None, tracker=None, flight=None) -> dict:
    """One VectorLogSink per fleet-wide signal at ``scenario.log_rate``; name -> sink.
    ``command`` is the port of the vehicles' (v, ω) as applied by the tracking law."""
    period = 1.0 / scenario.log_rate
    logs = {}

    def log(name, port):
        sink = builder.AddSystem(VectorLogSink(port.size(), period))
        sink.set_name(f"log/{name}")
        builder.Connect(port, sink.get_input_port())
        logs[name] = sink

    log("gamma", timing.GetOutputPort("gamma"))
    log("gamma_dot", timing.GetOutputPort("gamma_dot"))
    log("uav_state", uav.GetOutputPort("pose"))
    log("uav_command", command)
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
    if flight is not None:
        for name, port in flight.logs.items():
            log(name, port)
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
    if handles.flight is None:
        handles.uav.set_poses(sub(handles.uav), initial_poses(scenario, plan))
    else:
        set_flight_initial(scenario, plan, handles.flight, sub)
    handles.target.set_state(sub(handles.target), [0.0])
    if handles.pace is not None:
        handles.pace.set_state(sub(handles.pace), handles.pace.initial_state())
    if handles.sensors is not None:
        handles.sensors.set_initial(sub(handles.sensors), np.concatenate(
            [timer.initial_sample(0.0)[0] for timer in handles.timers]))
    if handles.delivery is not None:
        handles.delivery.set_initial(sub(handles.delivery), gamma0, np.ones(scenario.n))
    if handles.roles is not None:
        handles.roles.set_initial(sub(handles.roles), np.zeros(handles.roles.size))


def graph_history(network: GraphProcess | None, n: int, t_end: float):
    """(graph_times, graph_links, graph_pairs): the times at which the working links changed
    (the first 0), the pairs ever linked over [0, t_end] (L, 2), and which of them are linked
    from each change (M, L) bool (the mission log's graph history, :mod:`drake_mon.mission.log`).

    Reconstructed from the network's pure function of (seed, update index), so nothing is
    recorded during the simulation.
    """
    if network is None:
        return np.zeros(1), np.zeros((1, 0), bool), np.zeros((0, 2), np.int64)
    times = network.update_times(t_end)
    links = network.link_sequence(len(times))
    changed = np.ones(len(times), bool)
    changed[1:] = np.any(links[1:] != links[:-1], axis=1)
    used = np.flatnonzero(links.any(axis=0))
    pairs = np.stack([network.pairs[0][used], network.pairs[1][used]], axis=1)
    return times[changed], links[changed][:, used], pairs.astype(np.int64)


class Mission:
    """A built mission: its Diagram, handles, Simulator and Context, initial conditions set.

    ``run()`` flies the run (:func:`drake_mon.mission.horizon.fly`) and returns its log. ``t_final``
    (default: the scenario's) ends the run there; None flies the default horizon: t_f, then
    on until every γ_i has passed its intercept by Δ/4, watched by a Simulator monitor on the
    fleet's γ (the ``gamma`` output of ``coordination``), at most until
    :func:`drake_mon.scenario.horizon.longest`. The sensor and network sequences are computed for the
    longest the run can last. Callers that need more (events that change the mission, a
    termination condition of their own) can use ``simulator`` directly before ``run``; a
    monitor of their own needs an explicit ``t_final`` (the default horizon sets its own past
    t_f and clears it at the end).
    """

    def __init__(self, scenario: Scenario, plan, *, seed: int | None = None,
                 coordination: bool = True, t_final: float | None = None,
                 engine: str = "auto"):
        self.scenario, self.plan = scenario, plan
        self.seed = scenario.random_seed if seed is None else int(seed)
        self.t_final = scenario.t_final if t_final is None else float(t_final)
        self.coordination = bool(coordination)
        self.engine = resolve_engine(engine, scenario.n)
        t_end = scenario.longest_duration() if self.t_final is None else self.t_final
        self.diagram, self.handles = build_mission_diagram(
            scenario, plan, seed=self.seed, coordination=coordination, t_end=t_end,
            engine=self.engine)
        self.shape = shape_key(scenario, plan, coordination=self.coordination,
                               t_final=self.t_final, engine=self.engine)
        self.simulator = Simulator(self.diagram)
        ApplySimulatorConfig(scenario.simulator, self.simulator)
        self.context = self.simulator.get_mutable_context()
        set_initial_conditions(scenario, plan, self.diagram, self.handles, self.context)
        self.runs = 0

    def reset(self, scenario: Scenario | None = None, plan=None, *, seed: int | None = None,
              t_final: float | None = None):
        """Re-arms the built diagram for another run, as if it had just been built for
        ``scenario``, ``plan`` and ``seed`` (each default: the current one): the Context back
        to its defaults (``SetDefaultContext``) at t = 0, the logs emptied, the sensor and
        network sequences of the new seed (and noise, dropout, schedule) replayed, the
        vectorized blocks' gains and plan set as Context parameters, the initial conditions
        set. The log of the next run is that of a fresh build bit for bit.

        Raises ValueError when the new run needs another diagram (:func:`shape_key`: other
        vehicles, blocks, baked gains or plan, horizon, or a network linking other pairs)."""
        scenario = self.scenario if scenario is None else scenario
        plan = self.plan if plan is None else plan
        seed = scenario.random_seed if seed is None else int(seed)
        t_final = scenario.t_final if t_final is None else float(t_final)
        key = shape_key(scenario, plan, coordination=self.coordination, t_final=t_final,
                        engine=self.engine)
        if key != self.shape:
            raise ValueError("this run needs another mission diagram")
        h, context = self.handles, self.context
        if h.delivery is not None:
            network = GraphProcess.of(scenario, seed)
            h.delivery.set_network(network)  # raises ValueError (before any change) if not
            h.network = network
        if h.sensors is not None:
            model = TargetModel(scenario.target)
            h.timers = leader_sensors(scenario, model, seed)
            h.sensors.set_values(sensor_samples(scenario, model, seed, h.t_end, h.timers))
        if h.flight is not None:
            replay_wind(scenario, h.flight, seed)
        self.diagram.SetDefaultContext(context)
        context.SetTime(0.0)
        for sink in h.logs.values():
            sink.FindMutableLog(context).Clear()

        def sub(block):
            return self.diagram.GetMutableSubsystemContext(block.system, context)

        if self.engine == "vectorized":
            h.tracker.set_gains(sub(h.tracker), scenario.tracker, scenario.limits)
            h.tracker.set_plan(sub(h.tracker), plan)
            if self.coordination:
                h.coordination.set_gains(sub(h.coordination), scenario.coordination)
        set_initial_conditions(scenario, plan, self.diagram, h, context)
        self.scenario, self.plan, self.seed, self.t_final = scenario, plan, seed, t_final

    def run(self, progress: bool | None = None) -> MissionLog:
        """Flies the run and returns its log; ``log.ending`` says when and why it ended.
        Raises StageError when the state left the reals. ``progress``: see :func:`simulate`."""
        start = _time.perf_counter()
        self.simulator.Initialize()
        gamma = self.handles.coordination.GetOutputPort("gamma")
        t_max = self.scenario.longest_duration() if self.t_final is None else self.t_final
        what = "simulating" if self.handles.coordinated else "simulating without coordination"
        with SimulationBar(t_max, f"{self.scenario.name}: {what}",
                           self.handles.replanner, enabled=progress) as bar:
            on_step = bar.monitor if bar.active else None
            if self.scenario.monitoring is not None:
                ending = horizon.fly_monitoring(self.simulator, self.scenario,
                                                self.handles.target_time or gamma,
                                                self.t_final, on_step=on_step,
                                                replanner=self.handles.replanner)
            else:
                ending = horizon.fly(self.simulator, self.scenario, self.plan, gamma,
                                     self.t_final, on_step=on_step)
        wall = _time.perf_counter() - start
        self.runs += 1
        log = collect_log(self.scenario, self.handles, self.context, self.seed, ending.t_end,
                          wall)
        log.ending = ending
        _check_finite(log)
        return log


def simulate(scenario: Scenario, plan, *, seed: int | None = None, coordination: bool = True,
             t_final: float | None = None, engine: str = "auto",
             reuse: bool = True, progress: bool | None = None) -> MissionLog:
    """Simulates the mission with Drake's Simulator and returns its log.

    ``seed`` (default: the scenario's) seeds the sensor noise and the network; the same seed
    gives the same log bit for bit. ``coordination=False`` flies the nominal timing.
    ``t_final`` (default: the scenario's) ends the run at that time; None flies the default
    horizon of :mod:`drake_mon.mission.horizon` (at least t_f, then on until every vehicle's virtual
    time has passed its intercept). The log's ``ending`` says when and why the run ended.
    ``engine``: :data:`ENGINES`. ``progress``: a bar of the simulated time on stderr (None: as
    :mod:`drake_mon.util.progress` is configured, off unless the command line turned it on); it
    does not change the run.

    With ``reuse`` (the default) the diagram of an earlier call of the same shape
    (:func:`shape_key`) is re-armed (:meth:`Mission.reset`) instead of built again: the
    same log bit for bit, without the build, and nothing new for pydrake to keep
    (:data:`REUSED` missions are kept, the oldest dropped first; a mission in use is out of
    the store, so threads never share one). A mission that replans is always built afresh.
    """
    t_final = scenario.t_final if t_final is None else float(t_final)
    engine = resolve_engine(engine, scenario.n)
    if not reuse or _replans(scenario, coordination):  # a Replanner keeps records: fresh
        return Mission(scenario, plan, seed=seed, coordination=coordination,
                       t_final=t_final, engine=engine).run(progress=progress)
    key = shape_key(scenario, plan, coordination=coordination, t_final=t_final,
                    engine=engine)
    mission = _REUSABLE.pop(key, None)
    if mission is not None:
        try:
            mission.reset(scenario, plan, seed=seed, t_final=t_final)
        except ValueError:  # a network linking other pairs: a diagram of its own
            mission = None
    if mission is None:
        mission = Mission(scenario, plan, seed=seed, coordination=coordination,
                          t_final=t_final, engine=engine)
    try:
        return mission.run(progress=progress)
    finally:
        _REUSABLE[key] = mission  # most recently used last
        while len(_REUSABLE) > REUSED:
            _REUSABLE.pop(next(iter(_REUSABLE)))


REUSED = 4
"""How many built missions :func:`simulate` keeps for reuse (of distinct shapes)."""

_REUSABLE: dict = {}

_NOT_BUILT_IN = ("name", "description", "planner", "t_final", "d_safe", "random_seed")
"""Scenario fields the diagram does not hold (``t_final`` enters through the horizon)."""

_NOT_BUILT_IN_VEHICLE = ("initial_position", "initial_heading", "final_position",
                         "final_heading", "intercept_time", "intercept_heading",
                         "initial_gamma", "initial_pose_offset")
"""Vehicle fields the diagram does not hold (initial conditions are set, not built)."""

_REPLAYED = {"target": ("sensor_noise", "sensor_smoothing", "estimator",
                        "estimator_acceleration"),
             "network": ("topology", "schedule", "edge_probability", "dropout_probability"),
             "coordination": ("gamma_dot_max", "gamma_ddot_max")}
"""Fields that only change the replayed sequences (or the horizon, whose length is part of
the shape). Not γ̈_d,max: the rate-limited pace law clips its filter's rate to it."""

_PARAMETERS = {"coordination": ("a", "b", "k"), "tracker": ("k_x", "k_y", "k_theta"),
               "limits": ("v_min", "v_max", "omega_max")}
"""Fields that are Context parameters of the vectorized blocks (built into the symbolic)."""


def shape_key(scenario: Scenario, plan, *, coordination: bool = True,
              t_final: float | None = None, engine: str = "auto") -> str:
    """What a mission diagram is built from, as text: two runs with the same key fly the
    same diagram (:meth:`Mission.reset`). The scenario without the fields a run sets
    (seed, initial conditions, the sequences' noise and dropouts, and — with the vectorized
    blocks — the gains and limits), the plan (its shape only with the vectorized blocks,
    whose tracker reads it from a parameter), the horizon the sequences cover, the engine.
    A mission that replans (a Python Replanner with records of its own) is never reused."""
    import hashlib
    import json

    engine = resolve_engine(engine, scenario.n)
    data = scenario_to_dict(scenario)
    for k in _NOT_BUILT_IN:
        data.pop(k, None)
    for v in data["vehicles"]:
        for k in _NOT_BUILT_IN_VEHICLE:
            v.pop(k, None)
    fields = dict(_REPLAYED)
    if engine == "vectorized":
        for section, names in _PARAMETERS.items():
            fields[section] = fields.get(section, ()) + names
    for section, names in fields.items():
        for k in names:
            data[section].pop(k, None)
    horizon_end = scenario.longest_duration() if t_final is None else float(t_final)
    if engine == "vectorized" and not _replans(scenario, coordination):
        plan_part = [plan.n, plan.segments, plan.degree]
    else:
        digest = hashlib.sha256()
        for a in (plan.control_points, plan.segment_breaks):
            digest.update(np.ascontiguousarray(a, float).tobytes())
        plan_part = digest.hexdigest()
    key = json.dumps([data, plan_part, bool(coordination), repr(horizon_end), engine],
                     sort_keys=True)
    if _replans(scenario, coordination):
        key += f"#{id(object())}:{_time.perf_counter_ns()}"  # unique: never reused
    return key


def _replans(scenario, coordination: bool) -> bool:
    return bool(coordination and scenario.monitoring is not None and scenario.monitoring.replan)


def _check_finite(log: MissionLog) -> None:
    """A run whose state left the reals (a step too large for the gains: the validated
    inputs are all finite) is an error, not a mission; raises StageError naming when."""
    bad = ~(np.isfinite(log.uav_state).all(axis=(1, 2)) & np.isfinite(log.gamma).all(axis=1))
    if bad.any():
        raise StageError("simulation", f"the state became NaN or infinite at t = "
                         f"{log.t[np.argmax(bad)]:.3g} s (most likely at fault: "
                         "simulator.max_step_size, simulator.integration_scheme, the "
                         "coordination and tracker gains)")


def collect_log(scenario, handles, context, seed, t_end, wall) -> MissionLog:
    """The MissionLog of a simulated mission from its sinks (and the network's sequence);
    ``t_end`` [s] is when the run ended (the graph history covers [0, t_end])."""
    n = scenario.n

    def data(name):  # a copy: the log's storage is the Context's, emptied for a reuse
        return np.array(handles.logs[name].FindLog(context).data().T)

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
    graph_times, graph_links, graph_pairs = graph_history(handles.network, n, t_end)
    return MissionLog(
        t=t, gamma=data("gamma"), gamma_dot=data("gamma_dot"), chi_I=chi,
        gamma_dot_d=gamma_dot_d, gamma_t=gamma_t,
        uav_state=data("uav_state").reshape(K, n, 3),
        uav_command=data("uav_command").reshape(K, n, 2),
        target_position=data("target_position"), graph_times=graph_times,
        graph_links=graph_links, graph_pairs=graph_pairs, leaders=np.array(scenario.leaders, int),
        seed=seed, scenario=scenario_to_dict(scenario), coordination=coordination,
        saturation=saturation, pace_state=pace_state, wall_seconds=wall,
        **_monitoring_log(scenario, handles, data),
        **({} if handles.flight is None else {k: data(k) for k in handles.flight.logs}))


def _monitoring_log(scenario, handles, data) -> dict:
    """The monitoring arrays and the replans of a monitoring mission (nothing otherwise)."""
    if scenario.monitoring is None:
        return {}
    gamma = data("gamma")
    out = {"reference": data("reference")}
    if handles.replanner is not None:
        out.update(target_time=data("target_time"), warp=data("warp"),
                   replans=list(handles.replanner.records),
                   plans_flown=list(handles.replanner.plans),
                   faults=list(handles.replanner.faults))
    else:  # no replanning: the first plan's identity warp, τ_i = γ_i
        K = len(gamma)
        out.update(target_time=gamma.copy(), warp=np.tile([0.0, 0.0, 1.0], (K, 1)),
                   replans=[])
    return out

