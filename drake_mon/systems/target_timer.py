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
run is reproducible bit for bit and independent of other systems.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

_BLOCK = 512


class TargetTimer(LeafSystem):
    """A leader's sensor of γ_t. In ``target_position`` (2); out ``gamma_t_sample`` (3),
    ``gamma_t_measured`` (1)."""

    def __init__(self, model, rate: float, noise: float, seed: int, stream: int,
                 smoothing: float = 0.8):
        LeafSystem.__init__(self)
        self._model = model
        self._period = 1.0 / rate
        self._noise = float(noise)
        self._seed, self._stream = int(seed), int(stream)
        theta = float(smoothing)
        self._alpha, self._beta = 1.0 - theta * theta, (1.0 - theta) ** 2
        self._draws = {}
        self._position = self.DeclareVectorInputPort("target_position", 2)
        # Discrete state: [γ̂_k, r̂_k, t_k] | [γ_t measured, s estimate, k].
        self._sample = self.DeclareDiscreteState(3)
        self._internal = self.DeclareDiscreteState(3)
        self.DeclareStateOutputPort("gamma_t_sample", self._sample)
        self.DeclareVectorOutputPort("gamma_t_measured", 1, self._calc_measured,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def set_initial(self, context, target_abscissa: float):
        """Starts the estimate at the target's initial abscissa, nominal rate."""
        gamma0 = target_abscissa / self._model.nominal.nominal_speed
        context.SetDiscreteState(self._sample, [gamma0, 1.0, -self._period])
        context.SetDiscreteState(self._internal, [gamma0, target_abscissa, 0.0])

    def _noise_of(self, k: int) -> np.ndarray:
        block, row = divmod(k, _BLOCK)
        draws = self._draws.get(block)
        if draws is None:
            rng = np.random.default_rng([self._seed, self._stream, block])
            draws = self._draws[block] = rng.standard_normal((_BLOCK, 2))
        return draws[row]

    def _calc_measured(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._internal).GetAtIndex(0))

    def _update(self, context, discrete_state):
        t = context.get_time()
        gamma_prev, rate_prev, t_prev = context.get_discrete_state(self._sample).value()
        _, s_prev, k = context.get_discrete_state(self._internal).value()
        k = int(k)
        p = self._position.Eval(context)
        if self._noise > 0.0:
            p = p + self._noise * self._noise_of(k)
        gamma_meas, s = self._model.gamma_t_of_position(p, s_prev)
        T = t - t_prev
        predicted = gamma_prev + T * rate_prev
        residual = gamma_meas - predicted
        gamma_hat = predicted + self._alpha * residual
        rate_hat = rate_prev + (self._beta / T) * residual
        discrete_state.set_value(self._sample, [gamma_hat, rate_hat, t])
        discrete_state.set_value(self._internal, [gamma_meas, s, k + 1])
