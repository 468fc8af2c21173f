"""The after-solve check (drake_mon/planning/check.py) fed hand-made plans that violate one
constraint group each by a known amount: the check must flag that group with that amount (in
the group's unit), name the vehicle or pair where it occurs, and leave the groups that hold
alone.

The plans are polynomials of time written in Bernstein form here (interpolation with a basis
built from ``math.comb``, not with drake_mon.bernstein), on a small two-vehicle problem made by
hand: N = 5, S = 2 segments of h = 1 s, v ∈ [1, 3] m/s, |ω| ≤ 0.5 rad/s, d_safe = 5 m,
ε = 1 m.
"""

import math

import numpy as np
import pytest

from drake_mon.planning.check import check_plan, describe_violations, sample_fleet
from drake_mon.planning.problem import Intercept, PlanningLimits, PlanningProblem, VehicleTask

N, S, T_F = 5, 2, 2.0
H = T_F / S
LIMITS = PlanningLimits(v_min=1.0, v_max=3.0, omega_max=0.5)
D_SAFE, EPS = 5.0, 1.0
T_INTERCEPT = 0.5
SAMPLES = 400  # 200 per segment: both ends of each segment, so t = 0, 1, 2 s are sampled
TOL = 1e-9


def _basis(taus):
    return np.array([[math.comb(N, j) * t ** j * (1 - t) ** (N - j) for j in range(N + 1)]
                     for t in taus])


def control_points(f):
    """(S, N+1, 2) control points of the polynomial curve f(t) -> (2,) (degree ≤ N)."""
    taus = np.linspace(0.0, 1.0, N + 1)
    B = _basis(taus)
    out = np.zeros((S, N + 1, 2))
    for k in range(S):
        values = np.array([f(k * H + H * tau) for tau in taus])
        out[k] = np.linalg.solve(B, values)
    return out


class Curve:
    """A polynomial curve f(t) and its velocity df(t), both (2,)."""

    def __init__(self, f, df):
        self.f, self.df = f, df

    def __call__(self, t):
        return self.f(t)


def straight(x0, y0, vx, vy):
    return Curve(lambda t: np.array([x0 + vx * t, y0 + vy * t]), lambda t: np.array([vx, vy]))


def task_for(name, f, *, start_offset=(0.0, 0.0), start_heading_offset=0.0,
             final_offset=(0.0, 0.0), final_heading_offset=0.0, intercept_offset=(0.0, 0.0),
             intercept_heading_offset=0.0):
    """The task that curve f meets exactly, with the given offsets added to its poses."""
    v0, v1, vi = f.df(0.0), f.df(T_F), f.df(T_INTERCEPT)
    ic = Intercept(time=T_INTERCEPT, heading=math.atan2(vi[1], vi[0]) + intercept_heading_offset,
                   target=f(T_INTERCEPT) + np.array(intercept_offset), segment=0,
                   tau=T_INTERCEPT / H, on_break=False)
    return VehicleTask(name=name, start=f(0.0) + np.array(start_offset),
                       start_heading=math.atan2(v0[1], v0[0]) + start_heading_offset,
                       final=f(T_F) + np.array(final_offset),
                       final_heading=math.atan2(v1[1], v1[0]) + final_heading_offset,
                       intercept=ic)


def problem_for(tasks):
    return PlanningProblem(n=len(tasks), degree=N, segments=S, elevation=0, t_f=T_F,
                           breaks=np.linspace(0.0, T_F, S + 1), limits=LIMITS, d_safe=D_SAFE,
                           epsilon=EPS, tasks=tuple(tasks))


# Two vehicles flying straight at 2 m/s, 20 m apart: every group holds.
A = straight(0.0, 0.0, 2.0, 0.0)
B = straight(0.0, 20.0, 0.0, 2.0)
SLACK = {"speed_min": 1.0, "speed_max": 1.0, "turn_rate": 0.5, "separation": 20.0 - D_SAFE,
         "initial_position": 0.0, "initial_heading": 0.0, "final_position": 0.0,
         "final_heading": 0.0, "intercept_position": EPS, "intercept_heading": 0.0,
         "continuity": 0.0}


def check(curves, tasks):
    cp = np.stack([control_points(f) for f in curves])
    return check_plan(problem_for(tasks), cp, SAMPLES, TOL)


