"""SDP certificates for the time-coordination error dynamics ė = A(σ(t)) e + E γ̈_d.

The modes A(G) come from :mod:`drake_mon.analysis.error_dynamics` (the mission's blocks,
linearized). Three certificates, each a Drake ``MathematicalProgram``, and one exact rate:

* :func:`best_common_rate` — a common quadratic Lyapunov function V = eᵀPe with
  A_iᵀP + PA_i + 2λP ⪯ 0 for every mode, I ⪯ P ⪯ tI (t minimized: the tightest κ), and
  bisection for the largest λ. Valid for *arbitrary* switching among the modes; it needs every
  mode Hurwitz (every graph connected).
* :func:`best_periodic_rate` — for a periodic schedule, also with disconnected graphs: a
  continuous, periodic P(t) with A(t)ᵀP + PA(t) + Ṗ + 2λP ⪯ 0 at every t, given by its values
  at the piece ends and by the flow of ė = A e in between (so the node inequalities are exact,
  not a discretization). It is a finite-dimensional version of the paper's P(t) of (29).
* :func:`best_mean_square_rate` — for an i.i.d. graph process (random topology and/or
  dropouts, one draw per network update of length h): Σ_G p(G) Φ_Gᵀ P Φ_G ⪯ ρ² P with
  Φ_G = exp(A(G) h), so E[V(e_{k+1})] ≤ ρ² E[V(e_k)] — mean-square exponential stability at
  rate −ln ρ / h (a statement about E‖e‖², not about every sample path).
* :func:`exact_periodic_rate` — the monodromy matrix Φ = Π_j exp(A_j τ_j) of a periodic
  schedule: the exact exponential rate −ln ρ(Φ)/period (Floquet), and
  :func:`exact_mean_square_rate`, −ln ρ(Σ p Φ⊗Φ)/(2h), the exact mean-square rate.

Every certificate is re-checked after the solve with plain numpy, never taken on the solver's
word: the solver's P is symmetrized, λ_min(P) > 0 is checked, and the rate reported is the one
*this P* proves, recomputed from generalized eigenvalues (for the CQLF: min_i λ_min of
P^{-1/2}(−A_iᵀP − PA_i)P^{-1/2}/2). Rates are in 1/s. Each bisection step asks the solver for a
little more than the trial rate (× (1 + tol/4)) and counts as feasible only if the re-checked
rate reaches the trial (× (1 − tol/4)) — solvers meet a requested margin only loosely; the
solver's status is recorded but not trusted.

Solvers: "scs", "clarabel", "csdp" (the drake wheel's) or "auto", and the program kit they
are used through, in :mod:`drake_mon.analysis.sdp` (its names are re-exported here).

The ISS gain of the CQLF certificate turns it into a bound of the form (21): ‖e(t)‖ ≤ κ₁‖e(0)‖e^{−λt} + κ₂ sup|γ̈_d| with κ₁ = √(λ_max(P)/λ_min(P)) and
κ₂ = ‖P^{1/2}E‖ / (λ √λ_min(P)) (from d√V/dt ≤ −λ√V + ‖P^{1/2}E‖|γ̈_d|).
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg
from drake_mon.analysis.linalg import expm, generalized_eigvalsh, sqrtm_psd, sym
from drake_mon.analysis.sdp import (AUTO_CLARABEL_MAX, SOLVERS, Certificate,  # noqa: F401
                                    SymmetricVariable, _generalized_min, add_lmi, bisect_rate,
                                    pick_solver, solve_program)
from pydrake.solvers import MathematicalProgram

_sym = sym


def spectral_abscissa(A) -> float:
    return float(np.max(np.linalg.eigvals(A).real))


# ----------------------------------------------------------------------------------------
# Common quadratic Lyapunov function
# ----------------------------------------------------------------------------------------
def cqlf_rate_of(P, modes) -> float:
    """The decay rate a given P proves for every mode: min_i λ_min(−(A_iᵀP + PA_i), P)/2."""
    P = _sym(P)
    if np.linalg.eigvalsh(P)[0] <= 0:
        return -math.inf
    return min(_generalized_min(-(A.T @ P + P @ A), P) for A in modes) / 2.0


def _bounded_p_program(N: int, count: int = 1):
    """A MathematicalProgram with ``count`` symmetric N×N P_j and one scalar t,
    I ⪯ P_j ⪯ tI for every j.

    Args:
        N: the size of each P_j.
        count: how many P_j.

    Returns:
        tuple: (program, [P_j as SymmetricVariables], t) — the caller adds its decrease LMIs
        and the cost (min t: the bound on the condition number of the P_j).
    """
    prog = MathematicalProgram()
    Ps = [SymmetricVariable(prog, N, f"P{j}" if count > 1 else "P") for j in range(count)]
    t = prog.NewContinuousVariables(1, "t")[0]
    I = np.eye(N)
    for P in Ps:
        add_lmi(prog, [(P, lambda E: E)], -I)
        F = [np.zeros((N, N))] + [-E for E in P.E] + [I]
        prog.AddLinearMatrixInequalityConstraint(F, np.concatenate([P.vars, [t]]))
    return prog, Ps, t


def common_lyapunov(modes, rate: float, solver: str = "auto"):
    """One SDP: P with I ⪯ P ⪯ tI, A_iᵀP + PA_i + 2·rate·P ⪯ 0 ∀i, min t. Returns (P|None, …)."""
    N = modes[0].shape[0]
    prog, (P,), t = _bounded_p_program(N)
    for A in modes:
        add_lmi(prog, [(P, lambda E, A=A: -(np.transpose(A) @ E + E @ A + 2.0 * rate * E))],
             np.zeros((N, N)))
    prog.AddLinearCost(t)
    result, name, status = solve_program(prog, solver, N * (len(modes) + 2))
    if not result.is_success():
        return None, name, status
    return _sym(P.value(result)), name, status


def iss_constants(P, rate, E):
    """(κ₁, κ₂) of ‖e(t)‖ ≤ κ₁‖e(0)‖e^{−λt} + κ₂ sup|γ̈_d| from a certificate P at rate λ."""
    w = np.linalg.eigvalsh(_sym(P))
    if w[0] <= 0 or rate <= 0:
        return None, None
    half = sqrtm_psd(P)
    return (float(math.sqrt(w[-1] / w[0])),
            float(np.linalg.norm(half @ np.asarray(E, float)) / (rate * math.sqrt(w[0]))))




def best_common_rate(modes, E=None, solver: str = "auto", rel_tol: float = 0.02,
                     max_solves: int = 14) -> Certificate:
    """Bisection on λ for the largest rate a common quadratic Lyapunov function certifies.

    The upper end is min_i (−spectral abscissa of A_i) (each A_i + λI must be Hurwitz); when it
    is ≤ 0 no CQLF with a positive rate exists and the certificate says why (rate 0).
    """
    modes = [np.asarray(A, float) for A in modes]
    start = time.perf_counter()
    hi = min(-spectral_abscissa(A) for A in modes)
    if hi <= 0:
        worst = int(np.argmax([spectral_abscissa(A) for A in modes]))
        return Certificate("common_quadratic", 0.0, -math.inf, None, "", "not attempted", 0,
                           time.perf_counter() - start, message=(
                               f"mode {worst} has an eigenvalue with real part "
                               f"{spectral_abscissa(modes[worst]):.3g} ≥ 0 (its graph is "
                               "disconnected or the law is unstable): no common quadratic "
                               "Lyapunov function proves a positive rate for arbitrary "
                               "switching"))
    lo, best, solves, last_name, last_status = 0.0, None, 0, "", ""
    # One feasibility test near λ = 0 first: when even that fails no CQLF exists.
    P, name, status = common_lyapunov(modes, 1e-3 * hi, solver)
    solves += 1
    if P is None or cqlf_rate_of(P, modes) <= 0:
        return Certificate("common_quadratic", 0.0, -math.inf, None, name, status, solves,
                           time.perf_counter() - start, message=(
                               "no common quadratic Lyapunov function exists for these modes "
                               f"(infeasible at λ = {1e-3 * hi:.3g}): arbitrary switching "
                               "among them is not proved stable"))
    lo = cqlf_rate_of(P, modes)
    best, solves, (last_name, last_status), _ = bisect_rate(
        lambda rate: common_lyapunov(modes, rate, solver), lambda P: cqlf_rate_of(P, modes),
        hi, rel_tol, max_solves, lo=lo, best=(lo, P, name, status), solves=solves,
        last=(name, status))
    seconds = time.perf_counter() - start
    if best is None:
        return Certificate("common_quadratic", 0.0, -math.inf, None, last_name, last_status,
                           solves, seconds, message="no trial rate was certified")
    rate, P, name, status = best
    margin = min(float(np.linalg.eigvalsh(-(A.T @ P + P @ A + 2 * rate * P))[0])
                 for A in modes) / float(np.linalg.eigvalsh(P)[-1])
    k1, k2 = iss_constants(P, rate, E) if E is not None else (None, None)
    return Certificate("common_quadratic", rate, margin, P, name, status, solves, seconds,
                       k1, k2, message=f"common P for {len(modes)} mode(s), arbitrary switching")


# ----------------------------------------------------------------------------------------
# Periodic P(t)
# ----------------------------------------------------------------------------------------
def _periodic_pieces(modes, durations, pieces):
    """[(A, h, Φ = exp(A h))] for each piece of the period: every epoch cut into ``pieces``."""
    out = []
    for A, tau in zip(modes, durations):
        k = max(1, int(pieces))
        A = np.asarray(A, float)
        h = float(tau) / k
        out += [(A, h, expm(A * h))] * k
    return out


def periodic_rate_of(Ps, plist) -> float:
    """The rate the nodes P_j prove: min_j −ln λ_max(Φ_jᵀP_{j+1}Φ_j, P_j)/(2h_j) (exact).

    With these nodes P(t) of :func:`best_periodic_rate` satisfies AᵀP + PA + Ṗ ⪯ −2·rate·P
    on every piece."""
    m = len(Ps)
    best = math.inf
    for j, (_, h, Phi) in enumerate(plist):
        if np.linalg.eigvalsh(Ps[j])[0] <= 0:
            return -math.inf
        R = Phi.T @ Ps[(j + 1) % m] @ Phi
        top = float(generalized_eigvalsh(R, Ps[j])[-1])
        best = min(best, -math.log(top) / (2 * h) if top > 0 else math.inf)
    return best


def periodic_p_of_t(Ps, plist, rate, j, s):
    """P(t_j + s), 0 ≤ s ≤ h_j, of the certificate (see :func:`best_periodic_rate`)."""
    A, h, Phi = plist[j]
    Y = math.exp(2 * rate * h) * Phi.T @ Ps[(j + 1) % len(Ps)] @ Phi
    X = (1 - s / h) * Ps[j] + (s / h) * Y
    Fi = np.linalg.inv(expm(A * s))
    return math.exp(-2 * rate * s) * _sym(Fi.T @ X @ Fi)


def periodic_lyapunov(plist, rate, solver="auto"):
    """One SDP: nodes I ⪯ P_j ⪯ tI with Φ_jᵀP_{j+1}Φ_j ⪯ e^{−2·rate·h_j}P_j (cyclic), min t."""
    N, m = plist[0][0].shape[0], len(plist)
    prog, Ps, t = _bounded_p_program(N, m)
    for j, (_, h, Phi) in enumerate(plist):
        rho2 = math.exp(-2 * rate * h)
        add_lmi(prog, [(Ps[j], lambda E, r=rho2: r * E),
                    (Ps[(j + 1) % m], lambda E, F_=Phi: -(np.transpose(F_) @ E @ F_))],
             np.zeros((N, N)))
    prog.AddLinearCost(t)
    result, name, status = solve_program(prog, solver, N * 3 * m)
    Pv = [_sym(P.value(result)) for P in Ps] if result.is_success() else None
    return Pv, name, status


def periodic_bounds(Ps, plist, rate):
    """(P_max, P_min): λ_max(P(t)) ≤ P_max and λ_min(P(t)) ≥ P_min for every t (proved).

    On piece j, P(t_j + s) = e^{−2λs}Φ(s)^{−T}X(s)Φ(s)^{−1} with Y_j ⪯ X(s) ⪯ P_j, so
    λ_max ≤ λ_max(P_j)e^{2g_j h_j} and λ_min ≥ λ_min(P_{j+1})e^{−2g_j h_j}, g_j =
    max(0, −λ − λ_min((A_j + A_jᵀ)/2)) (σ_min(e^{As}) ≥ e^{λ_min((A+Aᵀ)/2)s})."""
    m = len(Ps)
    top, bottom = 0.0, math.inf
    for j, (A, h, _) in enumerate(plist):
        g = max(0.0, -rate - float(np.linalg.eigvalsh(0.5 * (A + A.T))[0]))
        top = max(top, float(np.linalg.eigvalsh(Ps[j])[-1]) * math.exp(2 * g * h))
        bottom = min(bottom, float(np.linalg.eigvalsh(Ps[(j + 1) % m])[0])
                     * math.exp(-2 * g * h))
    return top, bottom


def best_periodic_rate(modes, durations, E=None, pieces=2, solver="auto", rel_tol=0.02,
                       max_solves=14, upper=None) -> Certificate:
    """A periodic Lyapunov function V = eᵀP(t)e for a periodic schedule (disconnected graphs
    allowed): bisection on λ for the largest rate it certifies (≤ the exact Floquet rate).

    Each epoch is cut into ``pieces`` pieces of length h; P(t) is fixed by its values P_j at
    the piece ends (one SDP in the nodes, :func:`periodic_lyapunov`) and, inside piece j
    (constant A, Φ(s) = e^{As}, Y_j = e^{2λh}Φ(h)ᵀP_{j+1}Φ(h)), follows the flow:

        P(t_j + s) = e^{−2λs} Φ(s)^{−T} [(1 − s/h)P_j + (s/h)Y_j] Φ(s)^{−1}.

    This P(t) is continuous and periodic, and along ė = Ae, V(t) = e^{−2λs}e_jᵀ[(1 − s/h)P_j
    + (s/h)Y_j]e_j, so AᵀP + PA + Ṗ + 2λP = e^{−2λs}Φ^{−T}(Y_j − P_j)Φ^{−1}/h ⪯ 0 exactly,
    at every t, whenever the node inequality Φᵀ P_{j+1} Φ ⪯ e^{−2λh}P_j holds: the
    differential LMI of the paper's P(t) (29) without discretization error. (A P(t) linear
    between nodes needs dozens of pieces per epoch to follow the exponential flow.) Any λ below the Floquet rate is feasible already with one piece per
    epoch (take P₀ from the Stein equation of the monodromy and the other nodes by the flow);
    more pieces only tighten κ₁, κ₂.

    ``upper``: a known upper bound (the exact Floquet rate); default: computed here.
    κ₁ = √(P_max/P_min), κ₂ = ‖E‖√(P_max/P_min)/λ with the bounds of :func:`periodic_bounds`
    (from d√V/dt ≤ −λ√V + ‖P^{1/2}E‖|γ̈_d|).
    """
    start = time.perf_counter()
    hi = exact_periodic_rate(modes, durations)["rate"] if upper is None else upper
    if not hi > 0:
        return Certificate("periodic", 0.0, -math.inf, None, "", "not attempted", 0,
                           time.perf_counter() - start,
                           message="the exact Floquet rate is ≤ 0: nothing to certify")
    plist = _periodic_pieces(modes, durations, pieces)

    def solve(rate):
        return periodic_lyapunov(plist, rate, solver)

    best, solves, last, _ = bisect_rate(solve, lambda Ps: periodic_rate_of(Ps, plist), hi,
                                        rel_tol, max_solves)
    seconds = time.perf_counter() - start
    if best is None:
        return Certificate("periodic", 0.0, -math.inf, None, last[0], last[1], solves,
                           seconds, message="no trial rate was certified")
    rate, Ps, name, status = best
    margin = 2 * (periodic_rate_of(Ps, plist) - rate) * min(h for _, h, _ in plist)
    top, bottom = periodic_bounds(Ps, plist, rate)
    k1 = math.sqrt(top / bottom)
    k2 = float(np.linalg.norm(E) * k1 / rate) if E is not None else None
    return Certificate("periodic", rate, margin, Ps, name, status, solves, seconds, k1, k2,
                       message=f"periodic P(t), {len(plist)} pieces per period, exact "
                               "between nodes")


def stein_period_certificate(modes, durations, fraction: float = 0.9,
                             exact: dict | None = None) -> Certificate:
    """A period-sampled quadratic Lyapunov function from the Stein equation (no SDP).

    For large fleets the SDPs above cost minutes a solve (N = 58). With Φ the monodromy and
    λ = fraction · (exact Floquet rate), Ψ = e^{λ·period}Φ has ρ(Ψ) < 1 and
    P = Σ_k (Ψᵀ)^k Ψ^k solves ΨᵀPΨ − P = −I (``scipy.linalg.solve_discrete_lyapunov``;
    milliseconds at N = 58 with scipy's OpenBLAS pinned to one thread,
    :mod:`drake_mon.util.threads`, several times more unpinned on a loaded machine), so
    ΦᵀPΦ ⪯ e^{−2λ·period}P: V(e) = eᵀPe decays by e^{−2λ·period} over every period. The rate
    reported is re-checked from P (generalized eigenvalue), and
    κ₁ = √cond(P) · e^{Σ_j max(ν_j + λ, 0)τ_j} covers the growth within a period
    (ν_j the logarithmic norm of A_j). No κ₂. ``exact``: :func:`exact_periodic_rate` of
    these modes when the caller has it (its monodromy and rate are reused).
    """
    start = time.perf_counter()
    ex = exact_periodic_rate(modes, durations) if exact is None else exact
    if not ex["rate"] > 0:
        return Certificate("stein_period", 0.0, -math.inf, None, "numpy", "not attempted", 0,
                           time.perf_counter() - start,
                           message="the exact Floquet rate is ≤ 0: nothing to certify")
    period = ex["period"]
    lam = fraction * ex["rate"]
    Phi = ex["monodromy"]
    Psi = Phi * math.exp(lam * period)
    P = _sym(scipy.linalg.solve_discrete_lyapunov(Psi.T, np.eye(Phi.shape[0])))
    R = Phi.T @ P @ Phi
    top = float(generalized_eigvalsh(R, P)[-1])
    rate = -math.log(top) / (2 * period) if top > 0 else math.inf
    w = np.linalg.eigvalsh(P)
    growth = math.exp(sum(max(float(np.linalg.eigvalsh(0.5 * (A + A.T))[-1]) + rate, 0.0) * d
                          for A, d in zip(modes, durations)))
    return Certificate("stein_period", rate, 2 * (rate - lam) * period, P, "numpy (Stein)",
                       "re-checked", 0, time.perf_counter() - start,
                       float(math.sqrt(w[-1] / w[0]) * growth), None,
                       message="period-sampled V from the Stein equation (SDPs too large)")


def exact_periodic_rate(modes, durations) -> dict:
    """Floquet: Φ = exp(A_m τ_m)…exp(A_1 τ_1); rate = −ln ρ(Φ)/period; multipliers."""
    N = np.asarray(modes[0]).shape[0]
    Phi = np.eye(N)
    for A, tau in zip(modes, durations):
        Phi = expm(np.asarray(A, float) * float(tau)) @ Phi
    period = float(np.sum(durations))
    rho = float(np.max(np.abs(np.linalg.eigvals(Phi))))
    rate = -math.log(rho) / period if rho > 0 else math.inf
    return {"rate": rate, "spectral_radius": rho, "period": period, "monodromy": Phi}


# ----------------------------------------------------------------------------------------
# Mean-square stability of an i.i.d. graph process
# ----------------------------------------------------------------------------------------
def exact_mean_square_rate(transitions, probabilities, h) -> dict:
    """−ln ρ(Σ p Φ⊗Φ)/(2h): the exact decay rate of E‖e‖ in the mean-square sense."""
    N = transitions[0].shape[0]
    K = np.zeros((N * N, N * N))
    for Phi, p in zip(transitions, probabilities):
        K += p * np.kron(Phi, Phi)
    rho = float(np.max(np.abs(np.linalg.eigvals(K))))
    return {"rate": -math.log(rho) / (2 * h) if rho > 0 else math.inf, "spectral_radius": rho}


def _ms_operator(transitions, probabilities):
    N = transitions[0].shape[0]
    K = np.zeros((N * N, N * N))
    for Phi, p in zip(transitions, probabilities):
        K += p * np.kron(Phi.T, Phi.T)  # vec(ΦᵀPΦ) = (Φᵀ⊗Φᵀ) vec(P)
    return K


def ms_rate_of(P, K, h) -> float:
    P = _sym(P)
    N = P.shape[0]
    if np.linalg.eigvalsh(P)[0] <= 0:
        return -math.inf
    R = _sym((K @ P.reshape(-1, order="F")).reshape(N, N, order="F"))
    rho2 = float(generalized_eigvalsh(R, P)[-1])
    return -math.log(rho2) / (2 * h) if rho2 > 0 else math.inf


def periodic_mean_square_operator(steps):
    """The second-moment map of one period of a periodic Markov-jump process (i.i.d. links
    within each update, a schedule across updates).

    ``steps`` is [(transitions, probabilities, count)] in time order: ``count`` consecutive
    network updates, each drawing one Φ of ``transitions`` with its probability. Returns
    (K, K_forward): vec(E[ΨᵀPΨ]) = K vec(P) for the product Ψ over the period (what a
    period-sampled V(e) = eᵀPe needs), and vec(E[e eᵀ] after one period) = K_forward vec(X)
    (the second-moment recursion X ↦ Σ p ΦXΦᵀ, applied update by update).
    """
    K = K_forward = None
    for transitions, probabilities, count in steps:
        step = np.linalg.matrix_power(_ms_operator(transitions, probabilities), int(count))
        fwd = np.linalg.matrix_power(_ms_forward(transitions, probabilities), int(count))
        K = step if K is None else K @ step  # E[Ψ₁ᵀ(Ψ₂ᵀPΨ₂)Ψ₁]: the earlier map outside
        K_forward = fwd if K_forward is None else fwd @ K_forward
    return K, K_forward


def _ms_forward(transitions, probabilities):
    N = transitions[0].shape[0]
    K = np.zeros((N * N, N * N))
    for Phi, p in zip(transitions, probabilities):
        K += p * np.kron(Phi, Phi)  # vec(ΦXΦᵀ) = (Φ⊗Φ) vec(X)
    return K


def exact_periodic_mean_square_rate(steps) -> dict:
    """The exact mean-square rate −ln ρ(K)/(2·period) [1/s] of a periodic Markov-jump process,
    ``steps`` = [(transitions, probabilities, count, h [s])] over one period (K of
    :func:`periodic_mean_square_operator`, period = Σ count·h): E‖e‖² decays like
    ρ^{t/period}. Returns rate, spectral_radius, period and both operators."""
    K, K_forward = periodic_mean_square_operator([(t, p, c) for t, p, c, _ in steps])
    period = float(sum(c * h for _, _, c, h in steps))
    rho = float(np.max(np.abs(np.linalg.eigvals(K_forward))))
    return {"rate": -math.log(rho) / (2 * period) if rho > 0 else math.inf,
            "spectral_radius": rho, "period": period, "operator": K, "forward": K_forward}


def best_mean_square_rate(transitions, probabilities, h, solver="auto", rel_tol=0.02,
                          max_solves=14) -> Certificate:
    """Bisection on ρ for Σ p Φᵀ P Φ ⪯ ρ² P, I ⪯ P ⪯ tI; rate = −ln ρ / h (re-checked)."""
    K = _ms_operator(transitions, probabilities)
    hi = exact_mean_square_rate(transitions, probabilities, h)["rate"]
    return _best_mean_square_of_operator(
        K, h, hi, "mean_square", solver, rel_tol, max_solves,
        f"E[V] decays at 2λ for the i.i.d. process of {len(transitions)} graphs per {h:g} s "
        "update")


def best_periodic_mean_square_rate(steps, solver="auto", rel_tol=0.02,
                                   max_solves=14) -> Certificate:
    """A period-sampled quadratic V(e) = eᵀPe in the mean square for a periodic Markov-jump
    process (``steps`` = [(transitions, probabilities, count, h)], one schedule period):
    E[ΨᵀPΨ] ⪯ e^{−2λ·period}P with Ψ the product of the period's transition matrices, so
    E[V] decays by e^{−2λ·period} over every period (bisection on λ, re-checked)."""
    ex = exact_periodic_mean_square_rate(steps)
    return _best_mean_square_of_operator(
        ex["operator"], ex["period"], ex["rate"], "periodic_mean_square", solver, rel_tol,
        max_solves, f"E[V] over each {ex['period']:g} s period of {sum(c for *_, c, _ in steps)} "
        "updates with i.i.d. link losses (period-sampled P)")


def _best_mean_square_of_operator(K, h, hi, kind, solver, rel_tol, max_solves,
                                  message) -> Certificate:
    """Bisection for the largest λ with K(P) ⪯ e^{−2λh}P, I ⪯ P ⪯ tI (K acting on vec(P))."""
    start = time.perf_counter()
    N = int(round(math.sqrt(K.shape[0])))
    if not hi > 0:
        return Certificate(kind, 0.0, -math.inf, None, "", "not attempted", 0,
                           time.perf_counter() - start,
                           message="the exact mean-square rate is ≤ 0: E‖e‖² does not decay")

    def solve(rate):
        prog, (P,), t = _bounded_p_program(N)
        rho2 = math.exp(-2 * rate * h)

        def decrease(E):  # ρ²E − sym(K(E)), through K acting on vec(E)
            R = np.einsum("ij,kj->ki", K, E.reshape(len(E), -1, order="F"))
            R = R.reshape(E.shape, order="F")
            return rho2 * E - 0.5 * (R + np.transpose(R, (0, 2, 1)))

        add_lmi(prog, [(P, decrease)], np.zeros((N, N)))
        prog.AddLinearCost(t)
        result, name, status = solve_program(prog, solver, N)
        return (_sym(P.value(result)) if result.is_success() else None), name, status

    best, solves, last, _ = bisect_rate(solve, lambda Pv: ms_rate_of(Pv, K, h), hi, rel_tol,
                                      max_solves)
    seconds = time.perf_counter() - start
    if best is None:
        return Certificate(kind, 0.0, -math.inf, None, last[0], last[1], solves,
                           seconds, message="no trial rate was certified")
    rate, Pv, name, status = best
    margin = 2 * (ms_rate_of(Pv, K, h) - rate) * h
    w = np.linalg.eigvalsh(Pv)
    return Certificate(kind, rate, margin, Pv, name, status, solves, seconds,
                       float(math.sqrt(w[-1] / w[0])), None, message=message)
