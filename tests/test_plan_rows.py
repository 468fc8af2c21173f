"""The rows of Problem 1 against an independent dense evaluation.

The quadratic forms of :mod:`drake_mon.planning.forms` (speed, turn rate, separation), the row
program of :mod:`drake_mon.planning.nlp` (bounds, values, Jacobians, Hessians, the cost, the
intercept balls) and the linear rows of :mod:`drake_mon.planning.linear` (point maps, headings,
C² continuity, the acceleration cost), each compared with what the curve is: its control
points turned into monomials of time by ``numpy.polynomial`` (a least-squares fit of samples,
exact for a polynomial of the degree), differentiated and evaluated on a dense grid, and
Bernstein coefficients evaluated with a basis built from ``math.comb`` — none of it with
drake_mon.bernstein.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from drake_mon.planning import linear
from drake_mon.planning.forms import separation_forms, speed_turn_forms
from drake_mon.planning.nlp import INTERCEPT_MARGIN, SEPARATION_SCALE_LENGTH, build_row_program
from drake_mon.planning.problem import (Intercept, PlanningLimits, PlanningProblem,
                                        VehicleTask, build_problem, planning_limits)
from drake_mon.scenario import load_scenario

TAU = np.linspace(0.0, 1.0, 401)


def bernstein_values(coefficients, tau=TAU):
    """Σ_k c_k b_{k,M}(τ), M = len(c) − 1, with the basis from math.comb."""
    M = len(coefficients) - 1
    B = np.array([[math.comb(M, k) * t ** k * (1 - t) ** (M - k) for k in range(M + 1)]
                  for t in tau])
    return B @ coefficients


def monomials(points, h):
    """x(t), y(t) as numpy Polynomials on t ∈ [0, h] from a segment's (N+1, 2) control
    points (fit through N+1 + 10 samples of the Bernstein curve)."""
    N = len(points) - 1
    tau = np.linspace(0.0, 1.0, N + 11)
    xy = np.stack([bernstein_values(points[:, d], tau) for d in range(2)], axis=1)
    return [Polynomial.fit(h * tau, xy[:, d], N, domain=[0, h], window=[0, h])
            for d in range(2)]


def small_problem(degree=5, segments=3, elevation=2, omega_max=0.4, d_safe=3.0, margin=0.5,
                  t_f=12.0):
    task = VehicleTask(name="a", start=np.zeros(2), start_heading=0.3, final=None,
                       final_heading=None,
                       intercept=Intercept(time=5.0, heading=0.7, target=np.array([7.0, 4.0]),
                                           segment=1, tau=0.25, on_break=False))
    other = VehicleTask(name="b", start=np.array([0.0, 9.0]), start_heading=-0.2,
                        final=np.array([20.0, 2.0]), final_heading=0.1,
                        intercept=Intercept(time=8.0, heading=0.0,
                                            target=np.array([14.0, 6.0]), segment=2,
                                            tau=0.0, on_break=True))
    return PlanningProblem(n=2, degree=degree, segments=segments, elevation=elevation,
                           t_f=t_f, breaks=np.linspace(0.0, t_f, segments + 1),
                           limits=PlanningLimits(0.7, 2.5, omega_max), d_safe=d_safe,
                           epsilon=0.8, tasks=(task, other), intercept_weight=0.3,
                           intercept_aim=0.2, separation_margin=margin)


RNG = np.random.default_rng(20261217)


@pytest.mark.parametrize("degree, elevation", [(5, 0), (5, 2), (7, 4), (3, 1)])
def test_speed_and_turn_forms_are_the_bernstein_coefficients_of_speed_and_turn(degree,
                                                                                elevation):
    problem = small_problem(degree=degree, elevation=elevation)
    h, w = problem.h, problem.limits.omega_max
    H = speed_turn_forms(problem)
    K = 2 * degree - 1 + elevation
    assert H.shape == (3 * K, 2 * degree + 2, 2 * degree + 2)
    np.testing.assert_array_equal(H, H.transpose(0, 2, 1))
    for _ in range(3):
        points = RNG.normal(scale=5.0, size=(degree + 1, 2))
        z = points.reshape(-1)  # (j, d) order, as linear.index
        g = np.einsum("u,kuv,v->k", z, H, z)
        x, y = monomials(points, h)
        dx, dy, ddx, ddy = x.deriv(), y.deriv(), x.deriv(2), y.deriv(2)
        t = h * TAU
        speed2 = dx(t) ** 2 + dy(t) ** 2
        cross = dx(t) * ddy(t) - dy(t) * ddx(t)
        scale = np.abs(speed2).max() + w * np.abs(cross).max()
        for rows, dense in [(g[:K], speed2), (g[K:2 * K], w * speed2 - cross),
                            (g[2 * K:], w * speed2 + cross)]:
            np.testing.assert_allclose(bernstein_values(rows), dense, atol=1e-9 * scale)


@pytest.mark.parametrize("degree, elevation", [(5, 0), (5, 3), (7, 4)])
def test_separation_forms_are_the_bernstein_coefficients_of_the_squared_distance(degree,
                                                                                  elevation):
    problem = small_problem(degree=degree, elevation=elevation)
    H = separation_forms(problem)
    V = 2 * degree + 2
    assert H.shape == (2 * degree + 1 + elevation, 2 * V, 2 * V)
    np.testing.assert_array_equal(H, H.transpose(0, 2, 1))
    pi = RNG.normal(scale=5.0, size=(degree + 1, 2))
    pj = RNG.normal(scale=5.0, size=(degree + 1, 2)) + np.array([3.0, -1.0])
    z = np.concatenate([pi.reshape(-1), pj.reshape(-1)])
    g = np.einsum("u,kuv,v->k", z, H, z)
    xi, yi = monomials(pi, problem.h)
    xj, yj = monomials(pj, problem.h)
    t = problem.h * TAU
    dist2 = (xi(t) - xj(t)) ** 2 + (yi(t) - yj(t)) ** 2
    np.testing.assert_allclose(bernstein_values(g), dist2, atol=1e-9 * dist2.max())
    # Translating both vehicles together leaves every coefficient unchanged.
    shift = np.tile([4.0, -7.0], 2 * (degree + 1))
    np.testing.assert_allclose(np.einsum("u,kuv,v->k", z + shift, H, z + shift), g,
                               atol=1e-9 * dist2.max())


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture
def program():
    problem = small_problem()
    return problem, build_row_program(problem, [0, 1], pairs=[(0, 1, (0, 2))])


def test_row_bounds_are_the_limits(program):
    problem, prog = program
    lim = problem.limits
    dyn, sep = prog.rows
    K = dyn.H.shape[0] // 3
    assert dyn.group == "dynamics" and sep.group == "separation"
    np.testing.assert_array_equal(dyn.lo, np.r_[np.full(K, lim.v_min ** 2), np.zeros(2 * K)])
    np.testing.assert_array_equal(dyn.hi, np.r_[np.full(K, lim.v_max ** 2),
                                                np.full(2 * K, np.inf)])
    np.testing.assert_allclose(dyn.spread, np.r_[np.full(K, lim.v_max ** 2 - lim.v_min ** 2),
                                                 np.full(2 * K, 2 * lim.omega_max
                                                         * lim.v_max ** 2)])
    assert dyn.scale == 1.0 and dyn.curvature and not sep.curvature
    assert sep.scale == pytest.approx(1.0 / SEPARATION_SCALE_LENGTH ** 2)
    bound = (problem.d_safe + problem.separation_margin) ** 2 / SEPARATION_SCALE_LENGTH ** 2
    np.testing.assert_allclose(sep.lo, bound)
    assert np.all(np.isinf(sep.hi))
    np.testing.assert_allclose(sep.spread, bound)
    # One dynamics block per vehicle-segment, one separation block per pair-segment asked for.
    assert dyn.labels == [f"dynamics[{v}, {k}]" for v in "ab" for k in range(3)]
    assert sep.labels == ["separation[a-b, 0]", "separation[a-b, 2]"]
    V = 2 * (problem.degree + 1)
    nv = linear.n_vars(problem)
    assert prog.n_vars == 2 * nv
    np.testing.assert_array_equal(dyn.idx[4], nv + V + np.arange(V))
    np.testing.assert_array_equal(sep.idx[1], np.r_[2 * V + np.arange(V),
                                                    nv + 2 * V + np.arange(V)])


def test_each_vehicle_starts_at_its_offset(program):
    problem, prog = program
    nv = linear.n_vars(problem)
    assert prog.offset(0) == 0 and prog.offset(1) == nv
    other = build_row_program(problem, [1])
    assert other.offset(1) == 0 and other.n_vars == nv


def _curves(problem):
    """Random C²-incoherent control points (n, S, N+1, 2): the rows are checked pointwise."""
    return RNG.normal(scale=4.0, size=(problem.n, problem.segments, problem.degree + 1, 2))


def test_row_values_jacobians_and_hessians(program):
    problem, prog = program
    cp = _curves(problem)
    z = prog.pack(cp)
    back = prog.unpack(z, np.zeros_like(cp))
    np.testing.assert_array_equal(back, cp)
    for rb in prog.rows:
        values, jac = rb.values(z)
        assert values.shape == (rb.blocks, rb.H.shape[0])
        for b in range(rb.blocks):
            zb = z[rb.idx[b]]
            expected = rb.scale * np.einsum("u,kuv,v->k", zb, rb.H, zb)
            np.testing.assert_allclose(values[b], expected, rtol=1e-12)
            # Jacobian by central differences (the rows are quadratic: exact up to rounding).
            e = 1e-4
            fd = np.empty((rb.H.shape[0], len(zb)))
            for u in range(len(zb)):
                dz = np.zeros_like(z)
                dz[rb.idx[b][u]] = e
                fd[:, u] = (rb.values(z + dz)[0][b] - rb.values(z - dz)[0][b]) / (2 * e)
            np.testing.assert_allclose(jac[b], fd, atol=1e-6 * np.abs(fd).max())
        y = RNG.uniform(size=values.shape)
        hess = rb.hessians(y)
        for b in range(rb.blocks):
            np.testing.assert_allclose(hess[b], 2 * rb.scale * np.einsum("k,kuv->uv", y[b], rb.H))
        # Violation: the largest amount outside [lo, hi] per block, 0 inside.
        viol = rb.violation(values)
        expected = np.maximum(np.maximum(rb.lo - values, values - rb.hi), 0).max(axis=1)
        np.testing.assert_array_equal(viol, expected)
        inside = np.clip(values, rb.lo, np.where(np.isinf(rb.hi), 1e300, rb.hi))
        np.testing.assert_array_equal(rb.violation(inside), 0.0)


def test_the_speed_rows_of_a_straight_flight_are_its_speed_squared(program):
    problem, prog = program
    N, S, h = problem.degree, problem.segments, problem.h
    speed = 1.7
    cp = np.zeros((2, S, N + 1, 2))
    for k in range(S):
        t = k * h + h * np.arange(N + 1) / N
        cp[:, k, :, 0] = speed * t
        cp[1, k, :, 1] = 5.0
    values, _ = prog.rows[0].values(prog.pack(cp))
    K = prog.rows[0].H.shape[0] // 3
    w = problem.limits.omega_max
    np.testing.assert_allclose(values[:, :K], speed ** 2, rtol=1e-12)
    np.testing.assert_allclose(values[:, K:], w * speed ** 2, rtol=1e-12)
    sep, _ = prog.rows[1].values(prog.pack(cp))
    np.testing.assert_allclose(sep, 25.0 / SEPARATION_SCALE_LENGTH ** 2, rtol=1e-12)


def _acceleration_energy(problem, cp):
    """Σ_i ∫‖p̈_i‖² dt [m²/s³] from the curves' monomials."""
    h, energy = problem.h, 0.0
    for i in range(problem.n):
        for k in range(problem.segments):
            x, y = monomials(cp[i, k], h)
            a2 = (x.deriv(2) ** 2 + y.deriv(2) ** 2).integ()
            energy += a2(h) - a2(0.0)
    return energy


