"""The exact spectrum of a delay system: the delay margin τ* (the smallest delay at which a
characteristic root reaches the imaginary axis, by eigenvalue branches of A₀ + A₁e^{−iθ}) and
the rightmost root at one delay (Chebyshev collocation of the infinitesimal generator);
:mod:`drake_mon.analysis.delay` describes both. Times in s, rates in 1/s.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from drake_mon.analysis.delay.model import DelaySystem, characteristic_residual
from drake_mon.util.threads import one_blas_thread


def _eig(ds: DelaySystem, theta: float) -> np.ndarray:
    return np.linalg.eigvals(ds.A0 + ds.A1 * np.exp(-1j * theta))


def _match(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Index array p with b[p[k]] the continuation of a[k]."""
    _, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return cols


def _refine(ds, lo, hi, lam_lo, lam_hi, iterations=60):
    """The zero of Re λ(θ) along the branch through lam_lo … lam_hi in [lo, hi], by regula
    falsi with the Illinois modification (the bracket kept; a few eigenvalue problems where
    bisection takes ~40): returns (θ, λ there)."""
    f_lo, f_hi = lam_lo.real, lam_hi.real
    side = 0
    theta, lam = 0.5 * (lo + hi), 0.5 * (lam_lo + lam_hi)
    for _ in range(iterations):
        if hi - lo < 1e-14:
            break
        theta = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < theta < hi:
            theta = 0.5 * (lo + hi)
        weight = (theta - lo) / (hi - lo)
        ev = _eig(ds, theta)
        lam = ev[np.argmin(np.abs(ev - (lam_lo + weight * (lam_hi - lam_lo))))]
        if lam.real == 0.0:
            return theta, lam
        if np.sign(lam.real) == np.sign(f_lo):
            lo, lam_lo, f_lo = theta, lam, lam.real
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, lam_hi, f_hi = theta, lam, lam.real
            if side == 1:
                f_lo *= 0.5
            side = 1
        if abs(lam.real) <= 1e-15 * max(1.0, abs(lam)):
            break
    return theta, lam


COARSE = 8
"""Fine θ points per interval of the coarse sweep of :func:`delay_margin`."""

MOTION = 2.0
"""A branch is taken to move at most this times its displacement between two coarse points
within their interval (:func:`delay_margin`: intervals where it could reach the imaginary
axis, or reach it at a higher frequency, are searched on the fine grid)."""


ESTIMATE = 0.05
"""Relative accuracy taken for the delay of a crossing interpolated linearly on the fine grid
(measured: ≤ 1e-4 on verify_50uav's graphs): brackets whose estimate exceeds the smallest
crossing by more are not refined."""


def _branches(ds, thetas, first=None):
    """Eigenvalues at each of ``thetas`` (the first given as ``first`` when known) with each
    column the continuation of the previous one (:func:`_match`)."""
    out = [(_eig(ds, thetas[0]) if first is None else first)]
    for theta in thetas[1:]:
        cur = _eig(ds, theta)
        out.append(cur[_match(out[-1], cur)])
    return out


def _fine_brackets(ds, thetas, first):
    """The brackets of crossings on the fine sweep over ``thetas``: sign changes of Re λ
    along each matched branch with ω > 0, as (the delay θ/ω at the linear interpolation of
    the zero, θ_lo, θ_hi, λ(θ_lo), λ(θ_hi))."""
    brackets = []
    prev = first
    for k in range(1, len(thetas)):
        cur = _eig(ds, thetas[k])
        p = _match(prev, cur)
        for a in range(len(prev)):
            la, lb = prev[a], cur[p[a]]
            if np.sign(la.real) != np.sign(lb.real) and min(la.imag, lb.imag) > 1e-9:
                f = la.real / (la.real - lb.real)
                theta = thetas[k - 1] + f * (thetas[k] - thetas[k - 1])
                brackets.append((theta / (la.imag + f * (lb.imag - la.imag)), thetas[k - 1],
                                 thetas[k], la, lb))
        prev = cur
    return brackets


