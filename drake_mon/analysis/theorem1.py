"""Theorem 1 and its proof (Appendix B) as numbers: γ̄_λ, c̄₁…c̄₄, β, η, λ_TC, κ₁, κ₂, the
matrix inequality (32), and the conditions (19), (20).

Given the gains a [1/s²], b [1/s], k [1/s²], the PE constants (μ, T [s]) of condition (9) and
the numbers of vehicles n and leaders n_l, :func:`theorem1` first solves (32) as a semidefinite
program (:mod:`.lmi32`: δ, c̄₃ and β searched, c̄₄ = c̄₃), and then evaluates every constant of
the proof at the (δ, c̄₃, β) that certify the largest λ_TC = δγ̄_λ: κ₁ (36), κ₂ (37), and the
conditions (19), (20). When (32) is infeasible there is no λ_TC and no κ: Theorem 1's proof
does not apply to these gains, and nothing is reported as if it did. (20) also has necessary
conditions that no gain can meet: κ₁ ≥ 1 (κ₁ = ‖S⁻¹‖√(·)‖S‖ ≥ cond S) and κ₂ > 0, so (20)
needs max(‖x_TC(0)‖, γ̈_d,max) < min(γ̇_i,max − γ̇_d,max, γ̈_i,max/(3b + 1));
:attr:`Theorem1.condition_20_reason` says so when they fail. :func:`appendix_b_gains` gives
the proof's own gain choice (a = b/n, k = γ̄_λ/(4bn)). :func:`bound_21` is the bound
‖x_TC(t)‖ ≤ κ₁‖x_TC(0)‖e^{−λ_TC t} + κ₂ sup|γ̈_d|, with x_TC the three-block vector of (35)
(:func:`drake_mon.metrics.x_tc`).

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
10. The bound on V̇ before (32) prints its ‖χ‖² coefficient as c̄₃ − 2(bk/a)c̄₃/γ_λ; with
    2(kb/a)‖P‖ ≤ 2(kb/a)c̄₂ = (kb/a)c̄₃/γ̄_λ it is c̄₃ − (bk/a)c̄₃/γ̄_λ, as in M.
11. k_λ. Appendix B applies Khalil's Lemma 4.14 with k_λ = 1 (c̄₂ = c̄₄/(2γ̄_λ)), i.e.
    ‖Φ(t, τ)‖ ≤ e^{−γ̄_λ(t−τ)} over every interval. A switching graph does not give that: an
    initial φ in the null space of one graph's L̄ does not decay while that graph is in force
    (on the 5-UAV schedule ‖φ(2)‖ = ‖φ(0)‖). The PE condition bounds the contraction over a
    window T, which gives k_λ = e^{γ̄_λT} (:func:`~drake_mon.analysis.lmi32.k_lambda_of`),
    used here in c̄₂ = k_λ²c̄₃/(2γ̄_λ), hence in (32), κ₁, κ₂ and (21).

Figures "as printed" (``lmi_as_printed``, ``lambda_tc_as_printed``) solve (32) with the
paper's printed γ̄_λ (extra 1/T) and k_λ = 1: they are reported beside the corrected ones
wherever the two differ.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.analysis.error_dynamics import paper_coordinates
from drake_mon.analysis.lmi32 import Lmi32, gamma_bar_lambda, k_lambda_of, lmi32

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
    "M: full cross-term coefficients off the diagonal (not halves), kept as printed "
    "(conservative)",
    "V̇ bound: ‖χ‖² coefficient printed c̄₃ − 2(bk/a)c̄₃/γ_λ; 2(kb/a)c̄₂ = (kb/a)c̄₃/γ̄_λ gives "
    "M₁₁ = c̄₃ − (bk/a)c̄₃/γ̄_λ",
    "k_λ = 1 in Khalil's Lemma 4.14 (c̄₂ = c̄₄/(2γ̄_λ)) does not hold for switching graphs (a "
    "null-space initial condition of one graph's L̄ does not decay over that graph's interval); "
    "the PE window gives k_λ = e^{γ̄_λT}, used in c̄₂ = k_λ²c̄₃/(2γ̄_λ), (32), κ₁, κ₂ and (21)",
]


def appendix_b_gains(n: int, b: float, mu: float, T: float) -> dict:
    """The proof's gains: a = b/n and k = γ̄_λ/(4bn) (γ̄_λ evaluated with a = b/n)."""
    a = b / n
    g = gamma_bar_lambda(a, b, n, mu, T)
    return {"a": a, "b": b, "k": g / (4 * b * n)}


