"""The pace law (Eq. 23) for several leaders and at its anti-windup corners, and the leaders'
α-β sensor of γ_t, step by step against the filter written out by hand."""

import numpy as np
import pytest

from drake_mon.path import TargetModel
from drake_mon.scenario import CoordinationConfig, PathConfig, PathSegment, TargetConfig
from drake_mon.systems.pace import PacePI
from drake_mon.systems.target_timer import TargetSensor

KP, KI, M = 0.5, 0.05, 0.25


def _pace(count, integral, gamma, samples, t):
    pace = PacePI("pace", CoordinationConfig(kp=KP, ki=KI, gamma_dot_d_max=M, pace_law="paper"),
                 count=count)
    ctx = pace.CreateDefaultContext()
    ctx.SetTime(t)
    pace.set_state(ctx, integral)
    pace.GetInputPort("gamma").FixValue(ctx, gamma)
    pace.GetInputPort("gamma_t_sample").FixValue(ctx, np.ravel(samples))
    return (pace.GetOutputPort("gamma_dot_d").Eval(ctx),
            pace.EvalTimeDerivatives(ctx).CopyToVector(),
            pace.GetOutputPort("saturated").Eval(ctx))


def test_each_leader_has_its_own_sample_integral_and_saturation():
    # Leader 0: γ̂_t(12) = 20 + 1.1·0.1 = 20.11, e = 0.21; leader 1: γ̂_t(12) = 30 − 0.5·0.3
    # = 29.85, e = −0.15 (its sample is 0.3 s old, rate 0.5); leader 2: far behind.
    samples = [[20.0, 1.1, 11.9], [30.0, 0.5, 12.3], [40.0, 1.0, 12.0]]
    gamma = [19.9, 30.0, 30.0]
    integral = [0.4, -1.0, 2.0]
    out, di, sat = _pace(3, integral, gamma, samples, 12.0)
    e = np.array([20.11 - 19.9, 29.85 - 30.0, 40.0 - 30.0])
    u = 1 + KP * e + KI * np.array(integral)
    np.testing.assert_allclose(out, np.clip(u, 1 - M, 1 + M), rtol=1e-12)
    np.testing.assert_allclose(di, [e[0], e[1], 0.0], rtol=1e-12)  # leader 2 saturated high
    np.testing.assert_array_equal(sat, [0.0, 0.0, 1.0])


def test_saturated_the_integral_still_unwinds():
    """Saturated high but behind no more (e < 0): the integral follows e, which brings u back
    inside; saturated low and ahead no more (e > 0): likewise. Only winding further stops."""
    # u = 1 + 0.5·(−0.1) + 0.05·20 = 1.95 > 1.25 with e = −0.1.
    out, di, sat = _pace(1, [20.0], [10.1], [[10.0, 1.0, 5.0]], 5.0)
    assert out[0] == 1 + M and sat[0] == 1.0
    assert di[0] == pytest.approx(-0.1)
    # u = 1 + 0.5·0.1 + 0.05·(−20) = 0.05 < 0.75 with e = 0.1.
    out, di, sat = _pace(1, [-20.0], [9.9], [[10.0, 1.0, 5.0]], 5.0)
    assert out[0] == 1 - M and sat[0] == -1.0
    assert di[0] == pytest.approx(0.1)
    # Saturated low and still ahead (e < 0): the integral stops.
    out, di, sat = _pace(1, [-20.0], [10.1], [[10.0, 1.0, 5.0]], 5.0)
    assert sat[0] == -1.0 and di[0] == 0.0


def test_the_followers_offset_follows_the_leaders_mean_rate_at_most_at_the_rate_limit():
    """Feedforward: the followers' offset o (PacePI's last state, its ``rate_offset`` output)
    moves towards r̄ − 1 (the leaders' mean sample rate) at ω (r̄ − 1 − o), clipped to
    γ̈_d,max (18): a jump of the estimate reaches no pace faster than the leaders' own."""
    config = CoordinationConfig(kp=KP, ki=KI, gamma_dot_d_max=M, gamma_ddot_d_max=0.1,
                                pace_bandwidth=2.0, pace_law="feedforward")
    pace = PacePI("pace", config, count=2)
    assert pace.initial_state().tolist() == [0.0, 0.0, 1.0, 1.0, 0.0]
    ctx = pace.CreateDefaultContext()
    ctx.SetTime(5.0)
    pace.GetInputPort("gamma").FixValue(ctx, [5.0, 5.0])
    for offset, rates, rate in ((0.0, [1.03, 1.01], 2.0 * 0.02), (0.0, [1.4, 1.2], 0.1),
                                (0.05, [0.5, 0.5], -0.1), (0.1, [1.1, 1.1], 0.0)):
        pace.set_state(ctx, [0.0, 0.0, 1.0, 1.0, offset])
        pace.GetInputPort("gamma_t_sample").FixValue(ctx, [5.0, rates[0], 5.0,
                                                            5.0, rates[1], 5.0])
        assert pace.GetOutputPort("rate_offset").Eval(ctx)[0] == offset
        assert pace.EvalTimeDerivatives(ctx).CopyToVector()[-1] == pytest.approx(rate, abs=1e-12)