def _fine_crossings(ds, thetas, first):
    """Every crossing (τ, ω) of the fine sweep over ``thetas``, each refined (:func:`_refine`)."""
    return _refined(ds, _fine_brackets(ds, thetas, first))


def _refined(ds, brackets):
    out = []
    for _, lo, hi, la, lb in brackets:
        theta, lam = _refine(ds, lo, hi, la, lb)
        if lam.imag > 1e-9:
            out.append((theta / lam.imag, float(lam.imag)))
    return out


def _coarse_intervals(ds, thetas):
    """The coarse intervals [c_a, c_b] (indices into ``thetas``, every :data:`COARSE`-th
    point) in which a branch may cross the imaginary axis at ω > 0, each with a lower bound
    θ_a/ω_max on the delay of such a crossing, and the eigenvalues at its first point."""
    marks = list(range(0, len(thetas), COARSE))
    if marks[-1] != len(thetas) - 1:
        marks.append(len(thetas) - 1)
    values = _branches(ds, thetas[marks])
    out = []
    for c in range(len(marks) - 1):
        la, lb = values[c], values[c + 1]
        move = MOTION * np.abs(lb - la)
        near = ((np.minimum(np.abs(la.real), np.abs(lb.real)) <= move)
                | (np.sign(la.real) != np.sign(lb.real)))
        near &= np.maximum(la.imag, lb.imag) + move > 1e-9
        if near.any():
            omega = float(np.max(np.maximum(la.imag, lb.imag)[near] + move[near]))
            out.append((thetas[marks[c]] / omega, marks[c], marks[c + 1],
                        _eig(ds, thetas[marks[c]])))
    return out


def delay_margin(ds: DelaySystem, grid: int = 512) -> dict:
    """The exact delay margin τ* of one graph: the delay system is exponentially stable
    (apart from the shift root s = 0) for 0 ≤ τ < τ* and has a root on the imaginary axis at
    τ*. ``tau_star`` is inf when no root ever crosses, 0 when the undelayed system is not
    stable.

    The eigenvalues of M(θ) are followed on a fine grid of ``grid`` intervals of (0, 2π),
    searched coarse to fine: first every :data:`COARSE`-th point, then the fine points only
    of the coarse intervals where a branch could reach the imaginary axis (its real part
    within :data:`MOTION` times its displacement, or of changing sign), taken in order of the
    smallest delay θ/ω a crossing there could have, until that bound exceeds the smallest
    crossing found; the crossings' brackets are refined (regula falsi) in order of their
    linearly interpolated delays while one could still be the smallest (:data:`ESTIMATE`): the
    fine sweep's τ* without its other crossings. A root crossing at s = 0 (det(A_e + τF) = 0) is found exactly.

    Args:
        ds: the DelaySystem.
        grid: intervals of the fine θ grid over (0, 2π).

    Returns:
        dict: tau_star [s], omega [rad/s] of the crossing (0 for a root crossing at s = 0),
        the crossings refined (τ, ω), smallest first, the residual of the crossing root, and
        the number of coarse intervals searched on the fine grid (``searched``).
    """
    if np.max(np.linalg.eigvals(ds.Ae).real) >= 0.0:
        return {"tau_star": 0.0, "omega": None, "crossings": [], "residual": 0.0,
                "message": "the graph's undelayed error dynamics are not stable"}
    crossings = []
    # A real root through s = 0: det(Ae + τF) = 0 for real τ > 0.
    with np.errstate(all="ignore"):
        w = scipy.linalg.eigvals(ds.Ae, -ds.F)
    for tau in w[np.isfinite(w)]:
        if abs(tau.imag) <= 1e-9 * max(1.0, abs(tau)) and tau.real > 0:
            crossings.append((float(tau.real), 0.0))
    thetas = np.linspace(0.0, 2.0 * np.pi, grid + 1)[1:-1]
    searched, brackets = 0, []
    for bound, a, b, first in sorted(_coarse_intervals(ds, thetas), key=lambda c: c[0]):
        best = min([c[0] for c in crossings] + [(1.0 + ESTIMATE) * e[0] for e in brackets],
                   default=math.inf)
        if bound >= best:
            break
        brackets += _fine_brackets(ds, thetas[a:b + 1], first)
        searched += 1
    # Refined in order of their estimates while one could still be the smallest.
    for bracket in sorted(brackets, key=lambda e: e[0]):
        if crossings and (1.0 - ESTIMATE) * bracket[0] >= min(crossings)[0]:
            break
        crossings += _refined(ds, [bracket])
    if not crossings:
        return {"tau_star": math.inf, "omega": None, "crossings": [], "residual": 0.0,
                "searched": searched}
    crossings.sort()
    tau, omega = crossings[0]
    return {"tau_star": float(tau), "omega": float(omega), "crossings": crossings,
            "residual": characteristic_residual(ds, 1j * omega, tau), "searched": searched}


