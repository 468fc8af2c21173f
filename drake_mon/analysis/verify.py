"""``drake-mon verify``: the paper's guarantees for a scenario, as one report.

:func:`verify` runs, in order:

1. the PE condition (9) for the scenario's graph process (:mod:`.graphs`): for a fixed
   schedule μ(T) exactly; for a random process or dropouts, μ of the expected Laplacian and
   the worst case over ``samples`` seeded sample paths of the mission's Network on [0, t_f];
   the smallest T with μ > 0, and the T that maximizes Theorem 1's γ̄_λ;
2. Theorem 1 (:mod:`.theorem1`) with the scenario's gains and with the proof's own gains;
3. the certificates (:mod:`.certificates`, :mod:`.sos`) on the error dynamics read from the
   mission's coordination blocks (:mod:`.error_dynamics`): a common quadratic Lyapunov function
   (all graphs connected), a periodic P(t) (a periodic schedule with disconnected graphs), or
   mean-square stability (an i.i.d. process with few enough links to enumerate its graphs);
   the exact Floquet or mean-square rate as a cross-check; the tracker's SOS decrease and the
   ISS-type SOS inequality;
4. a simulated run (``drake_mon.mission.simulate``) with the bound (21) drawn over ‖x_TC(t)‖;
5. the delay margin of the schedule's graphs (:mod:`.delay`);
6. per fault of the scenario (:mod:`.faults`: a vehicle lost, a radio lost), the network of
   the vehicles left judged by (9) and the certificates.

The verdict ``stable`` is True only when something *proves* exponential stability: the exact
Floquet rate of a periodic schedule (ρ(Φ) < 1), a re-checked certificate, or the exact
mean-square rate of an i.i.d. process. When (9) holds but the closed loop is not stable, the
messages say so plainly and no rate is reported as if it were one.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from drake_mon.util import progress
from drake_mon.util.files import writing
from drake_mon.analysis import certificates as cert
from drake_mon.analysis import graphs
from drake_mon.analysis import sos
from drake_mon.analysis.error_dynamics import model_for
from drake_mon.analysis.linalg import distinct, expm
from drake_mon.metrics import assumption_bounds, x_tc_norm
from drake_mon.util.threads import one_blas_thread
from drake_mon.analysis.theorem1 import (DISCREPANCIES, appendix_b_gains, best_T, bound_21,
                                         theorem1_for_scenario)

from drake_mon.analysis.network_judgement import (  # noqa: E402,F401  (verify's API)
    MAX_ENUMERATED_LINKS, MAX_SDP_STATES, certify as _certify, markov_jump_steps, pe_analysis)

_distinct = distinct


def _tracker_speed(scenario, plan):
    if plan is not None:
        t = np.linspace(0.0, scenario.t_f, 400)
        d = plan.evaluate(t, 1)
        return float(np.median(np.linalg.norm(d, axis=-1)))
    return 0.5 * (scenario.limits.v_min + scenario.limits.v_max)


def theorem1_messages(th, thb=None) -> list[str]:
    """Plain-text findings on Theorem 1 for the scenario's gains (and the proof's gains)."""
    out = [f"Theorem 1 is evaluated with γ̄_λ = (a/b)nμ/(1 + (a/b)nT)² = "
           f"{th.gamma_bar_lambda:.4g} 1/s (the cited lemma; the printed form with 1/T gives "
           f"{th.gamma_bar_lambda_as_printed:.4g}) and k_λ = e^{{γ̄_λT}} = {th.k_lambda:.4g} "
           "(the paper takes 1)"]
    lmi = th.lmi
    if lmi.feasible:
        inside = lmi.delta < lmi.delta_max
        out.append(f"(32) is feasible for the scenario's gains: largest λ_TC = "
                   f"{lmi.lambda_tc:.4g} 1/s at δ = {lmi.delta:.4g} ({lmi.delta_fraction:.3g} "
                   f"of the paper's limit (n_l/n)/(4b)"
                   + ("" if inside else ", beyond it") + f"), c̄₃ = {lmi.c3:.4g}, "
                   f"β = {lmi.beta:.4g} (SDP, {lmi.solver}, re-checked)")
        out.append(f"at that δ: (19) {'holds' if th.condition_19 else 'fails'}; κ₁ = "
                   f"{th.kappa1:.4g}, κ₂ = {th.kappa2:.4g}; (20) "
                   + ("holds" if th.condition_20 else "fails: " + th.condition_20_reason))
    else:
        out.append(f"(32) is infeasible for the scenario's gains: {lmi.reason}. Theorem 1's "
                   "bound (21) has no constants for these gains")
        if th.condition_20_necessary:
            out.append(th.condition_20_necessary)
    printed = th.lmi_as_printed
    if printed is not None and printed.feasible != lmi.feasible:
        out.append("with the printed γ̄_λ and k_λ = 1, (32) would be "
                   + (f"feasible (λ_TC = {printed.lambda_tc:.4g} 1/s)" if printed.feasible
                      else "infeasible") + ": the verdict above does not rest on them")
    if thb is not None:
        lb = thb.lmi
        out.append(f"with the proof's gains a = b/n = {thb.a:.4g}, k = γ̄_λ/(4bn) = "
                   f"{thb.k:.3g} (b = {thb.b:g}): (32) is "
                   + (f"feasible, largest λ_TC = {lb.lambda_tc:.3g} 1/s "
                      f"({lb.delta_fraction:.3g} of (n_l/n)/(4b))" if lb.feasible
                      else f"infeasible ({lb.reason})"))
    return out


@dataclasses.dataclass
class BoundCheck:
    """A run's ‖x_TC(t)‖ against the bound (21) (step 4 of :func:`verify`).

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
    """What :func:`verify` finds (``verify.json`` is :meth:`to_dict`; see the README).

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
    """Something proves exponential stability (see the module docstring)."""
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
    """Communication delay (:mod:`.delay`): the exact margin τ* of each graph of the
    schedule, the Lyapunov–Krasovskii τ_cert common to them (constant and time-varying
    delay), the ratio, and the decay rate against τ (None: not computed)."""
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


def verify(scenario, plan=None, *, samples: int = 10, solver: str = "auto",
           simulate: bool = True, log=None) -> VerifyReport:
    """The verification report of a scenario: steps 1–4 of the module docstring.

    Args:
        scenario: the Scenario.
        plan: the plan of the simulated run (default: the optimizer-free offset-path plan —
            the coordination loop does not depend on the trajectories).
        samples: seeded sample paths of a random graph process for (9).
        solver: the SDP solver of the certificates ("auto", "clarabel", "scs", "csdp").
        simulate: False skips step 4.
        log: an existing MissionLog to compare the bound with instead of simulating.

    Returns:
        VerifyReport: the findings, the verdict and the messages.
    """
    with one_blas_thread():  # small matrices: a threaded BLAS only oversubscribes
        return _verify(scenario, plan, samples, solver, simulate, log)


def _verify(scenario, plan, samples, solver, simulate, log) -> VerifyReport:
    start = time.perf_counter()
    report = VerifyReport(scenario=scenario.name, n=scenario.n,
                          n_leaders=len(scenario.leaders), paper_discrepancies=DISCREPANCIES)
    timing = report.timing_seconds

    # Quiet unless drake_mon.util.progress is configured (the command line on a terminal): the
    # step now running and how many are done (no total: a step count that others extend).
    bar = progress.Bar(None, "verify", unit="step", leave=False)

    def timed(name, step, *args):
        bar.describe(f"verify: {name}")
        t0 = time.perf_counter()
        out = step(*args)
        timing[name] = time.perf_counter() - t0
        bar.update(1)
        return out

    model = model_for(scenario)
    from drake_mon.analysis import delay
    margins = delay.start_delay_analysis(scenario, model.n_error, solver)  # beside the rest
    try:
        _steps(scenario, plan, samples, solver, simulate, log, model, report, timed, margins)
    finally:
        margins.cancel()
    bar.close()
    timing["total"] = time.perf_counter() - start
    return report


def _steps(scenario, plan, samples, solver, simulate, log, model, report, timed, margins):
    """The steps of :func:`verify` in order; ``margins``: the delay analysis begun."""
    pe = timed("pe", _check_pe, scenario, samples, report)
    x0_norm = float(np.linalg.norm(model.initial_error(
        [v.initial_gamma for v in scenario.vehicles])))
    th = _check_theorem1(scenario, pe, x0_norm, report)
    cr = timed("certificates", _check_stability, scenario, model, pe, th, solver, report)
    timed("sos", _check_sos, scenario, plan, model, cr, solver, report)
    timed("simulation", _check_simulation, scenario, plan, log, simulate, model, th, cr,
          x0_norm, pe, report)
    timed("delay_margin", _check_delay, margins, report)
    timed("faults", _check_faults, scenario, samples, solver, report)


def _check_faults(scenario, samples: int, solver: str, report: VerifyReport) -> None:
    """Step 6: each fault's network of the vehicles left (:mod:`.faults`)."""
    if not scenario.faults:
        return
    from drake_mon.analysis.faults import fault_analysis
    report.faults = fault_analysis(scenario, samples, solver)
    report.messages.extend(f["phrase"] for f in report.faults)