def test_cost_is_acceleration_energy_plus_aiming(program):
    problem, prog = program
    cp = _curves(problem)
    z = prog.pack(cp)
    h = problem.h
    energy = _acceleration_energy(problem, cp)
    aim = 0.0
    for i, task in enumerate(problem.tasks):
        ic = task.intercept
        x, y = monomials(cp[i, ic.segment], h)
        miss = np.array([x(h * ic.tau), y(h * ic.tau)]) - ic.target
        aim += problem.intercept_weight * float(miss @ miss)
    assert prog.cost(z) == pytest.approx(energy + aim, rel=1e-9)
    # The gradient by central differences.
    e = 1e-5
    fd = np.array([(prog.cost(z + e * np.eye(len(z))[u]) - prog.cost(z - e * np.eye(len(z))[u]))
                   / (2 * e) for u in range(len(z))])
    np.testing.assert_allclose(prog.cost_gradient(z), fd, atol=1e-5 * np.abs(fd).max())


def test_intercept_balls(program):
    problem, prog = program
    assert [b.label for b in prog.balls] == ["intercept_position[a]", "intercept_position[b]"]
    cp = _curves(problem)
    z = prog.pack(cp)
    h = problem.h
    for i, (ball, task) in enumerate(zip(prog.balls, problem.tasks)):
        assert ball.radius == pytest.approx(
            problem.intercept_aim * problem.epsilon * (1 - INTERCEPT_MARGIN))
        np.testing.assert_array_equal(ball.center, task.intercept.target)
        ic = task.intercept
        x, y = monomials(cp[i, ic.segment], h)
        np.testing.assert_allclose(ball.P @ z[ball.cols], [x(h * ic.tau), y(h * ic.tau)],
                                   rtol=1e-9)


