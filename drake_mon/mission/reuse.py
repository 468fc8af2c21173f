"""What a mission diagram is built from (:func:`shape_key`): two runs with the same key fly
the same diagram, re-armed by :meth:`drake_mon.mission.run.Mission.reset`.
"""

from __future__ import annotations

import time as _time

import numpy as np

from drake_mon.mission.diagram import resolve_engine
from drake_mon.scenario import Scenario, scenario_to_dict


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
