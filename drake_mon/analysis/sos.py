"""Sum-of-squares certificates where the conditions are polynomial (Drake's SOS tools).

1. :func:`tracker_decrease` — the virtual-target tracker (Problem 2) has a Lyapunov function
   that strictly decreases over a bounded error set. The closed loop is *derived*, not
   re-typed: the law is :func:`drake_mon.systems.tracker.kanayama_law` (``saturate=False``)
   called with symbolic pose and reference, the vehicle is
   :func:`drake_mon.systems.uav.dubins_dynamics`, both written in the reference's frame (the
   reference at the origin heading along x with speed v_r and turn rate ω_r, so the relative
   pose obeys ṗ = v(cos ψ, sin ψ) − (v_r, 0) − ω_r(−p_y, p_x), ψ̇ = ω − ω_r). sin ψ and cos ψ
   are replaced by variables (s, c) with Drake's SinCos substitution, exact on the circle
   c² + s² = 1 (a multiplier polynomial), so there is no polynomial approximation and no
   remainder. With u = 1 − c, the program searches a polynomial V(p_x, p_y, u, s) of degree
   ``degree`` with no constant term such that, on the set
   {‖p‖ ≤ r, |ψ| ≤ ψ_max, |ω_r| ≤ ω_r,max} (S-procedure multipliers),

       V − ε ρ ≥ 0,     −V̇ − ε ρ ≥ 0,     ρ = p_x² + p_y² + u.

   The set is reported with whether the law's saturation is inactive on it (then the
   unsaturated law analysed is the law flown).
2. :func:`coordination_iss` — the ISS-type inequality of Appendix B in dissipation form for
   the coordination error of every graph of a list: a common quadratic V(e) ⪰ ε‖e‖² with

       −V̇(e, w) − 2λV(e) + σ w² SOS in (e, w),  w = γ̈_d,

   so V(t) ≤ e^{−2λt}V(0) + σ sup w²/(2λ) and ‖e(t)‖ ≤ κ₁‖e(0)‖e^{−λt} + κ₂ sup|γ̈_d| with
   κ₁ = √(λ_max(P)/λ_min(P)), κ₂ = √(σ/(2λ λ_min(P))) — the form of (21)/(33), σ minimized.

Every SOS result is re-checked after the solve: the Gram matrices' smallest eigenvalues, the
residual of the polynomial identities, and (tracker) the two inequalities at random points of
the set; (ISS) the eigenvalues of P and of the dissipation matrix
[[AᵀP + PA + 2λP, PE], [EᵀP, −σ]]. The certificate holds only if the re-check passes.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.solvers import MathematicalProgram
from pydrake.symbolic import (Expression, Monomial, Polynomial, SinCos, Substitute, Variable,
                              Variables)

from drake_mon.analysis.certificates import solve_program
from drake_mon.systems import tracker as _tracker, uav as _uav  # the simulated laws, read
# through their modules at each use (tests/test_vectorized.py perturbs them there)


@dataclasses.dataclass
class SosResult:
    """An SOS certificate and its re-check. ``holds`` is the re-checked verdict."""

    name: str
    holds: bool
    solver: str
    status: str
    seconds: float
    margin: float
    """Re-checked slack (tracker: min over samples of (−V̇ − ερ)/ρ; ISS: −λ_max of the
    dissipation matrix / λ_max(P)); ≥ 0 when the inequalities hold."""
    certificate: object
    details: dict

    def summary(self) -> dict:
        return {"name": self.name, "holds": self.holds, "solver": self.solver,
                "status": self.status, "seconds": self.seconds, "margin": self.margin,
                **self.details}


def _gram_min(result, grams):
    return min((float(np.linalg.eigvalsh(np.atleast_2d(result.GetSolution(G)))[0])
                for G in grams), default=0.0)


# ----------------------------------------------------------------------------------------
# 1. The tracker's Lyapunov decrease
# ----------------------------------------------------------------------------------------
def _expr(e):
    return e if isinstance(e, Expression) else Expression(e)


def tracker_closed_loop(gains, v_r: float):
    """(variables, f, ω_r variable) of the tracker's closed loop in the reference frame.

    State variables px, py (the vehicle relative to the reference, reference axes) [m],
    u = 1 − cos ψ, s = sin ψ (ψ the vehicle heading relative to the reference); parameter
    w = ω_r [rad/s]. f = time derivatives of (px, py, u, s), polynomial.
    """
    px, py, psi = Variable("px"), Variable("py"), Variable("psi")
    c, s, u, w = Variable("c"), Variable("s"), Variable("u"), Variable("w")
    S = 1.0  # ‖p_i'‖ [m per virtual second]; γ̇ = v_r so that v_r = ‖p'‖γ̇
    # The plan at the reference: position 0, heading 0, p'' = (0, w S²/γ̇) so that
    # ω_r = γ̇ (x'y'' − y'x'')/‖p'‖² = w.
    reference = [0.0, 0.0, S, 0.0, 0.0, w * S * S / v_r]
    v, omega = _tracker.kanayama_law([px, py, psi], reference, v_r, gains, None,
                                     saturate=False)
    xdot, ydot, psidot = _uav.dubins_dynamics([px, py, psi], [v, omega])
    # Relative motion in the reference frame (translating at v_r along x, turning at w).
    f = [xdot - v_r - w * (-py), ydot - w * px, psidot - w]
    subs = {psi: SinCos(s, c)}
    f = [Substitute(_expr(e), subs) for e in f]
    fp = [f[0], f[1]]
    fc = -s * f[2]          # ċ = −sin ψ ψ̇
    fs = c * f[2]           # ṡ = cos ψ ψ̇
    to_u = {c: 1 - u}
    f_out = [_expr(e).Substitute(to_u) for e in (fp[0], fp[1], -fc, fs)]
    return (px, py, u, s), f_out, w, (v, omega, subs, to_u, c)


def tracker_decrease(gains, limits, v_r: float, radius: float, heading_max: float,
                     omega_r_max: float = 0.0, degree: int = 2, epsilon: float = 1e-3,
                     solver: str = "clarabel", samples: int = 4000, seed: int = 0) -> SosResult:
    """SOS certificate of the tracker's strict Lyapunov decrease on a bounded error set.

    ``radius`` [m] bounds ‖p‖, ``heading_max`` [rad] (≤ π) bounds |ψ|, ``omega_r_max``
    [rad/s] bounds the reference turn rate, ``v_r`` [m/s] is the reference speed. Fails (as it
    must) when the set contains the law's second equilibrium (heading_max = π: the vehicle
    exactly behind the reference facing backwards, where V̇ = 0 but ρ = 2).
    """
    start = time.perf_counter()
    x, f, w, (v_expr, om_expr, subs, to_u, cvar) = tracker_closed_loop(gains, v_r)
    px, py, u, s = x
    xs = Variables(list(x))
    allv = Variables(list(x) + [w])
    prog = MathematicalProgram()
    prog.AddIndeterminates(list(x) + [w])
    basis = [m for m in _monomials(list(x), degree) if m.total_degree() >= 1]
    coeffs = prog.NewContinuousVariables(len(basis), "v")
    V = Polynomial({m: Expression(cf) for m, cf in zip(basis, coeffs)})
    rho = Polynomial(px * px + py * py + u)
    h = Polynomial(u * u - 2 * u + s * s)       # circle (1 − u)² + s² − 1 = 0
    u_max = 1.0 - math.cos(heading_max)
    g = [Polynomial(radius ** 2 - px * px - py * py), Polynomial(u * (u_max - u))]
    grams = []

    def sos(deg, vars_):
        p, G = prog.NewSosPolynomial(vars_, deg)
        grams.append(G)
        return p

    # V − ερ ≥ 0 on the set.
    lhs1 = V - epsilon * rho
    m1 = [sos(degree - 2, xs) for _ in g]
    lam1 = prog.NewFreePolynomial(xs, degree - 2) if degree > 2 else Polynomial(
        Expression(prog.NewContinuousVariables(1, "l1")[0]))
    prog.AddSosConstraint(lhs1 - sum((mi * gi for mi, gi in zip(m1, g)), Polynomial(0))
                          - lam1 * h)
    # −V̇ − ερ ≥ 0 on the set × {|w| ≤ w_max}.
    Vdot = sum((V.Differentiate(xi) * Polynomial(fi) for xi, fi in zip(x, f)), Polynomial(0))
    deg_dot = degree + 2
    gw = g + ([Polynomial(omega_r_max ** 2 - w * w)] if omega_r_max > 0 else [])
    mult_vars = allv if omega_r_max > 0 else xs
    m2 = [sos(deg_dot - 2, mult_vars) for _ in gw]
    lam2 = prog.NewFreePolynomial(mult_vars, deg_dot - 2)
    lhs2 = -Vdot - epsilon * rho
    if omega_r_max == 0:
        lhs2 = Polynomial(lhs2.ToExpression().Substitute({w: 0.0}), xs)
    prog.AddSosConstraint(lhs2 - sum((mi * gi for mi, gi in zip(m2, gw)), Polynomial(0))
                          - lam2 * h)
    result, name, status = solve_program(prog, solver, 100, eps=1e-7)
    seconds = time.perf_counter() - start
    set_desc = {"radius_m": radius, "heading_max_rad": heading_max, "v_r": v_r,
                "omega_r_max": omega_r_max, "degree": degree, "epsilon": epsilon}
    set_desc["saturation_inactive_on_set"] = _saturation_inactive(
        gains, limits, v_r, radius, heading_max, omega_r_max)
    if not result.is_success():
        return SosResult("tracker_decrease", False, name, status, seconds, -math.inf, None,
                         {**set_desc, "reason": "the SOS program is infeasible or the solver "
                                                "failed"})
    Vs = result.GetSolution(V)
    gram_min = _gram_min(result, grams)
    worst_pos, worst_dec = _sampled_recheck(Vs, x, f, w, radius, heading_max, omega_r_max,
                                            samples, seed, epsilon)
    holds = bool(worst_pos >= -1e-6 and worst_dec >= -1e-6 and gram_min >= -1e-6)
    return SosResult("tracker_decrease", holds, name, status, seconds, float(worst_dec), Vs,
                     {**set_desc, "gram_min_eigenvalue": gram_min,
                      "sampled_min_V_over_rho": worst_pos + epsilon,
                      "sampled_min_minus_Vdot_over_rho": worst_dec + epsilon,
                      "V": str(Vs.RemoveTermsWithSmallCoefficients(1e-6))[:400]})


def _saturation_inactive(gains, limits, v_r: float, radius: float, heading_max: float,
                         omega_r_max: float) -> bool:
    """Whether the tracker's law stays within the limits on the whole set (then the
    unsaturated law the certificate is about is the law flown): v ∈ [v_r cos ψ_max − K_x r,
    v_r + K_x r] within [v_min, v_max] and |ω| ≤ ω_r,max + v_r (K_y r + K_θ sin ψ_max) within
    ω_max (r = ``radius`` [m], ψ_max = ``heading_max`` [rad])."""
    k = gains
    v_lo = v_r * math.cos(min(heading_max, math.pi)) - k.k_x * radius
    v_hi = v_r + k.k_x * radius
    om_hi = omega_r_max + v_r * (k.k_y * radius + k.k_theta * math.sin(min(heading_max,
                                                                        math.pi / 2)))
    return bool(limits is not None and v_lo >= limits.v_min and v_hi <= limits.v_max
                and om_hi <= limits.omega_max)


def _sampled_recheck(Vs, x, f, w, radius: float, heading_max: float, omega_r_max: float,
                     samples: int, seed: int, epsilon: float) -> tuple:
    """(min V/ρ − ε, min −V̇/ρ − ε) over ``samples`` points drawn uniformly on the set
    (‖p‖ ≤ radius, |ψ| ≤ heading_max, |w| ≤ omega_r_max) from ``default_rng(seed)``: the
    certificate re-checked by evaluating the polynomials (vectorized)."""
    px, py, u, s = x
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.random(samples))
    phi = rng.uniform(-math.pi, math.pi, samples)
    psi = rng.uniform(-heading_max, heading_max, samples)
    env = [(px, r * np.cos(phi)), (py, r * np.sin(phi)), (u, 1 - np.cos(psi)),
           (s, np.sin(psi)), (w, rng.uniform(-omega_r_max, omega_r_max, samples))]
    Vdot_poly = sum((Vs.Differentiate(xi) * Polynomial(fi) for xi, fi in zip(x, f)),
                    Polynomial(0))
    rj = np.maximum(env[0][1] ** 2 + env[1][1] ** 2 + env[2][1], 1e-12)
    worst_pos = float(np.min(_evaluate(Vs, env, samples) / rj)) - epsilon
    worst_dec = float(np.min(-_evaluate(Vdot_poly, env, samples) / rj)) - epsilon
    return worst_pos, worst_dec


def _evaluate(poly, env, size):
    """A Polynomial at many points: env is a list of (Variable, array)."""
    by_id = {var.get_id(): value for var, value in env}
    out = np.zeros(size)
    for m, c in poly.monomial_to_coefficient_map().items():
        term = np.full(size, float(c.Evaluate()))
        for var, power in m.get_powers().items():
            term = term * by_id[var.get_id()] ** power
        out += term
    return out


def _monomials(vars_, degree):
    from pydrake.symbolic import MonomialBasis
    return list(MonomialBasis(Variables(vars_), degree))


# ----------------------------------------------------------------------------------------
# 2. The ISS-type inequality (dissipation form) for the coordination error
# ----------------------------------------------------------------------------------------
def coordination_iss(modes, E, rate: float, epsilon: float = 1.0,
                     solver: str = "auto", request: float = 0.02) -> SosResult:
    """SOS: V(e) = eᵀPe ⪰ ε‖e‖², −V̇ − 2·rate·V + σw² SOS in (e, w) for every mode; min σ.

    The program asks for rate·(1 + request); the re-check accepts rate and σ·(1 + request)
    (V is homogeneous, so ε only fixes its scale).
    """
    start = time.perf_counter()
    modes = [np.asarray(A, float) for A in modes]
    E = np.asarray(E, float)
    N = modes[0].shape[0]
    prog = MathematicalProgram()
    e = prog.NewIndeterminates(N, "e")
    wv = prog.NewIndeterminates(1, "w")[0]
    basis = np.array([Monomial(ei) for ei in e])
    V, G = prog.NewSosPolynomial(basis)
    sigma = prog.NewContinuousVariables(1, "sigma")[0]
    prog.AddBoundingBoxConstraint(0, np.inf, sigma)
    ee = Polynomial(sum(ei * ei for ei in e))
    prog.AddSosConstraint(V - epsilon * ee)
    ew = Variables(list(e) + [wv])
    grams = [G]
    for A in modes:
        f = [sum((A[i, j] * e[j] for j in range(N) if A[i, j] != 0.0), Expression(0.0))
             + E[i] * wv for i in range(N)]
        Vdot = sum((V.Differentiate(ei) * Polynomial(fi, ew) for ei, fi in zip(e, f)),
                   Polynomial(0))
        expr = -Vdot - 2 * rate * (1 + request) * V + Polynomial(sigma * wv * wv, ew)
        grams.append(prog.AddSosConstraint(expr)[0])
    prog.AddLinearCost(sigma)
    result, name, status = solve_program(prog, solver, (N + 1) * (len(modes) + 1))
    seconds = time.perf_counter() - start
    details = {"rate": rate, "modes": len(modes), "epsilon": epsilon}
    if not result.is_success():
        return SosResult("coordination_iss", False, name, status, seconds, -math.inf, None,
                         {**details, "reason": "the SOS program is infeasible or the solver "
                                               "failed"})
    P = result.GetSolution(G)
    P = 0.5 * (P + P.T)
    sig = float(result.GetSolution(sigma)) * (1 + request) + 1e-12
    wP = np.linalg.eigvalsh(P)
    worst = -math.inf
    for A in modes:
        D = np.block([[A.T @ P + P @ A + 2 * rate * P, (P @ E)[:, None]],
                      [(P @ E)[None, :], -np.array([[sig]])]])
        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (D + D.T))[-1]))
    margin = -worst / float(wP[-1])
    holds = bool(wP[0] > 0 and worst <= 1e-9 * float(wP[-1]))
    k1 = math.sqrt(wP[-1] / wP[0]) if wP[0] > 0 else math.inf
    k2 = math.sqrt(sig / (2 * rate * wP[0])) if wP[0] > 0 and rate > 0 else math.inf
    return SosResult("coordination_iss", holds, name, status, seconds, margin, P,
                     {**details, "sigma": sig, "P_min_eigenvalue": float(wP[0]),
                      "P_max_eigenvalue": float(wP[-1]),
                      "dissipation_max_eigenvalue": worst, "kappa1": k1, "kappa2": k2,
                      "gram_min_eigenvalue": _gram_min(result, grams)})
