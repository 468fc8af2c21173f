"""Typed mission scenarios: dataclasses read from YAML with ``yaml_load_typed``, and validation.

A scenario holds everything a mission needs: the target's path and its true (unknown to the
UAVs) speed profile, the fleet with its limits, the planner's options (Problem 1), the network,
the coordination gains (Eq. 13/14), the leaders' pace law (Eq. 23), the tracker (Problem 2) and
the simulator. It follows the pattern of Drake's ``examples/hardware_sim``: one dataclass tree,
loaded by :func:`load_scenario` (through :mod:`drake_mon.scenario.typed_yaml`: UTF-8, no duplicate or
unknown keys, types as ``yaml_load_typed`` reads them, each error naming the full field path),
then checked by :func:`validate_scenario`, which raises :class:`~drake_mon.util.errors.ScenarioError`
naming the field at fault. Each dataclass states the rules of its fields in its ``validate``
method (see :mod:`drake_mon.scenario.validation`); every number must be finite whatever its rule.

Bounds beyond any mission of this model (:mod:`drake_mon.scenario.limits`) keep the
arithmetic on the inputs finite and the work a run asks for bounded.

The package's face: each section lives in its own module — :mod:`~drake_mon.scenario.target`,
:mod:`~drake_mon.scenario.vehicles`, :mod:`~drake_mon.scenario.planner`,
:mod:`~drake_mon.scenario.network`, :mod:`~drake_mon.scenario.control` (coordination and
tracker), :mod:`~drake_mon.scenario.monitoring`, :mod:`~drake_mon.scenario.simulator`,
:mod:`~drake_mon.scenario.faults`, :mod:`~drake_mon.scenario.flight` — the whole
:class:`Scenario` in :mod:`~drake_mon.scenario.mission`, reading and writing in
:mod:`~drake_mon.scenario.loading`; every name is imported from here.

Units: metres, seconds, radians throughout. Vehicle indices in arrays are 0-based in the order
of ``vehicles``; the YAML refers to vehicles by ``name``.
"""

import typing

from drake_mon.scenario import typed_yaml
from drake_mon.scenario.control import CoordinationConfig, TrackerConfig
from drake_mon.scenario.faults import FaultConfig, validate_faults
from drake_mon.scenario.flight import FixedWingConfig, WindConfig, validate_flight
from drake_mon.scenario.horizon import longest, slowest_pace
from drake_mon.scenario.limits import (
    MAX_ANGLE, MAX_CURVATURE, MAX_DELAY, MAX_DELAY_WORK, MAX_EVENTS, MAX_FIT_VALUES, MAX_GAIN,
    MAX_GRAPH_VALUES, MAX_INTERCEPTS, MAX_LENGTH, MAX_LOG_VALUES, MAX_PLANNER_VARIABLES,
    MAX_RATE, MAX_REALTIME_SECONDS, MAX_SEED, MAX_SELECTION_PRODUCT, MAX_SELECTION_VALUES,
    MAX_SPEED, MAX_STEPS, MAX_TIME, MAX_TURN_RATE, MIN_ACCURACY, MIN_DURATION,
    MIN_FIT_SENSOR_PERIODS, MIN_SPEED)
from drake_mon.scenario.loading import (load_scenario, parse_scenario, scenario_from_dict,
                                        scenario_to_dict, validate_scenario)
from drake_mon.scenario.mission import Scenario
from drake_mon.scenario.monitoring import TRIGGERS, MonitoringConfig
from drake_mon.scenario.network import DELAY_DISTRIBUTIONS, DelayConfig, GraphEpoch, NetworkConfig
from drake_mon.scenario.planner import PlannerConfig
from drake_mon.scenario.simulator import validate_simulator
from drake_mon.scenario.target import PathConfig, PathSegment, SpeedChange, TargetConfig
from drake_mon.scenario.validation import Fields, fmt, validate
from drake_mon.scenario.vehicles import VehicleConfig, VehicleLimits

Optional = typing.Optional

__all__ = [
    "Scenario", "load_scenario", "parse_scenario", "validate_scenario", "scenario_to_dict",
    "scenario_from_dict",
    "PathSegment", "PathConfig", "SpeedChange", "TargetConfig", "VehicleConfig",
    "VehicleLimits", "PlannerConfig", "GraphEpoch", "DelayConfig", "NetworkConfig",
    "CoordinationConfig", "TrackerConfig", "MonitoringConfig", "FaultConfig", "WindConfig",
    "FixedWingConfig",
    "MAX_LENGTH", "MAX_TIME", "MAX_ANGLE", "MIN_SPEED", "MAX_SPEED", "MAX_TURN_RATE",
    "MAX_CURVATURE", "MIN_DURATION", "MAX_RATE", "MAX_GAIN", "MAX_DELAY",
    "DELAY_DISTRIBUTIONS", "MAX_SELECTION_VALUES", "MAX_SELECTION_PRODUCT", "MAX_DELAY_WORK",
    "MAX_SEED", "MAX_EVENTS", "MAX_STEPS", "MAX_LOG_VALUES", "MAX_GRAPH_VALUES",
    "MAX_PLANNER_VARIABLES", "MIN_ACCURACY", "MAX_REALTIME_SECONDS", "MAX_FIT_VALUES",
    "MIN_FIT_SENSOR_PERIODS", "MAX_INTERCEPTS", "TRIGGERS",
]
