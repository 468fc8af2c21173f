"""The network of a scenario judged: the PE condition (9) and the certificates.

:func:`pe_analysis` finds μ, T and the smallest T of (9) for the scenario's graph process
(:mod:`.graphs`), :func:`certify` the certificates and exact rates of its error dynamics
(:mod:`.certificates`). ``drake-mon verify`` (:mod:`.verify`) reports them for the whole
fleet and :mod:`.faults` for the fleet left after a fault: one law, both callers.
"""

from __future__ import annotations

import math

import numpy as np

from drake_mon.analysis import certificates as cert
from drake_mon.analysis import graphs
from drake_mon.analysis.linalg import distinct, expm
from drake_mon.analysis.theorem1 import best_T

MAX_ENUMERATED_LINKS = 10
"""An i.i.d. process is enumerated (2^links graphs) for the mean-square certificate up to this."""
MAX_SDP_STATES = 16
"""Above this error dimension (6 vehicles and more) the SDPs are replaced by the Stein certificate
(their solves take seconds at N = 28 and minutes at N = 58: benchmarks/RESULTS.md,
"Verification")."""


def pe_analysis(scenario, samples: int = 10) -> dict:
    """μ, T and the smallest T of the PE condition (9) for the scenario's network.

    Args:
        scenario: the Scenario.
        samples: seeded sample paths of a random process.

    Returns:
        dict: deterministic, mu, T, T_min, reason, kind (and the signal of a schedule, the
        samples of a random process, mu_expected).
    """
    net = scenario.network
    names = scenario.names
    c = scenario.coordination
    n = scenario.n
    period = 1.0 / net.rate
    out = {"deterministic": graphs.is_deterministic(net)}
    if out["deterministic"]:
        signal = graphs.schedule_signal(net, names, scenario.random_seed)
        T_min, reason = graphs.smallest_T(signal, tol=period / 10)
        mu_fn = lambda T: graphs.mu(signal, T)  # noqa: E731
        out.update(signal=signal, kind="schedule (exact)")
        T_hi = max(4 * signal.period, 20 * period)
    else:
        seeds = [scenario.random_seed + s for s in range(samples)]
        sigs = graphs.sampled_signals(net, names, seeds, scenario.duration())
        mins = [graphs.smallest_T(s, tol=period / 4) for s in sigs]
        reasons = [r for t, r in mins if t is None]
        T_min = None if reasons else max(t for t, _ in mins)
        reason = reasons[0] if reasons else None
        mu_fn = lambda T: min(graphs.mu(s, T) for s in sigs)  # noqa: E731
        expected = graphs.expected_signal(net, names)
        out.update(samples=sigs, seeds=seeds, kind=f"worst case over {samples} seeded sample "
                   f"paths of {scenario.duration():g} s", expected=expected)
        T_hi = max(20 * period, 4 * (T_min or period))
    out.update(T_min=T_min, reason=reason)
    if T_min is None:
        out.update(T=None, mu=0.0, gamma_bar=0.0, mu_expected=None)
        if not out["deterministic"]:
            out["mu_expected"] = graphs.mu(out["expected"], period)
        return out
    Ts = graphs.window_grid(period, T_min, T_hi)
    T, mu, gbar = best_T(mu_fn, c.a, c.b, n, Ts)
    out.update(T=T, mu=mu, gamma_bar=gbar)
    out["mu_expected"] = graphs.mu(out["expected"], T) if not out["deterministic"] else mu
    return out


