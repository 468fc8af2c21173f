"""Problem 1 in a steady wind (drake_mon.planning.wind): the plan keeps the airspeed and the
air-relative turn rate within the limits, checked densely on the ground plan."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from drake_mon.planning import wind as in_wind
from drake_mon.planning.key import planning_key
from drake_mon.planning.planner import plan as make_plan
from drake_mon.planning.problem import build_problem
from drake_mon.scenario import load_scenario
from drake_mon.scenario.flight import WindConfig
from drake_mon.util.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper():
    return load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")


@pytest.fixture(scope="module")
def windy(paper):
    s = dataclasses.replace(paper, wind=WindConfig(speed=0.4, direction=1.5,
                                                   gust_intensity=0.1))
    return s, make_plan(s, progress=False)


def test_a_plan_for_a_steady_wind_passes_a_dense_check_of_the_air_relative_limits(windy):
    s, plan = windy
    w = np.asarray(s.wind.steady())
    m = in_wind.air_relative_margins(plan, w, samples=20000)
    assert min(m.values()) >= -1e-6, m
    assert plan.report.feasible
    # the limits are the airspeed limits shrunk by the pace margin in wind
    g = s.coordination.gamma_dot_max
    assert plan.v_min == pytest.approx((s.limits.v_min + g * 0.4) / (1 - g))
    assert plan.v_max == pytest.approx((s.limits.v_max - g * 0.4) / (1 + g))
    # over the ground: the intercepts within ε of the target, on the track heading θ_i
    problem = build_problem(s)
    for i, task in enumerate(problem.tasks):
        t = task.intercept.time
        p = plan.evaluate([t], 0, vehicles=[i])[0, 0]
        v = plan.evaluate([t], 1, vehicles=[i])[0, 0]
        assert np.linalg.norm(p - task.intercept.target) <= s.planner.epsilon
        assert abs(math.remainder(math.atan2(v[1], v[0]) - task.intercept.heading,
                                  2 * math.pi)) < 1e-6
        np.testing.assert_allclose(plan.evaluate([0.0], 0, vehicles=[i])[0, 0], task.start,
                                   atol=1e-6)
        if task.final is not None:
            np.testing.assert_allclose(plan.evaluate([s.t_f], 0, vehicles=[i])[0, 0],
                                       task.final, atol=1e-6)
    # the still-air plan of the same mission breaks the air-relative limits in this wind
    still = make_plan(dataclasses.replace(s, wind=dataclasses.replace(s.wind,
                                                                       planning="unaware")),
                      progress=False)
    assert in_wind.air_relative_margins(still, w)["speed_min"] < -0.1


def test_ground_control_points_add_w_t_exactly(windy):
    s, plan = windy
    w = np.array([0.3, -0.2])
    moved = dataclasses.replace(plan, control_points=in_wind.ground_control_points(
        plan.control_points, plan.segment_breaks, w))
    t = np.linspace(0, plan.t_f, 777)
    np.testing.assert_allclose(moved.evaluate(t, 0) - plan.evaluate(t, 0),
                               np.broadcast_to(t[:, None] * w, (plan.n, len(t), 2)),
                               atol=1e-9)
    np.testing.assert_allclose(moved.evaluate(t, 1) - plan.evaluate(t, 1),
                               np.broadcast_to(w, (plan.n, len(t), 2)), atol=1e-9)


def test_the_plan_key_holds_the_planned_wind(paper):
    k0 = planning_key(paper)
    aware = dataclasses.replace(paper, wind=WindConfig(velocity=[0.1, 0.2]))
    unaware = dataclasses.replace(paper, wind=WindConfig(velocity=[0.1, 0.2],
                                                         planning="unaware"))
    gusty = dataclasses.replace(paper, wind=WindConfig(velocity=[0.1, 0.2],
                                                       gust_intensity=0.3))
    assert planning_key(unaware) == k0
    assert planning_key(aware) != k0 and planning_key(gusty) == planning_key(aware)
    polar = dataclasses.replace(paper, wind=WindConfig(speed=math.hypot(0.1, 0.2),
                                                       direction=math.atan2(0.2, 0.1)))
    assert in_wind.planned_wind(polar) == pytest.approx((0.1, 0.2))


def test_an_intercept_out_of_reach_over_the_air_names_the_field(paper):
    headwind = dataclasses.replace(paper, wind=WindConfig(speed=0.4, direction=math.pi))
    with pytest.raises(ScenarioError) as e:
        make_plan(headwind, progress=False)
    assert e.value.where == "vehicles[1].final_position"
    assert "over the air" in e.value.message and "\n" not in e.value.message


def test_a_replan_in_a_new_wind_holds_the_join(paper):
    from drake_mon.planning.problem import PlanningLimits
    problem = build_problem(paper)
    vehicle = paper.limits
    tasks = tuple(dataclasses.replace(t, start_velocity=np.array([v, 0.0]),
                                      start_acceleration=np.array([0.0, a]))
                  for t, v, a in zip(problem.tasks, (1.0, 1.5, 2.9), (0.0, 0.1, 0.0)))
    tight = dataclasses.replace(problem, tasks=tasks, limits=PlanningLimits(1.2, 2.3, 0.03))
    held = in_wind.hold_the_join(tight, vehicle)
    j = in_wind.JOIN_SLACK
    assert held.limits.v_min == pytest.approx(1.0 - j)
    assert held.limits.v_max == pytest.approx(2.9 + j)
    assert held.limits.omega_max == pytest.approx(1.5 * 0.1 / 1.5 ** 2 + j)
    wide = dataclasses.replace(tight, limits=PlanningLimits(0.9, 3.0, 0.5))
    assert in_wind.hold_the_join(wide, vehicle) is wide  # within: unchanged
    beyond = dataclasses.replace(tight, tasks=tuple(
        dataclasses.replace(t, start_velocity=np.array([0.5, 0.0])) for t in tasks))
    assert in_wind.hold_the_join(beyond, vehicle).limits.v_min == vehicle.v_min  # never beyond


def test_monitoring_replans_are_planned_for_the_wind_estimate():
    from drake_mon.mission import simulate
    from drake_mon.metrics import monitoring
    s = load_scenario(ROOT / "diagrams" / "long_watch.yaml")
    s = dataclasses.replace(s, t_final=105.0, vehicle_model="fixed_wing",
                            wind=WindConfig(speed=0.4, direction=1.0, gust_intensity=0.1))
    plan = make_plan(s, progress=False)
    log = simulate(s, plan)
    switched = [r for r in log.replans if r["outcome"] == "switched"]
    assert len(switched) >= 2
    for r in log.replans:
        k = np.searchsorted(log.t, r["time"])
        # the record's wind is the fleet's mean estimate at the replan
        np.testing.assert_allclose(r["wind"], log.wind_estimate[k].reshape(-1, 2).mean(axis=0),
                                   atol=0.02)
    for flown, _, _ in log.plans_flown[1:]:
        assert flown.v_min > s.limits.v_min  # the airspeed range with the pace margin in wind
    met = [r for r in monitoring.intercepts(log, s) if r["outcome"] == "intercepted"]
    assert len(met) >= 2


def test_a_plan_the_pace_margin_in_wind_leaves_no_room_for_uses_the_still_air_margin():
    """Generated mission 2019 (benchmarks/monitoring_scenarios.py, single pass) in 0.4 m/s of
    wind from 2.22 rad: no plan with the pace margin in wind, one with the still-air margin
    on the airspeed."""
    import sys
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_wind import GUSTS, missions
    (_, base, direction), = missions([2019])[1:]
    s = dataclasses.replace(base, wind=WindConfig(speed=0.4, direction=direction, **GUSTS))
    plan = make_plan(s, progress=False)
    assert plan.solver_status.endswith("(still-air pace margin)")
    g = s.coordination.gamma_dot_max
    assert plan.v_min == pytest.approx(s.limits.v_min / (1 - g))
    assert min(in_wind.air_relative_margins(plan, s.wind.steady()).values()) >= -1e-6