def test_linear_rows_hold_for_a_curve_meeting_its_poses_and_fail_for_one_that_does_not():
    """A C² polynomial of time through the poses: every equality holds, the heading dots are
    positive; each perturbation breaks the row it should, by the amount it should."""
    problem = small_problem()
    N, S, h = problem.degree, problem.segments, problem.h
    task = problem.tasks[1]
    ic = task.intercept
    # b(t) through start (0, 9) with heading −0.2 at t=0, intercept (14, 6) at t=8 with
    # heading 0, final (20, 2) at t=12 with heading 0.1: a quintic in each coordinate fits
    # positions and the tangent directions (speeds chosen).
    def fit(values):
        # (t, value, derivative) constraints -> degree-5 polynomial.
        rows, rhs = [], []
        for t, v, dv in values:
            rows.append([t ** p for p in range(6)])
            rhs.append(v)
            rows.append([p * t ** (p - 1) if p else 0.0 for p in range(6)])
            rhs.append(dv)
        return Polynomial(np.linalg.solve(np.array(rows), np.array(rhs)))
    s0, s1, s2 = 1.5, 1.2, 1.0
    x = fit([(0, 0.0, s0 * math.cos(-0.2)), (8, 14.0, s1), (12, 20.0, s2 * math.cos(0.1))])
    y = fit([(0, 9.0, s0 * math.sin(-0.2)), (8, 6.0, 0.0), (12, 2.0, s2 * math.sin(0.1))])
    cp = np.zeros((S, N + 1, 2))
    taus = np.linspace(0, 1, N + 1)
    B = np.array([[math.comb(N, j) * t ** j * (1 - t) ** (N - j) for j in range(N + 1)]
                  for t in taus])
    for k in range(S):
        t = k * h + h * taus
        cp[k] = np.linalg.solve(B, np.stack([x(t), y(t)], axis=1))
    z = cp.reshape(-1)
    A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
    np.testing.assert_allclose(A_eq @ z, b_eq, atol=1e-8)
    assert np.all(A_in @ z > 0.1) and np.all(lb_in == 0.0)
    # Rows: 3 continuity orders × 2 coordinates × 2 joints, start (2 + cross), final
    # (2 + cross), intercept cross; inequalities: the three heading dots.
    assert A_eq.shape == (12 + 3 + 3 + 1, linear.n_vars(problem)) and A_in.shape[0] == 3
    # The exact intercept adds its position.
    A2, b2, _, _ = linear.linear_constraints(problem, task, exact_intercept=True)
    np.testing.assert_allclose(A2 @ z, b2, atol=1e-8)
    np.testing.assert_allclose(b2[-2:], ic.target)
    # Point maps: position, velocity, acceleration at any τ of any segment.
    for k, tau in [(0, 0.0), (1, 0.25), (2, 1.0), (1, 0.6)]:
        t = k * h + h * tau
        for r, (fx, fy) in enumerate([(x, y), (x.deriv(), y.deriv()),
                                      (x.deriv(2), y.deriv(2))]):
            np.testing.assert_allclose(linear.point_map(problem, k, tau, r) @ z, [fx(t), fy(t)],
                                       atol=1e-8 * (1 + abs(fx(t)) + abs(fy(t))))
    np.testing.assert_allclose(linear.intercept_position_map(problem, task) @ z, ic.target,
                               atol=1e-8)
    # A wrong heading at the start: the cross row is off by s0·sin(error)·h/N... i.e. the
    # control-point difference's cross product with the demanded direction.
    wrong = VehicleTask(name="b", start=task.start, start_heading=task.start_heading + 0.3,
                        final=task.final, final_heading=task.final_heading, intercept=ic)
    A3, b3, _, _ = linear.linear_constraints(problem, wrong)
    diff = cp[0, 1] - cp[0, 0]
    cross = math.cos(wrong.start_heading) * diff[1] - math.sin(wrong.start_heading) * diff[0]
    residual = A3 @ z - b3
    assert np.count_nonzero(np.abs(residual) > 1e-8) == 1
    assert residual[np.abs(residual) > 1e-8][0] == pytest.approx(cross, rel=1e-9)
    assert cross == pytest.approx(-np.linalg.norm(diff) * math.sin(0.3), rel=1e-9)
    # Breaking the joint between segments 0 and 1 (moving c_1 of segment 1) breaks only the
    # first-order rows there, by N δ/h·(h/N)... the rows compare control-point differences.
    broken = cp.copy()
    broken[1, 1, 0] += 0.05
    residual = A_eq @ broken.reshape(-1) - b_eq
    bad = np.flatnonzero(np.abs(residual) > 1e-9)
    assert len(bad) == 2  # the first- and second-order rows of that joint, in x
    np.testing.assert_allclose(np.abs(residual[bad]), [0.05, 0.1], atol=1e-9)


