"""Benchmark of Monte-Carlo campaigns: 200 paper missions with 1 and 2 local workers.

    .venv/bin/python benchmarks/bench_campaign.py [--plan DIR/plan.npz | --reference-plan]
                                                  [--runs-per-level 20] [--out DIR]

The campaign is diagrams/campaign_dropout.yaml (the paper scenario, 150 s missions, over the
dropout probability 0–0.9; 20 runs per level = 200 missions). Every run shares one plan: the
given ``--plan``, else the planner's (computed once, cached in OUT/plan/, its time reported
apart), or with ``--reference-plan`` the IPOPT-free plan of tests/reference_plan.py (the same
simulation cost, but the missions miss their intercepts). For 1 and 2 workers it reports the
wall time (including starting the worker processes), runs per second, the speed-up (goal ≥
1.8×), the time to 1000 missions extrapolated from the 2-worker rate (goal ≤ 1 min on the
2-core machine), the peak memory of each worker, and checks that both summaries are
byte-identical (``--runs-per-level 100 --workers 2`` runs the 1000 missions themselves). The machine's load average before and after each leg is printed: the
figures mean little if other work shares the cores.
"""

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _plan(args, out: Path):
    from drake_mon.planning.io import load_plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    if args.plan:
        return load_plan(args.plan), f"given ({args.plan})", 0.0
    if args.reference_plan:
        sys.path.insert(0, str(ROOT / "tests"))
        from reference_plan import offset_path_plan
        return offset_path_plan(scenario), "reference (tests/reference_plan.py, no IPOPT)", 0.0
    cached = out / "plan" / "plan.npz"
    if cached.is_file():
        return load_plan(cached), f"planner (cached in {cached})", 0.0
    from drake_mon.planning import plan, save_plan
    start = time.perf_counter()
    p = plan(scenario)
    seconds = time.perf_counter() - start
    save_plan(p, scenario, out / "plan")
    return p, f"planner ({p.solver}: {p.solver_status})", seconds


def _leg(campaign, plan, out: Path, workers: int):
    from drake_mon.campaign import run_campaign
    from drake_mon.campaign.runner import CampaignRunsFailed

    shutil.rmtree(out, ignore_errors=True)
    load_before = os.getloadavg()
    start = time.perf_counter()
    try:
        result = run_campaign(campaign, out, workers=workers, plan=plan, progress=True)
        errors = result.errors
    except CampaignRunsFailed as e:
        print(f"  {e}", file=sys.stderr)
        errors = -1
    wall = time.perf_counter() - start
    records = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("run_*.json"))]
    peak, sim, cpu = {}, [], []
    for r in records:
        w = r.get("worker") or {}
        cpu.append(w.get("cpu_seconds") or 0.0)
        if w.get("pid") is not None:
            peak[w["pid"]] = max(peak.get(w["pid"], 0.0), w["peak_rss_mb"])
        if r["status"] == "ok":
            sim.append(r["metrics"]["sim_wall_seconds"])
    n = len(records)
    # Steady rate: between the first and the last finished run (no worker start-up, no
    # summary), from the run files' modification times.
    mtimes = sorted(p.stat().st_mtime for p in (out / "runs").glob("run_*.json"))
    steady = (n - 1) / (mtimes[-1] - mtimes[0]) if n > 1 and mtimes[-1] > mtimes[0] else None
    return {"workers": workers, "runs": n, "errors": errors, "wall_s": wall,
            "runs_per_s": n / wall, "steady_runs_per_s": steady,
            "cpu_s_per_run": sum(cpu) / max(n, 1), "mean_sim_s": sum(sim) / max(len(sim), 1),
            "successes": sum(r["status"] == "ok" and r["metrics"]["success"] for r in records),
            "peak_rss_mb_per_worker": sorted(round(v, 1) for v in peak.values()),
            "load_before": [round(x, 2) for x in load_before],
            "load_after": [round(x, 2) for x in os.getloadavg()],
            "summary": (out / "summary.csv").read_bytes()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", help="an existing plan.npz of the paper scenario")
    parser.add_argument("--reference-plan", action="store_true",
                        help="use the IPOPT-free plan of tests/reference_plan.py")
    parser.add_argument("--runs-per-level", type=int, default=20,
                        help="runs per dropout level (10 levels; default 20 → 200 missions)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", default=str(ROOT / "out" / "bench_campaign"))
    args = parser.parse_args(argv)

    from drake_mon.campaign import load_campaign

    out = Path(args.out)
    campaign = load_campaign(ROOT / "diagrams" / "campaign_dropout.yaml")
    campaign.runs = args.runs_per_level
    plan, plan_source, plan_seconds = _plan(args, out)
    print(f"plan: {plan_source}" + (f", {plan_seconds:.1f} s" if plan_seconds else ""))
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}")

    legs = []
    for w in args.workers:
        leg = _leg(campaign, plan, out / f"workers_{w}", w)
        legs.append(leg)
        print(f"{w} worker(s): {leg['runs']} missions in {leg['wall_s']:.1f} s = "
              f"{leg['runs_per_s']:.2f} runs/s (steady {leg['steady_runs_per_s'] or 0:.2f}; "
              f"mean simulation {leg['mean_sim_s']:.3f} s, CPU per run "
              f"{leg['cpu_s_per_run']:.3f} s), "
              f"{leg['successes']} successful, errors {leg['errors']}; peak RSS per worker "
              f"{leg['peak_rss_mb_per_worker']} MB; load {leg['load_before']} → "
              f"{leg['load_after']}")
    base = min(legs, key=lambda leg: leg["workers"])
    for leg in [leg for leg in legs if leg is not base]:
        speedup = leg["runs_per_s"] / base["runs_per_s"]
        t1000 = 1000 / leg["runs_per_s"]
        startup = leg["wall_s"] - leg["runs"] / (leg["steady_runs_per_s"] or leg["runs_per_s"])
        t1000_steady = max(startup, 0.0) + 1000 / (leg["steady_runs_per_s"] or leg["runs_per_s"])
        same = leg["summary"] == base["summary"]
        steady_speedup = ((leg["steady_runs_per_s"] or 0) / (base["steady_runs_per_s"] or 1))
        print(f"speed-up {base['workers']} → {leg['workers']} workers: {speedup:.2f}× "
              f"(steady {steady_speedup:.2f}×; goal ≥ 1.8×); 1000 missions with "
              f"{leg['workers']} workers: {t1000:.0f} s = {t1000 / 60:.1f} min at the overall "
              f"rate, {t1000_steady:.0f} s = {t1000_steady / 60:.1f} min as start-up + steady "
              f"rate (goal ≤ 1 min); summaries identical: {same}")
        cores = min(leg["workers"], os.cpu_count() or 1)
        t_cpu = max(startup, 0.0) + 1000 * leg["cpu_s_per_run"] / cores
        print(f"  on {cores} otherwise idle cores (CPU time per run, no contention): "
              f"1000 missions ≈ {t_cpu:.0f} s = {t_cpu / 60:.1f} min")
    report = {"plan": plan_source, "plan_seconds": plan_seconds,
              "legs": [{k: v for k, v in leg.items() if k != "summary"} for leg in legs]}
    (out / "bench_campaign.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out / 'bench_campaign.json'}")


if __name__ == "__main__":
    main()