def test_the_hand_made_curves_are_what_the_check_samples():
    """The sampling the check relies on: positions, velocities and accelerations of the
    curves at the sample times, against the polynomials themselves."""
    df = lambda t: np.array([2.0 - 0.9 * t ** 2, 1.4 * (t - 1.0) + 0.5 * t ** 4])
    f = Curve(lambda t: np.array([1.0 + 2.0 * t - 0.3 * t ** 3,
                                  0.7 * (t - 1.0) ** 2 + 0.1 * t ** 5]), df)
    ddf = lambda t: np.array([-1.8 * t, 1.4 + 2.0 * t ** 3])
    problem = problem_for([task_for("a", f)])
    times, p, v, a = sample_fleet(problem, control_points(f)[None], 50)
    assert times.shape == (50,) and times[0] == 0.0 and times[-1] == pytest.approx(T_F)
    np.testing.assert_allclose(p[0], np.array([f(t) for t in times]), atol=1e-10)
    np.testing.assert_allclose(v[0], np.array([df(t) for t in times]), atol=1e-9)
    np.testing.assert_allclose(a[0], np.array([ddf(t) for t in times]), atol=1e-8)


def test_a_plan_that_meets_every_group_has_the_slacks_computed_by_hand():
    report = check([A, B], [task_for("a", A), task_for("b", B)])
    assert report.feasible and report.violated() == []
    assert set(report.margins) == set(SLACK)
    for group, slack in SLACK.items():
        assert report.margins[group] == pytest.approx(slack, abs=1e-7), group
    # The closest the two come: a at (2t, 0), b at (0, 20 + 2t), at t = 0: 20 m.
    assert report.min_separation == pytest.approx(20.0, abs=1e-9)
    assert report.samples_per_vehicle == SAMPLES
    assert report.tolerance == TOL
    assert report.worst["separation"] == "a-b"


def _only(report, group, amount, where):
    assert report.violated() == [group], report.margins
    assert report.margins[group] == pytest.approx(amount, abs=1e-7)
    assert report.worst[group] == where
    assert not report.feasible


@pytest.mark.parametrize("speed, group, amount", [(3.5, "speed_max", -0.5),
                                                  (0.7, "speed_min", -0.3)])
def test_speed_out_of_range_by_a_known_amount(speed, group, amount):
    fast = straight(0.0, 20.0, 0.0, speed)
    report = check([A, fast], [task_for("a", A), task_for("b", fast)])
    _only(report, group, amount, "b")
    # The other speed bound is met with the slack computed by hand (the smaller of b's and
    # a's, at 2 m/s).
    other = "speed_min" if group == "speed_max" else "speed_max"
    expected = min(speed - LIMITS.v_min, 2.0 - LIMITS.v_min) if other == "speed_min" else \
        min(LIMITS.v_max - speed, LIMITS.v_max - 2.0)
    assert report.margins[other] == pytest.approx(expected, abs=1e-9)


def test_turn_rate_exceeded_by_a_known_amount():
    """x = 2t, y = 0.6(t − 1)²: ω = ẋÿ/‖ṗ‖² = 2·1.2/(4 + 1.44(t − 1)²), largest at the joint
    t = 1 s: 0.6 rad/s, 0.1 over ω_max; the speed stays in [2, 2.33] m/s."""
    turning = Curve(lambda t: np.array([2.0 * t, 20.0 + 0.6 * (t - 1.0) ** 2]),
                    lambda t: np.array([2.0, 1.2 * (t - 1.0)]))
    report = check([turning, A], [task_for("b", turning), task_for("a", A)])
    _only(report, "turn_rate", -0.1, "b")
    # Turning the other way is the same violation (|ω|).
    mirrored = Curve(lambda t: np.array([2.0 * t, 20.0 - 0.6 * (t - 1.0) ** 2]),
                     lambda t: np.array([2.0, -1.2 * (t - 1.0)]))
    report = check([A, mirrored], [task_for("a", A), task_for("b", mirrored)])
    _only(report, "turn_rate", -0.1, "b")


def test_collision_by_a_known_amount_names_the_pair():
    """a at (2t, 0), b at (4 − 2t, 3): closest at t = 1 s, 3 m apart, 2 m inside d_safe."""
    towards = straight(4.0, 3.0, -2.0, 0.0)
    report = check([A, towards], [task_for("a", A), task_for("b", towards)])
    _only(report, "separation", 3.0 - D_SAFE, "a-b")
    assert report.min_separation == pytest.approx(3.0, abs=1e-9)
    assert describe_violations(report) == "separation (a-b, -2 m)"


