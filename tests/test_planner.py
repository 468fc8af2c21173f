"""The planner (Problem 1): the paper and the 5-UAV scenarios plan, and every constraint holds
by dense sampling, checked here from Plan.evaluate / Plan.flat_outputs (not from the report)."""

import math

import numpy as np
import pytest

from drake_mon.util.errors import PlanningError
from drake_mon.path import TargetModel
from drake_mon.planning import Plan, load_plan, plan, save_plan
from drake_mon.planning.problem import planning_limits
from drake_mon.scenario import load_scenario

SCENARIOS = ["diagrams/paper_3uav.yaml", "diagrams/five_uav_two_leaders.yaml"]
SAMPLES = 20001


@pytest.fixture(scope="module", params=SCENARIOS, ids=["paper_3uav", "five_uav"])
def planned(request):
    scenario = load_scenario(request.param)
    return scenario, plan(scenario)


def _angle(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


def test_plan_limits_are_the_pace_margin_limits(planned):
    scenario, p = planned
    lim = scenario.limits
    g = scenario.coordination.gamma_dot_max
    assert scenario.planner.pace_margin
    assert p.v_min == pytest.approx(lim.v_min / (1 - g))
    assert p.v_max == pytest.approx(lim.v_max / (1 + g))
    assert p.omega_max == pytest.approx(lim.omega_max / (1 + g))
    assert planning_limits(scenario).v_max == pytest.approx(p.v_max)


def test_dynamics_hold_by_dense_sampling(planned):
    _, p = planned
    t = np.linspace(0.0, p.t_f, SAMPLES)
    v, _, omega = p.flat_outputs(t)
    tol = 1e-6
    assert v.min() >= p.v_min - tol
    assert v.max() <= p.v_max + tol
    assert np.abs(omega).max() <= p.omega_max + tol


def test_separation_holds_by_dense_sampling(planned):
    scenario, p = planned
    t = np.linspace(0.0, p.t_f, SAMPLES)
    pos = p.evaluate(t)
    d = min(np.linalg.norm(pos[i] - pos[j], axis=-1).min()
            for i in range(p.n) for j in range(i + 1, p.n))
    assert d >= scenario.d_safe - 1e-6
    assert d == pytest.approx(p.report.min_separation, abs=1e-2)


def test_intercepts_and_boundary_conditions(planned):
    scenario, p = planned
    target = TargetModel(scenario.target)
    times = scenario.intercept_times()
    headings = scenario.intercept_headings()
    np.testing.assert_allclose(p.intercept_times, times)
    np.testing.assert_allclose(p.intercept_headings, headings)
    for i, veh in enumerate(scenario.vehicles):
        pos = p.evaluate([times[i]], vehicles=[i])[0, 0]
        miss = np.linalg.norm(pos - target.nominal_position(times[i]))
        assert miss <= scenario.planner.epsilon + 1e-6
        _, psi, _ = p.flat_outputs([times[i]])
        assert _angle(psi[i, 0], headings[i]) < 1e-5
        start = p.evaluate([0.0], vehicles=[i])[0, 0]
        np.testing.assert_allclose(start, veh.initial_position, atol=1e-4)
        _, psi0, _ = p.flat_outputs([0.0])
        assert _angle(psi0[i, 0], veh.initial_heading) < 1e-5
        if veh.final_position is not None:
            end = p.evaluate([p.t_f], vehicles=[i])[0, 0]
            np.testing.assert_allclose(end, veh.final_position, atol=1e-4)
        if veh.final_heading is not None:
            _, psif, _ = p.flat_outputs([p.t_f])
            assert _angle(psif[i, 0], veh.final_heading) < 1e-5


def test_c2_continuity_and_drake_trajectory(planned):
    _, p = planned
    eps = 1e-7
    for tb in p.segment_breaks[1:-1]:
        for r in range(3):
            left = p.evaluate([tb - eps], r)
            right = p.evaluate([tb + eps], r)
            np.testing.assert_allclose(left, right, atol=1e-4 * (1 + np.abs(left).max()))
    traj = p.trajectory(0)
    for t in np.linspace(0.0, p.t_f, 37):
        np.testing.assert_allclose(traj.value(t)[:, 0], p.evaluate([t])[0, 0], atol=1e-8)


def test_report_is_feasible_and_complete(planned):
    scenario, p = planned
    r = p.report
    assert r.feasible, r.margins
    for group in ("speed_min", "speed_max", "turn_rate", "separation", "intercept_position",
                  "intercept_heading", "initial_position", "final_position",
                  "initial_heading", "final_heading", "continuity"):
        assert group in r.margins
    assert r.samples_per_vehicle >= scenario.planner.dense_samples
    assert p.solver == scenario.planner.solver and p.solve_seconds > 0


@pytest.mark.parametrize("solver, status", [("ipopt", "Solve_Succeeded"),
                                            ("ipopt_drake", "Success")])
def test_ipopt_plans_a_small_mission(solver, status):
    """IPOPT on a 2-UAV, 50 s mission: with the exact Hessian (cyipopt, ``ipopt``) and as
    Drake's L-BFGS ``IpoptSolver`` (``ipopt_drake``)."""
    import yaml
    from drake_mon.scenario import parse_scenario
    d = yaml.safe_load(open("diagrams/paper_3uav.yaml"))
    d["t_f"], d["delta"] = 50.0, 25.0
    d["vehicles"] = [dict(d["vehicles"][0]), dict(d["vehicles"][2])]
    del d["vehicles"][0]["final_position"], d["vehicles"][0]["final_heading"]
    d["planner"].update(solver=solver, segments=2, degree=6, elevation=2)
    scenario = parse_scenario(yaml.safe_dump(d))
    p = plan(scenario)
    assert p.solver == solver and p.solver_status == status
    assert p.report.feasible, p.report.margins
    assert p.report.min_separation >= scenario.d_safe
    miss = np.linalg.norm(
        p.evaluate(p.intercept_times)[np.arange(2), np.arange(2)] - p.target_at_intercepts, axis=1)
    assert np.all(miss <= scenario.planner.intercept_aim * scenario.planner.epsilon + 1e-6)


def test_npz_arrays_and_round_trip(planned, tmp_path):
    scenario, p = planned
    save_plan(p, scenario, tmp_path / "out")
    assert sorted(f.name for f in (tmp_path / "out").iterdir()) == ["plan.json", "plan.npz"]
    with np.load(tmp_path / "out" / "plan.npz") as f:
        assert sorted(f.files) == sorted(Plan.ARRAYS)
        n, S, N = scenario.n, scenario.planner.segments, scenario.planner.degree
        assert f["control_points"].shape == (n, S, N + 1, 2)
        assert f["segment_breaks"].shape == (S + 1,)
        assert f["intercept_times"].shape == (n,)
        assert f["intercept_headings"].shape == (n,)
        assert f["target_at_intercepts"].shape == (n, 2)
        for k in ("t_f", "v_min", "v_max", "omega_max", "d_safe", "epsilon", "solve_seconds"):
            assert f[k].shape == ()
    q = load_plan(tmp_path / "out" / "plan.npz")
    for k in Plan.ARRAYS:
        np.testing.assert_array_equal(np.asarray(getattr(q, k)), np.asarray(getattr(p, k)))
    assert q.solver == p.solver and q.solver_status == p.solver_status
    assert q.report.margins == pytest.approx(p.report.margins)
    import json
    meta = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert meta["scenario"]["name"] == scenario.name
    assert meta["report"]["feasible"] is True
    assert "drake_mon_version" in meta


def test_solver_failure_names_the_violated_groups():
    scenario = load_scenario(SCENARIOS[0])
    scenario.planner.max_iterations = 1
    scenario.planner.solver = "ipopt"
    with pytest.raises(PlanningError) as info:
        plan(scenario)
    msg = str(info.value)
    assert msg.startswith("planner: IPOPT failed on uav1 (status")
    assert "violated at the returned point" in msg


def test_plan_aims_at_the_target(planned):
    """The plan flies over the target: ε (Eq. 2) only bounds the miss, and the aiming term of
    the cost puts the planned intercept well inside the ε-ball (dense evaluation of the plan
    at each intercept time against the target's nominal position there)."""
    scenario, p = planned
    target = TargetModel(scenario.target)
    eps = scenario.planner.epsilon
    for i, t in enumerate(scenario.intercept_times()):
        pos = p.evaluate([t], vehicles=[i])[0, 0]
        miss = float(np.linalg.norm(pos - target.nominal_position(t)))
        assert miss <= 0.1 * eps, (scenario.vehicles[i].name, miss)