def _check_delay(margins, report: VerifyReport) -> None:
    """Step 5 (beyond the paper): the delay margin of the schedule's graphs (:mod:`.delay`,
    begun by :func:`~drake_mon.analysis.delay.start_delay_analysis`: a large network's in a
    process of its own while the other steps run); the LK certificate only up to
    MAX_SDP_STATES error states."""
    dm = margins.result()
    report.delay_margin = dm
    if dm.get("ratio") is not None:
        report.messages.append(
            f"delay margin (continuous delivery, γ_j(t − τ)): exact τ* = {dm['tau_star']:.4g} s "
            f"(smallest over the schedule's graphs), certified τ_cert = {dm['tau_cert']:.4g} s "
            f"(ratio {dm['ratio']:.3g}; {dm['tau_cert_time_varying']:.3g} s for a delay "
            f"varying at |τ̇| ≤ {dm['time_varying_rate']:g}, {dm['tau_cert_jumping']:.3g} s "
            "for a delay per link that jumps); the delay flown, "
            + (f"{dm['delay_flown']:g} s, is " if dm.get("delay_distribution") is None else
               f"random per message ({dm['delay_distribution']}) up to {dm['delay_flown']:g} s, "
               "has its bound "
               + ("inside" if dm['delay_flown'] <= dm['tau_cert_jumping'] else "outside")
               + " the jumping-delay margin and ")
            + f"{'inside' if dm['inside_certified_margin'] else 'outside'} the certified margin")
    elif dm.get("tau_star") is not None:
        report.messages.append(f"delay margin (continuous delivery, γ_j(t − τ)): exact τ* = "
                               f"{dm['tau_star']:.4g} s (smallest over the schedule's "
                               f"graphs); {dm.get('message')}")
    else:
        report.messages.append(f"delay margin: {dm.get('message')}")


