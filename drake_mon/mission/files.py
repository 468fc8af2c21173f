"""The files of a flown mission: ``DIR/mission.npz`` and ``DIR/mission.json`` (one writer, one
reader), beside :mod:`drake_mon.mission.log`, which owns the arrays of ``mission.npz``.

``mission.json`` holds the scenario as flown, the seed, whether coordination ran, the plan it
flew (``plan.npz`` beside it, or the path given), the simulation's wall time, the verdict, the
success flag and the metrics of :func:`drake_mon.metrics.evaluate_mission`.
:func:`mission_record` is the one place that decides its keys (a new key is one line there);
:func:`save_mission` writes both files (the run command draws the figures beside them);
:func:`read_mission_record` reads the JSON back (``drake_mon.viz.scene.load_mission`` reads
through it).
"""

from __future__ import annotations

from pathlib import Path

from drake_mon.scenario.file_fields import JsonFields, sidecar
from drake_mon.util.files import write_json, write_npz

MISSION_NPZ = "mission.npz"
MISSION_JSON = "mission.json"


def mission_record(scenario, log, metrics, plan_ref: str) -> dict:
    """The content of ``mission.json``.

    Args:
        scenario: the Scenario flown.
        log: its MissionLog.
        metrics: the run's :class:`~drake_mon.metrics.MissionMetrics`.
        plan_ref: the plan flown: ``"plan.npz"`` (written beside) or the path it was read from.

    Returns:
        dict: the record (plain data).
    """
    from drake_mon.scenario import scenario_to_dict

    return {"scenario": scenario_to_dict(scenario), "seed": int(log.seed),
            "coordination": bool(log.coordination), "plan": plan_ref,
            "simulation_seconds": log.wall_seconds, "verdict": metrics.verdict,
            "success": metrics.success, "metrics": metrics.to_dict(),
            **_replanning_section(scenario, log)}


def _replanning_section(scenario, log) -> dict:
    """mission.json's "replanning" (every replan of a monitoring run), or nothing.
    ``active`` says whether the Replanner flew: ``monitoring.replan`` and coordination on
    (``--no-coordination`` flies the first plan only, whatever the scenario asks)."""
    if getattr(log, "replans", None) is None:
        return {}
    from drake_mon.replanning.records import replans_json
    active = bool(log.coordination and scenario.monitoring is not None
                  and scenario.monitoring.replan)
    return {"replanning": {"active": active, **replans_json(log.replans)}}


def save_mission(out_dir, scenario, log, metrics, *, plan_ref: str) -> Path:
    """Writes DIR/mission.npz and DIR/mission.json.

    Args:
        out_dir: the folder DIR (a staging folder of :class:`~drake_mon.util.files.OutputDir`
            when the files must appear together).
        scenario: the Scenario flown.
        log: the run's MissionLog.
        metrics: the run's :class:`~drake_mon.metrics.MissionMetrics`.
        plan_ref: see :func:`mission_record`.

    Returns:
        Path: DIR/mission.npz.
    """
    out = Path(out_dir)
    write_npz(out / MISSION_NPZ, log.arrays())
    write_json(out / MISSION_JSON, mission_record(scenario, log, metrics, plan_ref))
    return out / MISSION_NPZ


def read_mission_record(directory) -> dict:
    """The ``mission.json`` of DIR, checked: UTF-8 JSON, an object whose ``scenario`` (when
    present) is an object, ``plan`` a string, ``seed`` a number, ``metrics`` an object and
    ``replanning`` an object whose ``records`` is a list of objects.

    Args:
        directory: DIR.

    Returns:
        dict: its record (see :func:`mission_record`).

    Raises:
        FileFormatError: naming ``DIR/mission.json`` and the key at fault.
    """
    path = Path(directory) / MISSION_JSON
    record = sidecar(path, "mission record")
    j = JsonFields(record, path)
    j.get("scenario", "object")
    j.get("plan", "string")
    j.get("seed", "number")
    j.get("metrics", "object")
    replanning = j.get("replanning", "object")
    if replanning is not None:
        r = j.at("replanning", replanning)
        records = r.get("records", "list", [])
        for k in range(len(records)):
            _check_replan(r.at("records", records), k, r.at("records", records).get(k, "object"))
    return record


def _check_replan(records, k: int, replan: dict) -> None:
    """A replan record (:mod:`drake_mon.systems.replanner`) as the readers use it: its
    ``outcome`` and ``trigger`` strings, its ``time`` and ``switch_time`` times [s] in
    [0, MAX_TIME], the last two present when the outcome is "switched"."""
    from drake_mon.scenario import MAX_TIME

    x = records.at(k, replan)
    switched = x.get("outcome", "string") == "switched"
    why = " (the record of a switched replan)" if switched else ""
    x.time("time", MAX_TIME)
    x.time("switch_time", MAX_TIME, need=switched, why=why)
    if switched:
        x.need("trigger", "string", why)
    else:
        x.get("trigger", "string")