def certify(scenario, model, pe, solver, messages) -> dict:
    """Certificates and exact rates for the scenario's graph process."""
    net = scenario.network
    n = scenario.n
    out = {"certified_rate": None, "certified_rate_solver": None, "certified_rate_kind": None,
           "exact_rate": None, "exact_rate_kind": None, "certificates": [], "stable": False}
    if pe["deterministic"]:
        sig = pe["signal"]
        dyn = [model.error_dynamics(A) for A in sig.adjacency]
        modes = [d.A for d in dyn]
        E = dyn[0].E
        out["invariance_residual"] = max(d.invariance_residual for d in dyn)
        ex = cert.exact_periodic_rate(modes, sig.durations)
        out["exact_rate"] = ex["rate"]
        out["exact_rate_kind"] = "Floquet (monodromy of the periodic schedule)"
        out["floquet_spectral_radius"] = ex["spectral_radius"]
        out["stable"] = bool(ex["spectral_radius"] < 1 - 1e-12)
        distinct = _distinct(modes)
        cq = None
        if model.n_error > MAX_SDP_STATES:
            messages.append(f"error dimension {model.n_error} > {MAX_SDP_STATES}: the SDP "
                            "certificates are skipped (minutes per solve here); the "
                            "certificate is a period-sampled V from the Stein equation")
            if out["stable"]:
                out["certificates"].append(cert.stein_period_certificate(
                    modes, sig.durations, exact=ex))
        elif all(cert.spectral_abscissa(A) < 0 for A in distinct):
            cq = cert.best_common_rate(distinct, E, solver=solver)
            out["certificates"].append(cq)
            if cq.rate <= 0:
                messages.append(cq.message)
        if model.n_error > MAX_SDP_STATES:
            pass
        elif cq is None or cq.rate <= 0:
            if out["stable"]:
                out["certificates"].append(cert.best_periodic_rate(
                    modes, sig.durations, E, solver=solver, upper=ex["rate"]))
            elif not out["certificates"]:
                out["certificates"].append(cert.Certificate(
                    "none", 0.0, -math.inf, None, "", "not attempted", 0, 0.0,
                    message="the schedule is not stable: nothing to certify"))
        out["modes"] = modes
        out["E"] = E
    else:
        h = 1.0 / net.rate
        steps, why = markov_jump_steps(scenario, model)
        if steps is None:
            messages.append(why)
        else:
            ex = cert.exact_periodic_mean_square_rate(steps)
            out["exact_rate"] = None  # not a deterministic schedule
            out["exact_mean_square_rate"] = ex["rate"]
            out["mean_square_spectral_radius"] = ex["spectral_radius"]
            out["mean_square_period"] = ex["period"]
            if len(steps) == 1 and steps[0][2] == 1:
                c = cert.best_mean_square_rate(steps[0][0], steps[0][1], h, solver=solver)
            else:
                c = cert.best_periodic_mean_square_rate(steps, solver=solver)
            out["certificates"].append(c)
            out["stable"] = bool(ex["spectral_radius"] < 1 - 1e-12)
            out["stability_kind"] = ("mean square (E‖x_TC‖² decays), "
                                     + ("i.i.d. graph process" if len(steps) == 1 else
                                        "periodic schedule with i.i.d. link losses"))
        # The nominal topology's modes (no dropouts), for the ISS SOS.
        nominal = graphs.schedule_signal(net, scenario.names) if net.topology == "schedule" \
            else None
        if nominal is not None:
            dyn = [model.error_dynamics(A) for A in nominal.adjacency]
            out["modes"] = _distinct([d.A for d in dyn])
            out["E"] = dyn[0].E
    best = max(out["certificates"], key=lambda c: c.rate, default=None)
    if best is not None and best.rate > 0:
        out["certified_rate"] = best.rate
        out["certified_rate_solver"] = best.solver
        out["certified_rate_kind"] = best.kind
        out["best_certificate"] = best
    return out


def markov_jump_steps(scenario, model):
    """The scenario's random graph process as a periodic Markov-jump system of the error
    dynamics: ([(transitions Φ_G = e^{A(G)h}, probabilities, count, h)] over one period, "") —
    each network update (h = 1/rate) draws a graph G of the nominal graph in force, every
    link kept independently — or (None, why) when its graphs are too many to enumerate.

    Random topology: one step (every pair linked with probability p_edge(1 − p_drop)). A
    schedule with dropouts: one entry per epoch of the nominal schedule, ``count`` updates
    each (the schedule as the Network applies it on the update grid)."""
    net = scenario.network
    n = scenario.n
    h = 1.0 / net.rate
    keep = 1.0 - net.dropout_probability
    if net.topology == "random":
        epochs = [(np.ones((n, n)) - np.eye(n), 1)]
        keep = net.edge_probability * keep
    else:
        sig = graphs.schedule_signal(net, scenario.names)
        epochs = [(A, max(1, int(round(d / h)))) for A, d in zip(sig.adjacency, sig.durations)]
    links = max(int(np.sum(A > 0) // 2) for A, _ in epochs)
    if links > MAX_ENUMERATED_LINKS:
        return None, (f"the i.i.d. graph process has {links} links in a graph (> "
                      f"{MAX_ENUMERATED_LINKS}): its 2^{links} graphs are not enumerated and "
                      "no mean-square certificate is attempted")
    steps = []
    for A, count in epochs:
        trans, probs = [], []
        for G, p in graphs.enumerate_graphs(A, keep):
            trans.append(expm(model.error_dynamics(G).A * h))
            probs.append(p)
        steps.append((trans, probs, count, h))
    return steps, ""


_distinct = distinct