def test_acceleration_cost_is_the_integral_of_squared_acceleration():
    problem = small_problem()
    Q = linear.acceleration_cost(problem)
    cp = _curves(problem)[0]
    z = cp.reshape(-1)
    energy = 0.0
    for k in range(problem.segments):
        x, y = monomials(cp[k], problem.h)
        a2 = (x.deriv(2) ** 2 + y.deriv(2) ** 2).integ()
        energy += a2(problem.h) - a2(0.0)
    assert z @ Q @ z == pytest.approx(energy, rel=1e-9)


def test_the_paper_problem_numbers():
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    problem = build_problem(scenario)
    g = scenario.coordination.gamma_dot_max
    assert problem.limits == planning_limits(scenario)
    assert problem.limits.v_min == pytest.approx(0.8 / (1 - g))
    assert problem.limits.v_max == pytest.approx(3.0 / (1 + g))
    assert problem.limits.omega_max == pytest.approx(0.6 / (1 + g))
    assert problem.h == pytest.approx(25.0) and problem.names == ["uav1", "uav2", "uav3"]
    np.testing.assert_allclose(problem.breaks, np.linspace(0, 150, 7))
    # Intercepts at iΔ = 50, 100, 150 s: on the breaks 2, 4 and at t_f (segment 5, τ = 1).
    got = [(t.intercept.time, t.intercept.segment, t.intercept.tau, t.intercept.on_break)
           for t in problem.tasks]
    assert got == [(50.0, 2, 0.0, True), (100.0, 4, 0.0, True), (150.0, 5, 1.0, True)]
    assert problem.tasks[2].final is None and problem.tasks[0].final_heading == 1.2


