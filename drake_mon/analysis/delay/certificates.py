"""Lyapunov–Krasovskii certificates of a delay system's error coordinates, common to a set
of graphs: a constant or time-varying delay (:func:`lk_certificate`), a delay per link that
may jump (:func:`jump_certificate`), and the bisections on the delay bound and on the decay
rate (:mod:`drake_mon.analysis.delay` gives the functionals). Times in s, rates in 1/s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_mon.analysis.certificates import SymmetricVariable, add_lmi, solve_program
from drake_mon.analysis.delay.model import DelaySystem, delay_system, pair_couplings
from drake_mon.analysis.error_dynamics import CoordinationModel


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
    """Searches a common LK functional (package docstring) for the graphs of ``systems`` (a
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
