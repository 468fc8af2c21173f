"""The matrix inequality (32) of Appendix B as a semidefinite program (Drake MathematicalProgram).

Appendix B bounds V̇ of V = χᵀPχ + (β/2)zᵀz + (a²/k²)ζᵀ(CᵀQᵀQC)⁻¹ζ (31) by −yᵀMy, y = (‖χ‖,
‖z‖, ‖ζ‖), and V by yᵀW̄y with W̄ = diag(c̄₂, β/2, (a²/k²)(n/n_l)); (32) asks

    M(c̄₃, β) − λ_TC D(c̄₃, β) ⪰ 0,        D = 2W̄ = diag(c̄₃/γ̄_λ, β, 2(a²/k²)(n/n_l)),     (32)

with c̄₂ = k_λ²c̄₃/(2γ̄_λ) (c̄₄ = c̄₃, see below; k_λ = e^{γ̄_λT} of :func:`k_lambda_of`, the
paper's k_λ = 1 with ``k_lambda=1``: in M and D below γ̄_λ stands for γ̄_λ/k_λ²) and

    M = [[c̄₃ − (bk/a)c̄₃/γ̄_λ,  −((a/b)nc̄₃/γ̄_λ + βkb/a + β(a/b)n),  −(bc̄₃/γ̄_λ + 2b)],
         [        ·          ,          β(b − (a/b)n)            ,         −βb      ],
         [        ·          ,                 ·                 ,        2ab/k     ]].

Given the network's (n, n_l, μ, T) and the gains (a, b, k), the paper leaves these scalars free
and this module searches all of them:

* δ (λ_TC = δγ̄_λ): by bisection on λ. For fixed λ the inequality is affine in (c̄₃, β), and
  D ⪰ 0, so the set of feasible λ is an interval [0, λ*]: bisection finds λ* (a generalized
  eigenvalue problem; λ multiplies c̄₃ and β, so no change of variables makes it jointly
  linear).
* c̄₃ > 0 and β > 0: M and D are affine in them, so at each trial λ they are the decision
  variables of one small SDP (Clarabel by default): maximize t subject to
  Σ(c̄₃, β) ⪰ tI after a fixed diagonal congruence that balances the entries, c̄₃, β ≥ 0.
  The paper's own choice (c̄₃ = k/a, β = 2c̄₃/γ̄_λ) is one point of this set
  (:func:`paper_choice`).
* c̄₄: not searched — it enters only through c̄₂ = c̄₄/(2γ_λ) ≥ c̄₃/(2γ_λ) (c̄₄ ≥ c̄₃ bounds the
  Q(t) of Khalil's Theorem 4.14 from above), and a larger c̄₂ makes M₁₁ smaller, |M₁₂|, |M₁₃|
  and D₁₁ larger: c̄₄ = c̄₃ (the paper's choice) is optimal.
* not free: the ζ weight a²/k² is part of the paper's V (31), and γ̄_λ is the rate bound of
  (28) under (9); they are inputs here.

Nothing is taken on the solver's word. A trial counts as feasible only when the returned
(c̄₃, β) re-checked with numpy prove it: the largest λ they prove is the smallest generalized
eigenvalue of (M, D), computed exactly (:func:`rate_of`). Infeasibility above the bracket is
backed by a Farkas certificate Z ⪰ 0 with ⟨Z, Σ₀⟩ < 0 and ⟨Z, Σ_c̄₃⟩, ⟨Z, Σ_β⟩ ≤ 0 (then
⟨Z, M − λD⟩ < 0 for every c̄₃, β ≥ 0, and for every larger λ since ⟨Z, D⟩ ≥ 0), found by the
dual SDP and re-checked with numpy (:func:`farkas_certificate`). Necessary conditions read off
the diagonal give the bracket and, when they fail, the reason in plain words:
λ ≤ γ̄_λ − bk/a (M₁₁), λ ≤ b − (a/b)n (M₂₂), λ ≤ (bk/a)(n_l/n) (M₃₃).

Units: a [1/s²], b [1/s], k [1/s²] (as in :mod:`.theorem1`); λ_TC and γ̄_λ [1/s].
``drake-mon lmi32`` is the command line (:mod:`drake_mon.commands.lmi32`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_mon.analysis.certificates import SymmetricVariable, add_lmi, bisect_rate, solve_program


def gamma_bar_lambda(a: float, b: float, n: int, mu: float, T: float,
                     as_printed: bool = False) -> float:
    """γ̄_λ [1/s], the rate bound of φ̇ = −(a/b)L̄φ (28) under (9) (see theorem1 discrepancy 1)."""
    r = (a / b) * n
    value = r * mu / (1.0 + r * T) ** 2
    return value / T if as_printed else value


def k_lambda_of(gamma_bar: float, T: float) -> float:
    """k_λ = e^{γ̄_λT} ≥ 1: the constant of ‖Φ(t, τ)‖ ≤ k_λe^{−γ̄_λ(t−τ)} for φ̇ = −(a/b)L̄(t)φ
    (28) under the PE condition (9).

    (9) bounds the contraction over one window: ‖Φ(t + T, t)‖ ≤ √(1 − 2γ̄_λT) ≤ e^{−γ̄_λT}
    (the cited lemma), and L̄(t) ⪰ 0 makes Φ non-expansive, ‖Φ(t, τ)‖ ≤ 1. For t − τ = mT + r
    (0 ≤ r < T): ‖Φ(t, τ)‖ ≤ e^{−γ̄_λmT} ≤ e^{γ̄_λT}e^{−γ̄_λ(t−τ)}. k_λ = 1 (the paper) would
    need decay over every interval, which a switching graph does not give: an initial φ in
    the null space of one graph's L̄ does not move while that graph is in force."""
    return float(math.exp(gamma_bar * T)) if gamma_bar > 0 else 1.0


