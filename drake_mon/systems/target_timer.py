"""The TargetTimer block: a leader's sensor, which turns the target's position into γ_t.

At ``rate`` Hz it measures the target position (plus seeded Gaussian noise of standard
deviation σ per axis), finds the normalized curvilinear abscissa ℓ'_t on the known path
(nearest point, searched near the previous estimate) and forms the virtual time of the
target γ_t = η_t(ℓ'_t) (Section III). An α-β tracker smooths it and estimates its rate:

    γ⁻ = γ̂_{k−1} + T r̂_{k−1},   γ̂_k = γ⁻ + α (γ_t − γ⁻),   r̂_k = r̂_{k−1} + (β/T)(γ_t − γ⁻)

with the critically damped gains α = 1 − θ², β = (1 − θ)² (θ = ``smoothing`` ∈ [0, 1);
θ = 0 passes measurements through). Output ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k] (held; PacePI
extrapolates it) and ``gamma_t_measured`` (the raw γ_t of the last sample), both [s].

The noise of sample k is a pure function of (seed, stream, k): it is drawn in blocks from
``numpy.random.default_rng([seed, stream, block])``; the sample index k is discrete state, so a
run is reproducible bit for bit and independent of other systems. :class:`TargetSensor` holds
this as plain Python, and computes the whole sample sequence of a run from the target's true
trajectory (the mission diagram replays it with C++ primitives: no Python runs during a
mission, and no Python-subclassed system, which pydrake never frees, is built for it).
"""

from __future__ import annotations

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
                 smoothing: float = 0.8):
        self._model = model
        self.period = 1.0 / rate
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

    def measure(self, internal, position):
        """The measurement k = ``internal[2]`` of the target at ``position`` [m]: the noisy
        position projected on the known path, ``(γ_t [s], s [m])`` (searched near the
        previous abscissa ``internal[1]``)."""
        _, s_prev, k = internal
        p = np.asarray(position, float)
        if self._noise > 0.0:
            p = p + self._noise * self._noise_of(int(k))
        return self._model.gamma_t_of_position(p, s_prev)

    def filter_step(self, sample, t: float, gamma_meas: float):
        """The α-β update of the module docstring with the measurement γ_t = ``gamma_meas``
        at time t; a NaN measurement (a lost sample) predicts only. Returns [γ̂, r̂, t]."""
        gamma_prev, rate_prev, t_prev = sample
        T = t - t_prev
        predicted = gamma_prev + T * rate_prev
        if not np.isfinite(gamma_meas):
            return [predicted, rate_prev, t]
        residual = gamma_meas - predicted
        return [predicted + self._alpha * residual,
                rate_prev + (self._beta / T) * residual, t]

    def step(self, sample, internal, t: float, position):
        """One measurement at time t of the target at ``position`` [m] (:meth:`measure`)
        and the α-β update (:meth:`filter_step`). Returns the new (sample, internal)."""
        k = int(internal[2])
        gamma_meas, s = self.measure(internal, position)
        return self.filter_step(sample, t, gamma_meas), [gamma_meas, s, k + 1]

    def sample_times(self, t_end: float) -> np.ndarray:
        """Times of the measurements in [0, t_end]: k/rate."""
        return np.arange(floor_count(t_end, self.period) + 1) * self.period

    def measurement_sequence(self, t_end: float, target_abscissa: float = 0.0) -> np.ndarray:
        """(K,): the measured γ_t of each sample in [0, t_end] of the target on its true
        trajectory (:meth:`measure`; the projection, apart from any filter) [s]."""
        times = self.sample_times(t_end)
        positions = self._model.true_position(times)
        internal = self.initial_sample(target_abscissa)[1]
        out = np.empty(len(times))
        for k in range(len(times)):
            out[k], s = self.measure(internal, positions[k])
            internal = [out[k], s, k + 1]
        return out

    def sample_sequence(self, t_end: float, target_abscissa: float = 0.0,
                        measurements=None) -> np.ndarray:
        """(K, 3): ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k] of the α-β filter after each
        measurement in [0, t_end] of the target on its true trajectory (``measurements``:
        those of :meth:`measurement_sequence`, computed when not given; NaN: lost)."""
        times = self.sample_times(t_end)
        if measurements is None:
            measurements = self.measurement_sequence(t_end, target_abscissa)
        sample = self.initial_sample(target_abscissa)[0]
        out = np.empty((len(times), 3))
        for k, t in enumerate(times):
            sample = self.filter_step(sample, float(t), float(measurements[k]))
            out[k] = sample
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
