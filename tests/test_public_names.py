"""The packages' faces: every name importable from ``drake_mon.scenario``,
``drake_mon.metrics``, ``drake_mon.cli``, ``drake_mon.analysis.delay``,
``drake_mon.systems.delivery`` and ``drake_mon.mission`` when each was one module stays
importable from there, and is the object its new module defines."""

from __future__ import annotations

import importlib

import pytest

SCENARIO = (
    "Scenario", "load_scenario", "parse_scenario", "validate_scenario", "scenario_to_dict",
    "scenario_from_dict", "PathSegment", "PathConfig", "SpeedChange", "TargetConfig",
    "VehicleConfig", "VehicleLimits", "PlannerConfig", "GraphEpoch", "DelayConfig",
    "NetworkConfig", "CoordinationConfig", "TrackerConfig", "MonitoringConfig", "FaultConfig",
    "WindConfig", "FixedWingConfig", "MAX_LENGTH", "MAX_TIME", "MAX_ANGLE", "MIN_SPEED",
    "MAX_SPEED", "MAX_TURN_RATE", "MAX_CURVATURE", "MIN_DURATION", "MAX_RATE", "MAX_GAIN",
    "MAX_DELAY", "DELAY_DISTRIBUTIONS", "MAX_SELECTION_VALUES", "MAX_SELECTION_PRODUCT",
    "MAX_DELAY_WORK", "MAX_SEED", "MAX_EVENTS", "MAX_STEPS", "MAX_LOG_VALUES",
    "MAX_GRAPH_VALUES", "MAX_PLANNER_VARIABLES", "MIN_ACCURACY", "MAX_REALTIME_SECONDS",
    "MAX_FIT_VALUES", "MIN_FIT_SENSOR_PERIODS", "MAX_INTERCEPTS", "TRIGGERS", "typed_yaml",
    "longest", "slowest_pace", "validate_faults", "validate_flight", "Fields", "fmt",
    "validate", "Optional")
"""The module-level names of ``drake_mon/scenario/__init__.py`` when it held every section
(its standard-library and third-party imports aside)."""

METRICS = (
    "evaluate_mission", "MissionMetrics", "OUTCOMES", "COORDINATED_TOLERANCE", "VERDICT_LISTS",
    "x_tc_norm", "coordination_error", "gamma_ddot", "tracking_error", "pairwise_distances",
    "intercepts", "assumption_bounds", "judge_intercept", "_closest_approach", "_crossing",
    "_wrap", "_bound", "_outside", "_listed", "_label", "_theorem1_section")
"""The names ``drake_mon.metrics`` gave when it was one module (the private ones the tests
read)."""

CLI = ("main", "build_parser", "headline", "check_output_dir", "check_output_file", "bounded",
       "version_text", "MAX_TIME", "_report", "_COMMANDS")
"""The names of ``drake_mon.cli`` that tests and users read (the run line's ``headline`` now
lives in :mod:`drake_mon.commands.run`)."""

DELAY = (
    "MAX_CERTIFIED_STATES", "TIME_VARYING_RATE", "DelaySystem", "delay_system",
    "pair_couplings", "characteristic_residual", "_eig", "_match", "_refine", "COARSE",
    "MOTION", "ESTIMATE", "_branches", "_fine_brackets", "_fine_crossings", "_refined",
    "_coarse_intervals", "delay_margin", "_cheb", "rightmost_root", "_newton", "exact_rate",
    "DelayCertificate", "_phi_parts", "_vertices", "_phi", "lk_certificate", "_recheck",
    "jump_graphs", "certified_jump_delay", "_jump_phi", "jump_certificate", "certified_delay",
    "certified_rate", "graph_margins", "_isomorphic", "CURVE_FRACTIONS", "delay_analysis",
    "BACKGROUND_STATES", "_forked_analysis", "StartedAnalysis", "start_delay_analysis",
    "_delay_analysis", "_edges", "_margins_of", "margin_summary", "delay_section",
    "delay_phrase", "simulate_coordination", "settled_error")
"""The module-level names of ``drake_mon/analysis/delay.py`` when it was one module (its
``_FORKED`` aside: the forked analysis's own state, in
:mod:`drake_mon.analysis.delay.margin`)."""

