"""Small helpers shared by the notebooks (not part of the package).

``QUICK`` is True when the test suite runs a notebook (tests/test_notebooks.py sets
``DRAKE_MON_NOTEBOOK_TEST=1``), in the spirit of the ``running_as_notebook`` flag of Tedrake's
underactuated notebooks: long work is shortened there, and only there.

:func:`plan_cached` solves Problem 1 with the real planner and keeps the plan in
``notebooks/plans/<scenario name>/`` together with the scenario it was made for. A full run of
a notebook always re-plans (and refreshes the file); under the test suite a stored plan is used
when it was made for exactly the same scenario and passes the planner's dense-sampling
check again, so that each notebook runs in well under two
minutes on the 2-core machine (the planner has its own tests).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

QUICK = os.environ.get("DRAKE_MON_NOTEBOOK_TEST") == "1"
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


PLAN_INDEPENDENT = ("simulator", "network", "tracker", "t_final", "log_rate", "description")
"""Scenario fields that Problem 1 does not read: changing them keeps a stored plan."""


def scenario_key(scenario) -> dict:
    """What Problem 1 reads of the scenario, as plain JSON data (the target's true speed
    changes and its sensor, the network, the tracker and the simulator are left out). A stored
    plan is in any case checked again against the whole scenario before it is used."""
    out = {}
    for f in dataclasses.fields(scenario):
        if f.name in PLAN_INDEPENDENT:
            continue
        value = getattr(scenario, f.name)
        if dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        elif isinstance(value, list):
            value = [dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for v in value]
        out[f.name] = value
    target = out["target"]
    out["target"] = {"path": target["path"], "nominal_speed": target["nominal_speed"]}
    return json.loads(json.dumps(out))


def plan_cached(scenario, *, replan: bool | None = None):
    """(plan, how): the plan of ``scenario`` and "planned in … s" or "stored plan".

    ``replan`` None means: re-plan unless QUICK and a plan for this scenario is stored.
    """
    from drake_mon.files import read_json, write_json, write_npz
    from drake_mon.planning import load_plan, plan

    folder = HERE / "plans" / scenario.name
    key = scenario_key(scenario)
    stored = folder / "plan.npz"
    if replan is None:
        replan = not QUICK
    if not replan and stored.is_file() and (folder / "plan.json").is_file():
        meta = read_json(folder / "plan.json")
        if meta.get("scenario_key") == key:
            from drake_mon.planning.check import check_plan
            from drake_mon.planning.planner import check_tolerance
            from drake_mon.planning.problem import build_problem
            stored_plan = load_plan(stored)
            # Check the stored plan afresh against this scenario, as the planner does.
            problem = build_problem(scenario)
            stored_plan.report = check_plan(problem, stored_plan.control_points,
                                            scenario.planner.dense_samples,
                                            check_tolerance(problem, scenario.planner.tolerance))
            if stored_plan.report.feasible:
                return stored_plan, ("stored plan (made by a full run of this notebook), "
                                     "checked again by dense sampling")
    start = time.perf_counter()
    result = plan(scenario)
    seconds = time.perf_counter() - start
    write_npz(stored, result.arrays())
    write_json(folder / "plan.json", {
        "solver": result.solver, "solver_status": result.solver_status,
        "report": result.report.to_dict(), "scenario_key": key,
        "note": "made by notebooks/nbhelpers.plan_cached; re-made by a full notebook run"})
    return result, f"planned in {seconds:.1f} s"


def show(fig, dpi: int = 90):
    """Displays a matplotlib figure as a PNG (under any backend, Agg included) and closes it."""
    import io

    import matplotlib.pyplot as plt
    from IPython.display import Image, display
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buf.getvalue(), format="png"))
