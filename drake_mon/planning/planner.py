"""``plan(scenario) -> Plan``: build Problem 1, solve it with IPOPT (or SNOPT), check it.

Steps: the numbers of the problem and the reachability pre-check
(:mod:`~drake_mon.planning.problem`), the initial guess (:mod:`~drake_mon.planning.guess`), the
program (:mod:`~drake_mon.planning.transcription`), the solve, and the dense-sampling check of
every constraint group (:mod:`~drake_mon.planning.check`). A solver failure or a failed check
raises :class:`~drake_mon.errors.PlanningError` naming the violated groups at the returned point.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from drake_mon.errors import PlanningError
from drake_mon.planning.check import check_plan, describe_violations, sample_fleet
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import PlanningProblem, build_problem
from drake_mon.planning.transcription import build_program
from drake_mon.scenario import Scenario

IPOPT_OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    # Measured on the paper scenario: the monotone barrier update from a small initial μ
    # (the guess is good) needs fewer iterations and fewer linear solves than "adaptive".
    "mu_strategy": "monotone",
    "mu_init": 1e-2,
}
"""IPOPT options beyond tolerance and iteration limit (which come from the scenario). Drake
gives IPOPT no Hessian: it runs its limited-memory quasi-Newton method."""

SNOPT_OPTIONS = {}


def solver_options(scenario: Scenario, overrides=None) -> tuple:
    """(solver, SolverOptions) for ``scenario.planner``; ``overrides`` adds or replaces
    options of the chosen solver (the benchmark uses it)."""
    p = scenario.planner
    opts = SolverOptions()
    if p.solver == "snopt":
        solver = SnoptSolver()
        values = {"Major optimality tolerance": p.optimality_tolerance,
                  "Major feasibility tolerance": p.tolerance,
                  "Major iterations limit": p.max_iterations,
                  "Iterations limit": 100 * p.max_iterations,
                  **SNOPT_OPTIONS, **(overrides or {})}
    else:
        solver = IpoptSolver()
        values = {"tol": p.optimality_tolerance, "constr_viol_tol": p.tolerance,
                  "max_iter": p.max_iterations,
                  "limited_memory_max_history": p.ipopt_memory, **IPOPT_OPTIONS, **(overrides or {})}
    for k, v in values.items():
        opts.SetOption(solver.solver_id(), k, v)
    return solver, opts


def _status(result, solver_name) -> tuple:
    """(status text, iterations) from the solver details."""
    try:
        d = result.get_solver_details()
    except Exception:  # noqa: BLE001 - details are informative only
        return str(result.get_solution_result()), -1
    if solver_name == "ipopt":
        return d.ConvertStatusToString(), -1
    return f"info {d.info}", -1


def check_tolerance(problem: PlanningProblem, tolerance: float) -> float:
    """The check's tolerance: ``tolerance`` relative to the scene size [m] (at least 1), the
    accuracy to which a solver's relative feasibility tolerance holds the equalities."""
    pts = [t.start for t in problem.tasks] + [t.intercept.target for t in problem.tasks]
    pts += [t.final for t in problem.tasks if t.final is not None]
    return tolerance * max(1.0, float(np.abs(np.array(pts)).max()))


SEPARATION_WINDOW = 20.0
"""A pair's separation rows on a segment enter the program when the two vehicles come
closer than d_safe + this [m] on it in the initial guess (or in a returned solution: the
dense check covers every pair on every segment and adds the missing rows, then re-solves)."""


def separation_pairs(problem: PlanningProblem, control_points, window=SEPARATION_WINDOW,
                     include=None):
    """(i, j, segments) whose sampled distance on a segment is below d_safe + window."""
    _, p, _, _ = sample_fleet(problem, control_points, 40 * problem.segments)
    S = problem.segments
    p = p.reshape(problem.n, S, -1, 2)
    out = []
    for i in range(problem.n):
        for j in range(i + 1, problem.n):
            d = np.linalg.norm(p[i] - p[j], axis=-1).min(axis=1)  # (S,)
            segs = set(np.flatnonzero(d < problem.d_safe + window).tolist())
            if include:
                segs |= set(include.get((i, j), ()))
            if segs:
                out.append((i, j, tuple(sorted(segs))))
    return out


