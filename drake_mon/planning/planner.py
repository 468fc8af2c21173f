"""``plan(scenario) -> Plan``: build Problem 1, solve it cluster by cluster, check it.

Steps: the numbers of the problem and the reachability pre-check
(:mod:`~drake_mon.planning.problem`); the start, from a warm-start plan or the initial guess
(:mod:`~drake_mon.planning.warm`, :mod:`~drake_mon.planning.guess`); the solve, each vehicle
alone and then the clusters of vehicles that come near each other
(:mod:`~drake_mon.planning.clusters`), each cluster's program (:mod:`~drake_mon.planning.nlp`)
solved by the scenario's solver; and the dense-sampling check of every constraint group
(:mod:`~drake_mon.planning.check`). A solver failure or a failed check raises
:class:`~drake_mon.util.errors.PlanningError` naming the violated groups and vehicles at the
returned point.

Solvers (``planner.solver``):

- ``sqp`` (default): exact-Hessian SQP on Drake's Clarabel (:mod:`~drake_mon.planning.sqp`);
- ``ipopt``: IPOPT with the exact Lagrangian Hessian and MUMPS, through ``cyipopt``
  (:mod:`~drake_mon.planning.ipopt`; the extra ``drake-mon[ipopt]``);
- ``ipopt_drake``: Drake's ``IpoptSolver`` (limited-memory quasi-Newton: Drake passes no
  Hessian), on the ``MathematicalProgram`` of :mod:`~drake_mon.planning.transcription`;
- ``snopt``: Drake's ``SnoptSolver`` (quasi-Newton SQP).
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from drake_mon.util.errors import PlanningError, ScenarioError
from drake_mon.planning.check import check_plan, describe_violations, start_join_error
from drake_mon.planning.clusters import pair_distances, plan_by_clusters
from drake_mon.planning.guess import initial_guess
from drake_mon.planning import ipopt as exact_ipopt
from drake_mon.planning.nlp import build_row_program
from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import PlanningProblem, build_problem
from drake_mon.planning.sqp import SqpOptions, solve_sqp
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

SOLVER_LABELS = {"sqp": "SQP", "ipopt": "IPOPT", "ipopt_drake": "IPOPT (Drake, L-BFGS)",
                 "snopt": "SNOPT"}

SQP_COST_TOLERANCE = 0.1
"""The SQP stops when its model predicts a decrease below this × ``planner.optimality_
tolerance`` × the cost (1e-4 by default; measured: the paper plan's cost then agrees with a
1e-6 stop to 1e-5)."""

SQP_MAX_ITERATIONS = 500
"""Iterations of one SQP solve at most (``planner.max_iterations`` caps it further); an SQP
iteration costs a QP, IPOPT's and SNOPT's limits count far cheaper iterations."""

PROGRESS_AFTER = 2.0
"""Seconds after which a plan reports its progress on stderr (at most once a second)."""


def solver_options(scenario: Scenario, overrides=None) -> tuple:
    """(solver, SolverOptions) of ``scenario.planner`` for Drake's IPOPT (``ipopt_drake``) or
    SNOPT; ``overrides`` adds or replaces options of the chosen solver (the benchmark uses
    it)."""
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
                  "limited_memory_max_history": p.ipopt_memory, **IPOPT_OPTIONS,
                  **(overrides or {})}
    for k, v in values.items():
        opts.SetOption(solver.solver_id(), k, v)
    return solver, opts


def check_tolerance(problem: PlanningProblem, tolerance: float) -> float:
    """The check's tolerance: ``tolerance`` relative to the scene size [m] (at least 1), the
    accuracy to which a solver's relative feasibility tolerance holds the equalities."""
    pts = [t.start for t in problem.tasks] + [t.intercept.target for t in problem.tasks]
    pts += [t.final for t in problem.tasks if t.final is not None]
    return tolerance * max(1.0, float(np.abs(np.array(pts)).max()))