def test_the_worst_of_three_pairs_is_named():
    c_close = straight(0.0, 4.0, 2.0, 0.0)  # 4 m from a all the time
    far = straight(0.0, 40.0, 2.0, 0.0)
    tasks = [task_for("a", A), task_for("far", far), task_for("c", c_close)]
    report = check([A, far, c_close], tasks)
    _only(report, "separation", 4.0 - D_SAFE, "a-c")


@pytest.mark.parametrize("offsets, group, amount", [
    ({"start_offset": (0.15, 0.2)}, "initial_position", -0.25),
    ({"start_heading_offset": 0.1}, "initial_heading", -0.1),
    ({"start_heading_offset": -0.1 + 2 * math.pi}, "initial_heading", -0.1),
    ({"final_offset": (0.3, -0.4)}, "final_position", -0.5),
    ({"final_heading_offset": -0.2}, "final_heading", -0.2),
    ({"intercept_offset": (EPS + 0.3, 0.0)}, "intercept_position", -0.3),
    ({"intercept_offset": (0.6, 0.8)}, "intercept_position", 0.0),
    ({"intercept_heading_offset": 0.15}, "intercept_heading", -0.15),
])
def test_a_pose_missed_by_a_known_amount(offsets, group, amount):
    report = check([A, B], [task_for("a", A), task_for("b", B, **offsets)])
    if amount < 0:
        _only(report, group, amount, "b")
        # The message names the group, the vehicle and the amount with its unit.
        unit = "rad" if "heading" in group else "m"
        assert describe_violations(report) == f"{group} (b, {amount:.3g} {unit})"
    else:
        assert report.feasible
        assert report.margins[group] == pytest.approx(amount, abs=1e-9)


def _free(task):
    return VehicleTask(name=task.name, start=task.start, start_heading=task.start_heading,
                       final=None, final_heading=None, intercept=task.intercept)


def test_a_free_final_pose_is_not_checked():
    free = _free(task_for("b", B, final_offset=(5.0, 5.0), final_heading_offset=1.0))
    report = check([A, B], [_free(task_for("a", A, final_offset=(1.0, 0.0))), free])
    assert report.feasible
    assert report.margins["final_position"] == 0.0 and report.margins["final_heading"] == 0.0


@pytest.mark.parametrize("order", [0, 1, 2])
def test_a_joint_that_breaks_c2_by_a_known_amount(order):
    """Moving the control points of segment 1 so that only the order-th derivative jumps at
    the joint, by δ/h^r·(the Bernstein factor): δ = 0.01 in x."""
    delta = 0.01
    cp = np.stack([control_points(A), control_points(B)])
    # Added to c_0, c_1, c_2 of segment 1 of vehicle a: a jump of δ in the value (r = 0),
    # of N δ / h in the first derivative only (r = 1), of N(N − 1) δ / h² in the second
    # only (r = 2).
    shift = {0: [1.0, 1.0, 1.0], 1: [0.0, 1.0, 2.0], 2: [0.0, 0.0, 1.0]}[order]
    cp[0, 1, :3, 0] += delta * np.array(shift)
    jump = {0: delta, 1: N * delta / H, 2: N * (N - 1) * delta / H ** 2}[order]
    report = check_plan(problem_for([task_for("a", A), task_for("b", B)]), cp, SAMPLES, TOL)
    assert report.margins["continuity"] == pytest.approx(-jump, rel=1e-9)
    assert report.worst["continuity"] == "a"
    assert "continuity" in report.violated()
    assert describe_violations(report).startswith(f"continuity (a, {-jump:.3g})")


def test_tolerance_decides_what_is_violated():
    fast = straight(0.0, 20.0, 0.0, 3.0 + 1e-4)
    tasks = [task_for("a", A), task_for("b", fast)]
    cp = np.stack([control_points(A), control_points(fast)])
    assert check_plan(problem_for(tasks), cp, SAMPLES, 1e-3).feasible
    report = check_plan(problem_for(tasks), cp, SAMPLES, 1e-5)
    assert report.violated() == ["speed_max"]
    assert report.margins["speed_max"] == pytest.approx(-1e-4, abs=1e-9)


