"""Theorem 1 and its proof (Appendix B) as numbers: γ̄_λ, c̄₁…c̄₄, β, η, λ_TC, κ₁, κ₂, the
matrix inequality (32), and the conditions (19), (20).

Given the gains a [1/s²], b [1/s], k [1/s²], the PE constants (μ, T [s]) of condition (9), the
numbers of vehicles n and leaders n_l, and the choices of Appendix B for what the scenario does
not fix (c̄₃ = k/a, c̄₄ = c̄₃, β = 2c̄₃/γ̄_λ, λ_TC = δγ̄_λ with δ < (n_l/n)/(4b)),
:func:`theorem1` evaluates every constant of the proof and checks (32) by the eigenvalues of
the 3×3 matrix M − 2λ_TC W̄ (W̄ the norm-space bound of W). :func:`appendix_b_gains` gives the
proof's own gain choice (a = b/n, k = γ̄_λ/(4bn)). :func:`bound_21` is the bound
‖x_TC(t)‖ ≤ κ₁‖x_TC(0)‖e^{−λ_TC t} + κ₂ sup|γ̈_d|.

Discrepancies in the paper resolved here (each is also listed in :data:`DISCREPANCIES`):

1. γ̄_λ. Appendix B prints γ̄_λ = (a/b) nμ / (T(1 + (a/b)nT)²). With μ dimensionless (the
   1/(nT) normalization of (9)) that has units 1/s² and, for a constant complete graph
   (μ = 1 for every T), exceeds the true rate (a/b)n of (28) for small T — it cannot be a
   lower bound. The lemma it cites ([33, Lemma 5], as in Xargay et al. 2013) reads
   γ̄_λ = (a/b) nμ / (1 + (a/b)nT)²; used here. The printed value is reported as
   ``gamma_bar_lambda_as_printed``. Theorem 1's rate bound inherits the extra 1/T.
2. W in (31) has (CᵀQᵀCQ)⁻¹, which is not conformable; (CᵀQᵀQC)⁻¹ (as in V̇) is meant.
   Its eigenvalues are n_l/n (once, eigenvector 1) and 1, so a²/k² ≤ … ≤ (a²/k²)(n/n_l).
3. η. The γ̈_d terms of V̇ give η = β√n + 2(a²/k²)‖(CᵀQᵀQC)⁻¹1‖ = β√n + 2(a²/k²)(n/n_l)√(n−n_l).
   The paper prints (n_l/n)√(n−n_l) after (32) and (37), and (n_l/n)√n_l in (33); the
   derivation gives n/n_l (λ_min = n_l/n is inverted) and √(n−n_l) (the length of 1_{n−n_l}).
4. β₁ in (34), (36), (37) is β.
5. c̄₁ = c̄₃/(2n) of (29): Khalil's Theorem 4.14 gives c̄₁ = c̄₃/(2L) with L = (a/b)‖L̄‖ ≤ (a/b)n,
   i.e. c̄₃b/(2an). The paper's value is the same when a = b/n and smaller (so still a valid
   lower bound) when a ≤ b; here c̄₁ = min(c̄₃/(2n), c̄₃b/(2an)).
6. κ₂. From V̇ ≤ −2λ_TC V + η‖x̄‖|γ̈_d| and m‖x̄‖² ≤ V ≤ M̄‖x̄‖², the comparison lemma gives
   ‖x̄(t)‖ ≤ √(M̄/m)‖x̄(0)‖e^{−λ_TC t} + η sup|γ̈_d|/(2λ_TC m), so κ₂ = ‖S⁻¹‖ η/(2λ_TC m).
   (37) prints ‖S⁻¹‖√(M̄/m) η/(2γ̄_λ m) (γ̄_λ for λ_TC); reported as ``kappa2_as_printed``.
7. The χ–ζ cross term of the first bound on V̇ is printed ‖χ‖‖z‖; it is ‖χ‖‖ζ‖ (as in M). The
   ζ² coefficient is printed both 2ab/k and 2kb/a; M uses 2ab/k, which is what
   (a²/k²)·2(kb/a) gives.
8. S: the third block row of S is printed [−(k/a)CᵀQᵀ, 0, I]; with χ = bξ + Qz it is
   [−(k/a)bCᵀQᵀ, −(k/a)CᵀQᵀQ, I] (see :func:`~drake_mon.analysis.error_dynamics.paper_coordinates`).
9. M uses the full cross-term coefficients off the diagonal (not halves); that is conservative
   (M ⪰ 0 implies the exact quadratic form is ⪰ 0), kept as printed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.analysis.error_dynamics import paper_coordinates

DISCREPANCIES = [
    "γ̄_λ: printed with an extra 1/T (units 1/s², exceeds the true rate of (28) for a constant "
    "graph at small T); using (a/b)nμ/(1+(a/b)nT)² of the cited lemma",
    "W (31): (CᵀQᵀCQ)⁻¹ is not conformable; using (CᵀQᵀQC)⁻¹",
    "η: printed with (n_l/n)√(n−n_l) and (33) with (n_l/n)√n_l; the derivation gives "
    "2(a²/k²)(n/n_l)√(n−n_l)",
    "β₁ in (34), (36), (37) read as β",
    "c̄₁ = c̄₃/(2n) (29) taken as min(c̄₃/(2n), c̄₃b/(2an)) (Khalil Thm 4.14 with ‖(a/b)L̄‖ ≤ (a/b)n)",
    "κ₂ (37): the comparison lemma gives ‖S⁻¹‖η/(2λ_TC m), the paper prints "
    "‖S⁻¹‖√(M̄/m)η/(2γ̄_λ m)",
    "V̇ bound: χ–ζ cross term printed as ‖χ‖‖z‖; ζ² coefficient printed both 2ab/k and 2kb/a",
    "S: third block row printed [−(k/a)CᵀQᵀ, 0, I]; with χ = bξ + Qz it is "
    "[−(k/a)bCᵀQᵀ, −(k/a)CᵀQᵀQ, I]",
]


def gamma_bar_lambda(a: float, b: float, n: int, mu: float, T: float,
                     as_printed: bool = False) -> float:
    """γ̄_λ [1/s], the rate bound of φ̇ = −(a/b)L̄φ (28) under (9) (see discrepancy 1)."""
    r = (a / b) * n
    value = r * mu / (1.0 + r * T) ** 2
    return value / T if as_printed else value


def appendix_b_gains(n: int, b: float, mu: float, T: float) -> dict:
    """The proof's gains: a = b/n and k = γ̄_λ/(4bn) (γ̄_λ evaluated with a = b/n)."""
    a = b / n
    g = gamma_bar_lambda(a, b, n, mu, T)
    return {"a": a, "b": b, "k": g / (4 * b * n)}


