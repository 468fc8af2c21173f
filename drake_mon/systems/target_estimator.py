"""The fleet's estimator of the target's timing: one Kalman filter on the target's virtual
time, fed by every leader's samples.

State x = [γ, r]: the target's virtual time γ [s] (the nominal clock η_t at its place on the
path) and its rate r = dγ/dt [–] (1 at the nominal speed, 0 stopped). A white-noise
acceleration model between the sample times t_k = k T:

    x_k = F x_{k−1} + w_k,   F = [[1, T], [0, 1]],   Q = q [[T³/3, T²/2], [T²/2, T]],

q = (a / v_nom)² · 1 s [1/s³], so that over one second the rate may change by what a target
accelerating at a = ``target.estimator_acceleration`` [m/s²] changes it by (the standard
choice √(q τ) ≈ the velocity change over τ, Bar-Shalom, Li & Kirubarajan 2001, §6.2, with
τ = 1 s). Each leader ℓ measures γ_t,ℓ = γ + v_ℓ (its target position projected on the known
path: :meth:`~drake_mon.systems.target_timer.TargetSensor.measure`), v_ℓ ~ N(0, R),

    R = (max(σ, SIGMA_FLOOR) / v_nom)²,

σ = ``target.sensor_noise`` per axis [m] (its component along the path moves the measured
abscissa by σ, the nominal clock divides it by v_nom). The leaders' noises are independent,
so the measurements of one sample time are applied one after the other (a scalar update
each); a NaN measurement (a leader's lost sample) is skipped, and a time with every
measurement lost is a prediction only, so the covariance grows while the sensors are out.
Covariance updates are in Joseph form. A stop is simply r = 0 (no floor on the rate).

Before the first sample the estimate is that of :meth:`~drake_mon.systems.target_timer.
TargetSensor.initial_sample` (the target at its initial abscissa at t = 0 at the nominal
rate, stamped at −T) with covariance diag(R, RATE0²).

The target's trajectory does not depend on the fleet, so the filter's output is a pure
function of the scenario and seed: :func:`estimate_sequence` computes it for a whole run before
the simulation and the mission replays it with Drake primitives
(:class:`~drake_mon.systems.sequence.Sequence`), as it replays the sensors' samples: no Python
runs per sample during a mission. With a constant T and every sample present the gain
converges to the steady-state Kalman gain of Drake's ``SteadyStateKalmanFilter``
(tests/test_target_estimator.py checks both against a plain numpy filter).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.systems.target_timer import measurement_track, sample_sequences

SIGMA_FLOOR = 1e-3
"""The least per-axis measurement noise the filter assumes [m] (the projection's resolution;
a noiseless sensor would make R = 0 and the filter singular)."""

RATE0 = 0.1
"""σ of the rate before the first sample [–] (chosen: the target starts at its nominal speed
as far as the fleet knows, to within 10 %)."""

TAU = 1.0
"""τ of q = (a/v_nom)² τ [s] (module docstring)."""

ESTIMATE_COLUMNS = ("gamma", "rate", "t", "p_gamma", "p_gamma_rate", "p_rate")
"""The columns of :func:`estimate_sequence`: γ̂ [s], r̂ [–], t_k [s], P_γγ [s²], P_γr [s],
P_rr [–]."""


@dataclasses.dataclass(frozen=True)
class TimingModel:
    """The filter's noise parameters (module docstring)."""

    period: float
    """T, the time between samples [s]."""
    q: float
    """The rate's random-walk intensity [1/s³]."""
    r: float
    """R, one leader's measurement variance of γ_t [s²]."""

    @staticmethod
    def of(target) -> "TimingModel":
        """The model of a scenario's ``target`` section."""
        v = float(target.nominal_speed)
        sigma = max(float(target.sensor_noise), SIGMA_FLOOR)
        return TimingModel(1.0 / float(target.sensor_rate),
                           (float(target.estimator_acceleration) / v) ** 2 * TAU,
                           (sigma / v) ** 2)

    def matrices(self, T: float | None = None):
        """(F, Q) of a step of T seconds (default: the sample period)."""
        T = self.period if T is None else float(T)
        F = np.array([[1.0, T], [0.0, 1.0]])
        Q = self.q * np.array([[T ** 3 / 3.0, T ** 2 / 2.0], [T ** 2 / 2.0, T]])
        return F, Q