# --- Added for the full mutation run of planning_rows (benchmarks/MUTATION.md) ---------------


def test_heading_rows_at_an_interior_intercept_are_the_velocity_times_h_over_N():
    """Vehicle a meets the target inside segment 1 (τ = 0.25, t = 5 s): its heading rows are
    (h/N)(cos θ ẏ − sin θ ẋ) = 0 and (h/N)(cos θ ẋ + sin θ ẏ) ≥ 0 with the velocity of the
    curve at t (from its monomials), not a control-point difference."""
    problem = small_problem()
    N, h = problem.degree, problem.h
    task = problem.tasks[0]
    ic = task.intercept
    assert (ic.segment, ic.tau, ic.on_break) == (1, 0.25, False)
    cp = _curves(problem)[0]
    x, y = monomials(cp[ic.segment], h)
    vx, vy = x.deriv()(h * ic.tau), y.deriv()(h * ic.tau)
    c, s = math.cos(ic.heading), math.sin(ic.heading)
    A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
    z = cp.reshape(-1)
    # The intercept's rows are the last equality (cross) and the last inequality (dot).
    assert (A_eq[-1] @ z) == pytest.approx(h / N * (c * vy - s * vx), rel=1e-9)
    assert (A_in[-1] @ z) == pytest.approx(h / N * (c * vx + s * vy), rel=1e-9)
    assert b_eq[-1] == 0.0 and lb_in[-1] == 0.0
    # The rows touch segment 1 only, every one of its control points (not two of them).
    nv = linear.n_vars(problem)
    V = 2 * (N + 1)
    cols = np.flatnonzero(A_in[-1])
    assert cols.min() >= V and cols.max() < 2 * V and len(cols) == V and nv == 3 * V


