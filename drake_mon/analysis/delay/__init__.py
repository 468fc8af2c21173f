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
offset). Stability is that of the homogeneous part, which this package analyses:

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

The package, one concept a module: :mod:`~drake_mon.analysis.delay.model` (the delay system
of one graph), :mod:`~drake_mon.analysis.delay.spectrum` (τ* and the rightmost root),
:mod:`~drake_mon.analysis.delay.certificates` (the LK certificates),
:mod:`~drake_mon.analysis.delay.margin` (a scenario's margins, what verify reports, and their
analysis begun in a forked process), :mod:`~drake_mon.analysis.delay.report` (what a run's
verdict says about the delay it flew) and :mod:`~drake_mon.analysis.delay.simulation` (the
coordination loop alone, delayed). Their names are all read from here.
"""

from __future__ import annotations

from drake_mon.analysis.delay.certificates import (DelayCertificate, _jump_phi, _phi,
                                                   _phi_parts, _recheck, _vertices,
                                                   certified_delay, certified_jump_delay,
                                                   certified_rate, jump_certificate,
                                                   jump_graphs, lk_certificate)
from drake_mon.analysis.delay.margin import (BACKGROUND_STATES, CURVE_FRACTIONS,
                                             MAX_CERTIFIED_STATES, TIME_VARYING_RATE,
                                             StartedAnalysis, _delay_analysis, _edges,
                                             _forked_analysis, _isomorphic, delay_analysis,
                                             graph_margins, start_delay_analysis)
from drake_mon.analysis.delay.model import (DelaySystem, _delayed_dynamics, _gamma_map,
                                            characteristic_residual, delay_system,
                                            pair_couplings, settled_error)
from drake_mon.analysis.delay.report import (_margins_of, delay_phrase, delay_section,
                                             margin_summary)
from drake_mon.analysis.delay.simulation import simulate_coordination
from drake_mon.analysis.delay.spectrum import (COARSE, ESTIMATE, MOTION, _branches, _cheb,
                                               _coarse_intervals, _eig, _fine_brackets,
                                               _fine_crossings, _match, _newton, _refine,
                                               _refined, delay_margin, exact_rate,
                                               rightmost_root)

__all__ = [
    "DelaySystem", "delay_system", "pair_couplings", "characteristic_residual",
    "settled_error", "delay_margin", "rightmost_root", "exact_rate", "COARSE", "MOTION",
    "ESTIMATE", "DelayCertificate", "lk_certificate", "jump_graphs", "certified_jump_delay",
    "jump_certificate", "certified_delay", "certified_rate", "MAX_CERTIFIED_STATES",
    "TIME_VARYING_RATE", "graph_margins", "CURVE_FRACTIONS", "delay_analysis",
    "BACKGROUND_STATES", "StartedAnalysis", "start_delay_analysis", "margin_summary",
    "delay_section", "delay_phrase", "simulate_coordination",
]
