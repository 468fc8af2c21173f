"""The TargetTimer block: a leader's sensor, which turns the target's position into γ_t.

At ``rate`` Hz it measures the target position (plus seeded Gaussian noise of standard
deviation σ per axis), finds the normalized curvilinear abscissa ℓ'_t on the known path
(nearest point, searched near the previous estimate) and forms the virtual time of the
target γ_t = η_t(ℓ'_t) (Section III). An α-β tracker smooths it and estimates its rate:

    γ⁻ = γ̂_{k−1} + T r̂_{k−1},   γ̂_k = γ⁻ + α (γ_t − γ⁻),   r̂_k = r̂_{k−1} + (β/T)(γ_t − γ⁻)

with the critically damped gains α = 1 − θ², β = (1 − θ)² (θ = ``smoothing`` ∈ [0, 1);
θ = 0 passes measurements through). A NaN measurement (a lost sensor,
:mod:`drake_mon.scenario.faults`: ``blind`` intervals) is a predict-only step: γ̂_k = γ⁻,
r̂_k = r̂_{k−1}, stamped t_k (the estimate flies on its prediction). Output ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k] (held; PacePI
extrapolates it) and ``gamma_t_measured`` (the raw γ_t of the last sample), both [s].

The noise of sample k is a pure function of (seed, stream, k): it is drawn in blocks from
``numpy.random.default_rng([seed, stream, block])``; the sample index k is discrete state, so a
run is reproducible bit for bit and independent of other systems. :class:`TargetSensor` holds
this as plain Python, and computes the whole sample sequence of a run from the target's true
trajectory (the mission diagram replays it with C++ primitives: no Python runs during a
mission, and no Python-subclassed system, which pydrake never frees, is built for it).
The leaders' sequences are computed together (:func:`sample_sequences`): at each sample time
one measurement of all of them (:func:`measure`: noise, then one vectorized projection on the
path) and then their filter (:func:`alpha_beta_update`), the two parts kept apart.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mon.util.tolerance import floor_count

_BLOCK = 512


class TargetSensor:
    """A leader's sensor of γ_t as plain Python: the noise draws and the α-β update as pure
    functions, and the whole sample sequence of a run (:meth:`sample_sequence`; the target
    is exogenous, so the mission replays it with Drake primitives and builds no Python
    system). :class:`TargetTimer` is the same sensor as a Drake system."""

    def __init__(self, model, rate: float, noise: float, seed: int, stream: int,
                 smoothing: float = 0.8, blind=()):
        self._model = model
        self.period = 1.0 / rate
        self.blind = tuple((float(a), float(b)) for a, b in blind)
        """(from, until) [s]: the sensor measures NaN at the samples t_k in [from, until)."""
        self._noise = float(noise)
        self._seed, self._stream = int(seed), int(stream)
        theta = float(smoothing)
        self._alpha, self._beta = 1.0 - theta * theta, (1.0 - theta) ** 2
        self._draws = {}

    def initial_sample(self, target_abscissa: float = 0.0):
        """([γ̂, r̂, t], [γ_t measured, s estimate, k]) before the first measurement: the
        estimate one period before t = 0 of a target that reaches its initial abscissa at
        t = 0 at the nominal rate, [γ₀ − T, 1, −T] (T = 1/rate). Its prediction at t = 0 is
        γ₀, so the first residual is the sensor noise alone (unbiased)."""
        gamma0 = target_abscissa / self._model.nominal.nominal_speed
        return [gamma0 - self.period, 1.0, -self.period], [gamma0, target_abscissa, 0.0]

    def _noise_of(self, k: int) -> np.ndarray:
        block, row = divmod(k, _BLOCK)
        draws = self._draws.get(block)
        if draws is None:
            rng = np.random.default_rng([self._seed, self._stream, block])
            draws = self._draws[block] = rng.standard_normal((_BLOCK, 2))
        return draws[row]

    def _noise_rows(self, K: int) -> np.ndarray:
        """(K, 2): the noise draws of samples 0 … K − 1 (:meth:`_noise_of` of each)."""
        blocks = []
        for b in range((K + _BLOCK - 1) // _BLOCK):
            self._noise_of(b * _BLOCK)  # draws the block
            blocks.append(self._draws[b])
        return np.concatenate(blocks)[:K] if blocks else np.zeros((0, 2))

    def filter_step(self, sample, t: float, gamma_meas: float):
        """The α-β update of the module docstring with the measurement γ_t = ``gamma_meas``
        at time t [s]; a NaN measurement (a lost sample) predicts only. Returns [γ̂, r̂, t]."""
        new = alpha_beta_update(filter_gains([self]), np.asarray(sample, float)[None],
                                np.array([gamma_meas], float), float(t))
        return new[0].tolist()

    def step(self, sample, internal, t: float, position):
        """One measurement at time t of the target at ``position`` [m] (:func:`measure`) and
        the α-β update (:meth:`filter_step`). Returns the new (sample, internal) state."""
        _, s_prev, k = internal
        gamma_meas, s = measure([self], int(k), np.asarray(position, float)[None],
                                np.array([s_prev], float))
        return (self.filter_step(sample, t, float(gamma_meas[0])),
                [float(gamma_meas[0]), float(s[0]), int(k) + 1])

    def sample_times(self, t_end: float) -> np.ndarray:
        """Times of the measurements in [0, t_end]: k/rate."""
        return np.arange(floor_count(t_end, self.period) + 1) * self.period

    def measurement_sequence(self, t_end: float, target_abscissa: float = 0.0) -> np.ndarray:
        """(K,): the measured γ_t of each sample in [0, t_end] of the target on its true
        trajectory (:func:`measurement_track` of this sensor; the projection, apart from any
        filter) [s]."""
        return measurement_track([self], t_end, target_abscissa)[:, 0]

    def sample_sequence(self, t_end: float, target_abscissa: float = 0.0,
                        measurements=None) -> np.ndarray:
        """(K, 3): ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k] after each measurement in [0, t_end]
        of the target on its true trajectory (:func:`sample_sequences` of this sensor);
        ``measurements``: its measured γ_t (K,), NaN where a sample is lost (default: those
        of :meth:`measurement_sequence`)."""
        if measurements is not None:
            measurements = np.asarray(measurements, float)[:, None]
        return sample_sequences([self], t_end, target_abscissa, measurements)[:, 0]

def measure(sensors, k: int, positions, s_prev):
    """The measurement of sample k by each of ``sensors`` (one model): the target positions
    (m, 2) [m] plus each sensor's seeded noise, projected on the known path (one vectorized
    pass), each searched near its previous abscissa ``s_prev`` (m,) [m]. Returns (γ_t (m,) [s],
    s (m,) [m]): what the filter of the samples takes in."""
    points = np.array(positions, float).reshape(-1, 2)
    for i, sensor in enumerate(sensors):
        if sensor._noise > 0.0:
            points[i] = points[i] + sensor._noise * sensor._noise_of(k)
    return sensors[0]._model.gamma_t_of_positions(points, s_prev)


def measure_track(sensors, positions, s_start):
    """:func:`measure` of samples 0 … K − 1 by each of ``sensors`` at once: the target
    positions (K, 2) [m] of the sample times, each sensor's noise of every sample, and one
    tracking projection of all of them (:meth:`~drake_mon.path.TargetPath.project_track`,
    each sample searched near the sensor's previous abscissa, the first near ``s_start`` (m,)
    [m]). Returns (γ_t (K, m) [s], s (K, m) [m]), equal to K calls of :func:`measure`."""
    positions = np.asarray(positions, float)
    K, m = len(positions), len(sensors)
    points = np.repeat(positions[:, None, :], m, axis=1)
    for i, sensor in enumerate(sensors):
        if sensor._noise > 0.0:
            points[:, i] = points[:, i] + sensor._noise * sensor._noise_rows(K)
    model = sensors[0]._model
    s = model.path.project_track(points, s_start)
    return s / model.nominal.nominal_speed, s


def filter_gains(sensors):
    """(α (m,), β (m,)): the α-β gains of ``sensors``, for :func:`alpha_beta_update`."""
    return (np.array([sensor._alpha for sensor in sensors]),
            np.array([sensor._beta for sensor in sensors]))


def alpha_beta_update(gains, samples, gamma_meas, t: float) -> np.ndarray:
    """The α-β update of the module docstring for m sensors of ``gains`` (:func:`filter_gains`)
    at time t [s]: ``samples`` (m, 3) = [γ̂_{k−1}, r̂_{k−1}, t_{k−1}] and the measured γ_t
    (m,) → (m, 3); a NaN measurement (a lost sample) predicts only."""
    alpha, beta = gains
    T = t - samples[:, 2]
    predicted = samples[:, 0] + T * samples[:, 1]
    residual = np.where(np.isfinite(gamma_meas), gamma_meas - predicted, 0.0)
    out = np.empty_like(samples)
    out[:, 0] = predicted + alpha * residual
    out[:, 1] = samples[:, 1] + (beta / T) * residual
    out[:, 2] = t
    return out


def measurement_track(sensors, t_end: float, target_abscissa: float = 0.0) -> np.ndarray:
    """(K, m): the measured γ_t [s] of every sample in [0, t_end] by each of m ``sensors`` of
    one target model and rate, the target on its true trajectory (:func:`measure_track`);
    NaN inside a sensor's ``blind`` intervals."""
    first = sensors[0]
    if any(s._model is not first._model or s.period != first.period for s in sensors):
        raise ValueError("the sensors of one sequence share their target model and rate")
    times = first.sample_times(t_end)
    starts = [sensor.initial_sample(target_abscissa)[1][1] for sensor in sensors]
    measured = measure_track(sensors, first._model.true_position(times), starts)[0]
    for i, sensor in enumerate(sensors):
        for start, until in sensor.blind:  # a lost sensor measures nothing (NaN)
            measured[(times >= start - 1e-9) & (times < until - 1e-9), i] = np.nan
    return measured


