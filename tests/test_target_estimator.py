"""The fleet's timing estimator (drake_mon.systems.target_estimator) against a plain numpy
Kalman filter written here, Drake's steady-state gain, and constructed stops, ramps and
sprints measured through the leaders' real sensor with noise; and the unbiased first sample."""

import numpy as np
import pytest
from scipy import stats

from drake_mon.path import TargetModel
from drake_mon.scenario import PathConfig, PathSegment, SpeedChange, TargetConfig
from drake_mon.systems.target_estimator import (RATE0, TimingModel, estimate_sequence,
                                                steady_state_gain, timing_samples)
from drake_mon.systems.target_timer import TargetSensor


def reference_kf(model, times, z, gamma0=0.0):
    """The textbook filter in matrix form: a batch update of the leaders present."""
    T = model.period
    x = np.array([gamma0 - T, 1.0])
    P = np.diag([model.r, RATE0 ** 2])
    t_prev, out = -T, []
    for k, t in enumerate(times):
        F, Q = model.matrices(t - t_prev)
        x, P = F @ x, F @ P @ F.T + Q
        zk = z[k][np.isfinite(z[k])]
        if len(zk):
            H = np.tile([1.0, 0.0], (len(zk), 1))
            S = H @ P @ H.T + model.r * np.eye(len(zk))
            K = P @ H.T @ np.linalg.inv(S)
            x = x + K @ (zk - H @ x)
            P = (np.eye(2) - K @ H) @ P
        out.append([x[0], x[1], t, P[0, 0], P[0, 1], P[1, 1]])
        t_prev = t
    return np.array(out)


def _target(changes=(), noise=0.05, estimator="kalman", a=0.1):
    return TargetConfig(path=PathConfig(segments=[PathSegment(2000.0, 0.0)]),
                        nominal_speed=1.0, speed_changes=list(changes), sensor_noise=noise,
                        estimator=estimator, estimator_acceleration=a)


def test_the_filter_is_the_textbook_kalman_filter_with_lost_samples():
    rng = np.random.default_rng(3)
    model = TimingModel(0.1, 0.02, 0.05 ** 2)
    times = np.arange(300) * 0.1
    z = times[:, None] + 0.05 * rng.standard_normal((300, 2))
    z[rng.random((300, 2)) < 0.3] = np.nan  # a lost sample of one leader, or of both
    z[100:130] = np.nan  # every sensor out for 3 s: predictions only
    ours = estimate_sequence(model, times, z)
    np.testing.assert_allclose(ours, reference_kf(model, times, z), rtol=1e-9, atol=1e-12)
    # While every sensor is out the estimate is the prediction and the covariance grows.
    out = ours[100:130]
    np.testing.assert_allclose(np.diff(out[:, 0]), 0.1 * out[0, 1], rtol=1e-9)
    np.testing.assert_allclose(out[:, 1], ours[99, 1], rtol=0, atol=0)
    assert np.all(np.diff(out[:, 3]) > 0) and np.all(np.diff(out[:, 5]) > 0)
    assert ours[130, 3] < out[-1, 3]  # the first sample back shrinks it


def test_the_gain_converges_to_drakes_steady_state_kalman_gain():
    model = TimingModel(0.1, 0.01, 0.05 ** 2)
    times = np.arange(2000) * 0.1
    for leaders in (1, 2):
        est = estimate_sequence(model, times, np.zeros((2000, leaders)))
        a, b, c = est[-1, 3:]
        # The filter's gain of the last update from its posterior: K = P Hᵀ / R per leader.
        K = np.array([a, b]) / model.r
        np.testing.assert_allclose(np.full((2, leaders), K[:, None]),
                                   steady_state_gain(model, leaders), rtol=1e-6)


def _run(config, seed, t_end, leaders=1):
    model = TargetModel(config)
    sensors = [TargetSensor(model, 10.0, config.sensor_noise, seed, 10 + j)
               for j in range(leaders)]
    _, est = timing_samples(config, sensors, t_end)
    t = est[:, 2]
    truth = np.column_stack([model.true.distance(t) / 1.0, model.true.speed(t) / 1.0])
    return est, truth