@pytest.mark.parametrize("t, expected", [
    (5.0, (1, 0.25, False)), (11.0, (2, 0.75, False)), (0.5, (0, 0.125, False)),
    (0.0, (0, 0.0, True)), (4.0, (1, 0.0, True)), (8.0, (2, 0.0, True)),
    (12.0, (2, 1.0, True)), (4.0 + 1e-10, (1, 0.0, True)), (4.0 + 4e-6, (1, 1e-6, False))])
def test_locate_gives_the_segment_and_tau_of_a_time(t, expected):
    """Breaks 0, 4, 8, 12 s: the later segment on a break, S−1 and τ = 1 at t_f, a time within
    1e-9 segments of a break snapped onto it."""
    from drake_mon.planning.problem import locate
    k, tau, on_break = locate(t, np.linspace(0.0, 12.0, 4))
    assert (k, on_break) == (expected[0], expected[2])
    assert isinstance(k, int) and tau == pytest.approx(expected[1], rel=1e-6, abs=1e-15)


def _task(final=None, final_heading=None, t_ic=5.0, target=(7.0, 4.0)):
    return VehicleTask(name="a", start=np.array([1.0, 2.0]), start_heading=0.3, final=final,
                       final_heading=final_heading,
                       intercept=Intercept(time=t_ic, heading=0.7, target=np.array(target),
                                           segment=1, tau=0.25, on_break=False))


@pytest.mark.parametrize("final, final_heading, t_ic, expected", [
    ((20.0, 2.0), 0.1, 5.0, [(0.0, (1, 2), 0.3), (5.0, (7, 4), 0.7), (12.0, (20, 2), 0.1)]),
    ((20.0, 2.0), None, 5.0, [(0.0, (1, 2), 0.3), (5.0, (7, 4), 0.7), (12.0, (20, 2), None)]),
    (None, 0.1, 5.0, [(0.0, (1, 2), 0.3), (5.0, (7, 4), 0.7), (12.0, None, 0.1)]),
    (None, None, 5.0, [(0.0, (1, 2), 0.3), (5.0, (7, 4), 0.7)]),
    # An intercept at t_f is the last pose: the final pose is not added again.
    ((20.0, 2.0), 0.1, 12.0, [(0.0, (1, 2), 0.3), (12.0, (7, 4), 0.7)]),
    (None, 0.1, 12.0, [(0.0, (1, 2), 0.3), (12.0, (7, 4), 0.7)]),
])
def test_waypoints_are_the_required_poses_in_time_order(final, final_heading, t_ic, expected):
    task = _task(None if final is None else np.array(final), final_heading, t_ic)
    got = [(t, None if p is None else tuple(p), th) for t, p, th in task.waypoints(12.0)]
    assert got == [(t, None if p is None else tuple(map(float, p)), th)
                   for t, p, th in expected]