class Progress:
    """Progress lines on ``stream`` once a plan has run for ``after`` seconds, at most one a
    second: ``drake-mon: planning uav1+uav2, SQP iteration 12: cost 3.207 m²/s³, worst row
    violation 2.1e-04``."""

    def __init__(self, stream=None, after: float = PROGRESS_AFTER):
        self.stream = sys.stderr if stream is None else stream
        self.after = after
        self.t0 = time.perf_counter()
        self.last = -np.inf

    def due(self) -> bool:
        now = time.perf_counter()
        return now - self.t0 >= self.after and now - self.last >= 1.0

    def report(self, what: str, iteration: int, cost: float, violation: float):
        self.last = time.perf_counter()
        print(f"drake-mon: planning {what}, iteration {iteration}: cost {cost:.4g} m²/s³, "
              f"worst row violation {violation:.1e}", file=self.stream, flush=True)


def _cluster_solver(problem: PlanningProblem, scenario: Scenario, options, progress,
                    timings, trust_radius=None, max_iterations=None):
    """``solve(vehicles, pairs, control_points, obstacles=(), max_iterations=None)`` for
    :func:`plan_by_clusters` (``max_iterations`` caps that SQP solve further); adds the
    seconds spent in Clarabel (SQP) or in the solver call (IPOPT, SNOPT) to
    ``timings["solver"]`` (exact-Hessian IPOPT: the time in IPOPT itself, and its callbacks'
    in ``timings["evaluations"]``)."""
    p = scenario.planner
    label = SOLVER_LABELS[p.solver]
    if p.solver == "ipopt" and not exact_ipopt.available():
        raise ScenarioError("planner.solver", "'ipopt' (IPOPT with the exact Hessian) needs "
                            "cyipopt: pip install 'drake-mon[ipopt]' (or cyipopt-wheels); "
                            "'ipopt_drake' runs Drake's IpoptSolver (L-BFGS) without it")
    dynamics_multipliers = {}  # vehicle -> (S, K) of its latest SQP solve
    check_tol = check_tolerance(problem, p.tolerance)
    feasible_stall = [False]  # whether the latest SQP solve stalled at a feasible point

    spent = {}  # the timings at the start of the latest solve

    most = max_iterations  # the caller's cap on every SQP solve

    def solve(vehicles, pairs, cps, obstacles=(), max_iterations=None):
        feasible_stall[0] = False
        spent.clear()
        spent.update(timings)
        program = build_row_program(problem, vehicles, pairs, obstacles, cps)
        what = "+".join(problem.names[i] for i in vehicles) + f", {label}"
        report = _reporter(progress, what)
        z0 = program.pack(cps)
        if p.solver == "sqp":
            iterations = min(p.max_iterations, SQP_MAX_ITERATIONS, most or SQP_MAX_ITERATIONS,
                             max_iterations or SQP_MAX_ITERATIONS)
            out, feasible_stall[0] = _solve_sqp(program, z0, cps, problem, vehicles, p,
                                                iterations, trust_radius, dynamics_multipliers,
                                                timings, report, check_tol)
            return out
        if p.solver == "ipopt":
            return _solve_exact_ipopt(program, z0, cps, p, options, timings, report)
        return _solve_drake(program, z0, cps, scenario, options, timings, progress, what)

    def export(vehicles):
        """The state the latest solve (of ``vehicles``) left: its multipliers and seconds."""
        return ({i: dynamics_multipliers[i] for i in vehicles if i in dynamics_multipliers},
                {k: v - spent.get(k, 0.0) for k, v in timings.items()})

    def merge(state):
        """Takes a pool process's :func:`export` as if its solve had run here."""
        multipliers, seconds = state
        dynamics_multipliers.update(multipliers)
        for k, v in seconds.items():
            timings[k] = timings.get(k, 0.0) + v

    solve.feasible_stall = lambda: feasible_stall[0]
    solve.export, solve.merge = export, merge
    return solve


def _reporter(progress, what: str):
    """``report(iteration, cost, violation, …)``: the progress line of the solve ``what``,
    when one is due (nothing without ``progress``)."""
    def report(it, cost, viol, *_):
        if progress is not None and progress.due():
            progress.report(what, it, cost, viol)
    return report


