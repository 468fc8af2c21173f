"""Planner benchmark (not part of the test suite): Problem 1 for the paper, the 5-UAV and the
10-UAV scenario, with Drake + IPOPT, Drake + SNOPT, and the same transcription written with
CasADi Opti + IPOPT (exact Hessian, and L-BFGS like Drake's), from the same initial guess.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planner.py [--runs 5] [--markdown]

Each (scenario, method) runs in a fresh subprocess, so that its peak resident memory
(``resource.getrusage``, the C++ solvers included) and its tracemalloc peak (Python only) are
its own. Times are wall-clock medians over the runs: "total" is ``plan(scenario)`` end to end
(guess, build, solve, dense check) for Drake and build + solve for CasADi; "solve" is the
solver call alone.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {
    "paper_3uav": ROOT / "diagrams/paper_3uav.yaml",
    "five_uav": ROOT / "diagrams/five_uav_two_leaders.yaml",
    "ten_uav": ROOT / "benchmarks/scenarios/ten_uav.yaml",
}
METHODS = ("drake_ipopt", "drake_snopt", "casadi_ipopt", "casadi_ipopt_lbfgs")


def casadi_plan(scenario, hessian="exact"):
    """The same transcription in CasADi Opti (same variables, rows, bounds, cost, guess)."""
    import casadi as ca
    import numpy as np

    from drake_mon.planning import linear
    from drake_mon.planning.guess import initial_guess
    from drake_mon.planning.planner import separation_pairs
    from drake_mon.planning.problem import build_problem
    from drake_mon.planning.transcription import (
        INTERCEPT_MARGIN, SEPARATION_SCALE_LENGTH, separation_forms, speed_turn_forms)

    t0 = time.perf_counter()
    problem = build_problem(scenario)
    guess = initial_guess(problem)
    N, S = problem.degree, problem.segments
    V = 2 * (N + 1)
    lim = problem.limits
    opti = ca.Opti()
    X = [opti.variable(linear.n_vars(problem)) for _ in range(problem.n)]
    dyn = speed_turn_forms(problem)
    K = dyn.shape[0] // 3
    lb = np.concatenate([np.full(K, lim.v_min ** 2), np.zeros(2 * K)])
    ub = np.concatenate([np.full(K, lim.v_max ** 2), np.full(2 * K, np.inf)])
    Q = linear.acceleration_cost(problem)
    cost = 0
    for i, task in enumerate(problem.tasks):
        x = X[i]
        cost += ca.bilin(ca.DM(Q), x, x)
        A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
        opti.subject_to(ca.mtimes(ca.DM(A_eq), x) == ca.DM(b_eq))
        opti.subject_to(ca.mtimes(ca.DM(A_in), x) >= ca.DM(lb_in))
        P = linear.intercept_position_map(problem, task)
        eps = problem.intercept_aim * problem.epsilon * (1 - INTERCEPT_MARGIN)
        opti.subject_to(ca.sumsqr(ca.mtimes(ca.DM(P), x) - ca.DM(task.intercept.target))
                        <= eps ** 2)
        for k in range(S):
            z = x[k * V:(k + 1) * V]
            rows = ca.vertcat(*[ca.bilin(ca.DM(H), z, z) for H in dyn])
            opti.subject_to(opti.bounded(ca.DM(lb), rows, ca.DM(ub)))
        opti.set_initial(x, guess[i].reshape(-1))
    sep = separation_forms(problem) / SEPARATION_SCALE_LENGTH ** 2
    d2 = problem.d_safe ** 2 / SEPARATION_SCALE_LENGTH ** 2
    for i, j, segs in separation_pairs(problem, guess):
        for k in segs:
            z = ca.vertcat(X[i][k * V:(k + 1) * V], X[j][k * V:(k + 1) * V])
            rows = ca.vertcat(*[ca.bilin(ca.DM(H), z, z) for H in sep])
            opti.subject_to(rows >= d2)
    opti.minimize(cost)
    p = scenario.planner
    ipopt = {"print_level": 0, "sb": "yes", "tol": p.optimality_tolerance,
             "constr_viol_tol": p.tolerance, "max_iter": p.max_iterations,
             "mu_strategy": "monotone", "mu_init": 1e-2}
    if hessian != "exact":
        ipopt.update(hessian_approximation="limited-memory",
                     limited_memory_max_history=p.ipopt_memory)
    opti.solver("ipopt", {"print_time": False}, ipopt)
    t1 = time.perf_counter()
    sol = opti.solve()
    t2 = time.perf_counter()
    stats = sol.stats()
    return {"total": t2 - t0, "solve": t2 - t1, "iterations": stats.get("iter_count", -1),
            "status": stats.get("return_status", ""), "cost": float(sol.value(cost))}


def run_one(name: str, method: str) -> dict:
    import resource
    import tracemalloc

    from drake_mon.scenario import load_scenario

    scenario = load_scenario(SCENARIOS[name])
    tracemalloc.start()
    if method.startswith("drake"):
        from drake_mon.planning import plan
        scenario.planner.solver = method.split("_")[1]
        t0 = time.perf_counter()
        result = plan(scenario)
        total = time.perf_counter() - t0
        import numpy as np
        from drake_mon.planning import linear
        from drake_mon.planning.problem import build_problem
        Q = linear.acceleration_cost(build_problem(scenario))
        cost = float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in result.control_points))
        out = {"total": total, "solve": result.report.timings["solve"],
               "rounds": result.report.timings.get("rounds", 1),
               "status": result.solver_status, "cost": cost,
               "min_separation": result.report.min_separation}
    else:
        out = casadi_plan(scenario, "exact" if method == "casadi_ipopt" else "lbfgs")
    _, peak = tracemalloc.get_traced_memory()
    out["tracemalloc_peak_mb"] = peak / 2 ** 20
    out["maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    ap.add_argument("--methods", nargs="*", default=list(METHODS))
    ap.add_argument("--one", nargs=2, metavar=("SCENARIO", "METHOD"), help=argparse.SUPPRESS)
    ap.add_argument("--json", default=str(ROOT / "benchmarks/planner_results.json"))
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(*args.one)))
        return
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    results = {}
    for name in args.scenarios:
        for method in args.methods:
            runs = []
            for r in range(args.runs):
                proc = subprocess.run([sys.executable, __file__, "--one", name, method],
                                      capture_output=True, text=True, env=env)
                if proc.returncode != 0:
                    runs.append({"error": proc.stderr.strip().splitlines()[-1:]})
                    print(name, method, "run", r, "failed:", runs[-1]["error"], flush=True)
                    break
                runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
                print(name, method, "run", r, json.dumps(runs[-1]), flush=True)
            ok = [x for x in runs if "error" not in x]
            results[(name, method)] = {
                "runs": len(ok),
                "total": statistics.median(x["total"] for x in ok) if ok else None,
                "solve": statistics.median(x["solve"] for x in ok) if ok else None,
                "maxrss_mb": max(x["maxrss_mb"] for x in ok) if ok else None,
                "tracemalloc_peak_mb": max(x["tracemalloc_peak_mb"] for x in ok) if ok else None,
                "cost": ok[-1]["cost"] if ok else None,
                "status": ok[-1]["status"] if ok else str(runs[-1].get("error")),
                "iterations": ok[-1].get("iterations") if ok else None,
            }
    Path(args.json).write_text(json.dumps({f"{k[0]}/{k[1]}": v for k, v in results.items()},
                                          indent=2) + "\n")
    print(markdown(results, args.scenarios, args.methods))


def markdown(results, scenarios, methods) -> str:
    def f(x, fmt="{:.2f}"):
        return "—" if x is None else fmt.format(x)
    lines = ["| scenario | method | runs | median total [s] | median solve [s] | "
             "total / CasADi | peak RSS [MB] | Python peak [MB] | cost | status |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name in scenarios:
        ref = results.get((name, "casadi_ipopt"), {}).get("total")
        for method in methods:
            r = results[(name, method)]
            ratio = (r["total"] / ref) if (ref and r["total"]) else None
            lines.append(f"| {name} | {method} | {r['runs']} | {f(r['total'], '{:.3f}')} | "
                         f"{f(r['solve'], '{:.3f}')} | {f(ratio)}× | {f(r['maxrss_mb'], '{:.0f}')} | "
                         f"{f(r['tracemalloc_peak_mb'], '{:.1f}')} | {f(r['cost'], '{:.3f}')} | "
                         f"{r['status']} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