# --------------------------------------------------------------------------------------
# The exact decay rate (rightmost root) at one delay
# --------------------------------------------------------------------------------------
def _cheb(N: int):
    """Chebyshev points x_j = cos(jπ/N) and the differentiation matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.r_[2.0, np.ones(N - 1), 2.0] * (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    Dm = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    Dm -= np.diag(Dm.sum(axis=1))
    return x, Dm


def rightmost_root(ds: DelaySystem, tau: float, N: int = 24) -> complex:
    """The rightmost characteristic root s ≠ 0 of the delay system at delay τ (exact decay
    rate −Re s), from the spectrum of a Chebyshev collocation of its infinitesimal generator
    with N + 1 nodes on [−τ, 0], refined by Newton's method on det.

    Args:
        ds: the DelaySystem.
        tau: the delay [s].
        N: collocation degree.

    Returns:
        complex: the root [1/s].
    """
    if tau <= 0.0:
        ev = np.linalg.eigvals(ds.Ae)
        return complex(ev[np.argmax(ev.real)])
    nx = len(ds.A0)
    _, Dm = _cheb(N)
    Dm = Dm * (2.0 / tau)  # nodes θ_j = τ(x_j − 1)/2: θ_0 = 0, θ_N = −τ
    G = np.kron(Dm, np.eye(nx))
    G[:nx, :] = 0.0
    G[:nx, :nx] = ds.A0
    G[:nx, -nx:] = ds.A1
    with one_blas_thread():  # a pool of BLAS threads is 20× slower here on a loaded machine
        ev = np.linalg.eigvals(G)
    ev = np.delete(ev, np.argmin(np.abs(ev)))  # the shift root s = 0
    ev = ev[np.abs(ev) < 1e6]
    s = complex(ev[np.argmax(ev.real)])
    return _newton(ds, s, tau)


def _newton(ds, s, tau, iterations=20):
    """Newton on the smallest eigenvalue of the characteristic matrix (polishes a root)."""
    I = np.eye(len(ds.A0))
    for _ in range(iterations):
        M = s * I - ds.A0 - ds.A1 * np.exp(-s * tau)
        dM = I + tau * ds.A1 * np.exp(-s * tau)
        ev, V = np.linalg.eig(M)
        k = np.argmin(np.abs(ev))
        W = np.linalg.inv(V)
        d = (W[k] @ dM @ V[:, k])
        if d == 0:
            break
        step = ev[k] / d
        s = s - step
        if abs(step) < 1e-13 * max(1.0, abs(s)):
            break
    return complex(s)


def exact_rate(ds: DelaySystem, tau: float) -> float:
    """−Re of the rightmost root s ≠ 0 at delay τ [1/s] (> 0: decays)."""
    return -rightmost_root(ds, tau).real
