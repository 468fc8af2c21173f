"""Benchmark: simulating the mission diagram, against a scipy ``solve_ivp`` peer.

    .venv/bin/python benchmarks/bench_simulation.py [--runs 5] [--sizes 3 10 30 100]

For each fleet size it runs ``simulate`` (the Drake diagram) and ``scipy_peer.simulate_scipy``
(the same closed loop as one vectorized numpy right-hand side), each ``--runs`` times in a
fresh subprocess, and reports the median wall time, the CPU time, the ratio Drake/scipy, the
peak resident memory of the process, and how far the two logs are apart. n = 3 is the paper
scenario with its optimized plan (``drake_mon.planning.plan``); larger fleets are the paper
scenario widened (lanes 3 m apart, one leader in ten, complete graph with 20 % dropouts) and
flown on the optimizer-free plan of ``drake_mon.planning.reference``, which costs the same to
track.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def fleet_scenario(n: int):
    from drake_mon.scenario import VehicleConfig, load_scenario
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    s.t_final = s.t_f  # one fixed span for both engines (by default a run follows γ past t_f)
    if n == 3:
        return s
    vehicles = []
    for i in range(n):
        vehicles.append(VehicleConfig(
            name=f"uav{i + 1}", leader=(i % 10 == 0), initial_position=[-12.0, 3.0 * i],
            initial_heading=0.0, intercept_time=s.t_f * (i + 1) / n,
            initial_gamma=0.1 * ((i % 5) - 2) / 2, initial_pose_offset=[0.5, -0.5, 0.05]))
    s.vehicles = vehicles
    s.name = f"fleet_{n}"
    return s


def one(n: int, runs: int, engine: str, plan_path=None) -> dict:
    """Runs in a subprocess: ``runs`` simulations of size n with ``engine``."""
    import numpy as np
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from drake_mon.mission import simulate
    from drake_mon.planning.reference import offset_path_plan
    s = fleet_scenario(n)
    if n == 3:
        from drake_mon.planning import load_plan, plan
        the_plan = load_plan(plan_path) if plan_path else plan(s)
    else:
        the_plan = offset_path_plan(s, offsets=3.0 * np.arange(n))
    walls, cpus = [], []
    result = None
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        if engine == "drake":
            log = simulate(s, the_plan)
            result = {"t": log.t, "gamma": log.gamma, "uav_state": log.uav_state}
        else:
            from scipy_peer import simulate_scipy
            result = simulate_scipy(s, the_plan)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    out = Path(f"/tmp/bench_sim_{engine}_{n}.npz")
    np.savez(out, **result)
    return {"n": n, "engine": engine, "wall_median": statistics.median(walls),
            "wall_all": walls, "cpu_median": statistics.median(cpus),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "log": str(out)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 30, 100])
    parser.add_argument("--one", nargs=2, metavar=("N", "ENGINE"))
    parser.add_argument("--plan", help="plan.npz of the paper scenario (default: plan it)")
    parser.add_argument("--scipy-runs", type=int, default=None,
                        help="runs of the scipy peer (default: --runs)")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(int(args.one[0]), args.runs, args.one[1], args.plan)))
        return
    import numpy as np
    rows = []
    for n in args.sizes:
        res = {}
        for engine in ("drake", "scipy"):
            runs = args.runs if engine == "drake" or args.scipy_runs is None else args.scipy_runs
            extra = ["--plan", args.plan] if args.plan else []
            proc = subprocess.run([sys.executable, __file__, "--one", str(n), engine,
                                   "--runs", str(runs)] + extra, capture_output=True,
                                  text=True, check=True)
            res[engine] = json.loads(proc.stdout.strip().splitlines()[-1])
        a, b = np.load(res["drake"]["log"]), np.load(res["scipy"]["log"])
        gap = float(np.max(np.abs(a["uav_state"][..., :2] - b["uav_state"][..., :2])))
        row = {"n": n, "drake_s": res["drake"]["wall_median"],
               "drake_cpu_s": res["drake"]["cpu_median"],
               "scipy_s": res["scipy"]["wall_median"],
               "ratio": res["drake"]["wall_median"] / res["scipy"]["wall_median"],
               "drake_peak_mb": res["drake"]["peak_rss_mb"],
               "scipy_peak_mb": res["scipy"]["peak_rss_mb"], "max_position_gap_m": gap}
        rows.append(row)
        print(json.dumps(row), flush=True)
    print("\n| n | Drake median [s] | Drake CPU [s] | scipy median [s] | Drake/scipy | "
          "peak RSS Drake / scipy [MB] | max position gap [m] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']} | {r['drake_s']:.3f} | {r['drake_cpu_s']:.3f} | {r['scipy_s']:.3f} | "
              f"{r['ratio']:.2f} | {r['drake_peak_mb']:.0f} / {r['scipy_peak_mb']:.0f} | "
              f"{r['max_position_gap_m']:.2e} |")
    if len(rows) > 1:
        per = [(r["n"], r["drake_s"] / r["n"]) for r in rows]
        print("\nseconds per vehicle:", ", ".join(f"n={n}: {v:.4f}" for n, v in per))


if __name__ == "__main__":
    main()