def test_several_violations_are_described_in_group_order():
    fast_close = straight(0.0, 3.0, 3.5, 0.0)
    tasks = [task_for("a", A), task_for("b", fast_close, start_offset=(0.0, 1.0))]
    report = check([A, fast_close], tasks)
    assert report.violated() == ["speed_max", "separation", "initial_position"]
    assert describe_violations(report) == ("speed_max (b, -0.5 m/s), separation (a-b, -2 m), "
                                           "initial_position (b, -1 m)")


def test_turn_rate_of_a_turn_in_both_coordinates_and_at_low_speed():
    """The same parabola turned by 90° (y = 2t, x = −0.6(t − 1)²): ω = (ẋÿ − ẏẍ)/‖ṗ‖² takes
    its value from the ẏẍ term now; and at 0.5 m/s (below 1 m/s): y = 0.15(t − 1)², ω(1) =
    2·0.15/0.5 = 0.6 rad/s."""
    turned = Curve(lambda t: np.array([-0.6 * (t - 1.0) ** 2, 20.0 + 2.0 * t]),
                   lambda t: np.array([-1.2 * (t - 1.0), 2.0]))
    report = check([A, turned], [task_for("a", A), task_for("b", turned)])
    _only(report, "turn_rate", -0.1, "b")
    # Turned by 45°: both products ẋÿ and ẏẍ are non-zero (1.2 and −1.2 at t = 1 s).
    c, s_ = math.cos(math.pi / 4), math.sin(math.pi / 4)
    rot = np.array([[c, -s_], [s_, c]])
    diagonal = Curve(lambda t: rot @ np.array([2.0 * t, 0.6 * (t - 1.0) ** 2]) + [0.0, 20.0],
                     lambda t: rot @ np.array([2.0, 1.2 * (t - 1.0)]))
    report = check([A, diagonal], [task_for("a", A), task_for("b", diagonal)])
    assert report.margins["turn_rate"] == pytest.approx(-0.1, abs=1e-7)
    slow = Curve(lambda t: np.array([0.5 * t, 20.0 + 0.15 * (t - 1.0) ** 2]),
                 lambda t: np.array([0.5, 0.3 * (t - 1.0)]))
    report = check([A, slow], [task_for("a", A), task_for("b", slow)])
    assert report.margins["turn_rate"] == pytest.approx(0.5 - 0.6, abs=1e-7)
    assert report.worst["turn_rate"] == "b"
    assert describe_violations(report) == ("speed_min (b, -0.5 m/s), "
                                           "turn_rate (b, -0.1 rad/s)")


def test_a_joint_that_breaks_c2_on_longer_segments():
    """The same jumps on segments of h = 2 s (t_f = 4 s): N δ/h and N(N − 1) δ/h²."""
    import dataclasses
    problem = dataclasses.replace(problem_for([task_for("a", A), task_for("b", B)]), t_f=4.0,
                                  breaks=np.linspace(0.0, 4.0, S + 1))
    taus = np.linspace(0.0, 1.0, N + 1)
    B_ = _basis(taus)
    cp = np.zeros((2, S, N + 1, 2))
    for i, f in enumerate([A, B]):
        for k in range(S):
            cp[i, k] = np.linalg.solve(B_, np.array([f(2.0 * k + 2.0 * t) for t in taus]))
    delta = 0.01
    for shift, jump in [([0.0, 1.0, 2.0], N * delta / 2.0),
                        ([0.0, 0.0, 1.0], N * (N - 1) * delta / 4.0)]:
        broken = cp.copy()
        broken[0, 1, :3, 0] += delta * np.array(shift)
        report = check_plan(problem, broken, SAMPLES, TOL)
        assert report.margins["continuity"] == pytest.approx(-jump, rel=1e-9)


def test_one_segment_has_no_joint_and_few_samples_are_rounded_up():
    import dataclasses
    problem = dataclasses.replace(problem_for([task_for("a", A), task_for("b", B)]),
                                  segments=1, breaks=np.array([0.0, T_F]))
    taus = np.linspace(0.0, 1.0, N + 1)
    cp = np.stack([np.linalg.solve(_basis(taus), np.array([f(T_F * t) for t in taus]))[None]
                   for f in (A, B)])
    report = check_plan(problem, cp, SAMPLES, TOL)
    assert report.margins["continuity"] == 0.0 and report.feasible
    # At least two samples per segment, both ends: 2 samples asked for 2 segments give 4.
    times, p, _, _ = sample_fleet(problem_for([task_for("a", A)]), control_points(A)[None], 2)
    np.testing.assert_allclose(times, [0.0, 1.0, 1.0, 2.0])
