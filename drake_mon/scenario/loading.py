"""Reading and writing a scenario: :func:`load_scenario` and :func:`parse_scenario` (through
:mod:`drake_mon.scenario.typed_yaml`, then :func:`validate_scenario`), and the scenario as
plain data (:func:`scenario_to_dict`, :func:`scenario_from_dict`)."""

import dataclasses

from pydrake.systems.analysis import SimulatorConfig

from drake_mon.scenario import typed_yaml
from drake_mon.scenario.flight import FixedWingConfig
from drake_mon.scenario.validation import validate
from drake_mon.scenario.mission import Scenario


def load_scenario(path) -> Scenario:
    """Reads a scenario YAML file; raises FileFormatError for a file that is not one and
    ScenarioError naming the field for ill-typed, unknown or invalid fields."""
    scenario = typed_yaml.load_typed(Scenario, path=path, what="scenario")
    validate_scenario(scenario)
    return scenario


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parses and validates scenario YAML text."""
    scenario = typed_yaml.load_typed(Scenario, text=text, where=source, what="scenario")
    validate_scenario(scenario)
    return scenario


def scenario_to_dict(scenario: Scenario) -> dict:
    """The scenario as plain data (for JSON sidecars and worker processes)."""
    out = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if isinstance(value, SimulatorConfig):
            names = [getattr(k, "name", k) for k in SimulatorConfig.__fields__]
            value = {k: getattr(value, k) for k in names if k != "publish_every_time_step"}
        elif dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        elif isinstance(value, list):
            value = [dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for v in value]
        if f.name in _FLIGHT_DEFAULTS and value == _FLIGHT_DEFAULTS[f.name]():
            continue  # the flight sections at their defaults: the paper's data, unchanged
        out[f.name] = value
    return out


_FLIGHT_DEFAULTS = {"wind": lambda: None, "vehicle_model": lambda: "dubins",
                    "fixed_wing": lambda: dataclasses.asdict(FixedWingConfig())}
"""The flight fields (drake_mon.scenario.flight) that :func:`scenario_to_dict` leaves out at
their defaults, so that a still-air Dubins scenario's data (sidecars, campaign fingerprints,
diagram shape keys) holds no flight fields: the paper's model, described by the paper's
sections alone."""


def scenario_from_dict(data: dict) -> Scenario:
    """Inverse of :func:`scenario_to_dict` (validated)."""
    from pydrake.common.yaml import yaml_dump
    return parse_scenario(yaml_dump(data), source="<dict>")


def validate_scenario(s: Scenario) -> None:
    """Checks every field; raises ScenarioError naming the first one at fault."""
    validate(s)