@dataclasses.dataclass(frozen=True)
class Lmi32Terms:
    """M = c̄₃Mc + βMb + M0 and D = c̄₃Dc + βDb + D0 (the diagonal that multiplies λ in (32))."""

    Mc: np.ndarray
    Mb: np.ndarray
    M0: np.ndarray
    Dc: np.ndarray
    Db: np.ndarray
    D0: np.ndarray

    def M(self, c3: float, beta: float) -> np.ndarray:
        return c3 * self.Mc + beta * self.Mb + self.M0

    def D(self, c3: float, beta: float) -> np.ndarray:
        return c3 * self.Dc + beta * self.Db + self.D0

    def matrix(self, c3: float, beta: float, lam: float) -> np.ndarray:
        """The matrix of (32), M − λD, at (c̄₃, β, λ)."""
        return self.M(c3, beta) - lam * self.D(c3, beta)

    def pencil(self, lam: float):
        """(Σ₀, Σ_c̄₃, Σ_β): M − λD = Σ₀ + c̄₃Σ_c̄₃ + βΣ_β."""
        return (self.M0 - lam * self.D0, self.Mc - lam * self.Dc, self.Mb - lam * self.Db)


def lmi32_terms(n: int, n_l: int, a: float, b: float, k: float, g: float,
                k_lambda: float = 1.0) -> Lmi32Terms:
    """The affine pieces of M and D of (32) for γ̄_λ = g (M as printed, see theorem1 item 7).

    ``k_lambda`` is the constant of Khalil's Lemma 4.14 (‖Φ(t, τ)‖ ≤ k_λe^{−γ̄_λ(t−τ)}): every
    g below comes from c̄₂ = k_λ²c̄₄/(2γ̄_λ) with c̄₄ = c̄₃, so it is g/k_λ² (the paper: k_λ = 1).
    """
    g = g / (k_lambda * k_lambda)
    p = a / b * n
    Mc = np.array([[1.0 - b * k / (a * g), -p / g, -b / g],
                   [-p / g, 0.0, 0.0],
                   [-b / g, 0.0, 0.0]])
    q = -(k * b / a + p)
    Mb = np.array([[0.0, q, 0.0],
                   [q, b - p, -b],
                   [0.0, -b, 0.0]])
    M0 = np.array([[0.0, 0.0, -2.0 * b],
                   [0.0, 0.0, 0.0],
                   [-2.0 * b, 0.0, 2.0 * a * b / k]])
    Dc = np.diag([1.0 / g, 0.0, 0.0])
    Db = np.diag([0.0, 1.0, 0.0])
    D0 = np.diag([0.0, 0.0, 2.0 * a * a / (k * k) * n / n_l])
    return Lmi32Terms(Mc, Mb, M0, Dc, Db, D0)


