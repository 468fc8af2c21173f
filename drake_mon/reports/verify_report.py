"""What ``drake-mon verify`` finds, as data: :class:`VerifyReport` (``verify.json``) and
:class:`BoundCheck` (a run's ‖x_TC(t)‖ against the bound (21)); :data:`VERDICTS`, the words
printed for a verdict. Rates in 1/s, times in s.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class BoundCheck:
    """A run's ‖x_TC(t)‖ against the bound (21) (step 4 of
    :func:`~drake_mon.reports.verify.verify`).

    A bound that was not drawn (no Theorem 1 constants, no certificate with κ₁, κ₂) leaves
    its fields None.
    """

    t: np.ndarray
    """(K,) the run's log times [s]."""
    x_tc_norm: np.ndarray
    """(K,) ‖x_TC(t)‖ of the run (:func:`drake_mon.metrics.x_tc_norm`) [s]."""
    sup_gamma_ddot_d_observed: float
    """sup |γ̈_d| of the run [1/s], the input term of (21): from the pace law on the run's state
    (:func:`drake_mon.metrics.assumption_bounds`), between jumps if γ̇_d jumps."""
    x_tc0_norm_run: float
    """‖x_TC(0)‖ of the run [s]."""
    bound_theorem1: np.ndarray | None = None
    """(K,) bound (21) with Theorem 1's κ₁, κ₂, λ_TC (from (32))."""
    theorem1_bound_above_simulation: bool | None = None
    theorem1_min_ratio: float | None = None
    """min over t of bound / ‖x_TC‖ (≥ 1 when the bound holds)."""
    bound_certified: np.ndarray | None = None
    """(K,) the same bound with the best certificate's κ₁, κ₂ and rate."""
    certified_bound_above_simulation: bool | None = None
    certified_min_ratio: float | None = None
    mu_of_run: float | None = None
    """μ(T) of (9) on the graphs the run had, at the report's T."""
    T_min_of_run: float | None = None
    """The smallest T with μ > 0 on the run's graphs [s] (None: no such T)."""
    gamma_dot_d_jump: dict | None = None
    """The largest jump of γ̇_d, when, how many (None: γ̇_d continuous, (18) can hold)."""

    def summary(self) -> dict:
        """The numbers (no arrays), for verify.json."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if not isinstance(getattr(self, f.name), np.ndarray)}


VERDICTS = {"stable": "stable", "unstable": "UNSTABLE", "not certified":
            "stability not certified"}
"""``VerifyReport.verdict`` -> the word ``drake-mon verify`` prints."""


@dataclasses.dataclass
class VerifyReport:
    """What :func:`~drake_mon.reports.verify.verify` finds (``verify.json`` is
    :meth:`to_dict`; see the README).

    Rates are in 1/s, T in s; None where a step does not apply.
    """

    scenario: str
    n: int
    n_leaders: int
    mu: float = 0.0
    """μ(T) of the PE condition (9) at the reported T."""
    T: float | None = None
    """The window T of (9) that maximizes Theorem 1's γ̄_λ [s]."""
    T_min: float | None = None
    """The smallest T with μ(T) > 0 [s] (None: (9) fails)."""
    mu_kind: str = ""
    """How μ was found ("schedule (exact)", the worst case over sampled paths, …)."""
    mu_expected: float | None = None
    """μ of the expected Laplacian (random processes only)."""
    deterministic: bool = True
    """The graph process is a fixed schedule (else i.i.d. random or with dropouts)."""
    lmi_32_feasible: bool = False
    """(32) holds for the scenario's gains at some δ (an SDP, re-checked)."""
    lambda_tc: float | None = None
    """The largest decay rate λ_TC that (32) certifies [1/s]."""
    delta: float | None = None
    """The δ at which it does [1/s]."""
    delta_fraction: float | None = None
    """δ over the paper's limit (n_l/n)/(4b) [–]."""
    kappa1: float | None = None
    """κ₁ of the bound (21) at that δ [–]."""
    kappa2: float | None = None
    """κ₂ of the bound (21) at that δ [s]."""
    gamma_bar_lambda: float | None = None
    """γ̄_λ of (28) used throughout [1/s]: (a/b)nμ/(1 + (a/b)nT)² (the cited lemma's form)."""
    gamma_bar_lambda_as_printed: float | None = None
    """γ̄_λ as Appendix B prints it (an extra 1/T) [1/s²·s]: reported, not used."""
    k_lambda: float | None = None
    """Khalil's Lemma 4.14 constant used in c̄₂, κ₁, κ₂ and (21), e^{γ̄_λT} [–] (paper: 1)."""
    lmi_32_feasible_as_printed: bool | None = None
    """(32) with the printed γ̄_λ and k_λ = 1 (the printed-formula figure)."""
    lambda_tc_as_printed: float | None = None
    """The largest λ_TC of (32) with the printed γ̄_λ and k_λ = 1 [1/s] (null: infeasible)."""
    condition_19: bool = False
    """(19): γ̇_d,max < γ̇_i,max."""
    condition_20: bool = False
    """(20) at that δ."""
    certified_rate: float | None = None
    """The best re-checked certificate's decay rate [1/s]."""
    certified_rate_solver: str | None = None
    """The SDP solver that found it."""
    certified_rate_kind: str | None = None
    """"common_quadratic", "periodic", "mean_square" or "stein_period"."""
    exact_rate: float | None = None
    """The Floquet rate of a periodic schedule [1/s] (negative: ‖x_TC‖ grows)."""
    exact_rate_kind: str | None = None
    exact_mean_square_rate: float | None = None
    """The exact mean-square rate of a random graph process [1/s]: i.i.d. graphs, or a
    schedule with i.i.d. link losses (a periodic Markov-jump system, second-moment recursion
    over one period)."""
    mean_square_spectral_radius: float | None = None
    """ρ of the second-moment map of one period (< 1: mean-square stable) [–]."""
    mean_square_period: float | None = None
    """The period of that map [s] (one network update for an i.i.d. process)."""
    floquet_spectral_radius: float | None = None
    """ρ of the monodromy matrix of one schedule period [–] (< 1: stable)."""
    certified_over_lambda_tc: float | None = None
    """certified_rate / λ_TC [–] (> 1: the certificate is sharper than Theorem 1)."""
    stable: bool = False
    """Something proves exponential stability (:mod:`drake_mon.reports.verify`)."""
    verdict: str = "not certified"
    """"stable"; "unstable" (a schedule whose monodromy has ρ ≥ 1: proven not to decay);
    "not certified" (neither proven)."""
    certificates: list = dataclasses.field(default_factory=list)
    sos: list = dataclasses.field(default_factory=list)
    simulation: BoundCheck | None = None
    messages: list = dataclasses.field(default_factory=list)
    theorem1: dict | None = None
    theorem1_appendix_b_gains: dict | None = None
    paper_discrepancies: list = dataclasses.field(default_factory=list)
    delay_margin: dict | None = None
    """Communication delay (:mod:`drake_mon.analysis.delay`): the exact margin τ* of each
    graph of the schedule, the Lyapunov–Krasovskii τ_cert common to them (constant and
    time-varying delay), the ratio, and the decay rate against τ (None: not computed)."""
    faults: list = dataclasses.field(default_factory=list)
    """Per fault of the scenario (:func:`drake_mon.analysis.faults.fault_analysis`): the
    vehicles left, μ and T of (9) on their network, the certified and exact rates, and
    the phrase ("after uav2 is lost at 120 s the network's μ is …; certified rate …")."""
    timing_seconds: dict = dataclasses.field(default_factory=dict)
    """Wall time of each step [s]."""

    def to_dict(self) -> dict:
        """Plain data for verify.json (the simulation's arrays left out)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["simulation"] = None if self.simulation is None else self.simulation.summary()
        return out