def _solve_sqp(program, z0, cps, problem, vehicles, p, iterations, trust_radius, multipliers,
               timings, report, check_tol):
    """One SQP solve of ``program`` from z0 (at most ``iterations``), started from the
    vehicles' latest dynamics ``multipliers`` when each has them, which it updates. Returns
    ((control points, iterations, status), whether it stalled at a feasible point: every
    row within ``check_tol``)."""
    y0 = None
    if all(i in multipliers for i in vehicles):
        y0 = [np.concatenate([multipliers[i] for i in vehicles])]
        y0 += [np.zeros((rb.blocks, len(rb.H))) for rb in program.rows[1:]]
    result = solve_sqp(program, z0, SqpOptions(
        feasibility_tolerance=p.tolerance,
        cost_tolerance=SQP_COST_TOLERANCE * p.optimality_tolerance,
        max_iterations=iterations, max_radius=trust_radius),
        callback=report, multipliers=y0)
    timings["solver"] += result.qp_seconds
    timings["qp_solves"] = timings.get("qp_solves", 0.0) + result.qp_solves
    status = result.status
    stalled_feasible = (status in ACCEPTABLE_FAILURES
                        and _worst_row(program, result.z) <= check_tol)
    S = problem.segments
    for a, i in enumerate(vehicles):
        multipliers[i] = result.multipliers[0][a * S:(a + 1) * S]
    return (program.unpack(result.z, cps.copy()), result.iterations, status), stalled_feasible


def _solve_exact_ipopt(program, z0, cps, p, options, timings, report):
    """One exact-Hessian IPOPT solve: (control points, iterations, status); its seconds in
    IPOPT to ``timings["solver"]``, its callbacks' to ``timings["evaluations"]``."""
    result = exact_ipopt.solve_ipopt(
        program, z0, tolerance=p.tolerance, optimality_tolerance=p.optimality_tolerance,
        max_iterations=p.max_iterations, options=options, callback=report)
    timings["solver"] += result.ipopt_seconds
    timings["evaluations"] = timings.get("evaluations", 0.0) + result.evaluation_seconds
    return program.unpack(result.z, cps.copy()), result.iterations, result.status


def _solve_drake(program, z0, cps, scenario, options, timings, progress, what):
    """One solve by a Drake solver (IPOPT with L-BFGS, SNOPT) of the MathematicalProgram of
    ``program``: (control points, -1, status); the solver call's seconds to
    ``timings["solver"]``."""
    prog, z = build_program(program)
    if progress is not None:
        count = [0]

        def visualize(x):
            count[0] += 1
            if progress.due():
                worst = max(float(rb.violation(rb.values(x)[0]).max(initial=0.0))
                            for rb in program.rows)
                progress.report(what, count[0], program.cost(x), worst)
        prog.AddVisualizationCallback(visualize, z)
    solver, opts = solver_options(scenario, options)
    t0 = time.perf_counter()
    result = solver.Solve(prog, z0, opts)
    timings["solver"] += time.perf_counter() - t0
    return (program.unpack(result.GetSolution(z), cps.copy()), -1,
            _status(result, scenario.planner.solver))


def _worst_row(program, z) -> float:
    """The largest violation of any row of ``program`` at z, in the rows' units [m]."""
    return max(float(rb.violation(rb.values(z)[0]).max(initial=0.0)) for rb in program.rows)


def _status(result, solver_name) -> str:
    """The solver's own status text."""
    try:
        d = result.get_solver_details()
    except Exception:  # noqa: BLE001 - details are informative only
        return str(result.get_solution_result())
    if solver_name == "ipopt_drake":
        return d.ConvertStatusToString()
    return f"info {d.info}"


SUCCESS = {"sqp": ("converged",), "ipopt": exact_ipopt.SUCCESS,
           "ipopt_drake": ("Success", "Solved To Acceptable Level"),
           "snopt": ("info 1",)}


