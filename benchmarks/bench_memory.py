"""Benchmark: resident memory over many paper missions in one process, the caller never
calling the garbage collector.

    .venv/bin/python benchmarks/bench_memory.py [--missions 1000] [--t-final 150]
                                               [--no-reuse] [--engine E]

Each mission is ``simulate(scenario, plan, seed=k)`` as a user or a campaign worker calls it
(by default re-arming the diagram of the same shape, ``reuse``; ``--no-reuse`` builds every
mission afresh). Prints RSS (/proc/self/statm) after the first 20 missions and every 100,
the growth beyond the first 20 (goal ≤ 50 MB over 1000), the median seconds per mission and
the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def main():
    import numpy as np

    from drake_mon.mission import simulate
    from drake_mon.planning.plan import Plan
    from drake_mon.scenario import load_scenario

    parser = argparse.ArgumentParser()
    parser.add_argument("--missions", type=int, default=1000)
    parser.add_argument("--t-final", type=float, default=150.0)
    parser.add_argument("--no-reuse", action="store_true")
    parser.add_argument("--engine", default="auto")
    args = parser.parse_args()
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    s.t_final = args.t_final
    plan = Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))
    load = os.getloadavg()[0]
    marks, walls = {}, []
    for k in range(args.missions):
        w0 = time.perf_counter()
        simulate(s, plan, seed=k, engine=args.engine, reuse=not args.no_reuse)
        walls.append(time.perf_counter() - w0)
        if k + 1 == 20 or (k + 1) % 100 == 0:
            marks[k + 1] = rss_mb()
            print(f"{k + 1} missions: RSS {marks[k + 1]:.1f} MB", flush=True)
    print(json.dumps({"missions": args.missions, "t_final": args.t_final,
                      "reuse": not args.no_reuse, "engine": args.engine,
                      "rss_after_20_mb": marks.get(20),
                      "growth_beyond_20_mb": marks[max(marks)] - marks.get(20, marks[max(marks)]),
                      "median_s_per_mission": statistics.median(walls),
                      "load_before": load, "load_after": os.getloadavg()[0]}))


if __name__ == "__main__":
    main()
