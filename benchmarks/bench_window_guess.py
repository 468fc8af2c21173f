"""Benchmark: the replan window's initial guess, fitted Dubins legs against the
constant-speed witness of reachability (issue 20).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_solve.py capture --seeds S … --out F.pkl
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_guess.py F.pkl [--json J]

The windows are those :mod:`bench_window_solve` captures from real runs (every problem the
Replanner hands to the planner). Each hard window (not a relaxed retry, not an offline plan)
is solved twice in one process, with the initial guess of
:func:`drake_mon.planning.guess.initial_guess` ``legs="fit"`` (the legs fitted before issue
20's witness, the default) and ``legs="witness"`` (the witness from the join pose to the
intercept), in alternating order, and reported per variant and fleet size: windows solved
(as the Replanner solves them, stalled-but-feasible accepted), SQP iterations and CPU seconds
(``time.process_time``) median / p95, and the same for the windows where the fleet must lose
time (some vehicle's shortest path from the join to its intercept, the Dubins path of radius
v_min/ω_max, is shorter than v_min × the time to it: it has to loiter or detour). The load
average is printed with every figure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_window_solve import _load, replan_windows, scenario_of  # noqa: E402


def must_lose_time(problem) -> bool:
    """Some vehicle's shortest flight to its intercept at v_min arrives early."""
    from drake_mon.planning.dubins import dubins_path

    lim = problem.limits
    for task in problem.tasks:
        ic = task.intercept
        L = dubins_path(task.start, task.start_heading, ic.target, ic.heading,
                        lim.v_min / lim.omega_max).length
        if L < lim.v_min * ic.time:
            return True
    return False


def solve_one(scenario, item, legs):
    """(ok, cpu s, iterations, message) of the captured window with the ``legs`` guess."""
    from drake_mon.planning.guess import initial_guess
    from drake_mon.planning.planner import solve_problem
    from drake_mon.util.errors import DrakeMonError
    from drake_mon.util.threads import one_blas_thread

    c0 = time.process_time()
    try:
        with one_blas_thread():
            start = initial_guess(item["problem"], legs=legs)
            plan = solve_problem(item["problem"], scenario, start=start, **item["kwargs"])
        return True, time.process_time() - c0, int(plan.report.iterations), ""
    except DrakeMonError as e:
        return False, time.process_time() - c0, None, str(e)[:200]


def hard_windows(path):
    """The captured replan windows of ``path`` with hard intercepts (not relaxed)."""
    from drake_mon.replanning.window import RELAXED_RADIUS

    return [it for it in replan_windows(path) if it["problem"].epsilon < RELAXED_RADIUS]


def compare(path, json_path=None):
    windows = hard_windows(path)
    scenarios = {}
    rows = []
    for j, w in enumerate(windows):
        scen = scenario_of(w, scenarios)
        lose = must_lose_time(w["problem"])
        row = {"seed": w["seed"], "n": scen.n, "lose_time": lose}
        order = ("fit", "witness") if j % 2 == 0 else ("witness", "fit")
        for legs in order:
            ok, cpu, it, msg = solve_one(scen, w, legs)
            row[legs] = {"ok": ok, "cpu": cpu, "iterations": it, "message": msg}
        rows.append(row)
        print(f"{j:3d} seed {w['seed']} n={scen.n} lose={lose} "
              f"fit {row['fit']['ok']} {row['fit']['cpu']:.2f}s it={row['fit']['iterations']} "
              f"| witness {row['witness']['ok']} {row['witness']['cpu']:.2f}s "
              f"it={row['witness']['iterations']}  load {_load()}", flush=True)
    out = {"windows": rows, "load_end": _load(), "table": table(rows)}
    print(out["table"])
    if json_path:
        Path(json_path).write_text(json.dumps(out, indent=1))
    return out


def table(rows) -> str:
    lines = ["| fleet | windows | guess | solved | CPU median / p95 [s] | iterations median / p95 |",
             "|---|---|---|---|---|---|"]
    groups = [("3–4 UAVs", lambda r: r["n"] <= 4), ("5 UAVs", lambda r: r["n"] == 5),
              ("6 UAVs", lambda r: r["n"] >= 6)]
    for label, sel in groups:
        for lose in (None, True):
            sub = [r for r in rows if sel(r) and (lose is None or r["lose_time"])]
            if not sub:
                continue
            name = label + (" (must lose time)" if lose else "")
            for legs, pretty in (("fit", "fitted legs"), ("witness", "witness")):
                cpu = [r[legs]["cpu"] for r in sub]
                it = [r[legs]["iterations"] for r in sub if r[legs]["iterations"] is not None]
                ok = sum(r[legs]["ok"] for r in sub)
                lines.append(
                    f"| {name} | {len(sub)} | {pretty} | {ok}/{len(sub)} | "
                    f"{np.median(cpu):.2f} / {np.percentile(cpu, 95):.2f} | "
                    + (f"{np.median(it):.0f} / {np.percentile(it, 95):.0f} |" if it else "– |"))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path", help="windows captured by bench_window_solve.py capture")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    compare(a.path, a.json)


if __name__ == "__main__":
    main()
