"""The target's predicted rate with its uncertainty (drake_mon.replanning.prediction, issue 20):
the windowed fit of the leaders' samples, its standard error from the sensor noise, and the
drift trigger's threshold on constructed sample streams of the real sensor."""

import math

import numpy as np
import pytest

from drake_mon.replanning.prediction import RateEstimate, RateFit, drift_excess
from drake_mon.path import TargetModel
from drake_mon.scenario import SpeedChange, TargetConfig
from drake_mon.systems.target_timer import TargetSensor

CHECK = 0.1  # the Replanner's check period [s]
AHEAD = 30.0  # the target's virtual time to the next intercept [s]
DEFAULTS = dict(min_rate=0.4, max_rate=2.0, floor=1.0, share=0.2, gamma_dot_d_max=0.25,
                sigmas=3.0)


def stream(noise, seed=0, changes=(), theta=0.8, t_end=30.0):
    """The sensor's samples [γ̂_k, r̂_k, t_k] at 10 Hz of a target on a straight road."""
    model = TargetModel(TargetConfig(speed_changes=list(changes)))
    return TargetSensor(model, 10.0, noise, seed, 0, theta).sample_sequence(t_end)


def excess_along(samples, noise, sigmas=3.0, window=4.0):
    """(t_k, drift excess of an intercept AHEAD s away, or −∞ before the fit) per sample,
    the fit fed one sample per check as the Replanner sees them."""
    fit = RateFit(window, noise)  # nominal speed 1 m/s: σ_γ = σ
    out = []
    for row in samples:
        fit.add_samples(row)
        e = fit.estimate()
        ex = -math.inf if e is None else float(drift_excess(
            [AHEAD], 1.0, e, **{**DEFAULTS, "sigmas": sigmas})[0])
        out.append((row[2], ex))
    return np.array(out)


def test_the_fit_of_a_line_is_exact_and_waits_for_half_a_window():
    fit = RateFit(4.0, 0.0)
    for k in range(20):  # 1.9 s of samples of γ = 3 + 0.7 t
        fit.add_samples([[3.0 + 0.7 * 0.1 * k, 9.9, 0.1 * k]])
    assert fit.estimate() is None  # < min_span = 2 s
    fit.add_samples([[3.0 + 0.7 * 2.0, 9.9, 2.0]])
    fit.add_samples([[3.0 + 0.7 * 2.0, 9.9, 2.0]])  # the held sample again: ignored
    e = fit.estimate()
    assert e.rate == pytest.approx(0.7, abs=1e-12) and e.samples == 21
    assert e.span == pytest.approx(2.0) and e.sigma == 0.0
    for k in range(21, 100):
        fit.add_samples([[3.0 + 0.7 * 0.1 * k, 9.9, 0.1 * k]])
    assert fit.estimate().span == pytest.approx(4.0)  # only the last window is kept


def test_the_standard_error_comes_from_the_noise_and_the_sample_count():
    """σ_r = σ_γ/√Σ(t − t̄)²: for 41 samples 0.1 s apart (4 s), 0.132 σ_γ; two leaders pool
    twice the samples (÷√2); and it matches the scatter of the fitted slope over 100 noisy
    streams of the sensor (σ = 0.5 m, θ = 0.8) within 20 %."""
    t = np.arange(41) * 0.1
    sxx = float(((t - t.mean()) ** 2).sum())
    one, two = RateFit(4.0, 0.5), RateFit(4.0, 0.5)
    for tk in t:
        one.add_samples([[tk, 1.0, tk]])
        two.add_samples([[tk, 1.0, tk], [tk, 1.0, tk]])
    assert one.estimate().sigma == pytest.approx(0.5 / math.sqrt(sxx), rel=1e-12)
    assert two.estimate().sigma == pytest.approx(one.estimate().sigma / math.sqrt(2.0))
    slopes, sigmas = [], []
    for seed in range(100):
        fit = RateFit(4.0, 0.5)
        for row in stream(0.5, seed, t_end=12.0):
            fit.add_samples(row)
        e = fit.estimate()
        slopes.append(e.rate)
        sigmas.append(e.sigma)
    assert np.std(slopes) == pytest.approx(np.mean(sigmas), rel=0.2)
    assert abs(np.mean(slopes) - 1.0) < 3.0 * np.mean(sigmas) / math.sqrt(100) + 0.01


