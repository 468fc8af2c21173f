"""The planner's solver paths: the exact-Hessian SQP (default), exact-Hessian IPOPT and SNOPT
agree, the cluster decomposition couples the pairs that need it, warm starts, the null-space
basis, and the one-line errors of an infeasible instance."""

import io
import re

import numpy as np
import pytest

from drake_mon.util.errors import PlanningError
from drake_mon.planning import linear, plan
from drake_mon.planning.clusters import pair_distances
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.nlp import build_row_program
from drake_mon.planning.planner import Progress
from drake_mon.planning.problem import build_problem
from drake_mon.planning.sqp import solve_sqp
from drake_mon.planning.warm import adapt_plan
from drake_mon.scenario import load_scenario, scenario_from_dict, scenario_to_dict

PAPER = "diagrams/paper_3uav.yaml"


def acceleration_cost(scenario, p) -> float:
    Q = linear.acceleration_cost(build_problem(scenario))
    return float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in p.control_points))


def planned(path, solver):
    scenario = load_scenario(path)
    scenario.planner.solver = solver
    return scenario, plan(scenario, progress=False)


@pytest.fixture(scope="module")
def paper_plans():
    return {s: planned(PAPER, s) for s in ("sqp", "ipopt", "snopt")}


def test_paper_plans_agree_across_solvers(paper_plans):
    """The three paths reach the same local optimum: costs within 1 % of the best, every plan
    checked by dense sampling, the default (SQP) no costlier than quasi-Newton SNOPT and
    within its stopping tolerance (10⁻⁴ of the cost) of exact-Hessian IPOPT, which stops
    tighter (measured: 0.006 % below the SQP)."""
    costs = {s: acceleration_cost(*paper_plans[s]) for s in paper_plans}
    best = min(costs.values())
    for s, (_, p) in paper_plans.items():
        assert p.report.feasible, (s, p.report.margins)
        assert costs[s] <= 1.01 * best, costs
    assert costs["sqp"] <= costs["snopt"] * (1 + 1e-6), costs
    assert abs(costs["sqp"] - costs["ipopt"]) <= 1e-4 * costs["sqp"], costs
    sqp = paper_plans["sqp"][1]
    assert sqp.solver == "sqp" and sqp.solver_status == "converged"


def test_decomposition_recouples_the_pair_that_collides(paper_plans):
    """Planned alone, uav1 and uav2 of the paper scenario come closer than the separation the
    program keeps, d_safe + margin (they start 4 m apart and both turn towards the road); the
    planner couples exactly that pair, with separation rows, and the plan keeps it."""
    scenario, p = paper_plans["sqp"]
    problem = build_problem(scenario)
    alone = initial_guess(problem)
    for i in range(problem.n):
        program = build_row_program(problem, [i])
        result = solve_sqp(program, program.pack(alone))
        assert result.success
        program.unpack(result.z, alone)
    d = pair_distances(problem, alone).min(axis=2)
    bound = scenario.d_safe + scenario.planner.separation_margin
    assert d[0, 1] < bound - 0.25  # the decoupled plans come too near
    assert d[0, 2] > bound and d[1, 2] > bound
    coupled = [c for c in p.report.clusters if len(c["vehicles"]) > 1]
    assert [c["vehicles"] for c in coupled] == [["uav1", "uav2"]]
    assert coupled[0]["pair_segments"] > 0
    singles = [c["vehicles"] for c in p.report.clusters if len(c["vehicles"]) == 1]
    assert singles == [["uav1"], ["uav2"], ["uav3"]]
    t = np.linspace(0.0, p.t_f, 20001)
    pos = p.evaluate(t)
    sep = min(np.linalg.norm(pos[i] - pos[j], axis=-1).min()
              for i in range(p.n) for j in range(i + 1, p.n))
    assert sep >= scenario.d_safe + scenario.planner.separation_margin - 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("path, solvers", [
    ("diagrams/five_uav_two_leaders.yaml", ("sqp", "ipopt")),
    # IPOPT (quasi-Newton) needs tens of minutes on the ten-UAV clusters; the benchmark
    # measures it (benchmarks/RESULTS.md), the suite flies the default path.
    ("benchmarks/scenarios/ten_uav.yaml", ("sqp",))])
def test_larger_fleets(path, solvers):
    """5 and 10 UAVs plan and pass the dense check; on 5 UAVs the default path and IPOPT
    reach costs within 1 % of each other."""
    results = {s: planned(path, s) for s in solvers}
    costs = {}
    for s, (scenario, p) in results.items():
        assert p.report.feasible, (s, p.report.margins)
        assert p.report.min_separation >= scenario.d_safe
        costs[s] = acceleration_cost(scenario, p)
    assert max(costs.values()) <= 1.01 * min(costs.values()), costs


def same_trajectories(a, b, metres):
    t = np.linspace(0.0, a.t_f, 3001)
    return float(np.abs(a.evaluate(t) - b.evaluate(t)).max()) <= metres


