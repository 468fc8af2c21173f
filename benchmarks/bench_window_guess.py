"""Benchmark: the replan window's initial guess, fitted Dubins legs against the
constant-speed witness of reachability (issue 20).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_guess.py capture --seeds S … --out F.pkl
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_guess.py compare F.pkl [--json J]

``capture`` flies the generated monitoring missions of the seeds
(:mod:`monitoring_scenarios`) at the default settings and keeps every replan window the
Replanner asks for first (its hard solve: anchor, warp, next intercepts), as plain data.
``compare`` solves each kept window twice in one process, with the initial guess of
:func:`drake_mon.planning.guess.initial_guess` ``legs="fit"`` (the legs fitted before issue
20's witness, the default) and ``legs="witness"`` (the witness from the join pose to the
intercept), in
alternating order, and reports per variant and fleet size: windows solved (hard, as
:func:`drake_mon.replanning.solve_window` does it, stalled-but-feasible accepted),
SQP iterations and CPU seconds (``time.process_time``) median / p95, and the same for the
windows where the fleet must lose time (some vehicle's shortest path from the join to its
intercept, the Dubins path of radius v_min/ω_max, is shorter than v_min × the time to it:
it has to loiter or detour). The load average is printed with every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import monitoring_scenarios as ms  # noqa: E402


def _load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def capture(seeds, out_path, t_final=None):
    from drake_mon.mission import Mission
    from drake_mon.planning import plan
    import drake_mon.systems.replan_solve as rp

    windows = []
    real = rp.solve_window

    def keep(scenario, anchor, warp, next_index, skip=(), relaxed=False, refine=1):
        if not skip and not relaxed and refine == 1:
            windows.append({"seed": seed, "anchor": anchor, "warp": warp,
                            "next_index": [int(x) for x in next_index]})
        return real(scenario, anchor, warp, next_index, skip=skip, relaxed=relaxed,
                    refine=refine)

    rp.solve_window = keep
    try:
        for seed in seeds:
            scenario = ms.scenario(seed)
            w0 = time.perf_counter()
            Mission(scenario, plan(scenario, progress=False), t_final=t_final).run()
            print(f"seed {seed}: {sum(w['seed'] == seed for w in windows)} windows, "
                  f"{time.perf_counter() - w0:.0f} s wall, load {_load()}", flush=True)
            with open(out_path, "wb") as f:
                pickle.dump(windows, f)
    finally:
        rp.solve_window = real
    return windows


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


def solve_one(scenario, w, legs):
    """(ok, cpu s, iterations, message) of the hard window with the ``legs`` guess."""
    from drake_mon.replanning import too_early, window_problem
    from drake_mon.planning.guess import initial_guess
    from drake_mon.planning.planner import solve_problem
    from drake_mon.util.errors import DrakeMonError
    from drake_mon.util.threads import one_blas_thread

    c0 = time.process_time()
    try:
        problem, rows = window_problem(scenario, w["anchor"], w["warp"], w["next_index"],
                                       match_curvature=scenario.monitoring.match_curvature)
        too_early(problem, rows)
        with one_blas_thread():
            start = initial_guess(problem, legs=legs)
            plan = solve_problem(problem, scenario, start=start,
                                 accept_stalled=scenario.monitoring.accept_stalled)
        return True, time.process_time() - c0, int(plan.report.iterations), ""
    except DrakeMonError as e:
        return False, time.process_time() - c0, None, str(e)[:200]


def compare(path, json_path=None):
    from drake_mon.replanning import window_problem

    with open(path, "rb") as f:
        windows = pickle.load(f)
    scenarios = {}
    rows = []
    for j, w in enumerate(windows):
        scen = scenarios.get(w["seed"]) or scenarios.setdefault(w["seed"],
                                                                ms.scenario(w["seed"]))
        try:
            problem, _ = window_problem(scen, w["anchor"], w["warp"], w["next_index"])
            lose = must_lose_time(problem)
        except Exception:  # noqa: BLE001 - a window too close to plan: the solve says so
            lose = None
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
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--seeds", type=int, nargs="+", required=True)
    c.add_argument("--out", required=True)
    c.add_argument("--t-final", type=float, default=None)
    m = sub.add_parser("compare")
    m.add_argument("path")
    m.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if a.cmd == "capture":
        capture(a.seeds, a.out, a.t_final)
    else:
        compare(a.path, a.json)


if __name__ == "__main__":
    main()