@dataclasses.dataclass
class Theorem1:
    """Every constant of Theorem 1 / Appendix B for one set of gains and PE constants."""

    n: int
    n_l: int
    a: float
    b: float
    k: float
    mu: float
    T: float
    gamma_bar_lambda: float
    gamma_bar_lambda_as_printed: float
    c1: float
    c2: float
    c3: float
    c4: float
    beta: float
    delta: float
    delta_max: float
    lambda_tc: float
    """λ_TC = δγ̄_λ [1/s], the closed-form rate."""
    lambda_tc_bound: float
    """Theorem 1's strict upper bound (n_l/n)(1/(4b))γ̄_λ on λ_TC."""
    M: np.ndarray
    lmi_32: np.ndarray
    lmi_32_eigenvalues: np.ndarray
    lmi_32_holds: bool
    lambda_32_max: float
    """The largest λ for which the matrix of (32) is PSD with these constants (−inf if none)."""
    w_min: float
    w_max: float
    eta: float
    eta_as_printed: float
    norm_S: float
    norm_S_inv: float
    kappa1: float
    kappa2: float
    kappa2_as_printed: float
    x0_norm: float
    condition_19: bool
    condition_20: bool
    condition_20_lhs: float
    condition_20_rhs: float

    def summary(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


def _m_matrix(n, n_l, a, b, k, c3, g, beta):
    """M of Appendix B (the 3×3 matrix after (33)'s predecessor)."""
    m12 = -(a / b * n * c3 / g + beta * k * b / a + beta * a / b * n)
    m13 = -(b * c3 / g + 2 * b)
    m23 = -beta * b
    return np.array([[c3 - b * k / a * c3 / g, m12, m13],
                     [m12, beta * (b - a / b * n), m23],
                     [m13, m23, 2 * b * a / k]])


def _w_diag(n, n_l, a, k, c3, g, beta):
    """2W̄ / λ: the diagonal that multiplies λ_TC in (32)."""
    return np.array([c3 / g, beta, 2 * a * a / (k * k) * n / n_l])


def theorem1(n: int, n_l: int, a: float, b: float, k: float, mu: float, T: float, *,
             gamma_dot_max: float, gamma_ddot_max: float, gamma_dot_d_max: float,
             gamma_ddot_d_max: float, x0_norm: float, leaders=None,
             delta_fraction: float = 0.99) -> Theorem1:
    """Theorem 1's constants for these gains and PE constants (μ, T).

    ``x0_norm`` is ‖x_TC(0)‖ (the three-block error of (35)); ``leaders`` the 0-based leader
    indices (default: the first n_l, the paper's numbering) — only S depends on them.
    ``delta_fraction``: λ_TC = delta_fraction · (n_l/n)/(4b) · γ̄_λ.
    """
    leaders = list(range(n_l)) if leaders is None else list(leaders)
    g = gamma_bar_lambda(a, b, n, mu, T)
    g_printed = gamma_bar_lambda(a, b, n, mu, T, as_printed=True)
    c3 = k / a
    c4 = c3
    c1 = min(c3 / (2 * n), c3 * b / (2 * a * n))
    c2 = c4 / (2 * g) if g > 0 else math.inf
    beta = 2 * c3 / g if g > 0 else math.inf
    delta_max = n_l / n / (4 * b)
    delta = delta_fraction * delta_max
    lam = delta * g
    bound = delta_max * g
    if g > 0:
        M = _m_matrix(n, n_l, a, b, k, c3, g, beta)
        D = _w_diag(n, n_l, a, k, c3, g, beta)
        lmi = M - lam * np.diag(D)
        eig = np.linalg.eigvalsh(lmi)
        holds = bool(eig[0] >= 0)
        # Largest λ with M − λ diag(D) ⪰ 0.
        if np.linalg.eigvalsh(M)[0] < 0:
            lam32 = -math.inf
        else:
            Dh = np.diag(1 / np.sqrt(D))
            lam32 = float(np.linalg.eigvalsh(Dh @ M @ Dh)[0])
    else:
        M = lmi = np.full((3, 3), np.nan)
        eig = np.full(3, np.nan)
        holds, lam32 = False, -math.inf
    a2k2 = a * a / (k * k)
    w_min = min(c1, beta / 2, a2k2)
    w_max = max(c2, beta / 2, a2k2 * n / n_l)
    eta = beta * math.sqrt(n) + 2 * a2k2 * (n / n_l) * math.sqrt(n - n_l)
    eta_printed = beta * math.sqrt(n) + 2 * a2k2 * math.sqrt(n - n_l) * n_l / n
    S = paper_coordinates(n, leaders, a, b, k)
    sv = np.linalg.svd(S, compute_uv=False)
    nS, nSi = float(sv[0]), float(1 / sv[-1])
    root = math.sqrt(w_max / w_min) if w_min > 0 else math.inf
    kappa1 = nSi * root * nS
    kappa2 = nSi * eta / (2 * lam * w_min) if lam > 0 else math.inf
    kappa2_printed = nSi * root * eta_printed / (2 * g * w_min) if g > 0 else math.inf
    c19 = gamma_dot_d_max < gamma_dot_max
    lhs = max(x0_norm, gamma_ddot_d_max)
    rhs = min((gamma_dot_max - gamma_dot_d_max) / (kappa1 + kappa2),
              gamma_ddot_max / (3 * b * kappa1 + 3 * b * kappa2 + 1))
    return Theorem1(n, n_l, a, b, k, mu, T, g, g_printed, c1, c2, c3, c4, beta, delta,
                    delta_max, lam, bound, M, lmi, eig, holds, lam32, w_min, w_max, eta,
                    eta_printed, nS, nSi, kappa1, kappa2, kappa2_printed, float(x0_norm), c19,
                    bool(c19 and lhs < rhs), float(lhs), float(rhs))


def bound_21(t, x0_norm: float, sup_gamma_ddot_d: float, kappa1: float, kappa2: float,
             rate: float) -> np.ndarray:
    """κ₁‖x_TC(0)‖e^{−λt} + κ₂ sup|γ̈_d| (21)/(35), for an array of times t [s]."""
    t = np.asarray(t, float)
    return kappa1 * x0_norm * np.exp(-rate * t) + kappa2 * sup_gamma_ddot_d


def best_T(mu_of_T, a: float, b: float, n: int, Ts):
    """The T of ``Ts`` that maximizes γ̄_λ = (a/b)nμ(T)/(1+(a/b)nT)²: (T, μ(T), γ̄_λ).

    ``mu_of_T`` is a function T ↦ μ(T). Returns (None, 0, 0) if μ = 0 for every T.
    """
    best = (None, 0.0, 0.0)
    for T in Ts:
        m = mu_of_T(float(T))
        if not (m > 1e-12):
            continue
        g = gamma_bar_lambda(a, b, n, m, float(T))
        if g > best[2]:
            best = (float(T), float(m), g)
    return best
