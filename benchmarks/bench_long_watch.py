"""Benchmark: where the time of a long monitoring watch goes (issue 33).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_long_watch.py [--repeat R] [--profile]
        [--scenario diagrams/long_watch.yaml] [--symbolic-peer]

Flies the scenario (default ``diagrams/long_watch.yaml``, 3 UAVs, 600 s) with replanning and
without it (``scenario.monitoring.without_replanning``, the same first plan) in one process, ``repeat``
times each in alternation, and prints per run the CPU seconds (``time.process_time``) of the
whole ``Mission.run``, of the replans (the sum of the records' ``solve_cpu_seconds``: the
fallback, the assignment and the solves) and of the simulation (the rest), the wall seconds,
and the medians; then the ratio of the run with replanning to the one without. With
``--profile`` one more run with replanning under cProfile prints the 25 functions of largest
cumulative time below ``Mission.run``. The load average is printed with every run.

With ``--symbolic-peer`` the peer is instead the same run with replanning whose trackers
evaluate the switchable reference law as symbolic expressions (``switchable_reference_law``
after ``scale_law``: the law as flown before issue 33's numpy law), alternated with the run
as shipped (``SwitchableReference``); it prints their CPU split, the ratio, and whether the two
logs are equal bit for bit.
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


def symbolic_reference(n: int, degree: int):
    """The switchable reference as the symbolic laws (scale_law → switchable_reference_law),
    a Diagram with SwitchableReference's ports (the peer of ``--symbolic-peer``)."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_mon.systems.plan_switch import scale_law, switchable_reference_law
    builder = DiagramBuilder()
    ref_in, ref_out = switchable_reference_law("reference", n, degree).add_to(builder)
    scale_in, scale_out = scale_law("virtual_time", n).add_to(builder)
    builder.Connect(scale_out["virtual_time"], ref_in["virtual_time"])
    builder.ExportInput(scale_in["gamma"], "gamma")
    builder.ExportInput(scale_in["plan_scale"], "plan_scale")
    builder.ExportInput(ref_in["plan"], "plan")
    builder.ExportOutput(ref_out["reference"], "reference")
    return builder.Build()


def fly_symbolic_peer(scenario, first, repeat):
    """The shipped run against the symbolic-law peer, alternated; returns the rows."""
    from drake_mon.mission import Mission
    from drake_mon.systems import plan_switch

    shipped = plan_switch.SwitchableReference
    rows, logs = {"python": [], "symbolic": []}, {}
    for _ in range(repeat):
        for name in ("python", "symbolic"):
            plan_switch.SwitchableReference = shipped if name == "python" else \
                symbolic_reference
            try:
                load = _load()
                w0, c0 = time.perf_counter(), time.process_time()
                log = Mission(scenario, first).run()
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            finally:
                plan_switch.SwitchableReference = shipped
            solves = float(sum(r.get("solve_cpu_seconds") or 0.0 for r in log.replans or []))
            rows[name].append({"cpu": cpu, "wall": wall, "sim_cpu": cpu - solves})
            logs[name] = log
            print(f"{name:9s} CPU {cpu:.2f} s (simulation {cpu - solves:.2f}), wall "
                  f"{wall:.2f} s; load {load}", flush=True)
    a, b = logs["python"], logs["symbolic"]
    same = all(np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True)
               for k, v in vars(a).items() if isinstance(v, np.ndarray))
    return rows, same


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "diagrams" / "long_watch.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--symbolic-peer", action="store_true")
    args = ap.parse_args(argv)
    from drake_mon.scenario.monitoring import without_replanning
    from drake_mon.planning import plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    first = plan(scenario, progress=False)
    off = without_replanning(scenario)
    fly(off, first)  # warm-up (imports, caches)
    if args.symbolic_peer:
        rows, same = fly_symbolic_peer(scenario, first, args.repeat)
        med = {k: {f: float(np.median([r[f] for r in v])) for f in ("cpu", "sim_cpu")}
               for k, v in rows.items()}
        py, sym = med["python"], med["symbolic"]
        print(f"\nmedian simulation CPU (the run less its replans): SwitchableReference "
              f"{py['sim_cpu']:.2f} s, symbolic law {sym['sim_cpu']:.2f} s (ratio "
              f"{sym['sim_cpu'] / py['sim_cpu']:.2f}); whole run {py['cpu']:.2f} vs "
              f"{sym['cpu']:.2f} s; logs equal bit for bit: {same}")
        return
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