def write_delay_figure(report: VerifyReport, path) -> Path | None:
    """The decay rate against the delay: exact (rightmost root of the slowest graph) and
    certified (the common LK functional), with τ_cert, τ*, τ_cert,jump and the delay flown
    marked.

    Returns:
        Path | None: ``path``, or None without a delay margin.
    """
    dm = report.delay_margin
    if not dm or not dm.get("curve") or not dm["curve"]["tau"]:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = dm["curve"]
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(c["tau"], c["exact_rate"], "o-", label="exact (rightmost root, slowest graph)")
    ax.plot(c["tau"], c["certified_rate"], "s--", label="certified (LK functional, Wirtinger)")
    ax.axvline(dm["tau_cert"], color="tab:green", ls=":", label=f"τ_cert = {dm['tau_cert']:.3g} s")
    ax.axvline(dm["tau_star"], color="tab:red", ls=":", label=f"τ* = {dm['tau_star']:.3g} s")
    if dm.get("tau_cert_jumping"):
        ax.axvline(dm["tau_cert_jumping"], color="tab:purple", ls="-.",
                   label=f"τ_cert,jump = {dm['tau_cert_jumping']:.3g} s (a delay per link "
                   "that jumps)")
    if dm.get("delay_flown"):
        ax.axvline(dm["delay_flown"], color="0.4", ls="--",
                   label=(f"τ_max = {dm['delay_flown']:.3g} s flown (random)"
                          if dm.get("delay_distribution") else
                          f"τ = {dm['delay_flown']:.3g} s flown"))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("delay τ [s]")
    ax.set_ylabel("decay rate of ‖x_TC‖ [1/s]")
    ax.set_title(f"{report.scenario}: decay rate against communication delay")
    ax.set_xlim(left=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
              frameon=False)  # below the axes: never over a line
    fig.tight_layout()
    with writing(path):
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _check_pe(scenario, samples: int, report: VerifyReport) -> dict:
    """Step 1: the PE condition (9); fills μ, T, T_min and says whether (9) holds."""
    pe = pe_analysis(scenario, samples)
    report.mu, report.T, report.T_min = pe["mu"], pe["T"], pe["T_min"]
    report.mu_kind, report.mu_expected = pe["kind"], pe.get("mu_expected")
    report.deterministic = pe["deterministic"]
    if pe["T_min"] is None:
        report.messages.append(f"PE condition (9) fails: μ = 0 because {pe['reason']}")
    else:
        report.messages.append(f"PE condition (9) holds ({pe['kind']}): μ(T) > 0 for every "
                               f"T > {pe['T_min']:.3g} s; T = {pe['T']:.3g} s maximizes "
                               f"γ̄_λ, μ(T) = {pe['mu']:.4g}")
    if not pe["deterministic"]:
        report.messages.append("for an i.i.d. dropout/random process (9) holds only on the "
                               "sampled horizon: over [0, ∞) a run of lost links longer than "
                               "any T occurs almost surely, so Theorem 1 is applied to the "
                               "sampled worst case")
    return pe