def sample_sequences(sensors, t_end: float, target_abscissa: float = 0.0,
                     measurements=None) -> np.ndarray:
    """(K, m, 3): the sample sequences [γ̂_k, r̂_k, t_k] of m sensors of one target model
    and rate (the leaders') over [0, t_end] [s]: the measurements of all samples and sensors
    at once (:func:`measurement_track`, unless ``measurements`` (K, m) are given, NaN where a
    sample is lost), then the filter (:func:`alpha_beta_track`) sample by sample. Sensor i's
    column is its own :meth:`TargetSensor.sample_sequence` bit for bit."""
    if measurements is None:
        measurements = measurement_track(sensors, t_end, target_abscissa)
    times = sensors[0].sample_times(t_end)
    sample = np.array([sensor.initial_sample(target_abscissa)[0] for sensor in sensors], float)
    return alpha_beta_track(filter_gains(sensors), sample, np.asarray(measurements, float),
                            times)


def alpha_beta_track(gains, samples, gamma_meas, times) -> np.ndarray:
    """(K, m, 3): :func:`alpha_beta_update` applied sample after sample from ``samples``
    (m, 3) to the measurements ``gamma_meas`` (K, m) at ``times`` (K,) [s], bit for bit (the
    same operations on Python floats: a recursion in k, cheaper per step than numpy's
    per-call cost at a few sensors); a NaN measurement predicts only."""
    K, m = np.shape(gamma_meas)
    out = np.empty((K, m, 3))
    t_list = np.asarray(times, float).tolist()
    for i, (alpha, beta) in enumerate(zip(gains[0].tolist(), gains[1].tolist())):
        g, r, t_prev = (float(x) for x in samples[i])
        rows = []
        for t, meas in zip(t_list, gamma_meas[:, i].tolist()):
            T = t - t_prev
            predicted = g + T * r
            residual = meas - predicted if math.isfinite(meas) else 0.0
            g, r, t_prev = predicted + alpha * residual, r + (beta / T) * residual, t
            rows.append((g, r, t))
        out[:, i] = rows
    return out


