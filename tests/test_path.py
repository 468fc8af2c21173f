"""The target's path, its speed profiles and η_t."""

import numpy as np
from hypothesis import given, settings, strategies as st

from drake_mon.path import SYMBOLIC, TargetModel
from drake_mon.scenario import PathConfig, PathSegment, SpeedChange, TargetConfig, load_scenario


def _model():
    return TargetModel(load_scenario("diagrams/paper_3uav.yaml").target)


def test_path_is_arc_length_parametrized_with_continuous_heading():
    m = _model()
    s = np.linspace(-20.0, m.path.length + 20.0, 20001)
    p = m.path.position(s)
    speed = np.linalg.norm(np.gradient(p, s, axis=0), axis=1)
    np.testing.assert_allclose(speed, 1.0, atol=1e-6)
    heading = m.path.heading(s)
    assert np.max(np.abs(np.diff(heading))) < 1e-3
    tangent = np.gradient(p, s, axis=0)
    np.testing.assert_allclose(np.arctan2(tangent[:, 1], tangent[:, 0])[1:-1], heading[1:-1],
                               atol=5e-4)  # central differences across a joint


def test_symbolic_and_numpy_paths_agree():
    from pydrake.symbolic import Variable
    m = _model()
    v = Variable("s")
    x, y, th = m.path.pose(v, SYMBOLIC)
    for s in (-5.0, 10.0, 55.0, 100.0, 139.0, 300.0):
        np.testing.assert_allclose([x.Evaluate({v: s}), y.Evaluate({v: s}), th.Evaluate({v: s})],
                                   [*m.path.position(s), m.path.heading(s)], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(-30.0, 300.0), st.floats(-0.3, 0.3))
def test_projection_recovers_the_abscissa(s, lateral):
    m = _model()
    p = m.path.position(s)
    th = m.path.heading(s)
    q = p + lateral * np.array([-np.sin(th), np.cos(th)])  # off the path, along the normal
    assert abs(m.path.project(q) - s) < 1e-6
    assert abs(m.path.project(q, s_guess=s + 0.5) - s) < 1e-6


def test_speed_profile_distance_is_the_integral_of_speed():
    m = TargetModel(TargetConfig(
        path=PathConfig(segments=[PathSegment(500.0, 0.0)]), nominal_speed=1.0,
        speed_changes=[SpeedChange(10.0, 1.5, 4.0), SpeedChange(30.0, 0.8, 10.0)]))
    t = np.linspace(0.0, 60.0, 60001)
    v = m.true.speed(t)
    d = m.true.distance(t)
    np.testing.assert_allclose(np.gradient(d, t), v, atol=1e-6)
    assert v[0] == 1.0 and abs(v[t.searchsorted(20.0)] - 1.5) < 1e-12 and v[-1] == 0.8
    # The smoothstep ramp is C¹: the acceleration is continuous and bounded by 1.5 Δv/ramp.
    acc = np.gradient(v, t)
    assert np.max(np.abs(acc)) <= 1.5 * 0.5 / 4.0 + 1e-3


def test_eta_t_inverts_the_nominal_profile():
    m = _model()
    t = np.linspace(0.0, 150.0, 301)
    s = m.nominal_abscissa(t)
    np.testing.assert_allclose(m.eta_t(m.normalized_abscissa(s)), t, atol=1e-12)
    gamma, s_est = m.gamma_t_of_position(m.nominal_position(42.0))
    assert abs(gamma - 42.0) < 1e-9 and abs(s_est - m.nominal_abscissa(42.0)) < 1e-9


def test_vectorized_projection_is_the_scalar_one():
    """project_many (the leaders' sensors at once) finds what project finds point by point,
    with and without a guess, to rounding (the vectorized arctan2 and hypot may differ from
    math's in the last bit)."""
    m = _model()
    rng = np.random.default_rng(7)
    s = rng.uniform(-30.0, m.path.length + 30.0, 3000)
    points = m.path.position(s) + rng.normal(0.0, 2.0, (3000, 2))
    guess = s + rng.normal(0.0, 3.0, 3000)
    for g in (guess, None):
        expected = [m.path.project(p, None if g is None else g[i]) for i, p in enumerate(points)]
        np.testing.assert_allclose(m.path.project_many(points, g), expected, rtol=0, atol=1e-12)


def test_tracking_projection_searches_near_the_previous_result():
    """project_track is the sequential tracking projection (each point searched near the
    result of the previous one) bit for bit, also on a path that comes back near itself,
    where the unrestricted nearest point is on the wrong stretch: a hairpin (a 180° arc of
    radius 3 m between two parallel 40 m legs) walked with noise of 1.5 m."""
    m = TargetModel(TargetConfig(path=PathConfig(segments=[
        PathSegment(40.0, 0.0), PathSegment(np.pi * 3.0, 1 / 3.0), PathSegment(40.0, 0.0)]),
        nominal_speed=1.0))
    rng = np.random.default_rng(3)
    s = np.linspace(0.0, m.path.length, 400)
    points = np.stack([m.path.position(s) + rng.normal(0.0, 1.5, (400, 2)) for _ in range(3)],
                      axis=1)  # (K, 3 tracks, 2)
    track = m.path.project_track(points, [0.0, 0.0, 0.0])
    for i in range(3):
        previous, expected = 0.0, []
        for k in range(len(s)):
            previous = float(m.path.project_many(points[k, i][None], [previous])[0])
            expected.append(previous)
        np.testing.assert_array_equal(track[:, i], expected)
        # The restriction matters here: without it some samples jump to the other leg.
        assert np.any(np.abs(m.path.project_many(points[:, i]) - track[:, i]) > 10.0)