ACCEPTABLE_FAILURES = ("stalled", "iteration limit")
"""Solver statuses that ``accept_stalled`` lets through when the returned point passes every
check (the SQP's trust region collapsed, or its iterations ran out, at a feasible, not yet
optimal point: the best iterate, :func:`~drake_mon.planning.sqp.solve_sqp`)."""


def solve_problem(problem: PlanningProblem, scenario: Scenario, start=None, options=None,
                  progress=None, pairs=(), accept_stalled: bool = False,
                  trust_radius=None, max_iterations=None, workers: int = 1) -> Plan:
    """Solves a built problem from ``start`` (default: :func:`initial_guess`) and checks the
    result; raises PlanningError when a solve fails or the check finds a violation.
    ``pairs`` [(i, j, segments)] are coupled from the first solve on (warm starts).

    ``accept_stalled`` (replans): a solve that ended "stalled" or at its iteration limit
    (ACCEPTABLE_FAILURES) is
    accepted when its point passes the dense-sampling check of every constraint group at the
    planner's tolerance and holds the start conditions (:func:`~drake_mon.planning.check.
    start_join_error` within that tolerance): a feasible plan, though not a converged
    optimum; its ``solver_status`` says so. Never an infeasible one.

    ``trust_radius`` [m]: the SQP's largest trust region (:attr:`~drake_mon.planning.sqp.
    SqpOptions.max_radius`; replans set it); ``max_iterations``: a further cap on each SQP
    solve's iterations (replans set it). A PlanningError carries the returned point and
    its dense check (``control_points``, ``report``): the violations it names are the
    check's at that point. ``workers``: processes for the clusters solved apart
    (:func:`~drake_mon.planning.clusters.plan_by_clusters`; the same plan at any number)."""
    timings = {"solver": 0.0}
    t0 = time.perf_counter()
    if start is None:
        start = initial_guess(problem)
    timings["guess"] = time.perf_counter() - t0
    p = scenario.planner
    tol = check_tolerance(problem, p.tolerance)
    solve = _cluster_solver(problem, scenario, options, progress, timings, trust_radius,
                            max_iterations)
    t1 = time.perf_counter()
    cps, log = plan_by_clusters(problem, start, solve, tol,
                                succeeded=lambda status: status in SUCCESS[p.solver],
                                window_accepts=lambda status: status in ACCEPTABLE_FAILURES
                                and getattr(solve, "feasible_stall", lambda: False)(),
                                pairs=pairs, workers=workers,
                                judge=lambda c: pair_distances(problem, c, p.dense_samples))
    t2 = time.perf_counter()
    report = check_plan(problem, cps, p.dense_samples, tol)
    t3 = time.perf_counter()
    timings.update(solve=t2 - t1, check=t3 - t2, total=t3 - t0,
                   clusters=float(len(log)),
                   largest_cluster=float(max(len(c.vehicles) for c in log)))
    report.timings = timings
    report.iterations = int(sum(max(c.iterations, 0) for c in log))
    report.clusters = [_cluster_record(problem.names, c) for c in log]
    failed = [c for c in log if c.status not in SUCCESS[p.solver] and not c.discarded
              and not c.accepted]
    label = SOLVER_LABELS[p.solver]
    accepted = (accept_stalled and failed and report.feasible
                and all(c.status in ACCEPTABLE_FAILURES for c in failed)
                and start_join_error(problem, cps) <= tol)
    if (failed and not accepted) or not report.feasible:
        raise _failure(problem.names, label, failed, cps, report)
    status = "; ".join(sorted({c.status for c in log}))
    if any(c.accepted for c in log):
        status += (" (priority windows stalled at feasible points taken; the dense check "
                   "passes)")
    if accepted:
        status += " (accepted: the dense check passes)"
    return Plan(control_points=cps, segment_breaks=problem.breaks.copy(), t_f=problem.t_f,
                intercept_times=np.array([t.intercept.time for t in problem.tasks]),
                intercept_headings=np.array([t.intercept.heading for t in problem.tasks]),
                target_at_intercepts=np.array([t.intercept.target for t in problem.tasks]),
                v_min=problem.limits.v_min, v_max=problem.limits.v_max,
                omega_max=problem.limits.omega_max, d_safe=problem.d_safe,
                epsilon=problem.epsilon, solve_seconds=timings["solve"], solver=p.solver,
                solver_status=status, report=report)



