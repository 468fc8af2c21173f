"""The mission stage: the block diagram flown, its horizon, online replanning, the log it
writes and the files a run leaves.

* :mod:`~drake_mon.mission.diagram` — the block diagram of the paper's Fig. 2
  (:func:`build_mission_diagram`), :mod:`~drake_mon.mission.initial` its initial state,
  :mod:`~drake_mon.mission.run` the run (:class:`Mission`, :func:`simulate`),
  :mod:`~drake_mon.mission.reuse` the keys of a reused diagram,
  :mod:`~drake_mon.mission.collect` the log collected after a run (all re-exported here);
* :mod:`~drake_mon.mission.horizon` — how long a run is flown and the plans beyond t_f;
* :mod:`~drake_mon.replanning` — repeated intercepts, plans that switch;
* :mod:`~drake_mon.mission.log` — the :class:`MissionLog` a run writes;
* :mod:`~drake_mon.mission.files` — the files a run leaves in its directory.

The diagram's names are loaded on first use (PEP 562), so that the light modules here (the
horizon, the log) can be imported without building Drake systems.
"""

from __future__ import annotations

import importlib

_DIAGRAM = {**dict.fromkeys(("SENSOR_STREAM", "ENGINES", "VECTORIZED_FROM", "resolve_engine",
                             "MissionHandles", "leader_sensors", "build_mission_diagram"),
                            "diagram"),
            **dict.fromkeys(("initial_poses", "set_initial_conditions"), "initial"),
            **dict.fromkeys(("graph_history", "collect_log"), "collect"),
            **dict.fromkeys(("Mission", "simulate", "REUSED"), "run"),
            "shape_key": "reuse"}
"""The names of the diagram's modules this package re-exports, each with its module."""

__all__ = ["simulate", "build_mission_diagram", "Mission", "MissionHandles",
           "set_initial_conditions", "initial_poses", "collect_log", "shape_key",
           "resolve_engine", "ENGINES", "REUSED"]
"""What a user imports from here (the API reference documents these): ``simulate`` flies a
mission, ``build_mission_diagram`` builds its Diagram, ``Mission`` holds both with a
Simulator."""


def __getattr__(name: str):
    if name in _DIAGRAM:
        value = getattr(importlib.import_module(f"drake_mon.mission.{_DIAGRAM[name]}"), name)
        globals()[name] = value  # loaded once (and visible to pdoc's `make docs`)
        return value
    raise AttributeError(f"module 'drake_mon.mission' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_DIAGRAM))
