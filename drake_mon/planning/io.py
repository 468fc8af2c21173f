"""Plans to and from files: ``DIR/plan.npz`` (exactly the arrays of ``Plan.ARRAYS``) and
``DIR/plan.json`` (the scenario as loaded, its planning key, the solver and its status, the
PlanReport and the package version), written through :class:`~drake_mon.util.files.OutputDir` so
that a failure leaves no partial files. Both load without this package (``numpy.load``,
``json.load``). This module is the only writer and reader of the two files (the command line,
the campaign's plan cache and the notebooks' stored plans all go through it).
"""

from __future__ import annotations

from pathlib import Path


from drake_mon import __version__
from drake_mon.scenario.file_fields import sidecar as read_sidecar
from drake_mon.util.files import OutputDir, read_npz, write_json, write_npz
from drake_mon.planning.key import planning_key
from drake_mon.planning.plan import Plan, PlanReport
from drake_mon.planning.plan_file import (MAX_PLAN_BYTES, check_plan_arrays, check_plan_fits,
                                         check_plan_sidecar)
from drake_mon.scenario import scenario_to_dict


def save_plan(plan: Plan, scenario, out_dir) -> Path:
    """Writes DIR/plan.npz and DIR/plan.json (both or neither).

    Args:
        plan: the Plan.
        scenario: the Scenario it was planned for, or its plain data
            (:func:`~drake_mon.scenario.scenario_to_dict`).
        out_dir: the folder DIR (made if missing; files already there are replaced).

    Returns:
        Path: DIR/plan.npz.
    """
    data = scenario if isinstance(scenario, dict) else scenario_to_dict(scenario)
    with OutputDir(out_dir) as stage:
        write_npz(stage / "plan.npz", plan.arrays())
        write_json(stage / "plan.json", {
            "scenario": data,
            "planning_key": planning_key(data),
            "solver": plan.solver,
            "solver_status": plan.solver_status,
            "report": plan.report.to_dict(),
            "arrays": list(Plan.ARRAYS),
            "drake_mon_version": __version__,
        })
    return Path(out_dir) / "plan.npz"


def _npz_path(path) -> Path:
    path = Path(path)
    return path / "plan.npz" if path.is_dir() else path


def load_plan(path, scenario=None) -> Plan:
    """Reads a plan from DIR/plan.npz (or DIR).

    The sidecar plan.json, when present, gives the solver, its status and the report.

    Args:
        path: DIR/plan.npz or DIR.
        scenario: when given, the plan must be one of its fleet size and t_f.

    Returns:
        Plan: the plan.

    Raises:
        FileFormatError: naming the file and the array (or the sidecar's key) at fault, for
            a file that breaks a rule of :mod:`drake_mon.planning.plan_file` and, with
            ``scenario``, for a plan that does not fit it (refused, never flown).
    """
    path = _npz_path(path)
    arrays = read_npz(path, max_bytes=MAX_PLAN_BYTES)
    check_plan_arrays(arrays, path)
    sidecar = path.with_suffix(".json")
    meta = check_plan_sidecar(read_sidecar(sidecar, "plan record"), sidecar) \
        if sidecar.is_file() else {}
    plan = Plan.from_arrays(arrays, solver=meta.get("solver", ""),
                            solver_status=meta.get("solver_status", ""),
                            report=PlanReport.from_dict(meta.get("report", {})))
    if scenario is not None:
        check_plan_fits(plan, scenario, path)
    return plan


def stored_planning_key(path):
    """The planning key recorded in DIR/plan.json beside DIR/plan.npz (``path``: either, or
    DIR); None when there is no plan.json or it records none (a plan written before keys)."""
    sidecar = _npz_path(path).with_suffix(".json")
    if not sidecar.is_file():
        return None
    return check_plan_sidecar(read_sidecar(sidecar, "plan record"), sidecar)["planning_key"]


def load_plan_for(path, scenario):
    """The plan in DIR (or DIR/plan.npz) when it was saved for a scenario with the planning
    key of ``scenario`` (:func:`~drake_mon.planning.key.planning_key`), else None.

    Args:
        path: DIR/plan.npz or DIR (missing: None).
        scenario: a Scenario or its plain data.

    Returns:
        Plan | None: the stored plan, or None when there is none or it is another scenario's.
    """
    if not _npz_path(path).is_file() or stored_planning_key(path) != planning_key(scenario):
        return None
    return load_plan(path)
