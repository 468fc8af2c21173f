"""The flight part of a mission diagram: the wind, the vehicle model and the tracking law that
flies it, for scenarios with a ``wind`` section or ``vehicle_model: fixed_wing``
(:mod:`drake_mon.scenario.flight`). A scenario without them is wired by
:func:`drake_mon.mission.diagram.build_mission_diagram` exactly as the paper's (no system of
this module is built).

    wind (WindField) ─ wind ─> uav ─ ground_velocity, air_velocity ─> wind_estimator
    tracker ─ reference ─> tracker_in_wind <─ wind_estimate ─ wind_estimator
    tracker_in_wind ─ command (v, ω) ─> uav                          (Dubins in wind)
    tracker_in_wind ─ command ─> bank_mapping ─ autopilot_command ─> uav    (fixed wing)

In still air a fixed-wing mission keeps the Tracker's own command (the still-air Kanayama
law) and a zero wind. Systems: :mod:`drake_mon.systems.wind`,
:mod:`drake_mon.systems.fixed_wing`, :class:`drake_mon.systems.uav.UavInWind`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource

from drake_mon.scenario.flight import calm
from drake_mon.systems.fixed_wing import STATE, BankMapping, FixedWingUav, bank_command
from drake_mon.systems.uav import UavInWind
from drake_mon.systems.wind import TrackerInWind, WindEstimator, WindField


@dataclasses.dataclass
class Flight:
    """The flight blocks of a mission diagram and the ports the logs read."""

    uav: object
    """UavInWind or FixedWingUav (ports ``pose``, …: see their docstrings)."""
    wind: WindField | None
    estimator: WindEstimator | None
    command: object
    """The output port of the tracking law's (v, ω) (logged as ``uav_command``)."""
    logs: dict
    """Log name → output port (``wind``, ``wind_estimate``, ``air_state``)."""


def steady_wind(scenario) -> np.ndarray:
    """(2,) the steady wind [m/s] (zeros in still air)."""
    return np.zeros(2) if calm(scenario.wind) else np.asarray(scenario.wind.steady(), float)


def add_flight(builder, scenario, tracker, gamma_dot, seed: int, t_end: float) -> Flight:
    """Adds the flight blocks (module docstring) between ``tracker`` and the vehicles;
    ``gamma_dot`` is the fleet's γ̇ output port, ``seed`` seeds the gusts, which cover
    [0, t_end] [s]."""
    n = scenario.n
    fixed_wing = scenario.vehicle_model == "fixed_wing"
    logs = {}
    wind = estimator = None
    if fixed_wing:
        uav = FixedWingUav("uav", n, scenario.fixed_wing).add_to(builder)
        logs["air_state"] = uav.GetOutputPort("air_state")
    else:
        uav = UavInWind("uav", n).add_to(builder)
    if calm(scenario.wind):
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(2 * n)))
        zero.set_name("wind")
        builder.Connect(zero.get_output_port(), uav.GetInputPort("wind"))
        command = tracker.GetOutputPort("command")
    else:
        wind = WindField("wind", scenario, seed, t_end).add_to(builder)
        builder.Connect(wind.GetOutputPort("wind"), uav.GetInputPort("wind"))
        estimator = WindEstimator("wind_estimator", n,
                                  scenario.wind.estimator_time_constant).add_to(builder)
        for port in ("ground_velocity", "air_velocity"):
            builder.Connect(uav.GetOutputPort(port), estimator.GetInputPort(port))
        law = TrackerInWind("tracker_in_wind", scenario.tracker, scenario.limits,
                            n).add_to(builder)
        builder.Connect(tracker.GetOutputPort("reference"), law.GetInputPort("reference"))
        builder.Connect(estimator.GetOutputPort("wind_estimate"),
                        law.GetInputPort("wind_estimate"))
        builder.Connect(uav.GetOutputPort("pose"), law.GetInputPort("pose"))
        command = law.GetOutputPort("command")
        builder.Connect(gamma_dot, law.GetInputPort("gamma_dot"))
        logs["wind"] = wind.GetOutputPort("wind")
        logs["wind_estimate"] = estimator.GetOutputPort("wind_estimate")
    if fixed_wing:
        mapping = BankMapping("bank_mapping", n, scenario.fixed_wing, scenario.limits)
        m_in, m_out = mapping.add_to(builder)
        builder.Connect(command, m_in["command"])
        builder.Connect(uav.GetOutputPort("air_state"), m_in["air_state"])
        builder.Connect(m_out["autopilot_command"], uav.GetInputPort("autopilot_command"))
    else:
        builder.Connect(command, uav.GetInputPort("command"))
    builder.Connect(uav.GetOutputPort("pose"), tracker.GetInputPort("pose"))
    return Flight(uav, wind, estimator, command, logs)


def initial_states(scenario, plan, offsets=None) -> np.ndarray:
    """(n, 3) Dubins or (n, 5) fixed-wing initial states: the planned start position, the
    heading of the planned air-relative velocity ṗ(0) − w̄ (the ground course in still air),
    plus the scenario's pose offsets; the fixed wing at the airspeed ‖ṗ(0) − w̄‖ and the bank
    of the planned air-relative turn rate (both saturated to the limits)."""
    w = steady_wind(scenario)
    p0 = plan.evaluate([0.0], 0)[:, 0]
    d0 = plan.evaluate([0.0], 1)[:, 0] - w
    if offsets is None:
        offsets = np.array([v.initial_pose_offset for v in scenario.vehicles], float)
    pose = np.column_stack([p0[:, 0], p0[:, 1], np.arctan2(d0[:, 1], d0[:, 0])]) + offsets
    if scenario.vehicle_model != "fixed_wing":
        return pose
    dd0 = plan.evaluate([0.0], 2)[:, 0]
    speed = np.linalg.norm(d0, axis=1)
    omega = (d0[:, 0] * dd0[:, 1] - d0[:, 1] * dd0[:, 0]) / np.maximum(speed, 1e-9) ** 2
    lim, fw = scenario.limits, scenario.fixed_wing
    out = np.zeros((scenario.n, STATE))
    out[:, :3] = pose
    for i in range(scenario.n):
        v, phi = bank_command((speed[i], omega[i]), min(max(speed[i], lim.v_min), lim.v_max),
                              fw, lim)
        out[i, 3:] = [phi, v]
    return out


def set_initial(scenario, plan, flight: Flight, context_of) -> None:
    """The vehicles' initial states (:func:`initial_states`) and the wind estimate at the
    steady wind; ``context_of(block)`` gives a block's context."""
    states = initial_states(scenario, plan)
    if isinstance(flight.uav, FixedWingUav):
        flight.uav.set_states(context_of(flight.uav), states)
    else:
        flight.uav.set_poses(context_of(flight.uav), states)
    if flight.wind is not None:
        flight.wind.set_initial(context_of(flight.wind), flight.wind.first)
    if flight.estimator is not None:
        flight.estimator.set_state(context_of(flight.estimator),
                                   np.tile(steady_wind(scenario), scenario.n))


def replay(scenario, flight: Flight, seed: int) -> None:
    """Gives the wind the gusts of ``seed`` for the next run (:meth:`Mission.reset`)."""
    if flight.wind is not None:
        flight.wind.replay(scenario, seed)

