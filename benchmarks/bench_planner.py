"""Planner benchmark (not part of the test suite): Problem 1 for the paper, the 5-, 10-, 20- and
50-UAV scenarios with drake_mon's solver paths and a CasADi + IPOPT exact-Hessian peer.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planner.py [--runs 3] [--scenarios ...]

Methods, each run in a fresh subprocess (a warm process: imports and one small plan first, so
that the figure is ``plan()`` itself):

- ``drake_sqp``: ``plan(scenario)``, the default path (exact-Hessian SQP on Clarabel, cluster
  decomposition, clusters of more than ``clusters.MAX_COUPLED`` vehicles split by the priority
  sweep); ``drake_sqp_coupled``: the same with every cluster solved as one program (the
  planner before issue 23); ``drake_ipopt`` (exact-Hessian IPOPT through cyipopt),
  ``drake_ipopt_drake`` (Drake's L-BFGS IpoptSolver) and ``drake_snopt``: the default path
  with ``planner.solver`` set. "total" is ``plan()`` end to end (guess, solves, dense check);
  "solver" the time inside the QP solver (SQP), inside IPOPT itself apart from the callbacks
  (exact IPOPT; "evaluations" is the callbacks' time), or the NLP solver calls (Drake's).
- ``casadi_ipopt``: the same rows, bounds, cost and initial guess as one CasADi program for
  the whole fleet (separation rows on the pair-segments that come within 20 m in the guess,
  like the old planner), each row group one SX function mapped over its blocks in an MX
  graph, sparse linear rows, ``nlpsol`` with ``expand``, IPOPT with the exact Hessian. Reported twice: "total" is building the
  graph + solving (what a CasADi user waits), "solver" is IPOPT's own wall time including its
  function evaluations (``t_wall_total`` of the solver stats).

Figures are medians over the runs; "cost" is Σ_i ∫‖p̈_i‖² dt [m²/s³] of the returned plan, and
"vs best" its ratio to the lowest cost any method found on the instance.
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
    "twenty_uav": ROOT / "benchmarks/scenarios/twenty_uav.yaml",
    "fifty_uav": ROOT / "benchmarks/scenarios/fifty_uav.yaml",
}
METHODS = ("drake_sqp", "drake_sqp_coupled", "drake_ipopt", "drake_ipopt_drake", "drake_snopt",
           "casadi_ipopt")


def acceleration_cost(problem, control_points) -> float:
    from drake_mon.planning import linear
    Q = linear.acceleration_cost(problem)
    return float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in control_points))


def casadi_plan(scenario):
    """The fleet's program (:func:`drake_mon.planning.nlp.build_row_program`) in CasADi SX."""
    import casadi as ca
    import numpy as np

    from drake_mon.planning.check import check_plan
    from drake_mon.planning.clusters import pair_distances
    from drake_mon.planning.guess import initial_guess
    from drake_mon.planning.nlp import build_row_program
    from drake_mon.planning.planner import check_tolerance
    from drake_mon.planning.problem import build_problem

    t0, c0 = time.perf_counter(), time.process_time()
    problem = build_problem(scenario)
    guess = initial_guess(problem)
    d = pair_distances(problem, guess)
    bound = problem.d_safe + problem.separation_margin
    pairs = [(i, j, tuple(np.flatnonzero(d[i, j] < bound + 20.0).tolist()))
             for i in range(problem.n) for j in range(i + 1, problem.n)]
    prog = build_row_program(problem, range(problem.n), pairs)
    # Measured on the paper scenario (build, IPOPT): MX with mapped SX blocks and expand
    # 7.3 s, 0.64 s; plain SX 7.3 s, 0.69 s; MX without expand 3.1 s, 8.7 s.
    z = ca.MX.sym("z", prog.n_vars)

    def sparse_dm(A):
        A = A.tocsc()
        return ca.DM(ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(),
                                 A.indices.tolist()), A.data)

    V = prog.cost_idx.shape[1]
    x, Qv, qv = ca.SX.sym("x", V), ca.SX.sym("Q", V * V), ca.SX.sym("q", V)
    block_cost = ca.Function("cost", [x, Qv, qv], [
        0.5 * ca.dot(x, ca.mtimes(ca.reshape(Qv, V, V), x)) + ca.dot(qv, x)])
    Zc = ca.horzcat(*[z[ix.tolist()] for ix in prog.cost_idx])
    cost = ca.sum2(block_cost.map(len(prog.cost_idx))(
        Zc, ca.DM(prog.cost_Q.reshape(len(prog.cost_idx), -1).T), ca.DM(prog.cost_q.T)))
    cost += prog.cost_constant
    g = [ca.mtimes(sparse_dm(prog.A_eq), z), ca.mtimes(sparse_dm(prog.A_in), z)]
    lbg = [prog.b_eq, prog.b_in]
    ubg = [prog.b_eq, np.full(len(prog.b_in), np.inf)]
    for ball in prog.balls:
        r = ca.mtimes(ca.DM(ball.P), z[ball.cols.tolist()]) - ca.DM(ball.center)
        g.append(ca.sumsqr(r))
        lbg.append([-np.inf])
        ubg.append([ball.radius ** 2])
    for rb in prog.rows:
        x = ca.SX.sym("x", rb.idx.shape[1])
        H = ca.DM(rb.scale * rb.H.reshape(len(rb.H), -1))
        rows = ca.Function(rb.group, [x], [ca.mtimes(H, ca.vec(ca.mtimes(x, x.T)))])
        X = ca.horzcat(*[z[ix.tolist()] for ix in rb.idx])
        g.append(ca.vec(rows.map(rb.blocks)(X)))
        lbg.append(np.tile(rb.lo, rb.blocks))
        ubg.append(np.tile(rb.hi, rb.blocks))
    p = scenario.planner
    solver = ca.nlpsol("planner", "ipopt", {"x": z, "f": cost, "g": ca.vertcat(*g)},
                       {"expand": True, "print_time": False, "record_time": True,
                        "ipopt": {"print_level": 0, "sb": "yes", "tol": p.optimality_tolerance,
                                  "constr_viol_tol": p.tolerance, "max_iter": p.max_iterations,
                                  "mu_strategy": "monotone", "mu_init": 1e-2}})
    t1 = time.perf_counter()
    sol = solver(x0=prog.pack(guess), lbg=np.concatenate([np.ravel(v) for v in lbg]),
                 ubg=np.concatenate([np.ravel(v) for v in ubg]))
    t2 = time.perf_counter()
    stats = solver.stats()
    cps = prog.unpack(np.asarray(sol["x"]).ravel(), guess.copy())
    report = check_plan(problem, cps, p.dense_samples, check_tolerance(problem, p.tolerance))
    return {"total": t2 - t0, "cpu": time.process_time() - c0, "build": t1 - t0,
            "solve": t2 - t1,
            "solver": float(stats.get("t_wall_total", t2 - t1)),
            "iterations": int(stats.get("iter_count", -1)),
            "status": stats.get("return_status", ""), "cost": acceleration_cost(problem, cps),
            "feasible": bool(report.feasible), "min_separation": report.min_separation}


