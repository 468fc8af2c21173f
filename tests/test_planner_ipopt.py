"""IPOPT with the exact Hessian (planning/ipopt.py): its derivatives against finite differences
of its own callbacks, its plans against the default's, and a clear error without cyipopt."""

import numpy as np
import pytest

from drake_mon.util.errors import ScenarioError
from drake_mon.planning import ipopt as exact_ipopt
from drake_mon.planning import linear, plan
from drake_mon.planning.clusters import pair_distances
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.nlp import build_row_program
from drake_mon.planning.problem import build_problem
from drake_mon.scenario import load_scenario

PAPER = "diagrams/paper_3uav.yaml"


@pytest.fixture(scope="module")
def paper_pair_nlp():
    """The exact-Hessian NLP of the paper's uav1+uav2 cluster with separation rows on the
    segments where their initial guesses come within 20 m: every kind of row (linear, ball,
    dynamics, separation) and every kind of Hessian block."""
    problem = build_problem(load_scenario(PAPER))
    guess = initial_guess(problem)
    d = pair_distances(problem, guess)[0, 1]
    segs = tuple(np.flatnonzero(d < 20.0).tolist())
    assert segs
    program = build_row_program(problem, [0, 1], [(0, 1, segs)])
    return program, exact_ipopt.ExactHessianNLP(program), program.pack(guess)


def dense_hessian(nlp, z, lagrange, sigma):
    H = np.zeros((nlp.p.n_vars,) * 2)
    r, c = nlp.hessianstructure()
    np.add.at(H, (r, c), nlp.hessian(z, lagrange, sigma))
    assert np.all(r >= c)  # IPOPT takes the lower triangle
    return H + np.tril(H, -1).T


def test_hessian_is_the_derivative_of_the_lagrangian_gradient(paper_pair_nlp):
    """At a random point with random multipliers, the Hessian callback agrees with a central
    finite difference of ∇L = σ∇f + Jᵀλ built from the gradient and Jacobian callbacks."""
    program, nlp, z0 = paper_pair_nlp
    rng = np.random.default_rng(23)
    z = z0 + rng.normal(0.0, 0.5, z0.shape)
    lam = rng.normal(0.0, 1.0, nlp.m)
    sigma = 0.7
    r, c = nlp.jacobianstructure()

    def grad_lagrangian(x):
        J = np.zeros((nlp.m, program.n_vars))
        np.add.at(J, (r, c), nlp.jacobian(x))
        return sigma * nlp.gradient(x) + J.T @ lam

    h = 1e-6
    fd = np.array([(grad_lagrangian(z + h * e) - grad_lagrangian(z - h * e)) / (2 * h)
                   for e in np.eye(program.n_vars)]).T
    H = dense_hessian(nlp, z, lam, sigma)
    scale = np.abs(H).max()
    assert scale > 0
    np.testing.assert_allclose(H, fd, atol=1e-6 * scale, rtol=0)
    # The separation rows' curvature is in it (the SQP leaves it out, IPOPT needs it).
    sep = program.rows[1]
    assert sep.group == "separation" and sep.blocks > 0
    lam_sep = np.zeros(nlp.m)
    lam_sep[nlp.row_offsets[1]] = 1.0
    assert np.abs(dense_hessian(nlp, z, lam_sep, 0.0)).max() > 0


def test_jacobian_and_constraints_agree_with_finite_differences(paper_pair_nlp):
    """The sparse Jacobian is the derivative of the constraint callback, and its pattern
    holds every nonzero (a finite difference outside the pattern is zero)."""
    program, nlp, z0 = paper_pair_nlp
    rng = np.random.default_rng(5)
    z = z0 + rng.normal(0.0, 0.5, z0.shape)
    r, c = nlp.jacobianstructure()
    J = np.zeros((nlp.m, program.n_vars))
    np.add.at(J, (r, c), nlp.jacobian(z))
    h = 1e-6
    fd = np.array([(nlp.constraints(z + h * e) - nlp.constraints(z - h * e)) / (2 * h)
                   for e in np.eye(program.n_vars)]).T
    np.testing.assert_allclose(J, fd, atol=1e-6 * np.abs(J).max(), rtol=0)
    g = nlp.constraints(z)
    assert len(g) == nlp.m
    # The rows are the row description's: linear rows, balls, then the row blocks.
    np.testing.assert_allclose(g[:program.A_eq.shape[0]], program.A_eq @ z)
    vals = program.rows[0].values(z)[0].reshape(-1)
    o = nlp.row_offsets[0]
    np.testing.assert_allclose(g[o:o + len(vals)], vals)


def acceleration_cost(scenario, p) -> float:
    Q = linear.acceleration_cost(build_problem(scenario))
    return float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in p.control_points))


def test_paper_plan_with_the_exact_hessian():
    """The paper scenario through exact-Hessian IPOPT: the dense check passes, the cost is
    within 1 % of the default's, and the report separates IPOPT's own time from the
    callbacks' and counts its iterations."""
    results = {}
    for solver in ("sqp", "ipopt"):
        scenario = load_scenario(PAPER)
        scenario.planner.solver = solver
        results[solver] = (scenario, plan(scenario, progress=False))
    scenario, p = results["ipopt"]
    assert p.report.feasible, p.report.margins
    assert p.report.min_separation >= scenario.d_safe
    assert p.solver == "ipopt" and p.solver_status == "Solve_Succeeded"
    costs = {s: acceleration_cost(*results[s]) for s in results}
    assert abs(costs["ipopt"] - costs["sqp"]) <= 0.01 * costs["sqp"], costs
    t = p.report.timings
    assert t["solver"] > 0 and t["evaluations"] > 0 and t["solver"] + t["evaluations"] <= t["solve"]
    assert p.report.iterations >= len(p.report.clusters)
    assert all(c["iterations"] > 0 for c in p.report.clusters)


def test_solver_ipopt_without_cyipopt_names_the_field(monkeypatch):
    scenario = load_scenario(PAPER)
    scenario.planner.solver = "ipopt"
    monkeypatch.setattr(exact_ipopt, "available", lambda: False)
    with pytest.raises(ScenarioError) as info:
        plan(scenario, progress=False)
    assert str(info.value).startswith("planner.solver: 'ipopt'")
    assert "ipopt_drake" in str(info.value)


def test_progress_lines_carry_ipopt_iterations():
    """Progress on the stream from IPOPT's intermediate callback: its iteration, objective
    and primal infeasibility, one line a second at most (here: after 0 s, the first)."""
    import io
    import re

    from drake_mon.planning.planner import Progress

    scenario = load_scenario(PAPER)
    scenario.planner.solver = "ipopt"
    stream = io.StringIO()
    plan(scenario, progress=Progress(stream=stream, after=0.0))
    lines = stream.getvalue().splitlines()
    assert lines
    assert all(re.match(r"drake-mon: planning uav\d(\+uav\d)*, IPOPT, iteration \d+: cost "
                        r"[0-9.e+-]+ m²/s³, worst row violation [0-9.e+-]+$", s)
               for s in lines), lines