class TargetTimer(LeafSystem):
    """A leader's sensor of γ_t (a :class:`TargetSensor`, ``self.sensor``) as a Drake system.
    In ``target_position`` (2); out ``gamma_t_sample`` (3), ``gamma_t_measured`` (1)."""

    def __init__(self, model, rate: float, noise: float, seed: int, stream: int,
                 smoothing: float = 0.8):
        LeafSystem.__init__(self)
        self.sensor = TargetSensor(model, rate, noise, seed, stream, smoothing)
        self._period = self.sensor.period
        self._position = self.DeclareVectorInputPort("target_position", 2)
        # Discrete state: [γ̂_k, r̂_k, t_k] | [γ_t measured, s estimate, k].
        self._sample = self.DeclareDiscreteState(3)
        self._internal = self.DeclareDiscreteState(3)
        self.DeclareStateOutputPort("gamma_t_sample", self._sample)
        self.DeclareVectorOutputPort("gamma_t_measured", 1, self._calc_measured,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def __getattr__(self, name):
        if name == "sensor":
            raise AttributeError(name)
        return getattr(self.sensor, name)

    def set_initial(self, context, target_abscissa: float):
        """Starts the estimate at the target's initial abscissa, nominal rate."""
        sample, internal = self.sensor.initial_sample(target_abscissa)
        context.SetDiscreteState(self._sample, sample)
        context.SetDiscreteState(self._internal, internal)

    def _calc_measured(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._internal).GetAtIndex(0))

    def _update(self, context, discrete_state):
        sample, internal = self.sensor.step(context.get_discrete_state(self._sample).value(),
                                            context.get_discrete_state(self._internal).value(),
                                            context.get_time(), self._position.Eval(context))
        discrete_state.set_value(self._sample, sample)
        discrete_state.set_value(self._internal, internal)
