"""The steps of ``drake-mon verify`` (:mod:`drake_mon.reports.verify`), each filling its
fields and messages of the :class:`~drake_mon.reports.verify_report.VerifyReport`: the PE
condition (9), Theorem 1, the certificates and exact rates, the SOS certificates, a simulated
run against the bound (21), the delay margin and the faults. Rates in 1/s, times in s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.analysis import certificates as cert
from drake_mon.analysis import graphs
from drake_mon.analysis import sos
from drake_mon.analysis.network_judgement import MAX_SDP_STATES, pe_analysis
from drake_mon.analysis.network_judgement import certify as _certify
from drake_mon.analysis.theorem1 import appendix_b_gains, bound_21, theorem1_for_scenario
from drake_mon.metrics import assumption_bounds, x_tc_norm
from drake_mon.reports.verify_report import BoundCheck, VerifyReport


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


def _check_faults(scenario, samples: int, solver: str, report: VerifyReport) -> None:
    """Step 6: each fault's network of the vehicles left
    (:mod:`drake_mon.analysis.faults`)."""
    if not scenario.faults:
        return
    from drake_mon.analysis.faults import fault_analysis
    report.faults = fault_analysis(scenario, samples, solver)
    report.messages.extend(f["phrase"] for f in report.faults)


def _check_delay(margins, report: VerifyReport) -> None:
    """Step 5 (beyond the paper): the delay margin of the schedule's graphs
    (:mod:`drake_mon.analysis.delay`,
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