def rate_of(terms: Lmi32Terms, c3: float, beta: float) -> float:
    """The largest λ with M − λD ⪰ 0 at these (c̄₃, β): λ_min(D^{-1/2}MD^{-1/2}) (exact).

    −inf when c̄₃ or β is not positive; a negative value when M itself is not PSD.
    """
    if not (c3 > 0 and beta > 0):
        return -math.inf
    d = np.diag(terms.D(c3, beta))
    h = 1.0 / np.sqrt(d)
    return float(np.linalg.eigvalsh(h[:, None] * terms.M(c3, beta) * h[None, :])[0])


def paper_choice(a: float, k: float, g: float) -> tuple[float, float]:
    """Appendix B's printed choice (c̄₃, β) = (k/a, 2c̄₃/γ̄_λ)."""
    c3 = k / a
    return c3, 2.0 * c3 / g


def _balance(pencil, scales):
    """A diagonal congruence that brings the entries of the scaled pencil near 1."""
    s = np.abs(np.diag(pencil[0]))
    for F, sc in zip(pencil[1:], scales):
        s = s + sc * np.abs(np.diag(F))
    s = np.where(s > 0, s, 1.0)
    return 1.0 / np.sqrt(s)


def _scales(g):
    """Magnitudes of c̄₃ and β for the variable scaling (any positive numbers would do; c̄₃ ~ γ̄_λ
    keeps bc̄₃/γ̄_λ comparable with the constant 2b of M₁₃)."""
    return g, 1.0


def feasible_point(terms: Lmi32Terms, lam: float, g: float, solver: str = "clarabel"):
    """One SDP: (c̄₃, β) ≥ 0 maximizing the margin t of (M − λD) ⪰ tI (balanced), or None.

    Returns ((c̄₃, β) or None, solver name, status).
    """
    pencil = terms.pencil(lam)
    scales = _scales(g)
    d = _balance(pencil, scales)
    S = [d[:, None] * F * d[None, :] for F in pencil]
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    t = prog.NewContinuousVariables(1, "t")[0]
    prog.AddLinearMatrixInequalityConstraint(
        [S[0], scales[0] * S[1], scales[1] * S[2], -np.eye(3)], np.concatenate([x, [t]]))
    prog.AddBoundingBoxConstraint(0.0, np.inf, x)
    prog.AddBoundingBoxConstraint(-1.0, 1.0, t)
    prog.AddLinearCost(-t)
    result, name, status = solve_program(prog, solver, 3)
    if not result.is_success() or result.GetSolution(t) < 0:
        return None, name, status
    c3, beta = result.GetSolution(x) * np.asarray(scales)
    return (float(c3), float(beta)), name, status


def _farkas_solve(S, slack, solver):
    """min ⟨Z, S₀⟩ over Z ⪰ 0, tr Z = 1, ⟨Z, S_i⟩ ≤ −slack (i = 1, 2): Z or None."""
    prog = MathematicalProgram()
    Z = SymmetricVariable(prog, 3, "Z")
    add_lmi(prog, [(Z, lambda E: E)], np.zeros((3, 3)))
    inner = [np.einsum("kij,ij->k", Z.E, F) for F in S]
    prog.AddLinearEqualityConstraint(np.trace(Z.E, axis1=1, axis2=2)[None, :], [1.0], Z.vars)
    for c in inner[1:]:
        prog.AddLinearConstraint(c[None, :], [-np.inf], [-slack], Z.vars)
    prog.AddLinearCost(inner[0], 0.0, Z.vars)
    result, name, status = solve_program(prog, solver, 3)
    if not result.is_success():
        return None, name, status
    w, V = np.linalg.eigh(Z.value(result))
    return (V * np.maximum(w, 0.0)) @ V.T, name, status


