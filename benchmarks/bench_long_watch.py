"""Benchmark: where the time of a long monitoring watch goes (issue 33).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_long_watch.py [--repeat R] [--profile]
        [--scenario diagrams/long_watch.yaml]

Flies the scenario (default ``diagrams/long_watch.yaml``, 3 UAVs, 600 s) with replanning and
without it (``replanning.without_replanning``, the same first plan) in one process, ``repeat``
times each in alternation, and prints per run the CPU seconds (``time.process_time``) of the
whole ``Mission.run``, of the replans (the sum of the records' ``solve_cpu_seconds``: the
fallback, the assignment and the solves) and of the simulation (the rest), the wall seconds,
and the medians; then the ratio of the run with replanning to the one without. With
``--profile`` one more run with replanning under cProfile prints the 25 functions of largest
cumulative time below ``Mission.run``. The load average is printed with every run.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _load() -> str:
    return "%.2f %.2f %.2f" % os.getloadavg()


def fly(scenario, first):
    from drake_mon.mission import Mission

    w0, c0 = time.perf_counter(), time.process_time()
    log = Mission(scenario, first).run()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    rec = log.replans or []
    solves = float(sum(r.get("solve_cpu_seconds") or 0.0 for r in rec))
    return {"cpu": cpu, "wall": wall, "solves_cpu": solves, "sim_cpu": cpu - solves,
            "replans": len(rec), "t_end": float(log.t[-1]),
            "failed": sum(r["outcome"] == "failed" for r in rec),
            "fallback": sum(bool(r.get("fallback")) for r in rec),
            "late_cpu": sum(bool(r.get("late_cpu")) for r in rec)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "diagrams" / "long_watch.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args(argv)
    from drake_mon.mission import replanning
    from drake_mon.planning import plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    first = plan(scenario, progress=False)
    off = replanning.without_replanning(scenario)
    fly(off, first)  # warm-up (imports, caches)
    rows = {"with": [], "without": []}
    for _ in range(args.repeat):
        for name, sc in (("with", scenario), ("without", off)):
            load = _load()
            r = fly(sc, first)
            rows[name].append(r)
            print(f"{name:8s} CPU {r['cpu']:.2f} s (replans {r['solves_cpu']:.2f}, simulation "
                  f"{r['sim_cpu']:.2f}), wall {r['wall']:.2f} s, {r['replans']} replans, "
                  f"failed {r['failed']}, fallback {r['fallback']}, late (CPU) "
                  f"{r['late_cpu']}; load {load}", flush=True)
    med = {k: {f: float(np.median([r[f] for r in v])) for f in ("cpu", "wall", "solves_cpu",
                                                                  "sim_cpu")}
           for k, v in rows.items()}
    w, wo = med["with"], med["without"]
    print(f"\nmedian with replanning: CPU {w['cpu']:.2f} s = replans {w['solves_cpu']:.2f} + "
          f"simulation {w['sim_cpu']:.2f}; wall {w['wall']:.2f} s")
    print(f"median without: CPU {wo['cpu']:.2f} s; wall {wo['wall']:.2f} s")
    print(f"ratio with / without (CPU): {w['cpu'] / wo['cpu']:.2f}; simulation alone "
          f"{w['sim_cpu'] / wo['cpu']:.2f}")
    if args.profile:
        from drake_mon.mission import Mission
        pr = cProfile.Profile()
        pr.enable()
        Mission(scenario, first).run()
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("cumulative").print_stats(25)
        print(s.getvalue())


if __name__ == "__main__":
    main()