def _road():
    return TargetModel(TargetConfig(path=PathConfig(segments=[PathSegment(500.0, 0.0)]),
                                    nominal_speed=2.0))


def test_the_alpha_beta_filter_by_hand():
    """On a straight road from the origin at a nominal 2 m/s, γ_t of a point x is x/2. The
    filter with smoothing θ: α = 1 − θ², β = (1 − θ)²; predicted = γ̂ + T r̂, residual = γ_meas
    − predicted, γ̂ ← predicted + α·residual, r̂ ← r̂ + (β/T)·residual."""
    theta = 0.7
    sensor = TargetSensor(_road(), rate=10.0, noise=0.0, seed=1, stream=0, smoothing=theta)
    sample, internal = sensor.initial_sample(4.0)
    # Before the first measurement: at the target's abscissa 4 m (γ = 2 s), nominal rate,
    # stamped one period early where a target at nominal speed was then: unbiased at t = 0.
    assert sample == pytest.approx([1.9, 1.0, -0.1]) and internal == [2.0, 4.0, 0.0]
    alpha, beta = 1 - theta ** 2, (1 - theta) ** 2
    g, r, t_prev = sample
    for k, (t, x) in enumerate([(0.0, 4.0), (0.1, 4.3), (0.2, 4.5), (0.3, 5.1)]):
        sample, internal = sensor.step(sample, internal, t, [x, 0.0])
        T = t - t_prev
        predicted = g + T * r
        residual = x / 2.0 - predicted
        g, r, t_prev = predicted + alpha * residual, r + beta / T * residual, t
        np.testing.assert_allclose(sample, [g, r, t], rtol=1e-12, atol=1e-12)
        assert internal[0] == pytest.approx(x / 2.0) and internal[2] == k + 1
        assert internal[1] == pytest.approx(x, abs=1e-9)


def test_sensor_noise_is_added_to_the_measured_position():
    clean = TargetSensor(_road(), rate=10.0, noise=0.0, seed=1, stream=0)
    noisy = TargetSensor(_road(), rate=10.0, noise=0.5, seed=1, stream=0)
    s0, i0 = clean.initial_sample(10.0)
    _, a = clean.step(s0, i0, 0.0, [10.0, 0.0])
    _, b = noisy.step(s0, i0, 0.0, [10.0, 0.0])
    # Along a straight road the measured γ_t moves by the along-road noise over 2 m/s.
    dx = noisy._noise_of(0)[0] * 0.5
    assert b[0] - a[0] == pytest.approx(dx / 2.0, abs=1e-9)
    assert abs(dx) > 1e-6
    # The same draw for the same (seed, stream, k); another k, another draw.
    assert np.array_equal(noisy._noise_of(3), TargetSensor(_road(), 10.0, 0.5, 1, 0)._noise_of(3))
    assert not np.array_equal(noisy._noise_of(3), noisy._noise_of(4))
    times = noisy.sample_times(1.0)
    np.testing.assert_allclose(times, np.arange(11) / 10.0)


def test_a_lost_sample_is_a_prediction_only():
    """A NaN measurement (a leader's sensor lost) leaves the α-β rate and dead-reckons γ̂."""
    sensor = TargetSensor(_road(), rate=10.0, noise=0.0, seed=1, stream=0, smoothing=0.7)
    g, r, t = sensor.filter_step([3.0, 0.9, 1.0], 1.1, float("nan"))
    assert (g, r, t) == (pytest.approx(3.09), 0.9, 1.1)
    times = sensor.sample_times(2.0)
    z = times / 1.0
    z[5:12] = np.nan
    rows = sensor.sample_sequence(2.0, measurements=z)
    np.testing.assert_allclose(np.diff(rows[5:12, 0]), 0.1 * rows[4, 1], rtol=1e-12)
    assert np.all(rows[5:12, 1] == rows[4, 1])


def test_leaders_sequences_together_are_each_sensors_own_bit_for_bit():
    """sample_sequences (one measurement of all leaders per sample and one projection of the
    whole track) gives each leader's own sequence and the TargetTimer's step-by-step samples
    bit for bit, noise and speed changes included."""
    from drake_mon.mission import leader_sensors
    from drake_mon.scenario import load_scenario
    from drake_mon.systems.target_timer import sample_sequences
    s = load_scenario("diagrams/paper_3uav.yaml")
    s.target.sensor_noise = 0.4
    model = TargetModel(s.target)
    sensors = leader_sensors(s, model, 11) + [TargetSensor(model, s.target.sensor_rate, 0.0,
                                                            11, 40, 0.5)]
    together = sample_sequences(sensors, 60.0)
    for i, sensor in enumerate(sensors):
        assert np.array_equal(together[:, i], sensor.sample_sequence(60.0))
    sensor = sensors[0]
    sample, internal = sensor.initial_sample(0.0)
    positions = model.true_position(sensor.sample_times(60.0))
    for k, t in enumerate(sensor.sample_times(60.0)):
        sample, internal = sensor.step(sample, internal, float(t), positions[k])
        assert np.array_equal(sample, together[k, 0])
    assert not np.array_equal(together[:, 0], together[:, 1])  # their own noise streams
