"""Plans to and from files: ``DIR/plan.npz`` (exactly the arrays of ``Plan.ARRAYS``) and
``DIR/plan.json`` (the scenario as loaded, its planning key, the solver and its status, the
PlanReport and the package version), written through :class:`~drake_mon.files.OutputDir` so
that a failure leaves no partial files. Both load without this package (``numpy.load``,
``json.load``). This module is the only writer and reader of the two files (the command line,
the campaign's plan cache and the notebooks' stored plans all go through it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_mon import __version__
from drake_mon.errors import FileFormatError
from drake_mon.files import OutputDir, read_json, read_npz, write_json, write_npz
from drake_mon.planning.key import planning_key
from drake_mon.planning.plan import Plan, PlanReport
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
        FileFormatError: for a file that is not a plan (or holds non-finite numbers) and,
            with ``scenario``, for a plan of another fleet or mission duration.
    """
    path = _npz_path(path)
    arrays = read_npz(path, required=Plan.ARRAYS)
    for name in Plan.ARRAYS:
        a = arrays[name]
        if a.dtype.kind not in "fiu":
            raise FileFormatError(str(path), f"{name} must hold numbers, got {a.dtype}")
        bad = a.size - np.count_nonzero(np.isfinite(a))
        if bad:
            raise FileFormatError(str(path), f"{name} must hold finite numbers, got {bad} "
                                  "NaN or infinite")
    sidecar = path.with_suffix(".json")
    meta = read_json(sidecar) if sidecar.is_file() else {}
    cp = arrays["control_points"]
    if cp.ndim != 4 or cp.shape[-1] != 2 or arrays["segment_breaks"].shape != (cp.shape[1] + 1,):
        raise FileFormatError(str(path), f"control_points of shape {cp.shape} and "
                              f"segment_breaks of shape {arrays['segment_breaks'].shape} "
                              "do not describe a plan")
    plan = Plan.from_arrays(arrays, solver=meta.get("solver", ""),
                            solver_status=meta.get("solver_status", ""),
                            report=PlanReport.from_dict(meta.get("report", {})))
    if scenario is not None:
        if plan.n != scenario.n:
            raise FileFormatError(str(path), f"is a plan of {plan.n} vehicles, the scenario "
                                  f"has {scenario.n}")
        if not np.isclose(float(arrays["t_f"]), scenario.t_f):
            raise FileFormatError(str(path), f"is a plan for t_f = {float(arrays['t_f']):g} "
                                  f"s, the scenario has t_f = {scenario.t_f:g} s")
    return plan


def stored_planning_key(path):
    """The planning key recorded in DIR/plan.json beside DIR/plan.npz (``path``: either, or
    DIR); None when there is no plan.json or it records none (a plan written before keys)."""
    sidecar = _npz_path(path).with_suffix(".json")
    return read_json(sidecar).get("planning_key") if sidecar.is_file() else None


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
