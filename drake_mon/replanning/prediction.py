"""The target's predicted progress: a windowed fit of the leaders' samples of its virtual time,
with the standard error of its rate.

The Replanner predicts where the target will be in clock time from the rate of its virtual
time γ_t. The leaders' α-β rate r̂ (:mod:`drake_mon.systems.target_timer`) is one sample's
state, with no error attached, and after a change of speed it settles slowly (θ = 0.95:
still 0.34 of the old rate 2.5 s after a stop's ramp ended). :class:`RateFit` keeps the
leaders' samples (t_k, γ̂_k) of the last ``window`` clock seconds (every leader's, pooled:
they measure one target with independent noise) and fits the line γ = a + r t by least
squares:

    r = Σ (t_k − t̄)(γ_k − γ̄) / Σ (t_k − t̄)²,      σ_r = σ_γ / √(Σ (t_k − t̄)²),

σ_r the standard error of the slope for measurements of independent error σ_γ. σ_γ comes
from the sensor, not from the residuals: the leader measures the position with Gaussian
noise σ per axis, whose component along the path moves the measured abscissa by σ, so the
measured virtual time by σ_γ = σ / v_t (v_t the nominal speed, which the nominal clock η_t
divides by). The fitted samples are the α-β output, not the raw measurements; smoothing
makes them correlated but passes the low frequencies a slope over the window is made of
(unit gain at zero frequency): the slopes of noisy streams scatter by about σ_r at
θ = 0.8 and less at θ = 0.95 — right, or on the safe side (tests/test_monitoring_robust.py
checks θ = 0.8). Residuals are
not used: a target that changes speed within the window bends the samples off the line, and
an error taken from them would grow exactly when the trigger must fire.

A line over ``window`` seconds follows a change of rate within that time: a stop ramped over
4 s from t = 20 s (noise-free, 4 s window) reads 0.94 at 22.5 s (the α-β rate at θ = 0.95:
0.92), 0.68 at the ramp's end and 0.04 at 26.5 s (α-β: 0.72 and 0.34).
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class RateEstimate:
    """The fitted rate of the target's virtual time at the latest sample."""

    rate: float
    """r [–]: the slope of the fit."""
    sigma: float
    """σ_r [–]: the standard error of r from the sensor noise and the samples' spread."""
    samples: int
    """Samples in the fit (all leaders)."""
    span: float
    """Clock seconds between the fit's first and last sample."""


class RateFit:
    """Windowed least-squares fit of (t_k, γ̂_k) samples (see the module docstring).

    Args:
      window: clock seconds of samples kept [s].
      sigma_gamma: σ_γ, one sample's error in virtual time [s] (sensor noise / nominal speed).
      min_span: no estimate until the samples span this long [s] (default half the window).
    """

    def __init__(self, window: float, sigma_gamma: float, min_span: float | None = None):
        self.window = float(window)
        self.sigma_gamma = float(sigma_gamma)
        self.min_span = 0.5 * self.window if min_span is None else float(min_span)
        self._samples = collections.deque()  # (t_k, γ̂_k)
        self._last = {}  # leader → its latest sample time

    def add(self, leader: int, t_k: float, gamma: float) -> None:
        """A leader's sample; a sample of a time already seen (the held output of the sensor
        between its measurements) is ignored, as is one before the first measurement."""
        t_k = float(t_k)
        if t_k < 0.0 or t_k <= self._last.get(leader, -math.inf):
            return
        self._last[leader] = t_k
        self._samples.append((t_k, float(gamma)))
        latest = max(self._last.values())
        while self._samples and self._samples[0][0] < latest - self.window - 1e-9:
            self._samples.popleft()

    def add_samples(self, samples) -> None:
        """The Replanner's ``gamma_t_sample`` input, (n_l, 3) rows [γ̂_k, r̂_k, t_k]."""
        for leader, (g, _, t_k) in enumerate(np.asarray(samples, float).reshape(-1, 3)):
            self.add(leader, t_k, g)

    def estimate(self) -> RateEstimate | None:
        """The fit, or None while the samples span less than ``min_span``."""
        if len(self._samples) < 3:
            return None
        a = np.array(self._samples)
        t, g = a[:, 0], a[:, 1]
        span = float(t.max() - t.min())
        if span < self.min_span - 1e-9:
            return None
        x = t - t.mean()
        sxx = float(x @ x)
        rate = float(x @ (g - g.mean())) / sxx
        return RateEstimate(rate=rate, sigma=self.sigma_gamma / math.sqrt(sxx),
                            samples=len(t), span=span)