def test_a_steady_noisy_target_does_not_trigger():
    """σ = 0.5 m, θ = 0.8: the α-β rate r̂ scatters by ≈ 0.26, so the rule without the
    uncertainty (r̂, threshold max(1 s, 1.5 s)) fires at most checks; the fit with 3σ never
    does in 200 s (2000 checks)."""
    samples = stream(0.5, seed=3, t_end=200.0)
    ex = excess_along(samples, 0.5)
    assert np.all(ex[:, 1] <= 0.0), ex[ex[:, 1] > 0][:5]
    old = np.abs(AHEAD / np.clip(samples[:, 1], 0.4, 2.0) - AHEAD) - 1.5
    assert np.mean(old > 0) > 0.5
    # without the uncertainty term the fit itself fires too: the σ is what absorbs the noise
    assert np.any(excess_along(samples, 0.5, sigmas=0.0)[:, 1] > 0.0)


@pytest.mark.parametrize("noise", [0.0, 0.05, 0.5])
def test_a_stop_triggers_within_a_bounded_time(noise):
    """The target stops at t = 60 s (ramped over 4 s). Before it: no trigger; after: the
    trigger fires within 3 s of the ramp's start at the generator's noise (0.05 m) and
    without noise, within 4 s at 0.5 m (a larger threshold waits for a larger drift)."""
    samples = stream(noise, seed=1, changes=[SpeedChange(time=60.0, speed=1e-6, ramp=4.0)],
                     theta=0.95 if noise < 0.5 else 0.8, t_end=80.0)
    ex = excess_along(samples, noise)
    before = ex[ex[:, 0] < 60.0]
    assert np.all(before[:, 1] <= 0.0)
    fired = ex[(ex[:, 0] >= 60.0) & (ex[:, 1] > 0.0)]
    assert len(fired), "never fired"
    delay = fired[0, 0] - 60.0
    assert 1.0 < delay <= (3.0 if noise < 0.5 else 4.0), delay


def test_the_noise_level_scales_the_threshold():
    """One fit, three noise levels: the standard error and the absorbed drift beyond the
    floor scale with σ (3σ × 30 s × σ_r / r²)."""
    base = RateEstimate(rate=0.9, sigma=0.0, samples=41, span=4.0)
    drift = AHEAD / 0.9 - AHEAD  # 3.33 s; the floor and share absorb 1.5 s
    absorbed = []
    for sigma_r in (0.0, 0.01, 0.02):
        e = RateEstimate(0.9, sigma_r, 41, 4.0)
        absorbed.append(drift - float(drift_excess([AHEAD], 1.0, e, **DEFAULTS)[0]))
    assert absorbed[0] == pytest.approx(1.5)
    assert absorbed[1] - absorbed[0] == pytest.approx(3.0 * AHEAD * 0.01 / 0.81)
    assert absorbed[2] - absorbed[0] == pytest.approx(2.0 * (absorbed[1] - absorbed[0]))
    assert float(drift_excess([AHEAD], 1.0, base, **DEFAULTS)[0]) > 0  # 0.9 fires at σ = 0
    fits = {}
    for noise in (0.05, 0.5):
        fit = RateFit(4.0, noise)
        for row in stream(noise, t_end=10.0):
            fit.add_samples(row)
        fits[noise] = fit.estimate().sigma
    assert fits[0.5] == pytest.approx(10.0 * fits[0.05], rel=1e-9)