def _reach_problem(target, final, t_ic=10.0):
    """One vehicle from (0, 0) at 0 s, over `target` at t_ic, at `final` at 20 s; v_max 2.5
    m/s, the miss allowance intercept_aim·ε = 0.2 · 0.8 = 0.16 m (intercept_aim/ε = 0.25)."""
    task = VehicleTask(name="a", start=np.zeros(2), start_heading=0.0,
                       final=np.array(final, float), final_heading=None,
                       intercept=Intercept(time=t_ic, heading=0.0, target=np.array(target, float),
                                           segment=0, tau=0.5, on_break=False))
    return PlanningProblem(n=1, degree=5, segments=2, elevation=0, t_f=20.0,
                           breaks=np.linspace(0.0, 20.0, 3),
                           limits=PlanningLimits(0.7, 2.5, 0.4), d_safe=3.0, epsilon=0.8,
                           tasks=(task,), intercept_weight=0.0, intercept_aim=0.2)


def test_reachability_allows_the_miss_allowance_and_names_the_leg_that_is_too_long():
    from drake_mon.util.errors import ScenarioError
    from drake_mon.planning.problem import check_reachability
    # Start → intercept: 25 m (v_max · 10 s) + the 0.16 m allowance + 0.5e-9 relative: inside
    # the 1e-9 tolerance; intercept → final: exactly 25 m. Reachable.
    d = 25.0 * (1 + 0.5e-9) + 0.16
    check_reachability(_reach_problem((d, 0.0), (d + 25.0, 0.0)))
    def refused(*args, **kwargs):
        with pytest.raises(ScenarioError) as err:
            check_reachability(_reach_problem(*args, **kwargs))
        return err.value

    # 25.2 m to the intercept: 0.04 m more than the allowance covers (it would fit if the
    # allowance were intercept_aim/ε = 0.25 m).
    e = refused((25.2, 0.0), (50.0, 0.0))
    assert e.where == "vehicles[0].intercept_time"
    assert e.message == (
        "unreachable: a cannot fly from its start at t = 0 s to its intercept point "
        "(25.2, 0.0) m at t = 10 s: 25.2 m in 10 s needs 2.52 m/s > the plan's v_max 2.50 m/s")
    # The last leg, 1.5 × v_max: 37.5 m in 10 s.
    e = refused((20.0, 0.0), (57.5, 3.0))
    assert e.where == "vehicles[0].final_position"
    assert e.message == (
        "unreachable: a cannot fly from its intercept point at t = 10 s to its final position "
        "(57.5, 3.0) m at t = 20 s: 37.6 m in 10 s needs 3.76 m/s > the plan's v_max 2.50 m/s")
    # A leg shorter than a second: the speed it needs is distance / time, 2 m in 0.5 s.
    assert "2.0 m in 0.5 s needs 4.00 m/s" in refused((2.0, 0.0), (20.0, 0.0), t_ic=0.5).message


def test_planning_limits_without_the_pace_margin_and_an_empty_speed_range():
    from drake_mon.util.errors import ScenarioError
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    scenario.planner.pace_margin = False
    assert planning_limits(scenario) == PlanningLimits(0.8, 3.0, 0.6)
    # γ̇_max = 0.5, v ∈ [1, 3]: v_min/(1 − γ̇_max) = 2 = v_max/(1 + γ̇_max), an empty range.
    scenario.planner.pace_margin = True
    scenario.coordination.gamma_dot_max = 0.5
    scenario.limits.v_min, scenario.limits.v_max = 1.0, 3.0
    with pytest.raises(ScenarioError) as err:
        planning_limits(scenario)
    assert err.value.where == "limits"
    assert err.value.message == (
        "with the pace margin (coordination.gamma_dot_max = 0.5) the speed range of the plan "
        "is empty: v_min/(1−γ̇_max) = 2.000 m/s ≥ v_max/(1+γ̇_max) = 2.000 m/s")


