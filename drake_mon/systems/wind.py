"""The Wind block, the vehicles' wind estimator, and the tracking law in the air mass.

**Wind** (``WindField``): each vehicle i is in the wind w_i(t) = w̄ + g_i(t), w̄ the steady wind
of ``scenario.wind`` and g_i a gust. Each horizontal gust component is a Dryden-type coloured
noise: the first-order Gauss–Markov process whose spectrum is Dryden's longitudinal form
Φ(Ω) = σ² (2L/π) / (1 + (LΩ)²) (Ω [rad/m] the spatial frequency), met in time at the
vehicles' mean airspeed V̄ = ½(v_min + v_max) (Taylor's frozen field): correlation time
T_c = L / V̄. It is sampled exactly at the rate f_g (Δ = 1/f_g) and held:

    g_{k+1} = a g_k + σ √(1 − a²) ξ_k,   a = exp(−Δ / T_c),   g_0 = σ ξ_{−1},   ξ ~ N(0, 1),

so the held process has variance σ² and the autocorrelation σ² exp(−|τ|/T_c) at the samples.
The draws of vehicle i are ``numpy.random.default_rng([seed, WIND_STREAM, i])``: a run is
reproducible bit for bit, and vehicles far apart (beyond L) see independent gusts. The whole
sequence is computed before the run and replayed by C++ primitives
(:class:`~drake_mon.systems.sequence.Sequence`), like the sensors' samples.

**Wind estimator** (``WindEstimator``): each vehicle measures its ground velocity (GPS) and its
air velocity (airspeed sensor along its heading); their difference is the wind it is in. The
estimate is that difference through a first-order filter,

    dŵ_i/dt = (ṗ_i − v_a,i [cos ψ_i, sin ψ_i] − ŵ_i) / τ_w,

which averages gusts shorter than τ_w and follows the steady wind. It starts at the steady
wind (the vehicles measured it before the mission). Replans read the fleet's mean ŵ.

**Tracking in the air mass** (:func:`kanayama_in_wind`): in a steady wind the air-mass
coordinates q = p − w t turn each vehicle into a Dubins car in still air, and the reference
into q_r = p_r − w t with velocity ṗ_r − w and acceleration p̈_r. The Kanayama law of
:func:`~drake_mon.systems.tracker.kanayama_law` applied there (the position errors are the
same in both frames) is

    a = γ̇ p_i' − ŵ,   v = a·(cos ψ, sin ψ) + K_x e_x,
    ω = γ̇² (a × p_i'')/‖a‖² + ‖a‖ K_y e_y + K_θ (a × (cos ψ, sin ψ)),

saturated as the still-air law; the γ̈ p_i' term of p̈_r, which cancels in still air, here
contributes γ̈ (p_i' × ŵ)/‖a‖² and is left out (|γ̈| ≤ γ̈_max by (5), ‖ŵ‖ < v_min). With ŵ = 0 it
is the still-air law.
"""

from __future__ import annotations

import math

import numpy as np
from drake_mon.systems.block import SymbolicBlock, variables
from drake_mon.systems.scalar import cos, maximum, minimum, sin, sqrt
from drake_mon.systems.sequence import Sequence

WIND_STREAM = 90
"""Noise stream of the gusts: vehicle i draws from default_rng([seed, WIND_STREAM, i])."""


def correlation_time(wind, limits) -> float:
    """T_c = L / V̄ of the gusts [s], V̄ = ½(v_min + v_max) (module docstring)."""
    return float(wind.gust_length_scale) / (0.5 * (limits.v_min + limits.v_max))


def gust_sequence(wind, limits, n: int, seed: int, t_end: float) -> np.ndarray:
    """(K, 2n): the gusts g_i(t_k) of every vehicle at t_k = k/f_g, k < K = ⌈t_end f_g⌉ + 2,
    vehicle i in columns 2i, 2i+1 (module docstring; zeros without gusts)."""
    period = 1.0 / float(wind.gust_rate)
    K = int(math.ceil(float(t_end) / period)) + 2
    out = np.zeros((K, 2 * n))
    sigma = float(wind.gust_intensity)
    if sigma == 0.0:
        return out
    a = math.exp(-period / correlation_time(wind, limits))
    b = sigma * math.sqrt(1.0 - a * a)
    for i in range(n):
        xi = np.random.default_rng([int(seed), WIND_STREAM, i]).standard_normal((K, 2))
        g = np.empty((K, 2))
        g[0] = sigma * xi[0]
        for k in range(1, K):
            g[k] = a * g[k - 1] + b * xi[k]
        out[:, 2 * i:2 * i + 2] = g
    return out