def test_nees_is_consistent_when_the_target_follows_the_model():
    """A target whose rate is the model's random walk: the normalized estimation error
    (NEES, 2 degrees of freedom), averaged over 40 runs at every sample, is χ²(2)/… inside its
    99 % band (the runs are independent; the samples of one time are)."""
    model = TimingModel(0.1, 0.01, 0.05 ** 2)
    rng = np.random.default_rng(7)
    K, runs = 400, 40
    times = np.arange(K) * 0.1
    F, Q = model.matrices()
    C = np.linalg.cholesky(Q)
    nees = np.zeros((runs, K))
    for j in range(runs):
        x = np.array([-0.1, 1.0]) + np.array([np.sqrt(model.r), RATE0]) * rng.standard_normal(2)
        truth = []
        for _ in range(K):
            x = F @ x + C @ rng.standard_normal(2)
            truth.append(x)
        truth = np.array(truth)
        z = truth[:, :1] + np.sqrt(model.r) * rng.standard_normal((K, 2))
        est = estimate_sequence(model, times, z)
        err = est[:, :2] - truth
        P = np.stack([est[:, [3, 4]], est[:, [4, 5]]], axis=1)
        nees[j] = np.einsum("ki,kij,kj->k", err, np.linalg.inv(P), err)
    mean = nees.mean(axis=0)  # over the runs, per sample time
    lo, hi = stats.chi2.ppf([0.005, 0.995], 2 * runs) / runs
    inside = np.mean((mean > lo) & (mean < hi))
    assert inside > 0.97, inside
    assert abs(nees.mean() - 2.0) < 0.1


@pytest.mark.parametrize("kind", ["stop", "ramp", "sprint"])
def test_rate_error_is_bounded_and_the_covariance_covers_the_error(kind):
    """Constructed and measured through the sensor with its noise (0.05 m, the shipped
    scenarios'; two leaders): a stop (1 → 0 over 4 s and back), a 20 % slow-down over 2 s, a
    sprint to 1.4 over 3 s and back; 20 seeds. The rate error stays under what a ramp of the
    target's acceleration leaves, and the filter is not over-confident: the NEES averaged over
    the runs and times is at most its χ²(2) mean, and at most 2 % of the samples are beyond
    χ²(2)'s 99 % quantile (a target that does not accelerate between its events is quieter
    than the model, so the filter is conservative there)."""
    changes = {"stop": [SpeedChange(20.0, 1e-6, 4.0), SpeedChange(40.0, 1.0, 4.0)],
               "ramp": [SpeedChange(20.0, 0.8, 2.0)],
               "sprint": [SpeedChange(20.0, 1.4, 3.0), SpeedChange(35.0, 1.0, 3.0)]}[kind]
    config = _target(changes)
    nees, worst, late = [], 0.0, 0.0
    for seed in range(20):
        est, truth = _run(config, seed, 60.0, leaders=2)
        t = est[:, 2]
        err = est[:, :2] - truth
        P = np.stack([est[:, [3, 4]], est[:, [4, 5]]], axis=1)
        nees.append(np.einsum("ki,kij,kj->k", err, np.linalg.inv(P), err)[t > 1.0])
        worst = max(worst, float(np.max(np.abs(err[t > 1.0, 1]))))
        late = max(late, float(np.max(np.abs(err[t > 1.0, 0]))))
    nees = np.concatenate(nees)
    assert nees.mean() < 2.0, nees.mean()
    # The virtual time within 0.12 s everywhere: a quarter of ε = 0.5 m at 1 m/s.
    assert late < 0.12, late
    assert np.mean(nees > stats.chi2.ppf(0.99, 2)) < 0.02
    # Through a ramp of acceleration a the rate lags by about a·√2/ω (ω ≈ (q/(R T))^¼ ≈ 3
    # rad/s here; a stop ramps at 0.25·1.5 /s² at its steepest: 0.18), plus the rate's noise
    # (σ_r ≈ 0.065 in steady state).
    assert worst < {"stop": 0.3, "ramp": 0.25, "sprint": 0.25}[kind], worst


def test_a_stop_reads_rate_zero_not_a_floor():
    est, truth = _run(_target([SpeedChange(20.0, 1e-6, 4.0)]), 1, 40.0)
    t = est[:, 2]
    late = t > 28.0
    assert np.all(np.abs(est[late, 1]) < 0.3)  # one leader: σ_r ≈ 0.08
    assert abs(np.mean(est[late, 1])) < 0.02
    np.testing.assert_allclose(est[late, 0], truth[late, 0], atol=0.08)  # 3 σ_γ


@pytest.mark.parametrize("estimator", ["alpha_beta", "kalman"])
def test_the_first_sample_is_unbiased(estimator):
    """A target at nominal speed from s = 0, measured without noise: the estimate is exact
    from the first sample on (the initial sample stamped at −T is the target's place then)."""
    config = _target(noise=0.0, estimator=estimator)
    model = TargetModel(config)
    sensor = TargetSensor(model, 10.0, 0.0, 1, 10, smoothing=0.95)
    rows, _ = timing_samples(config, [sensor], 30.0)
    np.testing.assert_allclose(rows[:, 0], rows[:, 2], atol=1e-9)
    np.testing.assert_allclose(rows[:, 1], 1.0, atol=1e-9)
    assert sensor.initial_sample(0.0)[0] == pytest.approx([-0.1, 1.0, -0.1])