def run_one(name: str, method: str) -> dict:
    import resource

    from drake_mon.scenario import load_scenario

    scenario = load_scenario(SCENARIOS[name])
    if method.startswith("drake"):
        from drake_mon.planning import clusters, plan
        from drake_mon.planning.problem import build_problem
        solver = method[len("drake_"):]
        if solver == "sqp_coupled":
            solver, clusters.MAX_COUPLED = "sqp", 0  # 0: no limit, every cluster coupled
        scenario.planner.solver = solver
        warm = load_scenario(SCENARIOS["paper_3uav"])  # a warm process: imports, caches
        warm.planner.solver = scenario.planner.solver
        plan(warm, progress=False)
        c0, t0 = time.process_time(), time.perf_counter()
        result = plan(scenario, progress=False)
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        r = result.report
        out = {"total": total, "cpu": cpu, "solver": r.timings["solver"],
               "evaluations": r.timings.get("evaluations"), "guess": r.timings["guess"],
               "check": r.timings["check"], "clusters": len(r.clusters),
               "largest_cluster": int(r.timings["largest_cluster"]),
               "iterations": r.iterations, "status": result.solver_status,
               "cost": acceleration_cost(build_problem(scenario), result.control_points),
               "feasible": bool(r.feasible), "min_separation": r.min_separation}
    else:
        out = casadi_plan(scenario)
    out["maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out["load"] = os.getloadavg()[0]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    ap.add_argument("--methods", nargs="*", default=list(METHODS))
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per run")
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
                try:
                    proc = subprocess.run([sys.executable, __file__, "--one", name, method],
                                          capture_output=True, text=True, env=env,
                                          timeout=args.timeout)
                except subprocess.TimeoutExpired:
                    runs.append({"error": f"no result in {args.timeout:.0f} s"})
                    print(name, method, "run", r, runs[-1]["error"], flush=True)
                    break
                if proc.returncode != 0:
                    runs.append({"error": (proc.stderr.strip().splitlines() or ["?"])[-1]})
                    print(name, method, "run", r, "failed:", runs[-1]["error"], flush=True)
                    break
                runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
                print(name, method, "run", r, json.dumps(runs[-1]), flush=True)
            ok = [x for x in runs if "error" not in x]

            def med(key):
                vals = [x[key] for x in ok if x.get(key) is not None]
                return statistics.median(vals) if vals else None
            results[(name, method)] = {
                "runs": len(ok), "total": med("total"), "cpu": med("cpu"), "solver": med("solver"),
                "evaluations": med("evaluations"), "iterations": med("iterations"),
                "load": med("load"),
                "build": med("build"), "cost": ok[-1]["cost"] if ok else None,
                "feasible": all(x["feasible"] for x in ok) if ok else None,
                "maxrss_mb": max((x["maxrss_mb"] for x in ok), default=None),
                "status": ok[-1]["status"] if ok else runs[-1].get("error"),
                "clusters": ok[-1].get("clusters") if ok else None,
                "largest_cluster": ok[-1].get("largest_cluster") if ok else None}
    Path(args.json).write_text(json.dumps({f"{k[0]}/{k[1]}": v for k, v in results.items()},
                                          indent=2) + "\n")
    print(markdown(results, args.scenarios, args.methods))


def markdown(results, scenarios, methods) -> str:
    def f(x, fmt="{:.3f}"):
        return "—" if x is None else fmt.format(x)
    lines = ["| scenario | method | runs | total [s] | CPU [s] | solver [s] | evaluations [s] | "
             "iterations | total / peer solver | cost | vs best | clusters (largest) | "
             "peak RSS [MB] | load | status |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in scenarios:
        peer = results.get((name, "casadi_ipopt"), {}).get("solver")
        costs = [results[(name, m)]["cost"] for m in methods
                 if results[(name, m)]["cost"] is not None and results[(name, m)]["feasible"]]
        best = min(costs) if costs else None
        for method in methods:
            r = results[(name, method)]
            ratio = r["total"] / peer if (peer and r["total"]) else None
            rel = r["cost"] / best if (best and r["cost"] is not None) else None
            cl = ("—" if r["clusters"] is None
                  else f"{r['clusters']} ({r['largest_cluster']})")
            lines.append(
                f"| {name} | {method} | {r['runs']} | {f(r['total'])} | {f(r['cpu'])} | "
                f"{f(r['solver'])} | {f(r.get('evaluations'))} | "
                f"{f(r.get('iterations'), '{:.0f}')} | "
                f"{f(ratio, '{:.2f}')}× | {f(r['cost'], '{:.4f}')} | {f(rel, '{:.4f}')} | {cl} | "
                f"{f(r['maxrss_mb'], '{:.0f}')} | {f(r.get('load'), '{:.1f}')} | {r['status']} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
