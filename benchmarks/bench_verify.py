"""Benchmark: the whole ``verify`` (PE, Theorem 1, certificates, SOS, simulated run and bound)
for the paper scenario, the lossy 5-UAV scenario and 5, 10, 20 and 50 vehicles; median of ≥ 3
runs and peak memory.

    .venv/bin/python benchmarks/bench_verify.py [--runs 3] [--only paper,5]

Each scenario runs in a fresh child process (peak RSS from ``resource.getrusage`` of the
child); the simulation uses the optimizer-free offset-path plan (verify's default), so the
planner is not timed. Goals: paper ≤ 2 s, 20 vehicles ≤ 60 s, 50 vehicles ≤ 30 s (issue 21).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"paper": "diagrams/paper_3uav.yaml", "5": "diagrams/verify_5uav.yaml",
             "10": "diagrams/verify_10uav.yaml", "20": "diagrams/verify_20uav.yaml",
             "50": "diagrams/verify_50uav.yaml", "lossy5": "diagrams/five_uav_two_leaders.yaml"}

CHILD = r"""
import json, resource, sys, time
from drake_mon.scenario import load_scenario
from drake_mon.reports.verify import verify
sc = load_scenario(sys.argv[1])
t0 = time.perf_counter()
r = verify(sc)
wall = time.perf_counter() - t0
print(json.dumps({"wall": wall, "timing": r.timing_seconds,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "certified_rate": r.certified_rate, "kind": r.certified_rate_kind,
                  "solver": r.certified_rate_solver, "exact_rate": r.exact_rate,
                  "exact_ms": r.exact_mean_square_rate,
                  "lmi_32_feasible": r.lmi_32_feasible, "lambda_tc": r.lambda_tc,
                  "stable": r.stable}))
"""


def run(path: str) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, path], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--only", default=",".join(SCENARIOS))
    args = parser.parse_args(argv)
    rows = []
    for key in args.only.split(","):
        load_before = os.getloadavg()[0]
        results = [run(SCENARIOS[key]) for _ in range(args.runs)]
        walls = [r["wall"] for r in results]
        r = results[0]
        ratio = (r["certified_rate"] / r["lambda_tc"]
                 if r["certified_rate"] and r["lambda_tc"] else None)
        phases = {k: statistics.median(x["timing"][k] for x in results)
                  for k in r["timing"]}
        rows.append({"scenario": key, "median_s": statistics.median(walls), "runs": walls,
                     "peak_rss_mb": max(x["peak_rss_mb"] for x in results), "phases": phases,
                     "certified_rate": r["certified_rate"], "kind": r["kind"],
                     "solver": r["solver"], "exact_rate": r["exact_rate"] or r["exact_ms"],
                     "lmi_32_feasible": r["lmi_32_feasible"], "lambda_tc": r["lambda_tc"],
                     "certified_over_lambda_tc": ratio,
                     "load_1min": [load_before, os.getloadavg()[0]]})
        print(json.dumps(rows[-1]), flush=True)
    return rows


if __name__ == "__main__":
    main()