def drift_excess(ahead, warp_rate: float, estimate: RateEstimate, min_rate: float,
                 max_rate: float, floor: float, share: float, gamma_dot_d_max: float,
                 sigmas: float) -> np.ndarray:
    """Per vehicle, how far (clock s) the target's predicted arrival at its next intercept
    has drifted beyond what the plan absorbs; > 0 triggers a replan.

    ``ahead`` [virtual s]: how far the target still is from each next intercept. At the
    fitted rate r (clamped to [min_rate, max_rate]) it gets there in ahead/r clock s, at the
    warp's rate r_w in ahead/r_w (the plan's prediction); the drift is their difference.
    Absorbed: max(``floor``, ``share`` γ̇_d,max ahead/r_w) — what coordination's pace authority
    can take up over the time to go, at least the floor — plus ``sigmas`` × the standard
    error of the predicted arrival, ahead σ_r / r² (first order in σ_r), so a rate that noise
    alone could explain does not trigger."""
    ahead = np.maximum(np.asarray(ahead, float), 0.0)
    r = float(np.clip(estimate.rate, min_rate, max_rate))
    planned = ahead / warp_rate
    drift = np.abs(ahead / r - planned)
    sigma = ahead * estimate.sigma / (r * r)
    absorbed = np.maximum(floor, share * gamma_dot_d_max * planned) + sigmas * sigma
    return drift - absorbed



def predicted_miss(T_hat: float, rate: float, cov, tau, T_next, warp_rate: float,
                   speed: float, sigmas: float, authority: float, tracking=0.0,
                   horizon: float = math.inf) -> np.ndarray:
    """Per vehicle, the predicted miss at its next intercept [m] (the ``predicted_miss``
    trigger, ``monitoring.miss_share``).

    ``T_hat`` [s], ``rate`` [–]: the estimated target virtual time now and its rate, ``cov``
    = (P_γγ [s²], P_γr [s], P_rr [–]) their covariance; ``tau`` (n) [s]: each vehicle's
    target time through the plan's warp, τ_i = T(γ_i); ``T_next`` (n) [s]: the target time
    of its next intercept; ``warp_rate`` r_w: the plan's rate. The plan brings vehicle i
    there in Δ_i = max(T_next − τ_i, 0)/r_w clock s. Of the rate mismatch r̂ − r_w the pace
    law takes up ``authority`` (A = drift_share γ̇_d,max r_w: the share of its authority
    left to coordination, in the target's rate) and ``sigmas`` √P_rr is what the rate's
    noise explains; the rest drifts over Δ_i. The timing error at the intercept is

        e_i = (T̂ − τ_i) + sign(r̂ − r_w) max(|r̂ − r_w| − A − ``sigmas`` √P_rr, 0) Δ_i,

    and the miss (|e_i| + ``sigmas`` √P_γγ) × ``speed`` + ``tracking``_i, ``speed`` the
    target's nominal speed [m/s] (virtual time × nominal speed is arc length along the path)
    and ``tracking`` (n or scalar) each vehicle's tracking error now [m]. The rate's σ is not
    propagated over Δ_i: a rate the estimator learns later the pace law follows (the stop test
    of the hold reads it). A vehicle whose next intercept is more than ``horizon`` clock s
    away predicts −∞ (the window trigger replans before it comes)."""
    tau = np.asarray(tau, float)
    dt = np.maximum(np.asarray(T_next, float) - tau, 0.0) / float(warp_rate)
    mismatch = float(rate) - float(warp_rate)
    noise = float(sigmas) * math.sqrt(max(float(cov[2]), 0.0))
    excess = math.copysign(max(abs(mismatch) - float(authority) - noise, 0.0), mismatch)
    err = (float(T_hat) - tau) + excess * dt
    sigma = math.sqrt(max(float(cov[0]), 0.0))
    miss = (np.abs(err) + float(sigmas) * sigma) * float(speed) + np.asarray(tracking, float)
    return np.where(dt <= float(horizon), miss, -math.inf)
