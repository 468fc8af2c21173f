"""The PacePI block: the leaders' continuous-monitoring pace law (Eq. 23).

The paper writes γ̇_d = 1 + k_p(γ_i − γ_t) + k_i ∫(γ_i − γ_t). With k_p, k_i > 0 that law
speeds up a leader that is already ahead of the target (γ_i > γ_t), which is unstable. This
block uses the stabilizing sign (the paper's form with negative gains):

    e = γ̂_t(t) − γ_i,     u = 1 + k_p e + k_i I,     İ = e,
    v = clamp(u, 1 − γ̇_d,max, 1 + γ̇_d,max)                              (the bound (17))

with conditional integration (İ = 0 while u is saturated and e pushes it further) as
anti-windup. γ̂_t(t) = γ̂_k + r̂_k (t − t_k) extrapolates the leader's latest sensor sample
(TargetTimer's ``gamma_t_sample`` = [γ̂_k, r̂_k, t_k]) at its estimated rate. What the leader
flies, γ̇_d, depends on ``coordination.pace_law``:

* ``"paper"`` — γ̇_d = v, Eq. 23 as printed. γ̂_t is continuous between samples, but at each
  sample the new estimate differs from the extrapolated one, so γ̇_d *jumps* by k_p times
  that difference at every sensor sample: γ̈_d is unbounded there and (18) cannot hold
  (:mod:`drake_mon.metrics.assumptions` reports each jump).
* ``"rate_limited"`` — γ̇_d is a state that follows v through a first-order filter whose
  rate is clipped to (18): d(γ̇_d)/dt = clamp(ω(v − γ̇_d), −γ̈_d,max, γ̈_d,max), γ̇_d(0) = 1,
  ω = ``pace_bandwidth``. γ̇_d is continuous and |γ̈_d| ≤ γ̈_d,max by construction, and it
  stays inside (17) because it only moves towards v, which is.
* ``"feedforward"`` — the rate-limited law with the target's estimated rate fed forward in
  place of Eq. 23's nominal 1: u = r̂_k + k_p e + k_i I (r̂_k the sample's rate, in the
  fleet's virtual time through the warp when replanning), then the same saturation (17),
  anti-windup and rate-limited filter (18). A change of the target's speed reaches γ̇_d as
  soon as the estimator sees it, instead of only through the error it causes; the PI part
  removes what the estimate gets wrong. The followers take the change too: each adds the
  offset o to its χ_I,i in Eq. 13, o following r̄ − 1 (the leaders' mean r̂_k) through the
  same rate-limited filter (:func:`offset_rate`), so the estimate's sample-to-sample noise
  reaches no pace faster than γ̈_d,max. The feedforward enters outside the loop (r̂ depends
  on the target alone), so the loop's poles and margins are those of ``rate_limited``
  (:mod:`drake_mon.analysis.pace_loop`).

One system holds the laws of ``count`` leaders (each its own integral and sample). Ports: in
``gamma`` (the leaders' γ_i, n_l), ``gamma_t_sample`` (3 n_l); out ``gamma_dot_d`` (n_l) and
``saturated`` (n_l: +1 at the upper bound, −1 at the lower, 0 inside), ``state`` (for the
log) and, feedforward, ``rate_offset`` (1: the followers' offset o, :func:`offset_rate`, the
time coordination's ``rate_offset`` input). State: I [s²] (n_l), then, rate-limited, γ̇_d
(n_l), then, feedforward, o (1). :func:`pace_law` and :func:`offset_rate` are scalar-type
generic: the block builds them from symbolic Expressions, the assumption checks and the
benchmark peer evaluate them on numpy arrays.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import (Expression, Formula, Variable, if_then_else, logical_and,
                              logical_or, max as sym_max, min as sym_min)

from drake_mon.systems.block import SymbolicBlock, variables


def measured_target_time(g_hat, rate, t_k, t):
    """The leader's estimate of the target's virtual time at t [s]: its last sample γ̂_k
    (taken at t_k) dead-reckoned at the measured rate r̂_k, γ̂_k + r̂_k (t − t_k). Scalar-type
    generic (floats, numpy arrays, symbolic Expressions): the pace law in the diagram and
    the Replanner's triggers evaluate this one expression."""
    return g_hat + rate * (t - t_k)


PACE_LAWS = ("paper", "rate_limited", "feedforward")
"""The choices of ``coordination.pace_law`` (module docstring)."""


def _symbolic(*xs) -> bool:
    return any(isinstance(x, (Expression, Variable, Formula)) for x in xs)


