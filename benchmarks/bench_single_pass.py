"""Benchmark: single-pass missions whose target changes speed just before an intercept, each
flown with several pace laws and estimators (issue 32).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_single_pass.py [--seeds S …]
        [--variants paper/alpha_beta feedforward/kalman …] [--json F]

For each seed of :data:`single_pass_scenarios.SEEDS` it generates the scenario, plans it
once (Problem 1; the plan does not depend on the pace law or the estimator) and flies it with
each variant ``pace_law/estimator`` (``coordination.pace_law``, ``target.estimator``). Per
intercept: its miss distance (within ε or not) and the timing error |τ_i − T_true| at the
instant it is judged (γ_i reaches iΔ; T_true = the target's true virtual time then, its true
arc length over the nominal speed). Per run: whether Theorem 1's (5) (after the initial
transient of 10 s: the generated initial offsets alone exceed it at t = 0), (17) and (18)
hold, judged from the laws (drake_mon.metrics.assumptions). Totals per variant: intercepts within ε, the
median / 95th percentile / worst timing error against the goal 0.25 ε / v_nom, runs with
(5)/(18) violated, and the CPU seconds of the runs (``time.process_time``). The load average
is printed with every seed; results are written as JSON after every seed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import single_pass_scenarios as sp  # noqa: E402

VARIANTS = ("paper/alpha_beta", "rate_limited/alpha_beta", "feedforward/alpha_beta",
            "rate_limited/kalman", "feedforward/kalman")


def _load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def timing_errors(scenario, metrics) -> list:
    """|τ_i − T_true| [s] at each judged intercept (τ_i = its scheduled time then)."""
    from drake_mon.path import TargetModel

    model = TargetModel(scenario.target)
    v = float(scenario.target.nominal_speed)
    out = []
    for rec in metrics.intercepts:
        if rec.get("time") is None:
            out.append(None)
            continue
        true = float(model.true.distance(np.float64(rec["time"]))) / v
        out.append(abs(float(rec["scheduled_time"]) - true))
    return out


def run_seed(seed: int, variants, ki=None) -> dict:
    from drake_mon.analysis import pace_loop
    from drake_mon.metrics import evaluate_mission
    from drake_mon.mission import simulate
    from drake_mon.planning import plan

    base = sp.scenario(seed)
    out = {"seed": seed, "n": base.n, "leaders": len(base.leaders),
           "description": base.description, "load_before": _load(), "variants": {}}
    try:
        first = plan(base, progress=False)
    except Exception as e:  # noqa: BLE001 - a plan that fails is a result
        out["plan_error"] = str(e)
        return out
    gains = {}
    if ki == "damped":  # k_i by the loop analysis (pace_loop.damped_integral_gain)
        gains["ki"] = pace_loop.damped_integral_gain(
            base.coordination, pace_loop.mean_adjacency(base), base.leaders)
    elif ki is not None:
        gains["ki"] = float(ki)
    out["ki"] = gains.get("ki", float(base.coordination.ki))
    for variant in variants:
        law, estimator = variant.split("/")
        scen = sp.scenario(seed, coordination={"pace_law": law, **gains},
                           target={"estimator": estimator})
        c0 = time.process_time()
        log = simulate(scen, first)
        cpu = time.process_time() - c0
        m = evaluate_mission(log, first, scen)
        conds = m.theorem1["conditions"]
        b5 = m.to_dict()["bound_5_after_transient"]
        out["variants"][variant] = {
            "misses": [r["miss_distance"] for r in m.intercepts],
            "outcomes": [r["outcome"] for r in m.intercepts],
            "timing_errors": timing_errors(scen, m),
            "epsilon": float(scen.planner.epsilon),
            "bound_5": bool(b5["holds"]), "bound_17": bool(conds["(17)"]["holds"]),
            "bound_18": bool(conds["(18)"]["holds"]), "run_cpu": cpu}
    out["load_after"] = _load()
    return out


def summary(results, variants) -> str:
    """The RESULTS.md table: one row per variant."""
    lines = ["| pace law / estimator | within ε | worst miss [m] | timing error median / p95 / "
             "max [s] (goal p95 ≤ 0.125) | runs with (5) / (18) violated | run CPU median [s] |",
             "|---|---|---|---|---|---|"]
    for v in variants:
        rows = [r["variants"][v] for r in results if v in r.get("variants", {})]
        met = sum(o == "intercepted" for r in rows for o in r["outcomes"])
        total = sum(len(r["outcomes"]) for r in rows)
        misses = [x for r in rows for x in r["misses"] if x is not None]
        errs = [x for r in rows for x in r["timing_errors"] if x is not None]
        b5 = sum(not r["bound_5"] for r in rows)
        b18 = sum(not r["bound_18"] for r in rows)
        cpu = [r["run_cpu"] for r in rows]
        lines.append(
            f"| `{v}` | {met} / {total} ({100.0 * met / max(total, 1):.1f} %) | "
            f"{max(misses) if misses else float('nan'):.3f} | "
            f"{np.median(errs):.3f} / {np.percentile(errs, 95):.3f} / {max(errs):.3f} | "
            f"{b5} / {b18} of {len(rows)} | {np.median(cpu):.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(sp.SEEDS))
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS))
    ap.add_argument("--ki", default=None,
                    help="k_i of every run: a number, or 'damped' (the largest k_i·2^-j whose "
                         "linearized loop has damping ≥ 0.25: pace_loop.damped_integral_gain)")
    ap.add_argument("--json", help="write the results here (after every seed)")
    ap.add_argument("--table", help="read results from this JSON and print the table only")
    args = ap.parse_args(argv)
    if args.table:
        results = json.loads(Path(args.table).read_text())
        print(summary(results, args.variants))
        return
    results = []
    for seed in args.seeds:
        r = run_seed(seed, args.variants, args.ki)
        results.append(r)
        if "plan_error" in r:
            print(f"seed {seed}: plan failed: {r['plan_error'][:120]}", flush=True)
        else:
            parts = []
            for v, x in r["variants"].items():
                met = sum(o == "intercepted" for o in x["outcomes"])
                worst = max(m for m in x["misses"] if m is not None)
                parts.append(f"{v} {met}/{len(x['outcomes'])} worst {worst:.2f} m "
                             f"dt {max(e for e in x['timing_errors'] if e is not None):.2f} s")
            print(f"seed {seed} ({r['n']} UAVs, k_i {r['ki']:g}): " + "; ".join(parts)
                  + f"; load {r['load_before']}", flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(results, indent=1, default=float))
    print()
    print(summary(results, args.variants))


if __name__ == "__main__":
    main()