def test_warm_start_gives_the_cold_plan(paper_plans):
    """A warm start from the plan itself, and from the plan of a nearby scenario (one
    intercept heading 0.05 rad off), lands on the cold plan of the new scenario: the same
    cost to the solver's tolerance and the same trajectories to a few decimetres (the optimum
    is flat: a 1e-5 change of cost moves the free-ended leader by ~0.2 m)."""
    scenario, cold = paper_plans["sqp"]
    again = plan(scenario, warm_start=cold, progress=False)
    assert acceleration_cost(scenario, again) == pytest.approx(
        acceleration_cost(scenario, cold), rel=1e-4)
    assert same_trajectories(again, cold, 0.3)
    assert again.report.iterations < cold.report.iterations
    assert [c["vehicles"] for c in again.report.clusters][0] == ["uav1", "uav2"]
    data = scenario_to_dict(scenario)
    data["vehicles"][1]["intercept_heading"] = float(cold.intercept_headings[1]) + 0.05
    nearby = scenario_from_dict(data)
    warm = plan(nearby, warm_start=cold, progress=False)
    fresh = plan(nearby, progress=False)
    assert warm.report.feasible and fresh.report.feasible
    assert acceleration_cost(nearby, warm) == pytest.approx(acceleration_cost(nearby, fresh),
                                                            rel=1e-3)
    assert same_trajectories(warm, fresh, 0.5)


def test_adapt_plan_meets_the_new_boundary_conditions(paper_plans):
    """The warm start is moved onto the new problem's linear rows exactly."""
    scenario, cold = paper_plans["sqp"]
    data = scenario_to_dict(scenario)
    data["vehicles"][0]["initial_position"] = [-12.5, 4.5]
    problem = build_problem(scenario_from_dict(data))
    start = adapt_plan(problem, cold)
    for i, task in enumerate(problem.tasks):
        A, b, _, _ = linear.linear_constraints(problem, task)
        np.testing.assert_allclose(A @ start[i].reshape(-1), b, atol=1e-9)
    np.testing.assert_allclose(start[0, 0, 0], [-12.5, 4.5], atol=1e-9)
    np.testing.assert_allclose(start[2], cold.control_points[2], atol=1e-9)  # unchanged


def test_nullspace_basis_is_sparse_and_exact():
    problem = build_problem(load_scenario(PAPER))
    for task in problem.tasks:
        A, _, _, _ = linear.linear_constraints(problem, task)
        T = linear.nullspace_basis(A).toarray()
        assert T.shape == (A.shape[1], A.shape[1] - A.shape[0])
        np.testing.assert_allclose(A @ T, 0.0, atol=1e-12)
        assert np.linalg.matrix_rank(T) == T.shape[1]
        assert np.count_nonzero(T) <= 3 * T.shape[1]  # a few entries per column


def test_progress_reports_on_the_stream():
    scenario = load_scenario(PAPER)
    stream = io.StringIO()
    plan(scenario, progress=Progress(stream=stream, after=0.0))
    lines = stream.getvalue().splitlines()
    assert lines, "no progress line"
    assert all(re.match(r"drake-mon: planning uav\d(\+uav\d)*, SQP, iteration \d+: cost "
                        r"[0-9.e+-]+ m²/s³, worst row violation [0-9.e+-]+$", s) for s in lines)


@pytest.mark.parametrize("solver", ["sqp", "snopt"])
def test_infeasible_instance_names_the_vehicle_and_the_group(solver):
    """uav2 must turn around within its reach: the plan's turn-rate limit is a tenth of the
    paper's, so no trajectory exists; the error is one line naming uav2 and the violated
    constraint groups."""
    data = scenario_to_dict(load_scenario(PAPER))
    data["limits"]["omega_max"] = 0.06
    data["planner"]["solver"] = solver
    data["planner"]["max_iterations"] = 200
    scenario = scenario_from_dict(data)
    with pytest.raises(PlanningError) as info:
        plan(scenario, progress=False)
    msg = str(info.value)
    assert "\n" not in msg
    label = {"sqp": "SQP", "snopt": "SNOPT"}[solver]
    assert re.match(rf"planner: {label} failed on uav\d", msg), msg
    assert re.search(r"violated at the returned point: .*(turn_rate|speed_min|speed_max)"
                     r" \(uav\d", msg), msg


def test_campaign_points_start_from_the_nearest_cached_plan(paper_plans, tmp_path):
    """A campaign point that changes a planning field is planned from the cached plan nearest
    to it: the one whose curves pass nearest its required poses."""
    import types

    from drake_mon.campaign import plans
    from drake_mon.planning import save_plan

    scenario, cold = paper_plans["sqp"]
    data = scenario_to_dict(scenario)
    far = scenario_to_dict(scenario)
    far["vehicles"][0]["initial_position"] = [-40.0, 30.0]
    far_plan = plan(scenario_from_dict(far), progress=False)
    save_plan(cold, scenario, tmp_path / "plans" / "near")
    save_plan(far_plan, scenario_from_dict(far), tmp_path / "plans" / "far")
    data["vehicles"][1]["intercept_heading"] = float(cold.intercept_headings[1]) + 0.05
    warm = plans.warm_starts({"k": data}, types.SimpleNamespace(plans=tmp_path / "plans"))
    np.testing.assert_array_equal(warm["k"]["arrays"]["control_points"], cold.control_points)
    assert warm["k"]["report"]["clusters"] == cold.report.clusters