def farkas_certificate(terms: Lmi32Terms, lam: float, solver: str = "clarabel"):
    """Z ⪰ 0 proving that no c̄₃, β ≥ 0 satisfy (32) at λ (nor at any larger λ).

    The dual SDP: minimize ⟨Z, Σ₀⟩ subject to ⟨Z, Σ_c̄₃⟩ ≤ 0, ⟨Z, Σ_β⟩ ≤ 0, Z ⪰ 0, tr Z = 1;
    if ⟨Z, Σ₀⟩ < 0 then ⟨Z, M − λD⟩ < 0 for every c̄₃, β ≥ 0, so M − λD ⪰ 0 is impossible. At
    the optimum the two inequalities are active and a solver meets them only to ~1e-9, so a
    second solve asks for a small slack (10⁻³|⟨Z, Σ₀⟩|) that absorbs it. The answer is projected
    onto the PSD cone and re-checked with numpy. Returns {"proved", "Z", "inner" (the three inner
    products), "solver", "status"} or None when the solver finds no Z.
    """
    pencil = terms.pencil(lam)
    d = _balance(pencil, _scales(1.0))
    S = [d[:, None] * F * d[None, :] for F in pencil]
    out = None
    for slack in (0.0, None):
        if slack is None:
            if out is None or out["proved"] or not out["inner_balanced"][0] < 0:
                break
            slack = 1e-3 * abs(out["inner_balanced"][0])
        Zv, name, status = _farkas_solve(S, slack, solver)
        if Zv is None:
            break
        # Back to the unbalanced pencil: ⟨Z, DFD⟩ = ⟨DZD, F⟩.
        Zu = d[:, None] * Zv * d[None, :]
        Zu = Zu / np.trace(Zu)
        inner = [float(np.sum(Zu * F)) for F in pencil]
        out = {"proved": bool(inner[0] < 0 and inner[1] <= 0 and inner[2] <= 0), "Z": Zu,
               "inner": inner, "inner_balanced": [float(np.sum(Zv * F)) for F in S],
               "solver": name, "status": status}
    return out