@dataclasses.dataclass
class Theorem1:
    """Every constant of Theorem 1 / Appendix B for one set of gains and PE constants.

    The constants that need (32) (c̄₁…c̄₄, β, δ, λ_TC, η, κ₁, κ₂) are None when (32) is
    infeasible."""

    n: int
    n_l: int
    a: float
    b: float
    k: float
    mu: float
    T: float
    gamma_bar_lambda: float
    gamma_bar_lambda_as_printed: float
    k_lambda: float
    """k_λ of Khalil's Lemma 4.14 for the PE switched system, e^{γ̄_λT} (discrepancy 11)."""
    lmi: Lmi32
    """(32) solved: feasibility, the largest λ_TC, its δ, c̄₃, β (see :mod:`.lmi32`)."""
    lmi_as_printed: Lmi32 | None
    """(32) solved with the paper's printed γ̄_λ and k_λ = 1 (the printed-formula figure)."""
    c1: float | None
    c2: float | None
    c3: float | None
    c4: float | None
    beta: float | None
    delta: float | None
    delta_max: float
    """The paper's limit (n_l/n)/(4b) on δ."""
    lambda_tc: float | None
    """λ_TC = δγ̄_λ [1/s], the largest rate (32) certifies."""
    lambda_tc_bound: float
    """Theorem 1's strict upper bound (n_l/n)(1/(4b))γ̄_λ on λ_TC."""
    w_min: float | None
    w_max: float | None
    eta: float | None
    eta_as_printed: float | None
    norm_S: float
    norm_S_inv: float
    kappa1: float | None
    kappa2: float | None
    kappa2_as_printed: float | None
    x0_norm: float
    condition_19: bool
    condition_20: bool
    condition_20_lhs: float
    condition_20_rhs: float | None
    condition_20_reason: str
    """Why (20) fails, or "" when it holds."""
    condition_20_necessary: str
    """"" when (20)'s gain-free necessary condition max(‖x_TC(0)‖, γ̈_d,max) <
    min(γ̇_i,max − γ̇_d,max, γ̈_i,max/(3b + 1)) holds (κ₁ ≥ 1, κ₂ > 0); else why it fails."""

    @property
    def condition_20_impossible(self) -> bool:
        """(20) fails for every a and k (and every δ, c̄₃, β) at this b and these bounds."""
        return bool(self.condition_20_necessary) or not self.condition_19

    @property
    def lmi_32_feasible(self) -> bool:
        return self.lmi.feasible

    def summary(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.summary() if isinstance(v, Lmi32) else (
                v.tolist() if isinstance(v, np.ndarray) else v)
        out["lmi_32_feasible"] = self.lmi_32_feasible
        out["condition_20_impossible"] = self.condition_20_impossible
        printed = self.lmi_as_printed
        out["lmi_32_feasible_as_printed"] = None if printed is None else printed.feasible
        out["lambda_tc_as_printed"] = (None if printed is None or not printed.feasible
                                       else printed.lambda_tc)
        return out


def theorem1(n: int, n_l: int, a: float, b: float, k: float, mu: float, T: float, *,
             gamma_dot_max: float, gamma_ddot_max: float, gamma_dot_d_max: float,
             gamma_ddot_d_max: float, x0_norm: float, leaders=None, delta: float | None = None,
             solver: str = "clarabel", k_lambda: float | None = None,
             as_printed: bool = False) -> Theorem1:
    """Theorem 1's constants for these gains and PE constants (μ, T).

    ``x0_norm`` is ‖x_TC(0)‖ (the three-block error of (35)); ``leaders`` the 0-based leader
    indices (default: the first n_l, the paper's numbering) — only S depends on them.
    ``delta``: evaluate at this δ (c̄₃, β searched); default: the largest δ (32) certifies.
    ``k_lambda``: Khalil's constant (default e^{γ̄_λT}, discrepancy 11; 1 is the paper's).
    ``as_printed``: also solve (32) with the printed γ̄_λ and k_λ = 1 (``lmi_as_printed``).
    """
    leaders = list(range(n_l)) if leaders is None else list(leaders)
    g = gamma_bar_lambda(a, b, n, mu, T)
    g_printed = gamma_bar_lambda(a, b, n, mu, T, as_printed=True)
    k_lam = k_lambda_of(g, T) if k_lambda is None else float(k_lambda)
    res = lmi32(n, n_l, a, b, k, mu, T, delta=delta, solver=solver, k_lambda=k_lam)
    printed = (lmi32(n, n_l, a, b, k, mu, T, solver=solver, as_printed=True) if as_printed
               else None)
    delta_max = n_l / n / (4 * b)
    S = paper_coordinates(n, leaders, a, b, k)
    sv = np.linalg.svd(S, compute_uv=False)
    nS, nSi = float(sv[0]), float(1 / sv[-1])
    c19 = gamma_dot_d_max < gamma_dot_max
    lhs = float(max(x0_norm, gamma_ddot_d_max))
    consts = dict(c1=None, c2=None, c3=None, c4=None, beta=None, delta=None, lambda_tc=None,
                  w_min=None, w_max=None, eta=None, eta_as_printed=None, kappa1=None,
                  kappa2=None, kappa2_as_printed=None)
    rhs = None
    if res.feasible:
        c3 = res.c3
        beta = res.beta
        lam = res.lambda_tc
        c1 = min(c3 / (2 * n), c3 * b / (2 * a * n))
        c2 = k_lam * k_lam * c3 / (2 * g)
        a2k2 = a * a / (k * k)
        w_min = min(c1, beta / 2, a2k2)
        w_max = max(c2, beta / 2, a2k2 * n / n_l)
        eta = beta * math.sqrt(n) + 2 * a2k2 * (n / n_l) * math.sqrt(n - n_l)
        eta_printed = beta * math.sqrt(n) + 2 * a2k2 * math.sqrt(n - n_l) * n_l / n
        kappa1 = nSi * math.sqrt(w_max / w_min) * nS
        kappa2 = nSi * eta / (2 * lam * w_min)
        kappa2_printed = nSi * math.sqrt(w_max / w_min) * eta_printed / (2 * g * w_min)
        consts = dict(c1=c1, c2=c2, c3=c3, c4=c3, beta=beta, delta=res.delta, lambda_tc=lam,
                      w_min=w_min, w_max=w_max, eta=eta, eta_as_printed=eta_printed,
                      kappa1=kappa1, kappa2=kappa2, kappa2_as_printed=kappa2_printed)
        rhs = float(min((gamma_dot_max - gamma_dot_d_max) / (kappa1 + kappa2),
                        gamma_ddot_max / (3 * b * kappa1 + 3 * b * kappa2 + 1)))
    c20 = bool(c19 and rhs is not None and lhs < rhs)
    reasons = []
    if not c19:
        reasons.append(f"(19) fails: γ̇_d,max = {gamma_dot_d_max:g} ≥ γ̇_i,max = "
                       f"{gamma_dot_max:g}")
    necessary = condition_20_for_no_gains(x0_norm, gamma_dot_max, gamma_dot_d_max,
                                          gamma_ddot_d_max) if c19 else ""
    second = gamma_ddot_max / (3 * b + 1)
    if not necessary and lhs >= second:
        necessary = (f"(20) fails for every a, k at b = {b:g}: max(‖x_TC(0)‖, γ̈_d,max) = "
                     f"{lhs:.3g} ≥ γ̈_i,max/(3b + 1) = {second:.3g} (κ₁ ≥ 1, κ₂ > 0)")
    if necessary:
        reasons.append(necessary)
    if not res.feasible:
        reasons.append(f"(32) is infeasible, so there are no κ₁, κ₂: {res.reason}")
    elif not c20 and rhs is not None:
        reasons.append(f"(20) fails at the certifying δ: max(‖x_TC(0)‖, γ̈_d,max) = {lhs:.3g} "
                       f"is not below {rhs:.3g} (κ₁ = {consts['kappa1']:.3g}, "
                       f"κ₂ = {consts['kappa2']:.3g})")
    return Theorem1(n=n, n_l=n_l, a=a, b=b, k=k, mu=mu, T=T, gamma_bar_lambda=g,
                    gamma_bar_lambda_as_printed=g_printed, k_lambda=k_lam, lmi=res,
                    lmi_as_printed=printed, delta_max=delta_max,
                    lambda_tc_bound=delta_max * g, norm_S=nS, norm_S_inv=nSi,
                    x0_norm=float(x0_norm), condition_19=c19, condition_20=c20,
                    condition_20_lhs=lhs, condition_20_rhs=rhs,
                    condition_20_reason="; ".join(reasons) if not c20 else "",
                    condition_20_necessary=necessary, **consts)


def condition_20_for_no_gains(x0_norm: float, gamma_dot_max: float, gamma_dot_d_max: float,
                              gamma_ddot_d_max: float) -> str:
    """Why (19)/(20) fail whatever the gains (a, b, k) and δ, c̄₃, β, or "" if they need not.

    κ₁ ≥ 1 (κ₁ ≥ ‖S‖‖S⁻¹‖), so (20) needs max(‖x_TC(0)‖, γ̈_d,max) < γ̇_i,max − γ̇_d,max."""
    if not gamma_dot_d_max < gamma_dot_max:
        return f"(19) fails: γ̇_d,max = {gamma_dot_d_max:g} ≥ γ̇_i,max = {gamma_dot_max:g}"
    lhs = max(x0_norm, gamma_ddot_d_max)
    if lhs >= gamma_dot_max - gamma_dot_d_max:
        return (f"(20) fails for every gain: max(‖x_TC(0)‖, γ̈_d,max) = {lhs:.3g} ≥ "
                f"γ̇_i,max − γ̇_d,max = {gamma_dot_max - gamma_dot_d_max:.3g} (κ₁ ≥ 1)")
    return ""


def theorem1_for_scenario(scenario, mu: float, T: float, x0_norm: float, **kw) -> Theorem1:
    """:func:`theorem1` with a scenario's n, leaders, gains and bounds at (μ, T)."""
    c = scenario.coordination
    return theorem1(scenario.n, len(scenario.leaders), c.a, c.b, c.k, mu, T,
                    gamma_dot_max=c.gamma_dot_max, gamma_ddot_max=c.gamma_ddot_max,
                    gamma_dot_d_max=c.gamma_dot_d_max, gamma_ddot_d_max=c.gamma_ddot_d_max,
                    x0_norm=x0_norm, leaders=scenario.leaders, **kw)


def theorem1_of_run(log, scenario, x0_norm: float):
    """The PE condition (9) on the graphs a run had, and Theorem 1 at the window T that
    maximizes γ̄_λ: ({"mu", "T", "T_min", "reason"}, Theorem1 or None when μ = 0).

    ``x0_norm``: ‖x_TC(0)‖ of the run (:func:`drake_mon.metrics.x_tc_norm` at t = 0)."""
    from drake_mon.analysis import graphs

    c = scenario.coordination
    period = 1.0 / scenario.network.rate
    sig = graphs.run_signal(log.graph_times, log.graph_adjacency, float(log.t[-1]))
    T_min, reason = graphs.smallest_T(sig, tol=period / 4)
    pe = {"mu": 0.0, "T": None, "T_min": T_min, "reason": reason}
    if T_min is None:
        return pe, None
    T_hi = min(max(20 * period, 4 * T_min), float(log.t[-1] - log.t[0]))
    Ts = graphs.window_grid(period, T_min, T_hi, count=8)
    T, mu, _ = best_T(lambda T: graphs.mu(sig, T), c.a, c.b, scenario.n, Ts)
    if T is None:
        pe["reason"] = "μ(T) = 0 (or undefined) for every window that fits in the record"
        return pe, None
    pe.update(mu=mu, T=T)
    return pe, theorem1_for_scenario(scenario, mu, T, x0_norm)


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
