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

This module builds the diagram; the run is :mod:`drake_mon.mission.run` (:class:`Mission`,
:func:`simulate`), the initial state :mod:`drake_mon.mission.initial`, the reuse keys
:mod:`drake_mon.mission.reuse` and the log collection :mod:`drake_mon.mission.collect`
(all re-exported by :mod:`drake_mon.mission`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, VectorLogSink

from drake_mon.mission.flight import add_flight
from drake_mon.path import TargetModel
from drake_mon.scenario import Scenario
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
"""The fleet size from which "auto" flies the vectorized blocks: the size at which the
vectorized blocks' run time falls below the symbolic ones' (benchmarks/RESULTS.md,
"Issue 22")."""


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
    model = TargetModel(scenario.target)
    builder = DiagramBuilder()

    # Add the target, then (_add_fleet) the tracker, the UAVs and the fleet's timing.
    target = Target("target", model).add_to(builder)
    monitoring = scenario.monitoring
    replans = coordination and monitoring is not None and monitoring.replan
    # With replanning the trackers read the plan from the Replanner (drake_mon.replanning).
    from drake_mon.scenario.faults import handover_plan
    handovers = [(h["channel"], h["from"], h["to"]) for h in handover_plan(scenario)] \
        if coordination else []
    if handovers and engine == "vectorized":
        raise ValueError("a hand-over of the leader's role needs engine 'symbolic' or 'auto'")
    timing, tracker, uav, command, flight = _add_fleet(
        builder, scenario, plan, coordination=coordination, handovers=handovers,
        replans=replans, engine=engine, seed=seed, t_end=t_end)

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


def _add_fleet(builder, scenario: Scenario, plan, *, coordination: bool, handovers,
               replans: bool, engine: str, seed: int, t_end: float):
    """The tracker, the vehicles (the paper's UAVs, or the flight blocks of
    :mod:`drake_mon.mission.flight` for wind or a fixed-wing model) and the fleet's timing
    (Eq. 13, or γ_i(t) = t without ``coordination``), connected. Returns (timing, tracker,
    uav, the port of the applied (v, ω), the flight blocks or None)."""
    n, leaders, c = scenario.n, scenario.leaders, scenario.coordination
    # Wind or a fixed-wing model: the vehicles of drake_mon.mission.flight (built last).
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
    return timing, tracker, uav, command, flight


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