@dataclasses.dataclass
class Lmi32:
    """The answer for one (n, n_l, a, b, k, μ, T): is (32) feasible, and with which λ_TC."""

    feasible: bool
    """Some δ > 0, c̄₃ > 0, β > 0 satisfy (32) (re-checked)."""
    lambda_tc: float
    """The largest certified λ_TC [1/s] (0 when infeasible)."""
    delta: float
    """λ_TC/γ̄_λ."""
    delta_max: float
    """The paper's limit (n_l/n)/(4b) on δ."""
    c3: float | None
    beta: float | None
    gamma_bar_lambda: float
    eigenvalues: np.ndarray | None
    """Eigenvalues of M − λ_TC D at the answer (numpy), all ≥ 0 up to rounding."""
    lambda_infeasible: float | None
    """A λ from which on (32) is proved infeasible (Farkas, re-checked); None if not proved."""
    reason: str
    """Why it is infeasible, or what limits λ_TC, in plain words."""
    solver: str
    solves: int
    requested_delta: float | None = None
    """The δ asked for (feasibility at that δ only), or None (the largest δ was searched)."""
    k_lambda: float = 1.0
    """The constant of Khalil's Lemma 4.14 used in c̄₂ = k_λ²c̄₃/(2γ̄_λ) (:func:`k_lambda_of`)."""
    as_printed: bool = False
    """Solved with the paper's printed γ̄_λ (extra 1/T) and k_λ = 1."""

    @property
    def delta_fraction(self) -> float:
        """δ as a fraction of the paper's limit (n_l/n)/(4b)."""
        return self.delta / self.delta_max

    def summary(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["delta_fraction"] = self.delta_fraction
        if self.eigenvalues is not None:
            out["eigenvalues"] = self.eigenvalues.tolist()
        return out


def _necessary(n, n_l, a, b, k, g):
    """The diagonal's necessary bounds on λ: [(bound, sentence)] (exact, no solver); ``g`` is
    γ̄_λ/k_λ² (the c̄₂ of (32))."""
    def says(entry, expr, value, parts):
        tail = f"= {value:.3g}" if value > 0 else ("< 0" if value < 0 else "= 0")
        return f"{entry} ≥ λD needs λ ≤ {expr} = {parts} {tail}"

    b1, b2, b3 = g - b * k / a, b - a / b * n, b * k / a * n_l / n
    return [
        (b1, says("M₁₁", "γ̄_λ/k_λ² − bk/a", b1, f"{g:.3g} − {b * k / a:.3g}")),
        (b2, says("M₂₂", "b − (a/b)n", b2, f"{b:.3g} − {a / b * n:.3g}")),
        (b3, says("M₃₃", "(bk/a)(n_l/n)", b3, f"{b * k / a:.3g}·{n_l}/{n}")),
    ]


PROBE = 1e-6
"""The first trial is λ = PROBE × (the diagonal's bound on λ)."""


def lmi32(n: int, n_l: int, a: float, b: float, k: float, mu: float, T: float, *,
          delta: float | None = None, solver: str = "clarabel", rel_tol: float = 1e-3,
          max_solves: int = 40, k_lambda: float | None = None,
          as_printed: bool = False) -> Lmi32:
    """Solves (32) over δ, c̄₃, β for these gains and PE constants (see the module doc).

    ``delta``: test feasibility at this δ only (c̄₃, β still searched); default: the largest δ.
    ``k_lambda``: the constant of Khalil's Lemma 4.14 (default :func:`k_lambda` = e^{γ̄_λT},
    what the PE switched system needs; the paper takes 1). ``as_printed``: the paper's
    constants as printed — γ̄_λ with its extra 1/T (theorem1 discrepancy 1) and, unless
    ``k_lambda`` is given, k_λ = 1 (discrepancy 11) — for the "printed-formula" figures.
    """
    g = gamma_bar_lambda(a, b, n, mu, T, as_printed=as_printed)
    if k_lambda is not None:
        k_lam = float(k_lambda)
    else:
        k_lam = 1.0 if as_printed else k_lambda_of(g, T)
    dmax = n_l / n / (4.0 * b)
    empty = dict(c3=None, beta=None, gamma_bar_lambda=g, eigenvalues=None,
                 requested_delta=delta, k_lambda=k_lam, as_printed=as_printed)
    if not (g > 0):
        return Lmi32(False, 0.0, 0.0, dmax, lambda_infeasible=None,
                     reason="γ̄_λ = 0 (μ = 0): (9) fails", solver="", solves=0, **empty)
    terms = lmi32_terms(n, n_l, a, b, k, g, k_lam)
    nec = _necessary(n, n_l, a, b, k, g / (k_lam * k_lam))
    hi, why = min(nec, key=lambda x: x[0])
    if delta is not None and delta * g > hi:
        return Lmi32(False, 0.0, 0.0, dmax, lambda_infeasible=delta * g,
                     reason=f"δ = {delta:.4g}: " + why, solver="", solves=0, **empty)
    if hi <= 0:
        return Lmi32(False, 0.0, 0.0, dmax, lambda_infeasible=0.0,
                     reason=why, solver="", solves=0, **empty)

    if delta is not None:
        return _feasible_at(terms, delta, g, k_lam, dmax, solver, empty)
    return _largest_rate(terms, g, k_lam, dmax, (hi, why), solver, rel_tol, max_solves, empty)


def _programs(terms, g: float, k_lam: float, solver: str):
    """(solve, proved): solve(λ) → (x = (c̄₃, β) or None, solver name, status), the program
    (32) at rate λ [1/s]; proved(x), the largest λ the point x proves."""
    def solve(lam):
        return feasible_point(terms, lam, g / (k_lam * k_lam), solver)

    def proved(x):
        return rate_of(terms, *x)

    return solve, proved


def _feasible_at(terms, delta: float, g: float, k_lam: float, dmax: float, solver: str,
                 empty: dict) -> Lmi32:
    """(32) at λ_TC = δγ̄_λ alone: feasible with the point found, or not (with a Farkas
    certificate re-checked when the program gives one)."""
    solve, proved = _programs(terms, g, k_lam, solver)
    x, name, status = solve(delta * g)
    ok = x is not None and proved(x) >= delta * g
    if not ok:
        fk = farkas_certificate(terms, delta * g, solver)
        return Lmi32(False, 0.0, 0.0, dmax,
                     lambda_infeasible=delta * g if fk and fk["proved"] else None,
                     reason=(f"no c̄₃, β > 0 satisfy (32) at δ = {delta:.4g} "
                             + ("(Farkas certificate re-checked)" if fk and fk["proved"]
                                else f"({name}: {status}; infeasibility not proved)")),
                     solver=name, solves=1, **empty)
    lam = delta * g
    c3, beta = x
    return Lmi32(True, lam, delta, dmax, c3, beta, g,
                 np.linalg.eigvalsh(terms.matrix(c3, beta, lam)), None,
                 f"feasible at δ = {delta:.4g} (c̄₃ = {c3:.4g}, β = {beta:.4g}; the point "
                 f"proves λ up to {proved(x):.4g} 1/s)", name, 1, requested_delta=delta,
                 k_lambda=k_lam, as_printed=empty["as_printed"])


def _largest_rate(terms, g: float, k_lam: float, dmax: float, necessary: tuple, solver: str,
                  rel_tol: float, max_solves: int, empty: dict) -> Lmi32:
    """The largest λ_TC for which (32) is feasible, by bisection up to the bound ``hi`` of the
    necessary conditions (``necessary`` = (hi, why)), with the rate above it proved
    infeasible by a Farkas certificate when there is one."""
    hi, why = necessary
    solve, proved = _programs(terms, g, k_lam, solver)
    # One trial near λ = 0 first: when even that fails, (32) is infeasible for every δ above it.
    probe = PROBE * hi
    x, name, status = solve(probe)
    solves = 1
    if x is None or proved(x) < probe:
        fk = farkas_certificate(terms, probe, solver)
        return Lmi32(False, 0.0, 0.0, dmax,
                     lambda_infeasible=probe if fk and fk["proved"] else None,
                     reason=(f"no c̄₃, β > 0 satisfy (32) for any δ ≥ {probe / g:.3g} "
                             + ("(Farkas certificate re-checked)" if fk and fk["proved"]
                                else f"({name}: {status}; infeasibility not proved)")),
                     solver=name, solves=solves + 1, **empty)
    lo = min(proved(x), hi)
    best, solves, (name, status), (lo, up) = bisect_rate(
        solve, proved, hi, rel_tol, max_solves, lo=lo, best=(lo, x, name, status),
        solves=solves, last=(name, status))
    lam, (c3, beta), name, status = best
    fk = farkas_certificate(terms, up, solver) if up > lam * (1 + 1e-12) else None
    solves += fk is not None
    limit = (f"the off-diagonal couplings (the diagonal alone allows λ ≤ {hi:.4g})"
             if up < hi * (1 - 1e-9) else "the diagonal: " + why)
    return Lmi32(True, lam, lam / g, dmax, c3, beta, g,
                 np.linalg.eigvalsh(terms.matrix(c3, beta, lam)),
                 up if fk and fk["proved"] else None,
                 f"largest λ_TC = {lam:.4g} 1/s (δ = {lam / g:.4g}, {lam / g / dmax:.3g} of "
                 f"(n_l/n)/(4b)); limited by {limit}", name, solves, k_lambda=k_lam,
                 as_printed=empty["as_printed"])


def paper_choice_eigenvalues(n, n_l, a, b, k, mu, T, delta, k_lambda: float = 1.0):
    """Eigenvalues of the matrix of (32) at Appendix B's printed c̄₃ = k/a, β = 2c̄₃/γ̄_λ and
    λ_TC = δγ̄_λ (numpy; the evaluation the package did before (32) became a program), with
    the paper's k_λ = 1 unless given."""
    g = gamma_bar_lambda(a, b, n, mu, T)
    terms = lmi32_terms(n, n_l, a, b, k, g, k_lambda)
    c3, beta = paper_choice(a, k, g)
    return np.linalg.eigvalsh(terms.matrix(c3, beta, delta * g))