def solve_problem(problem: PlanningProblem, scenario: Scenario, guess=None,
                  options=None, max_rounds: int = 3) -> Plan:
    """Solves a built problem from ``guess`` (default: :func:`initial_guess`) and checks the
    result; raises PlanningError when the solver fails or the check finds a violation.

    Separation rows enter for the pairs and segments where the vehicles come near each other
    (:func:`separation_pairs`); when the returned point violates separation elsewhere, those
    rows are added and the program is solved again from that point (at most ``max_rounds``
    solves)."""
    timings = {"build": 0.0, "solve": 0.0, "check": 0.0}
    t0 = time.perf_counter()
    if guess is None:
        guess = initial_guess(problem)
    timings["guess"] = time.perf_counter() - t0
    p = scenario.planner
    tol = check_tolerance(problem, p.tolerance)
    start, include = guess, {}
    for round_ in range(max_rounds):
        t1 = time.perf_counter()
        pairs = separation_pairs(problem, start, include=include)
        tr = build_program(problem, pairs=pairs)
        tr.set_initial_guess(start)
        solver, opts = solver_options(scenario, options)
        t2 = time.perf_counter()
        result = solver.Solve(tr.prog, None, opts)
        t3 = time.perf_counter()
        cps = tr.control_points(result)
        report = check_plan(problem, cps, p.dense_samples, tol)
        t4 = time.perf_counter()
        timings["build"] += t2 - t1
        timings["solve"] += t3 - t2
        timings["check"] += t4 - t3
        if report.margins["separation"] >= -tol or round_ == max_rounds - 1:
            break
        # Add every pair-segment that comes near in the returned point; solve again from it.
        for i, j, segs in separation_pairs(problem, cps, window=0.5 * SEPARATION_WINDOW):
            include.setdefault((i, j), set()).update(segs)
        for i, j, segs in pairs:
            include.setdefault((i, j), set()).update(segs)
        start = cps
    timings["total"] = time.perf_counter() - t0
    timings["rounds"] = round_ + 1
    report.timings = timings
    name = p.solver
    status, iterations = _status(result, name)
    report.iterations = iterations
    label = "IPOPT" if name == "ipopt" else "SNOPT"
    if not result.is_success() or not report.feasible:
        what = describe_violations(report) or "none (the check passes)"
        head = (f"{label} failed (status {status})" if not result.is_success()
                else f"{label} returned {status} but the dense-sampling check fails")
        raise PlanningError("planner", f"{head}; violated at the returned point: {what}")
    ts = [t.intercept.time for t in problem.tasks]
    return Plan(control_points=cps, segment_breaks=problem.breaks.copy(), t_f=problem.t_f,
                intercept_times=np.array(ts),
                intercept_headings=np.array([t.intercept.heading for t in problem.tasks]),
                target_at_intercepts=np.array([t.intercept.target for t in problem.tasks]),
                v_min=problem.limits.v_min, v_max=problem.limits.v_max,
                omega_max=problem.limits.omega_max, d_safe=problem.d_safe,
                epsilon=problem.epsilon, solve_seconds=timings["solve"], solver=name,
                solver_status=status, report=report)


def plan(scenario: Scenario, options=None) -> Plan:
    """Solves Problem 1 for ``scenario`` and returns the checked Plan.

    Raises ScenarioError for a scenario the planner cannot take (an empty speed range with the
    pace margin, an unreachable intercept) and PlanningError when no feasible plan was found.
    ``options`` adds solver options (see :func:`solver_options`).
    """
    t0 = time.perf_counter()
    problem = build_problem(scenario)
    t1 = time.perf_counter()
    result = solve_problem(problem, scenario, options=options)
    result.report.timings["problem"] = t1 - t0
    result.report.timings["total"] += t1 - t0
    return result