def _check_theorem1(scenario, pe: dict, x0_norm: float, report: VerifyReport):
    """Step 2: Theorem 1 with the scenario's gains and the proof's (Appendix B) gains;
    returns the scenario's Theorem1 (None when μ = 0)."""
    c = scenario.coordination
    report.condition_19 = c.gamma_dot_d_max < c.gamma_dot_max
    if not pe["mu"] > 0:
        report.messages.append("Theorem 1 does not apply (μ = 0)")
        return None
    th = theorem1_for_scenario(scenario, pe["mu"], pe["T"], x0_norm, as_printed=True)
    gains = appendix_b_gains(scenario.n, c.b, pe["mu"], pe["T"])
    thb = theorem1_for_scenario(dataclasses.replace(scenario, coordination=dataclasses.replace(
        c, a=gains["a"], k=gains["k"])), pe["mu"], pe["T"], x0_norm)
    report.lmi_32_feasible = th.lmi.feasible
    report.lambda_tc, report.delta = th.lambda_tc, th.delta
    report.delta_fraction = th.lmi.delta_fraction if th.lmi.feasible else None
    report.kappa1, report.kappa2 = th.kappa1, th.kappa2
    report.gamma_bar_lambda = th.gamma_bar_lambda
    report.gamma_bar_lambda_as_printed = th.gamma_bar_lambda_as_printed
    report.k_lambda = th.k_lambda
    if th.lmi_as_printed is not None:
        report.lmi_32_feasible_as_printed = th.lmi_as_printed.feasible
        report.lambda_tc_as_printed = (th.lmi_as_printed.lambda_tc
                                       if th.lmi_as_printed.feasible else None)
    report.condition_19, report.condition_20 = th.condition_19, th.condition_20
    report.messages.extend(theorem1_messages(th, thb))
    report.theorem1 = th.summary()
    report.theorem1_appendix_b_gains = thb.summary()
    return th


