"""Bernstein algebra (drake_mon.bernstein) as property tests, against finite differences and
against Drake's BezierCurve."""

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays
from pydrake.trajectories import BezierCurve

from drake_mon import bernstein

degrees = st.integers(min_value=1, max_value=9)
finite = st.floats(min_value=-100.0, max_value=100.0, allow_nan=False, allow_infinity=False)
taus = arrays(float, st.integers(1, 20), elements=st.floats(0.0, 1.0))


@st.composite
def curves(draw, dim=2):
    N = draw(degrees)
    return draw(arrays(float, (N + 1, dim), elements=finite))


@settings(max_examples=60, deadline=None)
@given(curves())
def test_end_points_interpolate(c):
    ends = bernstein.evaluate(c, np.array([0.0, 1.0]))
    np.testing.assert_allclose(ends[0], c[0], atol=1e-9)
    np.testing.assert_allclose(ends[1], c[-1], atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(curves(dim=1), taus)
def test_convex_hull(c, tau):
    vals = bernstein.evaluate(c[:, 0], tau)
    assert np.all(vals >= c.min() - 1e-9) and np.all(vals <= c.max() + 1e-9)


@settings(max_examples=60, deadline=None)
@given(curves(), taus)
def test_evaluate_matches_basis_matrix_and_drake(c, tau):
    N = len(c) - 1
    B = bernstein.basis_matrix(N, tuple(tau))
    np.testing.assert_allclose(bernstein.evaluate(c, tau), B @ c, atol=1e-8)
    curve = BezierCurve(0.0, 1.0, c.T)
    drake = np.array([curve.value(t)[:, 0] for t in tau])
    np.testing.assert_allclose(B @ c, drake, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(curves(), st.floats(0.05, 0.95))
def test_derivative_against_finite_differences(c, tau):
    N = len(c) - 1
    d = bernstein.derivative_matrix(N) @ c
    step = 1e-6
    fd = (bernstein.evaluate(c, np.array([tau + step])) -
          bernstein.evaluate(c, np.array([tau - step])))[0] / (2 * step)
    scale = 1.0 + np.abs(c).max() * N
    np.testing.assert_allclose(bernstein.evaluate(d, np.array([tau]))[0], fd,
                               atol=1e-5 * scale)


@settings(max_examples=40, deadline=None)
@given(curves(), st.floats(0.5, 30.0), st.integers(1, 2))
def test_derivative_against_drake(c, duration, order):
    N = len(c) - 1
    if order > N:
        return
    curve = BezierCurve(0.0, duration, c.T)
    ours = bernstein.derivative_chain(N, order) @ c / duration ** order  # (N−r+1, 2)
    # AsLinearInControlPoints(r) is M with derivative control points = control_points @ M.
    M = curve.AsLinearInControlPoints(order).toarray()
    np.testing.assert_allclose(ours, (c.T @ M).T, rtol=1e-9, atol=1e-9 * (1 + np.abs(ours).max()))
    deriv = curve.MakeDerivative(order)
    np.testing.assert_allclose(ours, deriv.control_points().T, rtol=1e-9,
                               atol=1e-9 * (1 + np.abs(ours).max()))


@settings(max_examples=60, deadline=None)
@given(curves(), st.integers(1, 6), taus)
def test_elevation_leaves_the_curve_unchanged(c, by, tau):
    N = len(c) - 1
    e = bernstein.elevation_matrix(N, by) @ c
    np.testing.assert_allclose(bernstein.evaluate(e, tau), bernstein.evaluate(c, tau),
                               atol=1e-8 * (1 + np.abs(c).max()))
    # Drake's ElevateOrder agrees for one degree.
    if by == 1:
        curve = BezierCurve(0.0, 1.0, c.T)
        curve.ElevateOrder()
        np.testing.assert_allclose(curve.control_points().T, e, atol=1e-9 * (1 + np.abs(c).max()))


@settings(max_examples=60, deadline=None)
@given(curves(dim=1), curves(dim=1), taus)
def test_product_tensor_matches_pointwise_products(f, g, tau):
    m, n = len(f) - 1, len(g) - 1
    W = bernstein.product_tensor(m, n)
    h = np.einsum("kab,a,b->k", W, f[:, 0], g[:, 0])
    expected = bernstein.evaluate(f[:, 0], tau) * bernstein.evaluate(g[:, 0], tau)
    np.testing.assert_allclose(bernstein.evaluate(h, tau), expected,
                               atol=1e-8 * (1 + np.abs(f).max() * np.abs(g).max()))


@settings(max_examples=40, deadline=None)
@given(curves(dim=1), curves(dim=1))
def test_gram_matrix_integrates_products(f, g):
    N = min(len(f), len(g)) - 1
    f, g = f[:N + 1, 0], g[:N + 1, 0]
    tau = (np.arange(4000) + 0.5) / 4000
    numeric = np.mean(bernstein.evaluate(f, tau) * bernstein.evaluate(g, tau))
    np.testing.assert_allclose(f @ bernstein.gram_matrix(N) @ g, numeric,
                               atol=1e-5 * (1 + np.abs(f).max() * np.abs(g).max()))


@settings(max_examples=40, deadline=None)
@given(curves(dim=1), taus)
def test_monomial_conversion(c, tau):
    N = len(c) - 1
    a = bernstein.bernstein_to_monomial(N) @ c[:, 0]
    np.testing.assert_allclose(np.polyval(a[::-1], tau), bernstein.evaluate(c[:, 0], tau),
                               atol=1e-7 * (1 + np.abs(c).max()))
