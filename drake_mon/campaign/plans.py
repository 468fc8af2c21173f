"""A campaign's plans: one per distinct planning key (:func:`drake_mon.planning.key.planning_key`)
— the campaign's fixed plan, a plan cached in ``DIR/plans/<key>/`` (written and read by
:mod:`drake_mon.planning.io`), or one planned now on a worker, warm-started from the nearest
cached plan.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import sys
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from drake_mon.campaign.schema import Campaign
from drake_mon.campaign.worker import plan_task
from drake_mon.util.errors import ScenarioError
from drake_mon.planning.io import load_plan, load_plan_for, save_plan


def plan_arrays_hash(arrays: dict) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(memoryview(np.ascontiguousarray(arrays[name], float)))
    return h.hexdigest()[:16]


def fixed_plan(campaign: Campaign, plan, runs, keys):
    """The plan every run flies, when there is one (``plan=`` or the campaign's ``plan:``).

    Args:
        campaign: the Campaign.
        plan: a Plan or a plan path given to run_campaign (or None).
        runs: the RunSpecs.
        keys: their planning keys.

    Returns:
        Plan | None: the plan, or None when each planning key is planned.

    Raises:
        ScenarioError: when the runs vary a field the plan depends on.
        FileFormatError: when the plan does not fit the runs' scenario (fleet, t_f, limits,
            d_safe, ε, speed: :func:`drake_mon.planning.plan_file.check_plan_fits`).
    """
    from drake_mon.planning.plan import Plan

    source = plan if plan is not None else campaign.plan
    if source is None:
        return None
    fixed = source if isinstance(source, Plan) else load_plan(source)
    if len(set(keys)) > 1:
        varied = sorted({field for r in runs for field in r.params})
        raise ScenarioError("plan", "the campaign varies fields the plan depends on "
                            f"({', '.join(varied)}), but gives one fixed plan; remove plan: "
                            "to plan each setting")
    from drake_mon.planning.plan_file import check_plan_fits
    from drake_mon.scenario import scenario_from_dict

    # the runs share one planning key: the plan must fit their scenario (plan_file's policy)
    check_plan_fits(fixed, scenario_from_dict(runs[0].scenario),
                    "plan" if isinstance(source, Plan) else source)
    return fixed


def obtain_plans(fixed_plan, todo, keys, folder, pool):
    """The plan of every planning key of the runs to do.

    The fixed plan, a plan cached in DIR/plans/<key>/, or one planned now on a worker (once
    per key, in parallel, warm-started by :func:`warm_starts`) and cached.

    Args:
        fixed_plan: the campaign's fixed Plan or None.
        todo: the RunSpecs to run.
        keys: the planning key of every run index.
        folder: the campaign's Folder.
        pool: the Pool whose executor plans.

    Each key is planned from the first of its runs whose scenario is valid: runs share a key
    when they agree in the fields the plan depends on, and a run whose draw is invalid in
    another field (a delay bound beyond its limit) must not lend its error to the others.
    A key none of whose runs is valid is ("invalid", None): each of its runs is judged on its
    own scenario (the run task records its own error).

    Returns:
        dict: key -> ("ok", plan arrays), ("error", message) or ("invalid", None).
    """
    if fixed_plan is not None:
        arrays = fixed_plan.arrays()
        return {keys[r.index]: ("ok", arrays) for r in todo}
    from drake_mon.planning.plan import Plan, PlanReport

    by_key = {}
    for r in todo:
        by_key.setdefault(keys[r.index], []).append(r.scenario)
    plans, needed = {}, {}
    for key, scenarios in by_key.items():
        scenario = valid_scenario(scenarios)
        if scenario is None:
            plans[key] = ("invalid", None)
            continue
        cached = load_plan_for(folder.plans / key, scenario)
        if cached is not None:
            plans[key] = ("ok", cached.arrays())
        else:
            needed[key] = scenario
    if not needed:
        return plans
    from drake_mon.util import progress
    if progress.enabled():  # progress, like the bars: never a line before an error
        print(f"drake-mon: planning {len(needed)} distinct plan(s) for {len(todo)} runs",
              file=sys.stderr)
    warm = warm_starts(needed, folder)
    futures = {pool.executor.submit(plan_task, {"scenario": s, "warm_start": warm.get(key)}): key
               for key, s in needed.items()}
    for future in cf.as_completed(futures):
        key = futures[future]
        try:
            result = future.result()
        except BrokenProcessPool as e:
            result = {"status": "error", "error": f"the planning worker died ({e})"}
        except Exception as e:  # noqa: BLE001
            result = {"status": "error", "error": f"{type(e).__name__}: {e}"}
        if result["status"] == "ok":
            p = Plan.from_arrays(result["arrays"], solver=result["solver"],
                                 solver_status=result["solver_status"],
                                 report=PlanReport.from_dict(result["report"]))
            save_plan(p, needed[key], folder.plans / key)
            plans[key] = ("ok", p.arrays())
        else:
            plans[key] = ("error", f"planning failed: {result['error']}")
    if pool.recreatable and getattr(pool.executor, "_broken", False):
        pool.recreate()
    return plans


def valid_scenario(scenarios):
    """The first of ``scenarios`` (plain data) that validates, or None (each distinct one
    validated once)."""
    import json

    from drake_mon.scenario import scenario_from_dict
    from drake_mon.util.errors import DrakeMonError

    seen = set()
    for s in scenarios:
        text = json.dumps(s, sort_keys=True)
        if text in seen:
            continue
        seen.add(text)
        try:
            scenario_from_dict(s)
        except DrakeMonError:
            continue
        return s
    return None


def warm_starts(needed: dict, folder) -> dict:
    """The cached plan nearest to each scenario to plan (``planning.warm.nearest_plan``): a
    campaign point that changes a planning field starts from the nearest point planned.

    Args:
        needed: key -> the scenario (plain data) to plan.
        folder: the campaign's Folder (its ``plans`` folder).

    Returns:
        dict: key -> {"arrays", "report"} of the nearest cached plan (keys without one left
        out).
    """
    from drake_mon.planning.problem import build_problem
    from drake_mon.planning.warm import nearest_plan
    from drake_mon.scenario import scenario_from_dict

    cached = [load_plan(f) for f in sorted(folder.plans.glob("*/plan.npz"))]
    if not cached:
        return {}
    out = {}
    for key, s in needed.items():
        try:
            best = nearest_plan(build_problem(scenario_from_dict(s)), cached)
        except Exception:  # noqa: BLE001 - the planning task reports the scenario's error
            continue
        if best is not None:
            out[key] = {"arrays": best.arrays(), "report": best.report.to_dict()}
    return out