def wind_sequence(scenario, seed: int, t_end: float) -> np.ndarray:
    """(K, 2n): w̄ + g_i(t_k) of every vehicle (the table the Wind block replays)."""
    w = scenario.wind
    gusts = gust_sequence(w, scenario.limits, scenario.n, seed, t_end)
    return gusts + np.tile(np.asarray(w.steady(), float), scenario.n)


class WindField(Sequence):
    """The wind each vehicle is in, w̄ + g_i(t) (module docstring). Out ``wind`` (2n) [m/s]:
    sample k held on [k/f_g, (k+1)/f_g) by a ZeroOrderHold (its updates are simulator events,
    so no integration step straddles a change). :meth:`set_initial` the first sample;
    :meth:`replay` gives it another seed's gusts for the next run."""

    def __init__(self, name: str, scenario, seed: int, t_end: float):
        self.t_end = float(t_end)
        self.first = wind_sequence(scenario, seed, t_end)[0]
        super().__init__(name, 1.0 / scenario.wind.gust_rate,
                         wind_sequence(scenario, seed, t_end), "wind", hold=True)

    def replay(self, scenario, seed: int) -> None:
        values = wind_sequence(scenario, seed, self.t_end)
        self.first = values[0]
        self.set_values(values)


class WindEstimator(SymbolicBlock):
    """ŵ_i of every vehicle (module docstring). In ``ground_velocity``, ``air_velocity`` (2n
    [m/s]); out ``wind_estimate`` (2n [m/s], the state: no feedthrough)."""

    def __init__(self, name: str, count: int, time_constant: float):
        self.count = int(count)
        estimate = variables(name + "/estimate", 2 * self.count)
        ground = variables(name + "/ground_velocity", 2 * self.count)
        air = variables(name + "/air_velocity", 2 * self.count)
        tau = float(time_constant)
        dynamics = [(ground[k] - air[k] - estimate[k]) / tau for k in range(2 * self.count)]
        super().__init__(name, inputs={"ground_velocity": ground, "air_velocity": air},
                         outputs={"wind_estimate": estimate}, state=estimate,
                         dynamics=dynamics)


def kanayama_in_wind(pose, reference, gamma_dot, wind, gains, limits, saturate=True):
    """(v, ω) of the Kanayama law in the air mass (module docstring) for any scalar type:
    ``reference`` = [x, y, x', y', x'', y''] of the plan at γ_i, ``wind`` = (ŵ_x, ŵ_y) [m/s];
    v is the airspeed command [m/s], ω the turn-rate command [rad/s]."""
    x, y, psi = pose
    xr, yr, dxr, dyr, ddxr, ddyr = reference
    ax = gamma_dot * dxr - wind[0]  # air-relative reference velocity [m/s]
    ay = gamma_dot * dyr - wind[1]
    speed_squared = ax * ax + ay * ay
    c, s = cos(psi), sin(psi)
    dx, dy = xr - x, yr - y
    ex = c * dx + s * dy
    ey = c * dy - s * dx
    v = ax * c + ay * s + gains.k_x * ex
    omega = (gamma_dot * gamma_dot * (ax * ddyr - ay * ddxr) / speed_squared
             + gains.k_y * sqrt(speed_squared) * ey
             + gains.k_theta * (ay * c - ax * s))
    if saturate:
        v = minimum(maximum(v, limits.v_min), limits.v_max)
        omega = minimum(maximum(omega, -limits.omega_max), limits.omega_max)
    return v, omega


class TrackerInWind(SymbolicBlock):
    """The tracker's control law in the air mass for ``count`` vehicles: in ``pose`` (3n),
    ``reference`` (6n, the Tracker's ``reference`` output), ``gamma_dot`` (n),
    ``wind_estimate`` (2n); out ``command`` (2n: airspeed, turn rate; saturated)."""

    def __init__(self, name: str, gains, limits, count: int):
        pose = variables(name + "/pose", 3 * count)
        ref = variables(name + "/reference", 6 * count)
        gd = variables(name + "/gamma_dot", count)
        w = variables(name + "/wind_estimate", 2 * count)
        command = []
        for i in range(count):
            command += kanayama_in_wind(pose[3 * i:3 * i + 3], ref[6 * i:6 * i + 6], gd[i],
                                        w[2 * i:2 * i + 2], gains, limits)
        super().__init__(name, inputs={"pose": pose, "reference": ref, "gamma_dot": gd,
                                       "wind_estimate": w}, outputs={"command": command})
