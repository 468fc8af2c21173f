"""The PacePI block: the leaders' continuous-monitoring pace law (Eq. 23).

The paper writes γ̇_d = 1 + k_p(γ_i − γ_t) + k_i ∫(γ_i − γ_t). With k_p, k_i > 0 that law
speeds up a leader that is already ahead of the target (γ_i > γ_t), which is unstable. This
block uses the stabilizing sign (the paper's form with negative gains):

    e = γ̂_t(t) − γ_i,     u = 1 + k_p e + k_i I,     İ = e,
    γ̇_d = clamp(u, 1 − γ̇_d,max, 1 + γ̇_d,max)                         (the bound (17))

with conditional integration (İ = 0 while u is saturated and e pushes it further) as
anti-windup. γ̂_t(t) = γ̂_k + r̂_k (t − t_k) extrapolates the leader's latest sensor sample
(TargetTimer's ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k]) at its estimated rate, so γ̇_d is
continuous between measurements and does not kick γ̈_i at every sample.

One system holds the laws of ``count`` leaders (each its own integral and sample). Ports: in
``gamma`` (the leaders' γ_i, n_l), ``gamma_t_sample`` (3 n_l); out ``gamma_dot_d`` (n_l) and
``saturated`` (n_l: +1 at the upper bound, −1 at the lower, 0 inside). State: I [s²] (n_l).
"""

from __future__ import annotations

from pydrake.symbolic import (Variable, if_then_else, logical_and, logical_or,
                              max as sym_max, min as sym_min)

from drake_mon.systems.block import SymbolicBlock, variables


def measured_target_time(g_hat, rate, t_k, t):
    """The leader's estimate of the target's virtual time at t [s]: its last sample γ̂_k
    (taken at t_k) dead-reckoned at the measured rate r̂_k, γ̂_k + r̂_k (t − t_k). Scalar-type
    generic (floats, numpy arrays, symbolic Expressions): the pace law in the diagram and
    the Replanner's triggers evaluate this one expression."""
    return g_hat + rate * (t - t_k)


def pace_law(gamma, gamma_t, integral, gains):
    """(γ̇_d, İ, saturation flag) of the stabilizing Eq. 23, for symbolic scalars.

    Args:
        gamma: the leader's γ_i [s].
        gamma_t: its estimate γ̂_t of the target's virtual time [s].
        integral: the integral state I [s²].
        gains: a :class:`~drake_mon.scenario.CoordinationConfig`: k_p [1/s], k_i [1/s²] and
            the saturation γ̇_d,max of (17) [–].

    Returns:
        tuple: (γ̇_d [–], İ [s], +1/−1/0 when saturated high/low/not).
    """
    e = gamma_t - gamma
    u = 1.0 + gains.kp * e + gains.ki * integral
    hi, lo = 1.0 + gains.gamma_dot_d_max, 1.0 - gains.gamma_dot_d_max
    gamma_dot_d = sym_min(sym_max(u, lo), hi)
    winding_up = logical_or(logical_and(u > hi, e > 0), logical_and(u < lo, e < 0))
    integral_dot = if_then_else(winding_up, 0.0, e)
    saturated = if_then_else(u > hi, 1.0, if_then_else(u < lo, -1.0, 0.0))
    return gamma_dot_d, integral_dot, saturated


class PacePI(SymbolicBlock):
    """Eq. 23 (stabilizing sign) for ``count`` leaders, saturated to (17).

    Args:
        name: the system's name.
        config: ``scenario.coordination`` (k_p [1/s], k_i [1/s²], γ̇_d,max), read by
            :func:`pace_law`.
        count: the number of leaders.
    """

    def __init__(self, name: str, config, count: int = 1):
        self.config = config
        self.count = int(count)
        t = Variable(name + "/t")
        gamma = variables(name + "/gamma", self.count)
        sample = variables(name + "/gamma_t_sample", 3 * self.count)
        integral = variables(name + "/integral", self.count)
        out, flags, dynamics = [], [], []
        for j in range(self.count):
            g_hat, rate, t_k = sample[3 * j:3 * j + 3]
            gamma_dot_d, integral_dot, saturated = pace_law(
                gamma[j], measured_target_time(g_hat, rate, t_k, t), integral[j], config)
            out.append(gamma_dot_d)
            flags.append(saturated)
            dynamics.append(integral_dot)
        super().__init__(name, inputs={"gamma": gamma, "gamma_t_sample": sample},
                         outputs={"gamma_dot_d": out, "saturated": flags},
                         state=integral, dynamics=dynamics, time=t)