DELIVERY = ("NetworkDelivery", "DELIVERIES", "DELAY_STREAM", "ARRIVAL_LAG", "_DRAW_BLOCK",
            "delay_draws", "freshest", "delay_split", "delay_line", "set_delay_line", "_gain",
            "_clock", "_sink_for_unused")
"""The module-level names of ``drake_mon/systems/delivery.py`` when it was one module."""

MISSION = ("SENSOR_STREAM", "ENGINES", "VECTORIZED_FROM", "resolve_engine", "MissionHandles",
           "leader_sensors", "build_mission_diagram", "initial_poses", "set_initial_conditions",
           "graph_history", "Mission", "simulate", "REUSED", "shape_key", "collect_log")
"""The names ``drake_mon.mission`` gave from ``mission/diagram.py`` when it held the run."""

DELAY_HOMES = {"delay_system": "model", "delay_margin": "spectrum", "lk_certificate":
               "certificates", "start_delay_analysis": "margin", "delay_section": "report",
               "simulate_coordination": "simulation", "settled_error": "model"}
"""A few names and the module of ``drake_mon.analysis.delay`` that defines them."""

HOMES = {"Scenario": "mission", "load_scenario": "loading", "MonitoringConfig": "monitoring",
         "DelayConfig": "network", "TargetConfig": "target", "VehicleConfig": "vehicles",
         "PlannerConfig": "planner", "CoordinationConfig": "control", "MAX_TIME": "limits"}
"""A few names and the module of ``drake_mon.scenario`` that defines them."""


@pytest.mark.parametrize("package, names", [("drake_mon.scenario", SCENARIO),
                                            ("drake_mon.metrics", METRICS),
                                            ("drake_mon.cli", CLI),
                                            ("drake_mon.analysis.delay", DELAY),
                                            ("drake_mon.systems.delivery", DELIVERY),
                                            ("drake_mon.mission", MISSION)])
def test_every_public_name_stays_importable(package, names):
    face = importlib.import_module(package)
    missing = [name for name in names if not hasattr(face, name)]
    assert not missing, f"{package} no longer has {missing}"
    for name in getattr(face, "__all__", ()):
        assert hasattr(face, name), f"{package}.__all__ names the missing {name}"


def test_metrics_names_are_their_modules_objects():
    import drake_mon.metrics as face

    for name, module in (("evaluate_mission", "verdict"), ("MissionMetrics", "record"),
                         ("x_tc_norm", "signals"), ("intercepts", "requirements"),
                         ("assumption_bounds", "theorem1")):
        home = importlib.import_module(f"drake_mon.metrics.{module}")
        assert getattr(face, name) is getattr(home, name), name


def test_delay_names_are_their_modules_objects():
    import drake_mon.analysis.delay as face

    for name, module in DELAY_HOMES.items():
        home = importlib.import_module(f"drake_mon.analysis.delay.{module}")
        assert getattr(face, name) is getattr(home, name), name


def test_mission_names_are_their_modules_objects():
    import drake_mon.mission as face

    for name, module in (("build_mission_diagram", "diagram"), ("simulate", "run"),
                         ("Mission", "run"), ("set_initial_conditions", "initial"),
                         ("shape_key", "reuse"), ("collect_log", "collect")):
        home = importlib.import_module(f"drake_mon.mission.{module}")
        assert getattr(face, name) is getattr(home, name), name
    assert set(MISSION) <= set(dir(face))


def test_scenario_names_are_their_modules_objects():
    import drake_mon.scenario as face

    for name, module in HOMES.items():
        home = importlib.import_module(f"drake_mon.scenario.{module}")
        assert getattr(face, name) is getattr(home, name), name
    assert face.Scenario.__module__ == "drake_mon.scenario.mission"
    # The dataclasses read their field types from their own modules.
    import typing

    for cls in (face.Scenario, face.MonitoringConfig, face.VehicleConfig, face.NetworkConfig):
        assert typing.get_type_hints(cls), cls
    assert typing.get_type_hints(face.Scenario)["monitoring"] == typing.Optional[
        face.MonitoringConfig]


def test_the_run_line_is_the_run_command_s():
    from drake_mon import cli
    from drake_mon.commands import run

    assert cli.headline is run.headline
    assert cli._COMMANDS == ("plan", "run", "diagram", "verify", "lmi32", "gain-map", "animate",
                             "export", "sweep")