def _clamp(x, lo, hi):
    if _symbolic(x):
        return sym_min(sym_max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def _where(condition, a, b):
    if _symbolic(condition, a, b):
        return if_then_else(condition, a, b)
    return np.where(condition, a, b)


def _and(p, q):
    return logical_and(p, q) if _symbolic(p, q) else np.logical_and(p, q)


def _or(p, q):
    return logical_or(p, q) if _symbolic(p, q) else np.logical_or(p, q)


def pace_law(gamma, gamma_t, integral, gains, flown=None, rate=None):
    """(γ̇_d, İ, saturation flag, d(γ̇_d)/dt or None) of the stabilizing Eq. 23 for any scalar
    type (symbolic Expressions for the block, floats or numpy arrays for the checks).

    Args:
        gamma: the leader's γ_i [s].
        gamma_t: its estimate γ̂_t of the target's virtual time [s].
        integral: the integral state I [s²].
        gains: a :class:`~drake_mon.scenario.CoordinationConfig`: k_p [1/s], k_i [1/s²],
            γ̇_d,max of (17), γ̈_d,max of (18) [1/s], ``pace_law``, ``pace_bandwidth`` [1/s].
        flown: the rate-limited law's state γ̇_d (None for the paper's law).
        rate: the feedforward law's r̂, the target's estimated rate [–] (only read by
            ``"feedforward"``).

    Returns:
        tuple: (γ̇_d [–], İ [s], +1/−1/0 when u is saturated high/low/not, the rate-limited
        law's d(γ̇_d)/dt [1/s] or None for the paper's law).
    """
    e = gamma_t - gamma
    law = gains.pace_law
    u = (rate if law == "feedforward" else 1.0) + gains.kp * e + gains.ki * integral
    hi, lo = 1.0 + gains.gamma_dot_d_max, 1.0 - gains.gamma_dot_d_max
    v = _clamp(u, lo, hi)
    winding_up = _or(_and(u > hi, e > 0), _and(u < lo, e < 0))
    integral_dot = _where(winding_up, 0.0, e)
    saturated = _where(u > hi, 1.0, _where(u < lo, -1.0, 0.0))
    if law == "paper":
        return v, integral_dot, saturated, None
    limit = gains.gamma_ddot_d_max
    rate = _clamp(gains.pace_bandwidth * (v - flown), -limit, limit)
    return flown, integral_dot, saturated, rate


def follower_rate_offset(rates):
    """r̄ − 1: the leaders' mean estimated rate of the target [–] minus the nominal 1, the
    target that the ``feedforward`` law's follower offset o follows (:func:`offset_rate`).
    Scalar-type generic; ``rates`` (n_l,) or (…, n_l)."""
    if _symbolic(*rates):
        return sum(rates[1:], rates[0]) / len(rates) - 1.0
    return np.mean(np.asarray(rates, float), axis=-1) - 1.0


def offset_rate(offset, rates, gains):
    """ȯ [1/s] of the ``feedforward`` law's follower offset o [–], which every follower adds
    to its pace χ_I,i in Eq. 13 (so the whole fleet, not the leaders alone, takes a change of
    the target's rate; :mod:`drake_mon.analysis.pace_loop`): the leaders' pace filter applied
    to r̄ − 1 (:func:`follower_rate_offset`), ȯ = clamp(ω (r̄ − 1 − o), −γ̈_d,max, γ̈_d,max),
    ω = ``pace_bandwidth``, o(0) = 0. The estimate's noise reaches a follower's pace at no
    more than γ̈_d,max, as the leaders' does through (18). Scalar-type generic."""
    limit = gains.gamma_ddot_d_max
    target = follower_rate_offset(rates)
    return _clamp(gains.pace_bandwidth * (target - offset), -limit, limit)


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
        self.rate_limited = config.pace_law in ("rate_limited", "feedforward")
        t = Variable(name + "/t")
        gamma = variables(name + "/gamma", self.count)
        sample = variables(name + "/gamma_t_sample", 3 * self.count)
        integral = variables(name + "/integral", self.count)
        flown = variables(name + "/gamma_dot_d", self.count) if self.rate_limited else []
        self.feedforward = config.pace_law == "feedforward"
        offset = variables(name + "/rate_offset", 1) if self.feedforward else []
        out, flags, dynamics, filters = [], [], [], []
        for j in range(self.count):
            g_hat, rate, t_k = sample[3 * j:3 * j + 3]
            gamma_dot_d, integral_dot, saturated, pace_rate = pace_law(
                gamma[j], measured_target_time(g_hat, rate, t_k, t), integral[j], config,
                flown[j] if self.rate_limited else None, rate)
            out.append(gamma_dot_d)
            flags.append(saturated)
            dynamics.append(integral_dot)
            if self.rate_limited:
                filters.append(pace_rate)
        outputs = {"gamma_dot_d": out, "saturated": flags,
                   "state": list(integral) + list(flown) + list(offset)}
        if self.feedforward:
            outputs["rate_offset"] = list(offset)
            filters.append(offset_rate(offset[0], list(sample[1::3]), config))
        super().__init__(name, inputs={"gamma": gamma, "gamma_t_sample": sample},
                         outputs=outputs,
                         state=np.concatenate([integral, flown, offset]),
                         dynamics=dynamics + filters, time=t)

    def initial_state(self):
        """I(0) = 0, rate-limited γ̇_d(0) = 1 (the nominal pace) and, feedforward, the
        followers' offset o(0) = 0."""
        return np.concatenate([np.zeros(self.count),
                               np.ones(self.count if self.rate_limited else 0),
                               np.zeros(1 if self.feedforward else 0)])