def test_build_problem_takes_the_planner_weights_from_the_scenario():
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    scenario.planner.intercept_weight = 3.0
    scenario.planner.separation_margin = 0.75
    problem = build_problem(scenario)
    assert problem.intercept_weight == 3.0 and problem.separation_margin == 0.75
    assert problem.epsilon == 0.5


def test_an_exact_intercept_program_has_the_position_as_two_equality_rows():
    """ε = 0: no ball; the intercept position is two rows of A_eq (P z = p_t) and the aiming
    term is left out of the cost (it would be zero on the feasible set)."""
    import dataclasses
    problem = dataclasses.replace(small_problem(), epsilon=0.0)
    assert problem.intercept_weight > 0
    prog = build_row_program(problem, [0, 1])
    assert prog.balls == []
    cp = _curves(problem)
    z = prog.pack(cp)
    residual = prog.A_eq @ z - prog.b_eq
    h = problem.h
    start = 0
    for i, task in enumerate(problem.tasks):
        n_lin = linear.linear_constraints(problem, task)[0].shape[0]
        ic = task.intercept
        x, y = monomials(cp[i, ic.segment], h)
        miss = np.array([x(h * ic.tau), y(h * ic.tau)]) - ic.target
        np.testing.assert_allclose(residual[start + n_lin:start + n_lin + 2], miss, rtol=1e-9)
        start += n_lin + 2
    assert prog.A_eq.shape[0] == start == len(prog.b_eq)
    energy = _acceleration_energy(problem, cp)
    assert prog.cost(z) == pytest.approx(energy, rel=1e-9)


@pytest.mark.parametrize("with_acceleration", [True, False])
def test_re_anchored_start_rows_are_the_velocity_and_acceleration_at_t0(with_acceleration):
    """A replan's start (drake_mon.replanning): p'(0) = v₀ and p''(0) = a₀ as rows
    c₁ − c₀ = h v₀/N and c₂ − 2c₁ + c₀ = h² a₀/(N(N−1)) in place of the start heading; each
    row's value on any curve is (h/N) p'(0) or h²/(N(N−1)) p''(0) from its monomials."""
    import dataclasses
    problem = small_problem()
    N, h = problem.degree, problem.h
    v0, a0 = np.array([1.3, -0.4]), np.array([0.05, 0.02])
    task = dataclasses.replace(problem.tasks[0], start_velocity=v0,
                               start_acceleration=a0 if with_acceleration else None)
    A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
    # Continuity 3 orders × 2 coordinates × 2 joints, start position 2, velocity 2,
    # acceleration 2 (when given), intercept cross 1; the only inequality: the intercept dot.
    n_start = 4 if with_acceleration else 2
    assert A_eq.shape[0] == 12 + 2 + n_start + 1 and A_in.shape[0] == 1
    cp = _curves(problem)[0]
    z = cp.reshape(-1)
    x, y = monomials(cp[0], h)
    v = np.array([x.deriv()(0.0), y.deriv()(0.0)])
    np.testing.assert_allclose(A_eq[14:16] @ z, h / N * v, rtol=1e-9)
    np.testing.assert_allclose(b_eq[14:16], h / N * v0, rtol=1e-15)
    # The rows touch c₀ and c₁ of segment 0 only.
    assert set(np.flatnonzero(A_eq[14])) == {linear.index(problem, 0, 0, 0),
                                             linear.index(problem, 0, 1, 0)}
    if with_acceleration:
        a = np.array([x.deriv(2)(0.0), y.deriv(2)(0.0)])
        np.testing.assert_allclose(A_eq[16:18] @ z, h * h / (N * (N - 1)) * a, rtol=1e-9)
        np.testing.assert_allclose(b_eq[16:18], h * h / (N * (N - 1)) * a0, rtol=1e-15)
        assert set(np.flatnonzero(A_eq[17])) == {linear.index(problem, 0, j, 1) for j in range(3)}