def _check_stability(scenario, model, pe: dict, th, solver: str, report: VerifyReport) -> dict:
    """Step 3: the certificates and the exact rates; decides ``stable`` and ``verdict``."""
    cr = _certify(scenario, model, pe, solver, report.messages)
    report.certified_rate = cr["certified_rate"]
    report.certified_rate_solver = cr["certified_rate_solver"]
    report.certified_rate_kind = cr["certified_rate_kind"]
    report.exact_rate, report.exact_rate_kind = cr["exact_rate"], cr["exact_rate_kind"]
    report.exact_mean_square_rate = cr.get("exact_mean_square_rate")
    report.mean_square_spectral_radius = cr.get("mean_square_spectral_radius")
    report.mean_square_period = cr.get("mean_square_period")
    report.floquet_spectral_radius = cr.get("floquet_spectral_radius")
    report.stable = cr["stable"]
    report.certificates = [x.summary() for x in cr["certificates"]]
    if cr["stable"]:
        report.verdict = "stable"
        rate_txt = (f"exact rate {cr['exact_rate']:.4g} 1/s" if cr["exact_rate"] is not None
                    else f"exact mean-square rate {cr.get('exact_mean_square_rate'):.4g} 1/s")
        report.messages.append(
            f"STABLE: {rate_txt}" + (f"; certified {cr['certified_rate']:.4g} 1/s "
                                     f"({cr['certified_rate_kind']}, "
                                     f"{cr['certified_rate_solver']})"
                                     if cr["certified_rate"] else "; no certificate found"))
        if th is not None and th.lambda_tc and cr["certified_rate"]:
            report.certified_over_lambda_tc = cr["certified_rate"] / th.lambda_tc
    elif pe["deterministic"]:
        report.verdict = "unstable"
        report.certified_rate = None
        report.messages.append(_unstable_message(pe, cr, th))
    else:
        report.messages.append("stability not certified for this graph process")
    return cr


def _unstable_message(pe: dict, cr: dict, th) -> str:
    """Why a periodic schedule does not decay (its monodromy has ρ ≥ 1)."""
    rho = cr["floquet_spectral_radius"]
    if not (pe["mu"] > 0 and rho > 1 + 1e-12):
        return f"NOT asymptotically stable: the Floquet spectral radius is {rho:.6g} (≥ 1)"
    claim = ("" if th is None else
             "; (32) is infeasible for these gains, so Theorem 1 makes no claim"
             if not th.lmi.feasible else
             "; (32) is FEASIBLE for these gains — a contradiction with Theorem 1, please "
             "report it")
    return (f"UNSTABLE although the PE condition (9) holds (μ = {pe['mu']:.3g}): the "
            f"monodromy matrix of one schedule period has spectral radius {rho:.4g} > 1, "
            f"so ‖x_TC‖ grows like e^{{{-cr['exact_rate']:.3g} t}}. No decay rate is "
            f"reported{claim}.")


def _check_sos(scenario, plan, model, cr: dict, solver: str, report: VerifyReport) -> None:
    """Step 3 (SOS): the tracker's decrease and the ISS-type inequality of the coordination."""
    v_r = _tracker_speed(scenario, plan)
    omega_r_max = 0.5 * scenario.limits.omega_max
    tr = sos.tracker_decrease(scenario.tracker, scenario.limits, v_r, radius=1.0,
                              heading_max=math.radians(45), omega_r_max=omega_r_max)
    report.sos.append(tr.summary())
    report.messages.append(f"tracker: {'a' if tr.holds else 'no'} strictly decreasing "
                           f"Lyapunov function certified on ‖p‖ ≤ 1 m, |ψ| ≤ 45°, |ω_r| ≤ "
                           f"{omega_r_max:g} rad/s at v_r = {v_r:.3g} m/s (SOS, {tr.solver})")
    modes = cr.get("modes")
    if modes is not None and model.n_error > MAX_SDP_STATES:
        report.sos.append({"name": "coordination_iss", "holds": False,
                           "reason": f"skipped: error dimension {model.n_error} > "
                                     f"{MAX_SDP_STATES}"})
    elif modes is not None and all(cert.spectral_abscissa(A) < 0 for A in modes):
        rate = 0.5 * (cr["certified_rate"] or min(-cert.spectral_abscissa(A) for A in modes))
        iss = sos.coordination_iss(modes, cr["E"], rate, solver=solver)
        report.sos.append(iss.summary())
        report.messages.append(
            f"ISS-type inequality V̇ ≤ −2λV + σ|γ̈_d|² with a common V at λ = {rate:.3g} 1/s: "
            + (f"certified (σ = {iss.details['sigma']:.3g}, SOS, {iss.solver})" if iss.holds
               else "NOT certified (no common quadratic V)"))
    else:
        report.sos.append({"name": "coordination_iss", "holds": False,
                           "reason": "a graph of the nominal topology is disconnected (or the "
                                     "law is unstable): no common V can satisfy "
                                     "V̇ ≤ −2λV + σw²"})


