"""Benchmark: online replanning over a long mission (drake_mon.replanning).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_replanning.py [--sizes 3 5] [--json F]

For each fleet (3 UAVs: ``diagrams/long_watch.yaml``; 5 UAVs:
``benchmarks/scenarios/long_watch_5uav.yaml``, the same target with the fleet of
``five_uav_two_leaders.yaml``) it plans the first window, flies the whole monitoring mission
with replanning (``Mission.run``, as ``drake-mon run`` does) and, as the peer in the same
process, the same mission without replanning (the same diagram less the Replanner, its
warp and the switchable reference: the trackers' fixed-plan law). Reported:

* the replans' solve times (wall and CPU: ``time.process_time``, which the other engineers'
  jobs on the shared machine do not inflate), median and worst, over the replans that
  switched and over all of them (a failed replan costs its solver's full run);
* the whole run, wall and CPU, and what of it is not planning (the simulation with the
  Replanner's checks), against the run without replanning: the ratio is the price of the
  switchable plans and the checks;
* the per-evaluation cost of the trackers' reference law: the fixed-plan law, the switchable
  law on its 3-region window as symbolic expressions and as the Python LeafSystem the mission
  flies (``SwitchableReference``, from ``gamma``: the scale law included) and, for
  comparison, the symbolic law on the whole plan;
* the outcome: intercepts within ε of those scheduled, least separation.

The machine's load average (``os.getloadavg``) is printed before and after each fleet.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCENARIOS = {3: ROOT / "diagrams" / "long_watch.yaml",
             5: ROOT / "benchmarks" / "scenarios" / "long_watch_5uav.yaml"}


def _load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def reference_costs(n: int, repeats: int = 3000) -> dict:
    """µs per evaluation of the fixed-plan reference law, the switchable law on its window,
    and a switchable law holding a whole plan of S = 6 (R = 8 regions)."""
    from drake_mon.planning import load_plan
    from drake_mon.planning.regions import plan_regions
    from drake_mon.systems.block import SymbolicBlock
    from drake_mon.systems.plan_switch import plan_vector_size, switchable_reference_law
    from drake_mon.systems.tracker import reference_law

    plan = load_plan(ROOT / "notebooks" / "plans" / "paper_3uav")
    vehicles = [i % plan.n for i in range(n)]

    def per_eval(block, port_in, value_of):
        ctx = block.CreateDefaultContext()
        for name, value in value_of.items():
            block.GetInputPort(name).FixValue(ctx, value)
        out = block.GetOutputPort("reference")
        port = block.GetInputPort(port_in)
        vals = [np.full(n, 0.01 * (k % 100)) for k in range(repeats)]
        t0 = time.perf_counter()
        for v in vals:
            port.FixValue(ctx, v)
            out.Eval(ctx)
        t1 = time.perf_counter()
        for v in vals:  # FixValue alone, subtracted
            port.FixValue(ctx, v)
        t2 = time.perf_counter()
        return ((t1 - t0) - (t2 - t1)) / repeats * 1e6

    fixed = SymbolicBlock("f", law=reference_law("f", plan, vehicles))
    regions = plan_regions(plan)
    window = regions.window(1)
    coeff = regions.coefficients[vehicles][:, 1:4].reshape(-1)
    switch = SymbolicBlock("s", law=switchable_reference_law("s", n, plan.degree))
    whole = _whole_plan_law(n, plan.degree, regions.regions)
    whole_value = np.concatenate([[regions.scale[1]], regions.bounds,
                                  regions.coefficients[vehicles].reshape(-1)])
    from drake_mon.systems.plan_switch import SwitchableReference
    python_law = SwitchableReference(n, plan.degree)
    return {
        "python_window_us": per_eval(python_law, "gamma",
                                     {"plan": np.concatenate([window[:3], coeff]),
                                      "plan_scale": regions.scale}),
        "fixed_us": per_eval(fixed, "virtual_time", {}),
        "window_us": per_eval(switch, "virtual_time",
                              {"plan": np.concatenate([window[:3], coeff])}),
        "window_inputs": plan_vector_size(n, plan.degree),
        "whole_plan_us": per_eval(whole, "virtual_time", {"plan": whole_value}),
        "whole_plan_inputs": len(whole_value),
    }


def _whole_plan_law(n, degree, R):
    """The switchable law holding all R regions (the first design, kept for the figure)."""
    from drake_mon.systems.block import SymbolicBlock
    from drake_mon.systems.plan_switch import switchable_reference_law

    return SymbolicBlock("w", law=switchable_reference_law("w", n, degree, regions=R))


def bench_fleet(n: int, solver=None) -> dict:
    from drake_mon import replanning
    from drake_mon.metrics import monitoring
    from drake_mon.scenario.monitoring import without_replanning
    from drake_mon.metrics import pairwise_distances
    from drake_mon.mission import Mission
    from drake_mon.planning import plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(SCENARIOS[n])
    if solver is not None:
        scenario.planner.solver = solver
    out = {"n": n, "scenario": SCENARIOS[n].name, "solver": scenario.planner.solver,
           "load_before": _load()}
    first, w, c = _timed(lambda: plan(scenario, progress=False))
    out["first_plan"] = {"wall": w, "cpu": c}
    log, w, c = _timed(lambda: Mission(scenario, first).run())
    out["with_replanning"] = {"wall": w, "cpu": c, "t_end": float(log.t[-1])}
    rec = log.replans
    switched = [r for r in rec if r["outcome"] == "switched"]

    def stats(rows, key):
        vals = [r[key] for r in rows if r.get(key) is not None]
        return {"median": statistics.median(vals), "max": max(vals), "count": len(vals)} \
            if vals else None

    out["replans"] = {"count": len(rec), "switched": len(switched),
                      "failed": len(rec) - len(switched),
                      "triggers": replanning.summary(rec)["triggers"],
                      "switched_wall": stats(switched, "solve_seconds"),
                      "switched_cpu": stats(switched, "solve_cpu_seconds")}
    failed = [r for r in rec if r["outcome"] == "failed"]
    out["replans"]["failed_wall"] = stats(failed, "solve_seconds")
    out["replans"]["failed_cpu"] = stats(failed, "solve_cpu_seconds")
    planning_wall = sum(r["solve_seconds"] for r in rec)
    planning_cpu = sum(r["solve_cpu_seconds"] for r in rec)
    out["with_replanning"].update(planning_wall=planning_wall, planning_cpu=planning_cpu)
    inter = monitoring.intercepts(log, scenario)
    d, _ = pairwise_distances(log)
    out["outcome"] = {"intercepted": sum(x["outcome"] == "intercepted" for x in inter),
                      "scheduled": len(inter),
                      "worst_miss": max(x["miss_distance"] for x in inter
                                        if x["miss_distance"] is not None),
                      "min_separation": float(d.min()), "d_safe": scenario.d_safe}
    plain, w, c = _timed(lambda: Mission(without_replanning(scenario), first,
                                         t_final=float(log.t[-1])).run())
    inter0 = monitoring.intercepts(plain, scenario)
    out["without_replanning"] = {"wall": w, "cpu": c, "intercepted": sum(
        x["outcome"] == "intercepted" for x in inter0)}
    out["load_after"] = _load()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 5], choices=sorted(SCENARIOS))
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--solver", choices=("sqp", "ipopt", "ipopt_drake", "snopt"),
                    help="planner.solver of the first plan and the replans (default: the "
                         "scenario's)")
    args = ap.parse_args(argv)
    results = {"reference_law": {n: reference_costs(n) for n in args.sizes}, "fleets": []}
    for n, cost in results["reference_law"].items():
        print(f"reference law, n = {n}: fixed plan {cost['fixed_us']:.1f} µs, switchable "
              f"window ({cost['window_inputs']} inputs) {cost['window_us']:.1f} µs symbolic, "
              f"{cost['python_window_us']:.1f} µs as SwitchableReference, whole "
              f"plan ({cost['whole_plan_inputs']} inputs) {cost['whole_plan_us']:.1f} µs "
              "per evaluation")
    for n in args.sizes:
        r = bench_fleet(n, args.solver)
        results["fleets"].append(r)
        rp, wr, wo = r["replans"], r["with_replanning"], r["without_replanning"]
        sw, sc = rp["switched_wall"], rp["switched_cpu"]
        print(f"\n{n} UAVs ({r['scenario']}, solver {r['solver']}), load {r['load_before']} → "
              f"{r['load_after']}")
        print(f"  first plan {r['first_plan']['wall']:.2f} s wall, "
              f"{r['first_plan']['cpu']:.2f} s CPU")
        print(f"  replans: {rp['count']} ({rp['switched']} switched, {rp['failed']} failed; "
              f"{rp['triggers']})")
        if sw:
            print(f"  replan solve (switched): median {sw['median']:.3f} s wall / "
                  f"{sc['median']:.3f} s CPU, worst {sw['max']:.3f} s wall / "
                  f"{sc['max']:.3f} s CPU")
        if rp["failed_cpu"]:
            fc = rp["failed_cpu"]
            print(f"  failed replans: median {fc['median']:.3f} s CPU, worst {fc['max']:.3f} s "
                  f"CPU ({fc['count']} of them)")
        sim_wall = wr["wall"] - wr["planning_wall"]
        sim_cpu = wr["cpu"] - wr["planning_cpu"]
        print(f"  whole run to t = {wr['t_end']:.1f} s: {wr['wall']:.2f} s wall, "
              f"{wr['cpu']:.2f} s CPU; without the replans' solves "
              f"{sim_wall:.2f} s wall, {sim_cpu:.2f} s CPU")
        print(f"  peer, no replanning: {wo['wall']:.2f} s wall, {wo['cpu']:.2f} s CPU "
              f"(ratio of CPU with/without: {wr['cpu'] / wo['cpu']:.2f}, simulation only "
              f"{sim_cpu / wo['cpu']:.2f})")
        o = r["outcome"]
        print(f"  intercepts within ε: {o['intercepted']}/{o['scheduled']} (without "
              f"replanning {wo['intercepted']}/{o['scheduled']}), worst miss "
              f"{o['worst_miss']:.3f} m, least separation {o['min_separation']:.2f} m "
              f"(d_safe {o['d_safe']:g} m)")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=float))


if __name__ == "__main__":
    main()
