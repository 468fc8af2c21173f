"""The fallback by construction (drake_mon.planning.fallback, issue 33): the plan in force
to its end, a C² transition and phased loiter circles, checked like any plan."""

import dataclasses
import math

import numpy as np
import pytest

from drake_mon.planning.check import check_flyable, sample_curves
from drake_mon.planning.fallback import (closed_form_separation, fallback_plan,
                                         flyable_fallback)
from drake_mon.planning.plan import Plan
from drake_mon.planning.problem import PlanningLimits
from drake_mon.util.errors import PlanningError

LIMITS = PlanningLimits(1.0, 2.4, 0.48)
OWN = PlanningLimits(0.8, 3.0, 0.6)


def _straight_plan(starts, headings, speed=1.5, t_f=20.0, degree=7, segments=2):
    """Vehicles flying straight lines at ``speed`` from ``starts`` along ``headings``."""
    n = len(starts)
    breaks = np.linspace(0.0, t_f, segments + 1)
    cps = np.zeros((n, segments, degree + 1, 2))
    for i, (p0, h) in enumerate(zip(starts, headings)):
        u = speed * np.array([math.cos(h), math.sin(h)])
        for k in range(segments):
            tau = np.linspace(0.0, 1.0, degree + 1)
            t = breaks[k] + (breaks[k + 1] - breaks[k]) * tau
            cps[i, k] = np.asarray(p0, float) + t[:, None] * u
    return Plan(control_points=cps, segment_breaks=breaks, t_f=t_f,
                intercept_times=np.full(n, t_f / 2), intercept_headings=np.zeros(n),
                target_at_intercepts=np.zeros((n, 2)), v_min=LIMITS.v_min,
                v_max=LIMITS.v_max, omega_max=LIMITS.omega_max, d_safe=1.5, epsilon=0.5)


def test_the_fallback_continues_the_plan_then_loiters_within_the_limits():
    plan = _straight_plan([[0, 0], [0, 4], [0, -4]], [0.0, 0.0, 0.0])
    fb = fallback_plan(plan, 7.0, LIMITS, 1.5, tolerance=1e-6)
    assert fb.report.feasible, fb.report.margins
    # the same curves as the plan in force up to its end (γ = 20 s)
    g = np.linspace(7.0, 20.0, 200)
    for i in range(plan.n):
        a = np.array(plan.virtual_target(i, g)[0])
        b = np.array(fb.plan.virtual_target(i, g)[0])
        np.testing.assert_allclose(a, b, atol=1e-9)
    # C² at every joint, the speed and turn rate inside the limits, d_safe kept
    assert fb.report.margins["continuity"] >= -1e-9
    assert fb.report.margins["speed_min"] >= 0 and fb.report.margins["speed_max"] >= 0
    assert fb.report.margins["turn_rate"] >= 0
    assert fb.report.min_separation >= 1.5
    # the loiter: on a circle of the reported radius about each centre, at one speed
    t, p, v, _ = sample_curves(fb.plan.segment_breaks, fb.plan.control_points, 4000)
    on = t >= fb.loiter_start + 1e-9
    for i in range(plan.n):
        r = np.linalg.norm(p[i, on] - fb.centers[i], axis=1)
        np.testing.assert_allclose(r, fb.radius, rtol=1e-6)
        speed = np.linalg.norm(v[i, on], axis=1)
        assert np.ptp(speed) < 1e-5 * speed.mean()


def test_vehicles_abreast_loiter_apart_by_the_closed_form():
    """Same heading, 2 m apart: the circles are phased alike, the offsets rotate rigidly,
    and the dense check's separation agrees with the closed form."""
    plan = _straight_plan([[0, 0], [0, 2.0], [0, 4.0]], [0.3, 0.3, 0.3])
    fb = fallback_plan(plan, 10.0, LIMITS, 1.5)
    assert fb.report.feasible, fb.report.margins
    t, p, _, _ = sample_curves(fb.plan.segment_breaks, fb.plan.control_points, 8000)
    on = t >= fb.loiter_start
    least = min(np.linalg.norm(p[i, on] - p[j, on], axis=1).min()
                for i in range(3) for j in range(i + 1, 3))
    phases = np.full(3, 0.3 - fb.turn * math.pi / 2)
    assert closed_form_separation(fb.centers, phases, fb.radius) == pytest.approx(least,
                                                                                 abs=1e-6)
    assert least >= 1.5


def test_converging_vehicles_get_circles_placed_apart():
    # two vehicles heading at each other, 8 m apart at the plan's end
    plan = _straight_plan([[0, 0], [38, 0.0]], [0.0, math.pi], speed=1.5, t_f=10.0)
    fb = fallback_plan(plan, 2.0, LIMITS, 1.5)
    assert fb.report.feasible, fb.report.margins
    rep = check_flyable(fb.plan.segment_breaks, fb.plan.control_points, LIMITS, 1.5, 8000,
                        1e-6)
    assert rep.min_separation >= 1.5
    assert rep.margins == pytest.approx(fb.report.margins, abs=1e-4)


def test_a_fallback_from_the_straight_continuation_starts_at_the_anchor():
    plan = _straight_plan([[0, 0], [0, 5]], [0.0, 0.0])
    fb = fallback_plan(plan, 25.0, LIMITS, 1.5)  # 5 s beyond the plan's end
    assert fb.report.feasible
    assert fb.plan.segment_breaks[0] == pytest.approx(25.0)
    (x, y), (dx, dy), _ = fb.plan.virtual_target(0, np.array([25.0]))
    np.testing.assert_allclose([x[0], y[0], dx[0], dy[0]], [37.5, 0.0, 1.5, 0.0], atol=1e-9)


def test_no_fallback_from_a_state_outside_the_vehicle_limits_names_vehicle_and_group():
    plan = _straight_plan([[0, 0], [0, 5]], [0.0, 0.0], speed=1.5)
    fast = dataclasses.replace(plan, control_points=plan.control_points.copy())
    fast.control_points[1] = plan.control_points[1] * np.array([2.5, 1.0])  # 3.75 m/s
    fast.control_points[1, :, :, 1] = 5.0
    with pytest.raises(PlanningError, match=r"speed_max \(uav2"):
        flyable_fallback(fast, 2.0, LIMITS, OWN, 1.5, ["uav1", "uav2"])
    # within the vehicles' own limits though beyond the plan's: flyable at pace 1
    ok = flyable_fallback(plan, 2.0, LIMITS, OWN, 1.5, ["uav1", "uav2"])
    assert ok.report.feasible


def test_a_vehicle_that_left_the_mission_is_out_of_the_fallbacks_check():
    """A lost vehicle's plan runs through uav2's: the fleet left can still hold (the pair with
    the lost vehicle is neither checked nor kept apart from), and the same plan with every
    vehicle present has no flyable fallback, naming the pair."""
    plan = _straight_plan([[0, 0], [0, 0.5], [0, -5]], [0.0, 0.0, 0.0])
    names = ["uav1", "uav2", "uav3"]
    with pytest.raises(PlanningError, match="separation.*uav1-uav2"):
        flyable_fallback(plan, 7.0, LIMITS, OWN, 1.5, names)
    fb = flyable_fallback(plan, 7.0, LIMITS, OWN, 1.5, names, absent=[1])
    assert fb.report.feasible, fb.report.margins
    assert "uav2" not in fb.report.worst.values()
    assert fb.plan.n == 3  # the lost vehicle keeps its row, unchecked
    t, p, _, _ = sample_curves(fb.plan.segment_breaks, fb.plan.control_points, 4000)
    assert np.linalg.norm(p[0] - p[2], axis=1).min() >= 1.5