def _check_simulation(scenario, plan, log, simulate: bool, model, th, cr: dict,
                      x0_norm: float, pe: dict, report: VerifyReport) -> None:
    """Step 4: a simulated run (or ``log``) against the bound (21)."""
    if log is None and simulate and pe["deterministic"] and not cr["stable"]:
        report.messages.append("simulation skipped: the closed loop is not asymptotically "
                               "stable, there is no decay for a bound to describe")
    elif simulate or log is not None:
        report.simulation = _simulate_and_bound(scenario, plan, log, model, th, cr, x0_norm,
                                                pe, report.messages)


def _simulate_and_bound(scenario, plan, log, model, th, cr, x0_norm, pe,
                        messages) -> BoundCheck:
    if log is None:
        from drake_mon.mission import simulate
        if plan is None:
            from drake_mon.planning.reference import offset_path_plan
            plan = offset_path_plan(scenario)
            messages.append("the simulated run flies the optimizer-free offset-path plan "
                            "(the coordination loop does not depend on the trajectories); "
                            "pass --plan for a planned mission")
        log = simulate(scenario, plan)
    t = np.asarray(log.t)
    e = x_tc_norm(log)
    b18 = assumption_bounds(log, scenario)["bound_18"]  # from the pace law, one-sided
    out = BoundCheck(t=t, x_tc_norm=e, sup_gamma_ddot_d_observed=float(b18["worst"]),
                     x_tc0_norm_run=float(e[0]), gamma_dot_d_jump=b18.get("jump"))
    if b18.get("jump"):
        j = b18["jump"]
        messages.append(f"γ̇_d jumps {j['count']} times (up to {j['size']:.3g}, the paper's "
                        "pace law at its sensor samples): (18), a hypothesis of (21), fails; "
                        "the bounds below use sup|γ̈_d| between the jumps "
                        f"({b18['worst']:.3g} 1/s) and are indicative only")
    x0, sup_gdd = out.x_tc0_norm_run, out.sup_gamma_ddot_d_observed
    if th is not None and th.lmi.feasible:
        b = bound_21(t, x0, sup_gdd, th.kappa1, th.kappa2, th.lambda_tc)
        out.bound_theorem1 = b
        out.theorem1_bound_above_simulation = bool(np.all(b >= e))
        out.theorem1_min_ratio = float(np.min(b / np.maximum(e, 1e-300)))
    best = cr.get("best_certificate")
    if best is not None and best.kappa1 is not None and best.kappa2 is not None and cr["stable"]:
        b = bound_21(t, x0, sup_gdd, best.kappa1, best.kappa2, best.rate)
        out.bound_certified = b
        out.certified_bound_above_simulation = bool(np.all(b >= e * (1 - 1e-9)))
        out.certified_min_ratio = float(np.min(b / np.maximum(e, 1e-300)))
        if not pe["deterministic"]:
            messages.append("the certified bound uses a certificate for the nominal process; "
                            "for a sample path with dropouts it is indicative only")
    sig = graphs.run_signal(log.graph_times, log.graph_adjacency, float(t[-1]))
    if pe["T"] is not None:
        out.mu_of_run = graphs.mu(sig, pe["T"])
    out.T_min_of_run, _ = graphs.smallest_T(sig, tol=0.01)
    for name, check, ratio in (("bound (21) with Theorem 1's constants (from (32))",
                                out.theorem1_bound_above_simulation, out.theorem1_min_ratio),
                               ("bound with the certificate's constants",
                                out.certified_bound_above_simulation, out.certified_min_ratio)):
        if check is not None:
            messages.append(f"{name} " + ("lies above" if check else "is VIOLATED by")
                            + f" the simulated ‖x_TC(t)‖ (min ratio {ratio:.3g})")
    return out


