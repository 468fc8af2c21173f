"""Communication delay: the exact delay margin per graph and a Lyapunov–Krasovskii certificate.

With a delay τ on every message and continuous delivery (``network.delay``,
:mod:`drake_mon.systems.delivery`), vehicle i forms Σ_{j∈N_i}(γ_i(t) − γ_j(t − τ)): Eq. 13
with delayed neighbour terms. For a fixed graph G it is a linear delay system

    ẋ = A₀ x + A₁ x(t − τ) + B γ̇_d,      x = [γ (n), γ̇ (n), χ_I (followers)],

read, like every analysis here, from the mission's own TimeCoordination block
(:class:`~drake_mon.analysis.error_dynamics.CoordinationModel`): its dynamics with the
``messages`` input replaced by what continuous delivery with a delay puts there (S = A γ^τ,
R = 0, d = A1, t_k = t, with γ^τ fresh variables standing for γ(t − τ)); A₀ and A₁ are the
Jacobians in x and in γ^τ (constant: checked), and A₀ + A₁ is the undelayed A(G).

A common shift of all γ_i changes nothing, so s = 0 is a root of det(sI − A₀ − A₁e^{−sτ}) for
every τ (the mode the error coordinates e = [Qγ; γ̇ − γ̇_d1; χ_I − γ̇_d1] remove). Writing
γ(t − τ) = γ(t) − ∫_{t−τ}^t γ̇ gives the same dynamics in e exactly (no shift mode):

    ė = A_e e + F ∫_{t−τ}^t e(s) ds − τ γ̇_d b,     F = −T_e A₁ D T_e⁺,   b = T_e A₁ v,

with A_e = T_e A(G) T_e⁺ (error_dynamics.py), D the map γ̇ ↦ γ-slots and v the direction
γ = 1. The constant term is the price of an uncompensated delay: at pace γ̇_d each vehicle
sees its neighbours τγ̇_d behind, and the fleet settles at an offset e_∞ = τγ̇_d (A_e +
τF)⁻¹b, not at e = 0 (sampled delivery dead-reckons from the message's stamp and has no such
offset). Stability is that of the homogeneous part, which this module analyses:

* :func:`delay_margin` — the exact τ*(G): the smallest τ > 0 at which a characteristic root
  reaches the imaginary axis. For θ = ωτ ∈ (0, 2π) the eigenvalues of M(θ) = A₀ + A₁e^{−iθ}
  are followed; an eigenvalue iω (ω > 0) of M(θ) is a root at τ = θ/ω. Crossings are located
  by sign changes of Re λ along matched eigenvalue branches on a fine θ grid, searched coarse
  to fine (only the coarse intervals where a branch can reach the axis, in order of the
  smallest delay θ/ω a crossing there could have, until that exceeds the best found), and
  refined by regula falsi; a root crossing at s = 0 (det(A_e + τF) = 0) is found exactly.
* :func:`rightmost_root` — the exact decay rate −max Re s (s ≠ 0) at a given τ, by a Chebyshev
  collocation of the delay system's infinitesimal generator (Breda, Maset & Vermiglio): an
  independent check of τ* (it changes sign there) and the "exact" curve of the figure.
* :func:`lk_certificate` — a delay-dependent Lyapunov–Krasovskii functional for the reduced
  system, common to all graphs given (so valid under arbitrary switching among them) and for a
  time-varying delay 0 ≤ τ(t) ≤ τ̄ with |τ̇| ≤ μ < 1:

      V = [e; w]ᵀP[e; w] + ∫_{t−τ(t)}^t e^{2α(s−t)} eᵀSe ds
          + ∫_{−τ̄}^0 ∫_{t+θ}^t e^{2α(s−t)} eᵀZe ds dθ,            w = ∫_{t−τ(t)}^t e,

  and Jensen's inequality ∫_{t−τ}^t eᵀZe ≥ wᵀZw/τ̄. V̇ + 2αV ≤ ηᵀΦη with η = [e; (1 − τ̇)
  e(t − τ); w]; Φ ≺ 0, P ≻ 0, S, Z ⪰ 0 is an LMI, solved with Drake's MathematicalProgram
  (Clarabel, or SCS). It proves ‖e(t)‖ ≤ c e^{−αt} for every switching sequence of the
  graphs and every such delay. The solver's P, S, Z are re-checked with numpy (eigenvalues of
  Φ and P), never taken on the solver's word.
* :func:`jump_certificate` — a delay per link, 0 ≤ τ_p(t) ≤ τ̄, that may jump at any time
  (a random delay per message, ``network.delay.max``): with γ_j(t − τ_p(t)) the reduced form
  is ė = A_e e + Σ_p F_p ∫_{t−τ_p(t)}^t e (:func:`pair_couplings`, one delayed variable per
  ordered pair in the block), and V = eᵀPe + Σ_p ∫_{−τ̄}^0∫_{t+θ}^t e^{2α(s−t)} eᵀZ_p e, which
  does not depend on the τ_p(t), so their jumps leave it unchanged; Jensen per pair.
* :func:`certified_delay` bisects on τ̄ (at α → 0⁺) for the largest τ̄ certified (either
  functional); and :func:`certified_rate` bisects on α at a given τ̄.

Times in s, rates in 1/s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np
import scipy.linalg
from pydrake.solvers import MathematicalProgram
from pydrake.symbolic import Evaluate, Jacobian
from scipy.optimize import linear_sum_assignment

from drake_mon.analysis.certificates import SymmetricVariable, add_lmi, solve_program
from drake_mon.analysis.error_dynamics import CoordinationModel
from drake_mon.analysis.linalg import distinct
from drake_mon.systems.block import variables
from drake_mon.systems.coordination import continuous_coupling, message_layout
from drake_mon.util.threads import one_blas_thread


MAX_CERTIFIED_STATES = 8
"""verify's LK certificates up to this error dimension (3 vehicles: 7; measured: a 5-vehicle
LMI, 12 states, takes Clarabel seconds a solve here and a bisection dozens of solves); above
it, the exact margins only."""
TIME_VARYING_RATE = 0.5
"""|τ̇| ≤ μ of the time-varying-delay certificate verify reports (chosen: a delay that changes
by at most half a second per second)."""


# --------------------------------------------------------------------------------------
# The delay system of one graph, from the block
# --------------------------------------------------------------------------------------
@dataclasses.dataclass
class DelaySystem:
    """ẋ = A0 x + A1 x(t − τ) (full state) and ė = Ae e + F ∫_{t−τ}^t e (error coordinates)
    for one graph; ``bias`` b of the constant term −τγ̇_d b."""

    A0: np.ndarray
    A1: np.ndarray
    Ae: np.ndarray
    F: np.ndarray
    bias: np.ndarray
    adjacency: np.ndarray


def delay_system(model: CoordinationModel, adjacency) -> DelaySystem:
    """The delay system of ``model``'s TimeCoordination block over the fixed graph
    ``adjacency`` (module docstring).

    Args:
        model: the CoordinationModel (its ``block`` is the simulated law).
        adjacency: (n, n) the graph.

    Returns:
        DelaySystem.
    """
    block, n = model.block, model.n
    A = np.asarray(adjacency, float)
    delayed = variables("gamma_delayed", n)
    subs = continuous_coupling(block, A)
    S = block.input_variables["messages"][message_layout(n)["gamma_sum"]]
    for i in range(n):
        subs[S[i]] = sum((A[i, j] * delayed[j] for j in range(n) if A[i, j] != 0.0),
                         0.0 * block.gamma[i])
    for v in block.input_variables.get("gamma_dot_d", []):
        subs[v] = model.pace + 0.0
    f = np.array([e.Substitute(subs) for e in block.dynamics], dtype=object)
    A0 = np.asarray(Evaluate(Jacobian(f, model.state)), float)  # raises if not constant
    A1 = np.zeros_like(A0)
    A1[:, model.gamma_index] = np.asarray(Evaluate(Jacobian(f, delayed)), float)
    Te, Tp, _, v = model.transforms
    D = np.zeros_like(A0)
    D[model.gamma_index, model.gamma_dot_index] = 1.0
    Ae = Te @ (A0 + A1) @ Tp
    F = -Te @ A1 @ D @ Tp
    return DelaySystem(A0, A1, Ae, F, Te @ A1 @ v, A)


def pair_couplings(model: CoordinationModel, adjacency, pairs=None) -> list:
    """The reduced form with a delay of its own on every link (module docstring, "A delay
    per message"): ė = A_e e + Σ_p F_p ∫_{t−τ_p(t)}^t e, F_p for each ordered pair
    p = (i, j), receiver i hearing γ_j(t − τ_p). Read from the block as :func:`delay_system`,
    with one delayed variable per pair; Σ_p F_p is :func:`delay_system`'s F.

    Args:
        model: the CoordinationModel.
        adjacency: (n, n) the graph.
        pairs: the ordered pairs to return F_p for (default: the graph's links); a pair
            the graph does not link has F_p = 0.

    Returns:
        list of (pair, F_p).
    """
    block, n = model.block, model.n
    A = np.asarray(adjacency, float)
    linked = [(i, j) for i in range(n) for j in range(n) if i != j and A[i, j] != 0.0]
    pairs = linked if pairs is None else [tuple(p) for p in pairs]
    delayed = variables("gamma_pair_delayed", max(len(linked), 1))
    subs = continuous_coupling(block, A)
    S = block.input_variables["messages"][message_layout(n)["gamma_sum"]]
    for i in range(n):
        subs[S[i]] = sum((A[i, j] * delayed[p] for p, (r, j) in enumerate(linked) if r == i),
                         0.0 * block.gamma[i])
    for v in block.input_variables.get("gamma_dot_d", []):
        subs[v] = model.pace + 0.0
    f = np.array([e.Substitute(subs) for e in block.dynamics], dtype=object)
    J = np.asarray(Evaluate(Jacobian(f, delayed[:len(linked)])), float) if linked else None
    Te, Tp, _, _ = model.transforms
    D = np.zeros((len(model.state), len(model.state)))
    D[model.gamma_index, model.gamma_dot_index] = 1.0
    out = []
    for pair in pairs:
        A1 = np.zeros_like(D)
        if pair in linked:
            A1[:, model.gamma_index[pair[1]]] = J[:, linked.index(pair)]
        out.append((pair, -Te @ A1 @ D @ Tp))
    return out


def characteristic_residual(ds: DelaySystem, s: complex, tau: float) -> float:
    """σ_min(sI − A0 − A1 e^{−sτ}) / (1 + ‖A0‖ + ‖A1‖): ~0 at a characteristic root."""
    M = s * np.eye(len(ds.A0)) - ds.A0 - ds.A1 * np.exp(-s * tau)
    scale = 1.0 + np.linalg.norm(ds.A0, 2) + np.linalg.norm(ds.A1, 2)
    return float(np.linalg.svd(M, compute_uv=False)[-1] / scale)


# --------------------------------------------------------------------------------------
# The exact delay margin
# --------------------------------------------------------------------------------------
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


# --------------------------------------------------------------------------------------
# The Lyapunov–Krasovskii certificate
# --------------------------------------------------------------------------------------
@dataclasses.dataclass
class DelayCertificate:
    """A re-checked LK certificate for the constant delay ``tau`` (``mu`` None) or delays
    0 ≤ τ(t) ≤ ``tau`` with |τ̇| ≤ ``mu``, and decay rate ``rate``; ``margin`` =
    −λ_max(Φ)/λ_max(P) over the graphs (> 0: it holds)."""

    tau: float
    rate: float
    mu: float | None
    feasible: bool
    margin: float
    P: np.ndarray | None
    S: np.ndarray | None
    Z: np.ndarray | None
    R: np.ndarray | None
    solver: str
    status: str


def _phi_parts(Ae, F, tau, rate, rate_of_change, wirtinger):
    """The linear maps (P, S, Z, R) ↦ Φ of one graph and one vertex τ̇ = ``rate_of_change``,
    each acting on a stack of basis matrices (k, ·, ·) → (k, 3m, 3m); η = [e; e(t−τ); w]."""
    m = len(Ae)
    I, O = np.eye(m), np.zeros((m, m))
    Pi1 = np.block([[I, O, O], [O, O, I]])
    Pi2 = np.block([[Ae, O, F], [I, -(1.0 - rate_of_change) * I, O]])
    Pd = np.hstack([Ae, O, F])  # ė
    Pa = np.hstack([I, -I, O])  # e − e(t−τ) = ∫ė
    Pb = np.hstack([I, I, -(2.0 / tau) * I])  # Wirtinger's Ω (constant τ)
    decay = math.exp(-2.0 * rate * tau)

    def congruence(L, E, Rm):
        return np.matmul(np.matmul(L.T, E), Rm)

    def of_P(E):
        X = congruence(Pi1, E, Pi2)
        return X + np.transpose(X, (0, 2, 1)) + 2.0 * rate * congruence(Pi1, E, Pi1)

    def place(E, blocks):
        out = np.zeros((E.shape[0], 3 * m, 3 * m))
        for (r, c), w in blocks.items():
            out[:, r * m:(r + 1) * m, c * m:(c + 1) * m] += w * E
        return out

    def of_S(E):
        return place(E, {(0, 0): 1.0, (1, 1): -(1.0 - rate_of_change) * decay})

    def of_Z(E):
        return place(E, {(0, 0): tau, (2, 2): -decay / tau})

    def of_R(E):
        out = tau * congruence(Pd, E, Pd) - (decay / tau) * congruence(Pa, E, Pa)
        if wirtinger:
            out -= (3.0 * decay / tau) * congruence(Pb, E, Pb)
        return out

    return of_P, of_S, of_Z, of_R


def _vertices(mu):
    return [0.0] if mu is None else [-float(mu), float(mu)]


def _phi(Ae, F, tau, rate, mu, P, S, Z, R):
    """Φ at every vertex of τ̇ (numpy)."""
    out = []
    for v in _vertices(mu):
        parts = _phi_parts(Ae, F, tau, rate, v, mu is None)
        out.append(sum(f(X[None])[0] for f, X in zip(parts, (P, S, Z, R))))
    return out


def lk_certificate(systems, tau: float, rate: float = 0.0, mu: float | None = None,
                   solver: str = "auto") -> DelayCertificate:
    """Searches a common LK functional (module docstring) for the graphs of ``systems`` (a
    list of DelaySystem, or of (Ae, F) pairs) and decay rate ``rate``: for the constant delay
    ``tau`` (``mu`` None: Wirtinger's bound on the ė term), or for every delay
    0 ≤ τ(t) ≤ ``tau`` with |τ̇| ≤ ``mu`` < 1 (Jensen's bounds, the LMI at τ̇ = ±μ). The
    answer is re-checked with numpy.

    Returns:
        DelayCertificate (``feasible`` only if the re-check passes).
    """
    pairs = [(s.Ae, s.F) if isinstance(s, DelaySystem) else s for s in systems]
    m = len(pairs[0][0])
    tau = max(float(tau), 1e-9)
    prog = MathematicalProgram()
    P = SymmetricVariable(prog, 2 * m, "P")
    S = SymmetricVariable(prog, m, "S")
    Z = SymmetricVariable(prog, m, "Z")
    R = SymmetricVariable(prog, m, "R")
    add_lmi(prog, [(P, lambda E: E)], -np.eye(2 * m))  # P ⪰ I (scale)
    for X in (S, Z, R):
        add_lmi(prog, [(X, lambda E: E)], np.zeros((m, m)))
    eps = 1e-6
    for Ae, F in pairs:
        for v in _vertices(mu):
            parts = _phi_parts(Ae, F, tau, rate, v, mu is None)
            add_lmi(prog, [(X, lambda E, f=f: -f(E)) for X, f in zip((P, S, Z, R), parts)],
                    -eps * np.eye(3 * m))
    result, name, status = solve_program(prog, solver, 3 * m * len(pairs), eps=1e-9)
    if not result.is_success():
        return DelayCertificate(tau, rate, mu, False, -math.inf, None, None, None, None,
                                name, status)
    values = [X.value(result) for X in (P, S, Z, R)]
    margin = _recheck(pairs, tau, rate, mu, *values)
    return DelayCertificate(tau, rate, mu, margin > 0.0, margin, *values, name, status)


def _recheck(pairs, tau, rate, mu, P, S, Z, R) -> float:
    """−λ_max(Φ)/λ_max(P) over the graphs and vertices, −inf when P ⊁ 0 or S, Z, R ⋡ 0
    (numpy only)."""
    lp = np.linalg.eigvalsh(P)
    if lp[0] <= 0 or any(np.linalg.eigvalsh(X)[0] < -1e-12 * lp[-1] for X in (S, Z, R)):
        return -math.inf
    worst = max(np.linalg.eigvalsh(Phi)[-1] for Ae, F in pairs
                for Phi in _phi(Ae, F, tau, rate, mu, P, S, Z, R))
    return float(-worst / lp[-1])


def jump_graphs(model: CoordinationModel, adjacencies) -> list:
    """(A_e, [F_p]) of each graph over the union of their ordered pairs (F_p = 0 where a
    graph does not link p): what :func:`jump_certificate` takes."""
    mats = [np.asarray(A, float) for A in adjacencies]
    pairs = sorted({(i, j) for A in mats for i, j in zip(*np.nonzero(A)) if i != j})
    return [(delay_system(model, A).Ae, [F for _, F in pair_couplings(model, A, pairs)])
            for A in mats]


def certified_jump_delay(model: CoordinationModel, adjacencies, hi: float,
                         solver: str = "auto") -> float:
    """The largest bound τ̄ ≤ ``hi`` [s] under which :func:`jump_certificate` certifies a
    delay per link that may jump, common to the graphs (0.0: none)."""
    c = certified_delay(jump_graphs(model, adjacencies), hi, mu=math.inf, rel_tol=0.02,
                        lo=0.05, solver=solver)
    return c.tau if c is not None else 0.0


def _jump_phi(Ae, Fs, tau, rate, P, Zs):
    """Φ of the jump-tolerant functional (numpy), η = [e; w_1; …; w_P]."""
    m, k = len(Ae), len(Fs)
    Phi = np.zeros((m * (k + 1), m * (k + 1)))
    Phi[:m, :m] = P @ Ae + Ae.T @ P + 2.0 * rate * P + tau * sum(Zs, np.zeros((m, m)))
    decay = math.exp(-2.0 * rate * tau)
    for p, (F, Z) in enumerate(zip(Fs, Zs), start=1):
        Phi[:m, p * m:(p + 1) * m] = P @ F
        Phi[p * m:(p + 1) * m, :m] = F.T @ P
        Phi[p * m:(p + 1) * m, p * m:(p + 1) * m] = -decay * Z / tau
    return Phi


def jump_certificate(graphs, tau: float, rate: float = 0.0,
                     solver: str = "auto") -> DelayCertificate:
    """An LK functional for a delay of its own on every link that may jump at any time,
    0 ≤ τ_p(t) ≤ ``tau`` (no bound on τ̇: a random delay per message), common to the graphs
    ``graphs`` (a list of (A_e, [F_p]) with the same pairs p in the same order, F_p = 0 where
    a graph does not link p; :func:`pair_couplings`):

        V = eᵀPe + Σ_p ∫_{−τ̄}^0 ∫_{t+θ}^t e^{2α(s−t)} eᵀZ_p e ds dθ.

    V depends on no τ_p(t), so a jump changes nothing; Jensen's ∫_{t−τ̄}^t eᵀZ_p e ≥
    ∫_{t−τ_p}^t eᵀZ_p e ≥ w_pᵀZ_p w_p/τ̄ (w_p = ∫_{t−τ_p(t)}^t e) gives V̇ + 2αV ≤ ηᵀΦη,
    η = [e; w_1; …]; Φ ≺ 0, P ≻ 0, Z_p ⪰ 0 is an LMI (re-checked with numpy). It proves the
    homogeneous reduced system decays at α for every such delay; the constant term −τγ̇_d b
    of an uncompensated delay then stays bounded, it does not vanish.

    Returns:
        DelayCertificate with ``mu`` = inf, ``Z`` the stacked Z_p, ``S`` = ``R`` = None.
    """
    m, k = len(graphs[0][0]), len(graphs[0][1])
    tau = max(float(tau), 1e-9)
    prog = MathematicalProgram()
    P = SymmetricVariable(prog, m, "P")
    Zs = [SymmetricVariable(prog, m, f"Z{p}") for p in range(k)]
    add_lmi(prog, [(P, lambda E: E)], -np.eye(m))  # P ⪰ I (scale)
    for Z in Zs:
        add_lmi(prog, [(Z, lambda E: E)], np.zeros((m, m)))
    size, decay = m * (k + 1), math.exp(-2.0 * rate * tau)

    def place(E, blocks):
        out = np.zeros((E.shape[0], size, size))
        for (r, c), X in blocks.items():
            out[:, r * m:(r + 1) * m, c * m:(c + 1) * m] += X
        return out

    for Ae, Fs in graphs:
        def of_P(E, Ae=Ae, Fs=Fs):
            EA = np.matmul(E, Ae)
            blocks = {(0, 0): EA + np.transpose(EA, (0, 2, 1)) + 2.0 * rate * E}
            for p, F in enumerate(Fs, start=1):
                EF = np.matmul(E, F)
                blocks[(0, p)], blocks[(p, 0)] = EF, np.transpose(EF, (0, 2, 1))
            return -place(E, blocks)

        def of_Z(E, p):
            return -place(E, {(0, 0): tau * E, (p, p): -decay * E / tau})

        add_lmi(prog, [(P, of_P)] + [(Z, lambda E, p=p: of_Z(E, p))
                                      for p, Z in enumerate(Zs, start=1)],
                -1e-6 * np.eye(size))
    result, name, status = solve_program(prog, solver, size * len(graphs), eps=1e-9)
    if not result.is_success():
        return DelayCertificate(tau, rate, math.inf, False, -math.inf, None, None, None, None,
                                name, status)
    Pv, Zv = P.value(result), [Z.value(result) for Z in Zs]
    lp = np.linalg.eigvalsh(Pv)
    margin = -math.inf
    if lp[0] > 0 and all(np.linalg.eigvalsh(Z)[0] >= -1e-12 * lp[-1] for Z in Zv):
        worst = max(np.linalg.eigvalsh(_jump_phi(Ae, Fs, tau, rate, Pv, Zv))[-1]
                    for Ae, Fs in graphs)
        margin = float(-worst / lp[-1])
    return DelayCertificate(tau, rate, math.inf, margin > 0.0, margin, Pv, None,
                            np.array(Zv), None, name, status)


def certified_delay(systems, hi: float, rate: float = 0.0, mu: float | None = None,
                    rel_tol: float = 5e-3, solver: str = "auto",
                    lo: float = 0.01) -> DelayCertificate | None:
    """The largest τ̄ ≤ ``hi`` (e.g. the smallest τ* of the graphs) that the LK functional
    certifies at decay ``rate``: (1 − rel_tol)·hi if it is certified, else a bisection (on
    log τ̄) down to ``lo``·hi; None when even that fails. ``mu`` = inf: a delay per link
    that may jump (:func:`jump_certificate`, ``systems`` its graphs).

    Returns:
        the certificate at the largest certified τ̄.
    """
    if mu == math.inf:  # a delay per link that may jump: systems are jump_certificate's
        def certify(tau):
            return jump_certificate(systems, tau, rate, solver)
    else:
        def certify(tau):
            return lk_certificate(systems, tau, rate, mu, solver)
    first = certify((1.0 - rel_tol) * hi)
    if first.feasible:
        return first
    lo = lo * hi
    best = certify(lo)
    if not best.feasible:
        return None
    hi = (1.0 - rel_tol) * hi
    while hi - lo > rel_tol * hi:
        mid = math.sqrt(lo * hi)
        c = certify(mid)
        if c.feasible:
            lo, best = mid, c
        else:
            hi = mid
    return best


def certified_rate(systems, tau: float, hi: float, mu: float | None = None,
                   fractions=(0.9, 0.75, 0.5, 0.25, 0.1),
                   solver: str = "auto") -> float:
    """The largest decay rate α ≤ ``hi`` [1/s] the LK functional certifies at delay bound τ̄,
    from a ladder of fractions of ``hi`` (e.g. the exact rate, which no certificate exceeds):
    the first of ``fractions`` that is certified, times ``hi`` (0.0 when none)."""
    for f in fractions:
        if lk_certificate(systems, tau, f * hi, mu, solver).feasible:
            return f * hi
    return 0.0


# --------------------------------------------------------------------------------------
# A scenario's delay margin (what verify reports)
# --------------------------------------------------------------------------------------
def graph_margins(model, adjacencies, names, solver: str = "auto",
                  rel_tol: float = 5e-3, certify: bool = True) -> list[dict]:
    """τ*, τ_cert (constant delay, Wirtinger) and their ratio for each graph; graphs that a
    permutation of the followers (or of the leaders) maps onto an earlier one share its
    values (their delay systems are orthogonally similar).

    Returns:
        list of dicts: edges, connected, tau_star, omega, crossing_residual,
        exact_rate_below/above (at 0.95/1.05 τ*, the independent check), tau_cert, ratio
        and the DelaySystem under "system".
    """
    from drake_mon.analysis import graphs

    out = []
    for A in adjacencies:
        ds = delay_system(model, A)
        entry = {"edges": _edges(A, names), "connected": len(graphs.components(A)) == 1,
                 "system": ds}
        twin = next((e for e in out if _isomorphic(A, e["system"].adjacency, model.leaders)),
                    None)
        if twin is not None:
            entry.update({k: v for k, v in twin.items() if k not in entry})
        elif entry["connected"]:
            dm = delay_margin(ds)
            tau_star = dm["tau_star"]
            entry.update(tau_star=tau_star, omega=dm["omega"], crossing_residual=dm["residual"])
            if math.isfinite(tau_star) and tau_star > 0 and certify:  # (the cross-check)
                entry["exact_rate_below"] = exact_rate(ds, 0.95 * tau_star)
                entry["exact_rate_above"] = exact_rate(ds, 1.05 * tau_star)
            if math.isfinite(tau_star) and tau_star > 0 and certify:
                c = certified_delay([ds], tau_star, rel_tol=rel_tol, solver=solver)
                entry["tau_cert"] = c.tau if c is not None else 0.0
                entry["ratio"] = entry["tau_cert"] / tau_star
                entry["certificate"] = c
        out.append(entry)
    return out


def _isomorphic(A, B, leaders) -> bool:
    """Whether a permutation that maps leaders to leaders maps graph A onto B (n ≤ 7)."""
    import itertools

    n = len(A)
    if n > 7 or sorted(A.sum(axis=0)) != sorted(B.sum(axis=0)):
        return bool(np.array_equal(A, B))
    lead = set(leaders)
    for p in itertools.permutations(range(n)):
        if all((p[i] in lead) == (i in lead) for i in range(n)) and \
                np.array_equal(A[np.ix_(p, p)], B):
            return True
    return False


CURVE_FRACTIONS = (0.01, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
"""The delays of ``curve`` as fractions of τ_cert: from next to no delay (the certificate
needs τ > 0) to τ_cert, denser near it, where the rate falls to 0."""


def delay_analysis(scenario, solver: str = "auto",
                   curve_fractions=CURVE_FRACTIONS) -> dict:
    """The delay margin of a scenario's network at its coordination gains: the exact τ* and
    the certified τ_cert of each graph of the schedule, the certificate common to the
    schedule's graphs (arbitrary switching among them), and the decay rate against τ (exact:
    the slowest graph's rightmost root; certified: the common functional's rate).

    Returns:
        dict (floats, lists and strings only).
    """
    from drake_mon.analysis import graphs
    from drake_mon.analysis.error_dynamics import model_for

    with one_blas_thread():
        return _delay_analysis(scenario, solver, curve_fractions)


BACKGROUND_STATES = 40
"""Networks of at least this many error states have their :func:`delay_analysis` begun in a
forked process by :func:`start_delay_analysis` (verify's other steps go on meanwhile on the
second core); smaller ones take less than a process's start."""


_FORKED = None
"""(scenario, solver) of the analysis being forked (a Scenario does not pickle: the pool's
process reads it from its copy of this module)."""


def _forked_analysis() -> dict:
    return delay_analysis(*_FORKED)


class StartedAnalysis:
    """:func:`delay_analysis` of one scenario, running in a forked process or (``pool``
    None) computed when :meth:`result` is first called."""

    def __init__(self, scenario, solver, pool=None):
        self._args, self._pool, self._value = (scenario, solver), pool, None
        self._pending = (pool.apply_async(_forked_analysis) if pool is not None else None)

    def result(self) -> dict:
        """The analysis's dict (the same, bit for bit, wherever it ran)."""
        if self._value is None:
            if self._pending is not None:
                try:
                    self._value = self._pending.get()
                finally:
                    self.cancel()
            else:
                self._value = delay_analysis(*self._args)
        return self._value

    def cancel(self) -> None:
        """Ends the process (if any) without waiting for it."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = self._pending = None


def start_delay_analysis(scenario, n_error: int, solver: str = "auto") -> StartedAnalysis:
    """:func:`delay_analysis` begun: in a forked process when the error dimension ``n_error``
    is at least :data:`BACKGROUND_STATES`, the machine has two cores or more and this process
    may fork (not a daemonic pool worker); else computed on :meth:`StartedAnalysis.result`."""
    import multiprocessing
    import os

    global _FORKED
    if (n_error < BACKGROUND_STATES or (os.cpu_count() or 1) < 2
            or "fork" not in multiprocessing.get_all_start_methods()
            or multiprocessing.current_process().daemon):
        return StartedAnalysis(scenario, solver)
    _FORKED = (scenario, solver)
    try:
        pool = multiprocessing.get_context("fork").Pool(1)
    except OSError:
        return StartedAnalysis(scenario, solver)
    finally:
        _FORKED = None
    return StartedAnalysis(scenario, solver, pool)


def _delay_analysis(scenario, solver, curve_fractions):
    from drake_mon.analysis import graphs
    from drake_mon.analysis.error_dynamics import model_for

    start = time.perf_counter()
    model = model_for(scenario)
    net = scenario.network
    schedule = distinct(graphs.schedule_signal(net, scenario.names).adjacency)
    certify = model.n_error <= MAX_CERTIFIED_STATES
    per_graph = graph_margins(model, schedule, scenario.names, solver, certify=certify)
    flown = float(net.delay.bound)
    out = {"model": "continuous delivery: the neighbours' γ_j(t − τ) (drake_mon.analysis.delay)",
           "delay_flown": flown,
           "delay_distribution": net.delay.law if net.delay.random else None,
           "graphs": [{k: v for k, v in e.items() if k not in ("system", "certificate")}
                      for e in per_graph]}
    connected = all(e["connected"] for e in per_graph)
    finite = [e["tau_star"] for e in per_graph if math.isfinite(e.get("tau_star", math.inf))]
    if not connected or not finite:
        out.update(tau_star=min(finite, default=None), tau_cert=0.0, ratio=None,
                   inside_certified_margin=flown == 0.0,
                   message=("a graph of the schedule is disconnected: no delay is certified "
                            "under arbitrary switching" if not connected else
                            "no graph of the schedule has a finite delay margin"))
        out["seconds"] = time.perf_counter() - start
        return out
    systems = [e["system"] for e in per_graph]
    hi = min(finite)
    if not certify:
        out.update(tau_star=hi, tau_cert=None, ratio=None,
                   inside_certified_margin=flown == 0.0,
                   message=f"error dimension {model.n_error} > {MAX_CERTIFIED_STATES}: exact "
                           "margins only, no LK certificate")
        out["seconds"] = time.perf_counter() - start
        return out
    if len(systems) == 1:
        c = per_graph[0].get("certificate")
    else:
        c = certified_delay(systems, hi, solver=solver)
    out.update(tau_star=hi, tau_cert=c.tau if c is not None else 0.0,
               certificate_margin=c.margin if c is not None else None,
               solver=c.solver if c is not None else None)
    out["ratio"] = out["tau_cert"] / hi
    tv = certified_delay(systems, hi, mu=TIME_VARYING_RATE, rel_tol=0.05, lo=0.1,
                         solver=solver)
    out["tau_cert_time_varying"] = tv.tau if tv is not None else 0.0
    out["time_varying_rate"] = TIME_VARYING_RATE
    out["tau_cert_jumping"] = certified_jump_delay(model, schedule, hi, solver)
    out["inside_certified_margin"] = bool(flown <= out["tau_cert"])
    out["exact_rate_flown"] = min(exact_rate(ds, flown) for ds in systems)
    taus = np.asarray(curve_fractions, float) * out["tau_cert"] if c is not None else []
    exact = [min(exact_rate(ds, t) for ds in systems) for t in taus]
    out["curve"] = {"tau": [float(t) for t in taus], "exact_rate": exact,
                    "certified_rate": [certified_rate(systems, t, max(x, 1e-6), solver=solver)
                                       for t, x in zip(taus, exact)]}
    out["seconds"] = time.perf_counter() - start
    return out


def _edges(A, names) -> list:
    i, j = np.nonzero(np.triu(A))
    return [[names[a], names[b]] for a, b in zip(i, j)]


# --------------------------------------------------------------------------------------
# What a run's verdict says about the delay it flew
# --------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _margins_of(n, leaders, gains, schedule_key, names, solver, jumping=False):
    from drake_mon.scenario import CoordinationConfig

    model = CoordinationModel(n, list(leaders), CoordinationConfig(**dict(gains)))
    mats = [np.array(m, float).reshape(n, n) for m in schedule_key]
    certify = model.n_error <= MAX_CERTIFIED_STATES
    with one_blas_thread():
        per_graph = graph_margins(model, mats, list(names), solver, certify=certify)
        connected = all(e["connected"] for e in per_graph)
        finite = [e["tau_star"] for e in per_graph
                  if math.isfinite(e.get("tau_star", math.inf))]
        if not connected or not finite:
            return {"tau_star": min(finite, default=None), "tau_cert": 0.0}
        if not certify:
            return {"tau_star": min(finite), "tau_cert": None}
        if len(per_graph) == 1:
            c = per_graph[0].get("certificate")
        else:
            c = certified_delay([e["system"] for e in per_graph], min(finite), solver=solver)
        out = {"tau_star": min(finite), "tau_cert": c.tau if c is not None else 0.0}
        if jumping:
            out["tau_cert_jumping"] = certified_jump_delay(model, mats, min(finite), solver)
    return out


def margin_summary(scenario, solver: str = "auto", jumping: bool = False) -> dict:
    """τ* (the smallest over the schedule's graphs) and τ_cert (common to them, constant
    delay) of a scenario's network at its gains; with ``jumping`` also τ_cert,jump (a delay
    per link that may jump, :func:`jump_certificate`); cached per fleet, gains and schedule
    (a campaign evaluates many runs of one network).

    Returns:
        dict: tau_star [s] (None: no connected graph with a finite margin), tau_cert [s],
        tau_cert_jumping [s] (with ``jumping``, when certified at all).
    """
    from drake_mon.analysis import graphs

    net = scenario.network
    schedule = distinct(graphs.schedule_signal(net, scenario.names).adjacency)
    gains = tuple(sorted(dataclasses.asdict(scenario.coordination).items()))
    key = tuple(tuple(np.asarray(A, float).ravel().tolist()) for A in schedule)
    return dict(_margins_of(scenario.n, tuple(scenario.leaders), gains, key,
                            tuple(scenario.names), solver, bool(jumping)))


def delay_section(scenario) -> dict | None:
    """The delay flown against the delay margin of the scenario's network (None without
    a delay): a run's ``metrics["delay"]``. A random delay per message is judged by its
    bound ``max`` (``random`` true, its ``distribution``)."""
    config = scenario.network.delay
    tau = config.bound
    if tau == 0.0 and not config.random:
        return None
    m = margin_summary(scenario, jumping=config.random)
    jump = m.pop("tau_cert_jumping", None)
    out = {"delay": tau, "delivery": scenario.network.delivery, **m,
           "inside_certified_margin": bool(m["tau_cert"] is not None and tau <= m["tau_cert"]),
           "below_exact_margin": bool(m["tau_star"] is not None and tau < m["tau_star"])}
    if config.random:
        out.update(random=True, distribution=config.law, mean=config.mean,
                   tau_cert_jumping=jump,
                   inside_jumping_margin=bool(jump is not None and tau <= jump))
    return out


def delay_phrase(section: dict | None) -> str:
    """The verdict's words about the delay (empty without one).

    A random delay per message is compared by its bound with the margins of a *constant*
    delay (τ_k ≤ max < τ_cert: every constant delay the messages could have is certified)
    and with τ_cert,jump, the bound :func:`jump_certificate` certifies for a delay per link
    that jumps — what a random delay is, in the continuous-delivery model these margins are
    of (sampled delivery dead-reckons and is another system, as the phrase says)."""
    if section is None:
        return ""
    tau, cert, star = section["delay"], section["tau_cert"], section["tau_star"]
    margins = ("no delay margin (a graph of the schedule is disconnected)" if star is None
               else f"τ* = {star:.3g} s, not certified (fleet too large for the LMI)"
               if cert is None else f"τ_cert = {cert:.3g} s, τ* = {star:.3g} s")
    model = "" if section["delivery"] == "continuous" else \
        " (margins of the continuous-delivery model; sampled messages are dead-reckoned)"
    if section.get("random"):
        jump = section.get("tau_cert_jumping")
        where = ("inside the certified constant-delay margin"
                 if section["inside_certified_margin"]
                 else "beyond the exact constant-delay margin"
                 if not section["below_exact_margin"]
                 else "below the exact but not the certified constant-delay margin")
        law = section["distribution"] + (f", mean {section['mean']:.3g} s before truncation"
                                          if section.get("mean") is not None else "")
        head = (f"random delay per message 0 ≤ τ_k ≤ {tau:.3g} s ({law}) "
                f"flown (beyond the paper's assumption 2): its bound is {where} ({margins})")
        if jump is None:
            return head + "; a delay that jumps from message to message is not certified" \
                + model
        covered = ("inside" if section["inside_jumping_margin"] else "outside")
        return (f"{head}, and {covered} the margin certified for a delay per link that "
                f"jumps (τ_cert,jump = {jump:.3g} s){model}")
    where = ("inside the certified delay margin" if section["inside_certified_margin"]
             else "beyond the exact delay margin" if not section["below_exact_margin"]
             else "outside the certified delay margin")
    return f"delay τ = {tau:.3g} s flown (beyond the paper's assumption 2): {where} " \
           f"({margins}){model}"


# --------------------------------------------------------------------------------------
# The coordination loop alone, delayed (for the checks against simulation)
# --------------------------------------------------------------------------------------
def simulate_coordination(scenario, *, delay, delivery: str = "continuous",
                          t_end: float = 60.0, pace: float = 1.0, gamma0=None,
                          accuracy: float = 1e-9, log_period: float = 0.05, delays=None):
    """The mission's coordination loop on its own: TimeCoordination and the NetworkDelivery
    of the scenario's network (its schedule and dropouts, ``delivery``, the given ``delay``),
    with the leaders' γ̇_d held at ``pace`` (no sensor, no PacePI, no UAVs), simulated by
    Drake's error-controlled RK3 at ``accuracy``. ``delay``: τ [s] or a ``DelayConfig``
    (a random delay drawn with the scenario's seed); ``delays``: the messages' delays
    instead of the draws (:class:`~drake_mon.systems.delivery.NetworkDelivery`).

    Returns:
        tuple: (t (K,), x (K, nx) the block's state [γ, γ̇, χ_I], e (K, n_error) the error
        coordinates, the CoordinationModel).
    """
    from pydrake.systems.analysis import (ApplySimulatorConfig, Simulator,
                                          SimulatorConfig)
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

    from drake_mon.analysis.error_dynamics import model_for
    from drake_mon.systems.coordination import TimeCoordination
    from drake_mon.systems.delivery import NetworkDelivery
    from drake_mon.systems.network import GraphProcess

    model = model_for(scenario)
    n = scenario.n
    builder = DiagramBuilder()
    timing = TimeCoordination("coordination", n, scenario.leaders,
                              scenario.coordination).add_to(builder)
    network = GraphProcess(scenario.network, scenario.names, scenario.random_seed)
    net = NetworkDelivery("network", network, t_end, delivery, delay,
                          seed=scenario.random_seed, delays=delays).add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), net.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), net.GetInputPort("gamma_dot"))
    builder.Connect(net.GetOutputPort("messages"), timing.GetInputPort("messages"))
    if scenario.leaders:
        source = builder.AddSystem(ConstantVectorSource(np.full(len(scenario.leaders), pace)))
        builder.Connect(source.get_output_port(), timing.GetInputPort("gamma_dot_d"))
    sink = builder.AddSystem(VectorLogSink(len(model.state), log_period))
    state = timing.GetOutputPort("gamma"), timing.GetOutputPort("gamma_dot")
    from pydrake.systems.primitives import Multiplexer
    sizes = [n, n] + ([len(model.followers)] if model.followers else [])
    mux = builder.AddSystem(Multiplexer(sizes))
    builder.Connect(state[0], mux.get_input_port(0))
    builder.Connect(state[1], mux.get_input_port(1))
    if model.followers:
        builder.Connect(timing.GetOutputPort("chi_I"), mux.get_input_port(2))
    builder.Connect(mux.get_output_port(0), sink.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta3",
                                         accuracy=accuracy, max_step_size=0.05,
                                         use_error_control=True), simulator)
    context = simulator.get_mutable_context()
    g0 = np.array([v.initial_gamma for v in scenario.vehicles], float) if gamma0 is None \
        else np.asarray(gamma0, float)
    timing.set_state(diagram.GetMutableSubsystemContext(timing.system, context),
                     timing.initial_state(g0))
    net.set_initial(diagram.GetMutableSubsystemContext(net.system, context), g0, np.ones(n))
    simulator.AdvanceTo(t_end)
    log = sink.FindLog(context)
    t, x = log.sample_times().copy(), log.data().T.copy()
    Te, _, g, _ = model.transforms
    e = x @ Te.T - pace * g
    return t, x, e, model


def settled_error(ds: DelaySystem, tau: float, pace: float = 1.0) -> np.ndarray:
    """e_∞ = τγ̇_d (A_e + τF)⁻¹ b: where the error coordinates of a fixed graph settle under
    a constant delay τ and pace γ̇_d (continuous delivery; module docstring)."""
    return tau * pace * np.linalg.solve(ds.Ae + tau * ds.F, ds.bias)