def predict(x, P, T: float, q: float):
    """x, P (as (γ, r), (P_γγ, P_γr, P_rr)) advanced by T seconds under the model."""
    g, r = x
    a, b, c = P
    return ((g + T * r, r),
            (a + 2.0 * T * b + T * T * c + q * T ** 3 / 3.0, b + T * c + q * T * T / 2.0,
             c + q * T))


def update(x, P, z: float, R: float):
    """The scalar measurement z = γ + v, v ~ N(0, R): x, P updated (Joseph form), and the
    normalized innovation squared ν²/S. NaN z: x, P unchanged, NIS NaN."""
    if not math.isfinite(z):
        return x, P, math.nan
    g, r = x
    a, b, c = P
    S = a + R
    k1, k2 = a / S, b / S
    nu = z - g
    # Joseph form (I − K H) P (I − K H)ᵀ + K R Kᵀ with H = [1, 0].
    one = 1.0 - k1
    a2 = one * one * a + k1 * k1 * R
    b2 = one * (b - k2 * a) + k1 * k2 * R
    c2 = c - 2.0 * k2 * b + k2 * k2 * a + k2 * k2 * R
    return (g + k1 * nu, r + k2 * nu), (a2, b2, c2), nu * nu / S


def initial_estimate(model: TimingModel, gamma0: float = 0.0):
    """(x, P, t) before the first sample: [γ₀ − T, 1] at t = −T, diag(R, RATE0²)."""
    return (gamma0 - model.period, 1.0), (model.r, 0.0, RATE0 ** 2), -model.period


def estimate_sequence(model: TimingModel, times, measurements, gamma0: float = 0.0,
                      nis: list | None = None) -> np.ndarray:
    """(K, 6): the filter's estimate after the samples at each of ``times`` (K,), columns
    :data:`ESTIMATE_COLUMNS`, from ``measurements`` (K, n_l): each leader's measured γ_t
    [s], NaN where a leader's sample is lost. ``nis``: a list that receives each update's
    normalized innovation squared (for consistency checks)."""
    z = np.asarray(measurements, float)
    z = z.reshape(len(times), -1)
    x, P, t_prev = initial_estimate(model, gamma0)
    q, R = model.q, model.r
    out = np.empty((len(times), 6))
    for k, t in enumerate(np.asarray(times, float)):
        x, P = predict(x, P, t - t_prev, q)
        for zl in z[k]:
            x, P, e = update(x, P, float(zl), R)
            if nis is not None and math.isfinite(e):
                nis.append(e)
        out[k] = (x[0], x[1], t, P[0], P[1], P[2])
        t_prev = t
    return out


def leader_samples(estimate: np.ndarray, n_l: int) -> np.ndarray:
    """(K, 3 n_l): the estimate as every leader's ``gamma_t_sample`` row [γ̂_k, r̂_k, t_k]
    (each leader's pace law reads the fleet's one estimate)."""
    return np.tile(estimate[:, :3], (1, n_l))


def steady_state_gain(model: TimingModel, leaders: int = 1) -> np.ndarray:
    """The steady-state Kalman gain (2, leaders) of the model with every sample present, from
    Drake's ``DiscreteTimeSteadyStateKalmanFilter`` (the predictor gain of x_{k+1} = F x_k
    + w, z_k = H x_k + v, whose filter gain is F⁻¹ L)."""
    from pydrake.systems.estimators import DiscreteTimeSteadyStateKalmanFilter

    F, Q = model.matrices()
    H = np.ones((leaders, 1)) @ np.array([[1.0, 0.0]])
    L = DiscreteTimeSteadyStateKalmanFilter(F, H, Q, model.r * np.eye(leaders))
    return np.linalg.solve(F, L)


def timing_samples(target, sensors, t_end: float, measurements=None):
    """What the fleet reads of the target over [0, t_end], per ``target.estimator``:
    ((K, 3 n_l) every leader's ``gamma_t_sample`` rows, (K, 6) the Kalman estimate or None
    for "alpha_beta"). ``sensors``: the leaders' TargetSensors; ``measurements``: their
    measured γ_t (K, n_l), NaN where a sample is lost (default: each sensor's
    :func:`~drake_mon.systems.target_timer.measurement_track`, all leaders at once)."""
    if measurements is None:
        measurements = measurement_track(sensors, t_end)
    if target.estimator == "alpha_beta":
        rows = sample_sequences(sensors, t_end, measurements=measurements)
        return rows.reshape(len(rows), -1), None
    times = sensors[0].sample_times(t_end)
    estimate = estimate_sequence(TimingModel.of(target), times, measurements)
    return leader_samples(estimate, len(sensors)), estimate