def certified_decay(report: VerifyReport):
    """(κ₁, λ [1/s], kind) of the best certificate when it gives a decay rate and κ₁ but no
    κ₂ (a mean-square certificate: E‖x_TC(t)‖² ≤ κ₁²‖x_TC(0)‖²e^{−2λt} without input), the
    envelope :func:`write_figure` draws; None when the certificate's bound (21) is drawn or
    there is none."""
    sim = report.simulation
    if sim is None or sim.bound_certified is not None or report.certified_rate is None:
        return None
    best = next((c for c in report.certificates if c.get("kind") == report.certified_rate_kind
                 and c.get("rate") == report.certified_rate), None)
    if best is None or best.get("kappa1") is None:
        return None
    kind = {"mean_square": "mean square"}.get(best["kind"], best["kind"].replace("_", " "))
    return float(best["kappa1"]), float(best["rate"]), kind


def no_bound_text(report: VerifyReport) -> str:
    """What the figure says about the bound (21) it cannot draw ("" when it draws it)."""
    sim = report.simulation
    if sim is None or sim.bound_theorem1 is not None:
        return ""
    if report.theorem1 is None:
        why = "no bound (21): Theorem 1 does not apply (μ = 0)"
    elif not report.lmi_32_feasible:
        why = "no bound: (32) infeasible for these gains"
    else:
        why = "no bound (21) drawn"
    if sim.bound_certified is not None:
        return why + "\n(the certificate's bound is drawn instead)"
    if certified_decay(report) is not None:
        return why + "\n(the certified decay rate is drawn instead)"
    return why


def write_figure(report: VerifyReport, path) -> Path | None:
    """The bound(s) against the simulated ‖x_TC(t)‖ (log scale).

    Args:
        report: a :func:`verify` report.
        path: the PNG to write.

    Returns:
        Path | None: ``path``, or None when the report has no simulation.
    """
    sim = report.simulation
    if sim is None:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.semilogy(sim.t, np.maximum(sim.x_tc_norm, 1e-12), label="simulated ‖x_TC(t)‖")
    if sim.bound_theorem1 is not None:
        ax.semilogy(sim.t, sim.bound_theorem1, "--",
                    label="bound (21), Theorem 1's κ₁, κ₂, λ_TC (from (32))")
    if sim.bound_certified is not None:
        ax.semilogy(sim.t, sim.bound_certified, ":",
                    label="bound with the certificate's κ₁, κ₂, λ")
    decay = certified_decay(report)
    if decay is not None:
        kappa1, rate, kind = decay
        ax.semilogy(sim.t, kappa1 * sim.x_tc0_norm_run * np.exp(-rate * sim.t), "-.",
                    color="tab:green",
                    label=(f"certified {kind} decay, λ = {rate:.3g} 1/s, κ₁ = {kappa1:.3g}:\n"
                           r"$\kappa_1\|x_{TC}(0)\|e^{-\lambda t}$ (the error without input; "
                           r"the run is driven by $\ddot\gamma_d$)"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("‖x_TC‖ [s] (35)")
    note = no_bound_text(report)
    if note:
        ax.text(0.98, 0.97, note, transform=ax.transAxes, ha="right", va="top",
                fontsize=8, bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85})
    drawn = (sim.bound_theorem1 is not None or sim.bound_certified is not None
             or decay is not None)
    ax.set_title(f"{report.scenario}: what is certified against the simulation"
                 + ("" if drawn else " (nothing certified to draw)"), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    floor = float(np.min(np.maximum(sim.x_tc_norm, 1e-12)))
    ax.set_ylim(bottom=floor / 5)  # the envelope decays out of sight, not the data
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1,
              frameon=False)
    fig.tight_layout()
    with writing(path):
        fig.savefig(path, dpi=110, metadata={"Description": note or "bound (21) drawn"})
    plt.close(fig)
    return Path(path)