def _cluster_record(names, c) -> dict:
    """One solve of the cluster log as plan.json's ``report.clusters`` holds it."""
    def named(pairs):
        return [[names[i], names[j], [int(k) for k in s]] for i, j, s in pairs]
    return {"vehicles": [names[i] for i in c.vehicles], "pairs": named(c.pairs),
            "pair_segments": c.pair_segments, "iterations": c.iterations,
            "status": c.status, "seconds": c.seconds, "obstacles": named(c.obstacles),
            "discarded": c.discarded, "accepted": c.accepted}


def _failure(names, label: str, failed, cps, report) -> PlanningError:
    """The PlanningError of a plan whose last ``failed`` solve, or whose dense check, fails:
    it names the solve and the violations at the returned point, and carries that point."""
    what = describe_violations(report) or "none (the check passes)"
    if failed:
        c = failed[-1]
        head = f"{label} failed on {'+'.join(names[i] for i in c.vehicles)} (status {c.status})"
    else:
        head = f"{label} converged but the dense-sampling check fails"
    error = PlanningError("planner", f"{head}; violated at the returned point: {what}")
    error.control_points, error.report = cps, report
    error.iterations = report.iterations
    return error

def plan(scenario: Scenario, options=None, warm_start=None, progress=True,
         workers: int = 1) -> Plan:
    """Solves Problem 1 for ``scenario`` and returns the checked Plan.

    ``warm_start``: a Plan of a nearby scenario (same fleet size, segments and degree) to
    start from instead of the initial guess (see :func:`~drake_mon.planning.warm.warm_start`).
    ``progress``: True reports on stderr once the plan has run for 2 s; a
    :class:`Progress`, or False. ``options`` adds IPOPT/SNOPT solver options.
    ``workers``: processes that solve the clusters that do not interact side by side
    (:func:`~drake_mon.planning.clusters.plan_by_clusters`): the plan is the same bit for bit
    at any number; 1 (default) solves them in this process.

    Raises ScenarioError for a scenario the planner cannot take (an empty speed range with the
    pace margin, an unreachable intercept) and PlanningError when no feasible plan was found.
    """
    from drake_mon.planning.warm import adapt_plan, coupled_pairs

    from drake_mon.planning import wind as in_wind

    t0 = time.perf_counter()
    problem = ground = build_problem(scenario)
    w = in_wind.planned_wind(scenario)
    if w is not None:  # posed in the air mass (drake_mon.planning.wind)
        problem = in_wind.air_frame(ground, w, in_wind.air_limits(scenario, w))
    start, pairs = None, ()
    if warm_start is not None:
        if w is not None:
            warm_start = dataclasses.replace(warm_start, control_points=(
                in_wind.ground_control_points(warm_start.control_points,
                                              warm_start.segment_breaks, -np.asarray(w))))
        start, pairs = adapt_plan(problem, warm_start), coupled_pairs(problem, warm_start)
    t1 = time.perf_counter()
    if progress is True:
        progress = Progress()
    try:
        result = solve_problem(problem, scenario, start=start, options=options,
                               progress=progress or None, pairs=pairs, workers=workers)
    except PlanningError:
        if w is None or not scenario.planner.pace_margin:
            raise
        # The pace margin in wind leaves no plan: once more with the still-air margin on the
        # airspeed (drake_mon.planning.wind; the (γ̇ − 1)w term is then not covered).
        problem = in_wind.air_frame(ground, w, in_wind.air_limits(scenario, w, in_wind=False))
        result = solve_problem(problem, scenario, start=start, options=options,
                               progress=progress or None, pairs=pairs, workers=workers)
        result.solver_status += " (still-air pace margin)"
    if w is not None:
        result = in_wind.ground_plan(result, ground, w)
    result.report.timings["problem"] = t1 - t0
    result.report.timings["total"] += t1 - t0
    result.report.timings["warm_start"] = float(warm_start is not None)
    return result
