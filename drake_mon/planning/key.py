"""What a plan depends on: :func:`planning_inputs` and its hash :func:`planning_key`.

The one place that decides which scenario fields Problem 1 reads, next to
:func:`~drake_mon.planning.problem.build_problem` (which reads them) and the planner (which
reads ``planner``): two scenarios with the same key have the same plan. The campaign shares
one plan among the runs of a key, the notebooks reuse a stored plan of the same key, and
:func:`~drake_mon.planning.io.save_plan` records the key in ``plan.json``.

The inputs, read off :func:`~drake_mon.planning.problem.build_problem` and
:func:`~drake_mon.planning.planner.plan`:

- ``t_f``, ``d_safe``, ``limits`` and every ``planner`` field (the solver's options too);
- of the target, its path and nominal speed (not its true speed changes or its sensor);
- of each vehicle, its name (the report names vehicles), start and final poses and its
  intercept time and heading (not ``leader``, ``initial_gamma``, ``initial_pose_offset``);
- ``coordination.gamma_dot_max`` when ``planner.pace_margin`` shrinks the limits by it;
- ``delta`` when a vehicle's intercept time is (i+1)Δ, ``random_seed`` when a vehicle's
  intercept heading is drawn.

- ``wind``'s steady velocity when the plan is made for it (``wind.planning: aware``).
Everything else (network, coordination gains, tracker, simulator, ``t_final``, ``log_rate``,
names and descriptions, new online sections) leaves the plan unchanged. tests/test_planner.py
checks this list against ``build_problem``: a field left out of it must leave the problem
unchanged.
"""

from __future__ import annotations

import hashlib
import json

TARGET_FIELDS = ("path", "nominal_speed")
"""The target's fields the plan depends on."""

VEHICLE_FIELDS = ("name", "initial_position", "initial_heading", "final_position",
                  "final_heading", "intercept_time", "intercept_heading")
"""Each vehicle's fields the plan depends on."""


def _plain(value):
    """JSON data with every number a float (150 and 150.0 are the same t_f)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return value


def planning_inputs(scenario) -> dict:
    """The part of a scenario that its plan depends on, as plain JSON data.

    Args:
        scenario: a :class:`~drake_mon.scenario.Scenario` or its plain data
            (:func:`~drake_mon.scenario.scenario_to_dict`).

    Returns:
        dict: the planning inputs listed in the module docstring (numbers as floats).
    """
    if not isinstance(scenario, dict):
        from drake_mon.scenario import scenario_to_dict
        scenario = scenario_to_dict(scenario)
    vehicles = scenario["vehicles"]
    out = {
        "t_f": scenario["t_f"],
        "d_safe": scenario["d_safe"],
        "limits": scenario["limits"],
        "planner": scenario["planner"],
        "target": {k: scenario["target"][k] for k in TARGET_FIELDS},
        "vehicles": [{k: v.get(k) for k in VEHICLE_FIELDS} for v in vehicles],
    }
    if scenario["planner"].get("pace_margin"):
        out["coordination"] = {"gamma_dot_max": scenario["coordination"]["gamma_dot_max"]}
    if any(v.get("intercept_time") is None for v in vehicles):
        out["delta"] = scenario["delta"]
    if any(v.get("intercept_heading") is None for v in vehicles):
        out["random_seed"] = scenario["random_seed"]
    wind = _planned_wind(scenario.get("wind"))
    if wind is not None:
        out["wind"] = wind
    return _plain(out)


def _planned_wind(wind):
    """[w_x, w_y] of a wind-aware plan (drake_mon.planning.wind.planned_wind) from the plain
    data of a ``wind`` section, or None."""
    if not wind or wind.get("planning", "aware") != "aware":
        return None
    import math
    if wind.get("velocity") is not None:
        w = [float(wind["velocity"][0]), float(wind["velocity"][1])]
    else:
        speed, direction = float(wind.get("speed", 0.0)), float(wind.get("direction", 0.0))
        w = [speed * math.cos(direction), speed * math.sin(direction)]
    return None if w == [0.0, 0.0] else w


def planning_key(scenario) -> str:
    """A short hash of :func:`planning_inputs`: scenarios with the same key share one plan.

    Args:
        scenario: a :class:`~drake_mon.scenario.Scenario` or its plain data.

    Returns:
        str: 16 hexadecimal digits.
    """
    text = json.dumps(planning_inputs(scenario), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
