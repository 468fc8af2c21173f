"""What a run's verdict says about the delay it flew: the margins of a scenario's network
(cached per fleet, gains and schedule), a run's ``metrics["delay"]`` section and its phrase.
Times in s.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from drake_mon.analysis.delay.certificates import certified_delay, certified_jump_delay
from drake_mon.analysis.delay.margin import MAX_CERTIFIED_STATES, graph_margins
from drake_mon.analysis.error_dynamics import CoordinationModel
from drake_mon.analysis.linalg import distinct
from drake_mon.util.threads import one_blas_thread


@functools.lru_cache(maxsize=32)
def _margins_of(n, leaders, gains, schedule_key, names, solver, jumping=False):
    from drake_mon.scenario import CoordinationConfig

    model = CoordinationModel(n, list(leaders), CoordinationConfig(**dict(gains)))
    mats = [np.array(m, float).reshape(n, n) for m in schedule_key]
    certify = model.n_error <= MAX_CERTIFIED_STATES
    with one_blas_thread():
        per_graph = graph_margins(model, mats, list(names), solver, certify=certify)
        connected = all(e["connected"] for e in per_graph)
        finite = [e["tau_star"] for e in per_graph
                  if math.isfinite(e.get("tau_star", math.inf))]
        if not connected or not finite:
            return {"tau_star": min(finite, default=None), "tau_cert": 0.0}
        if not certify:
            return {"tau_star": min(finite), "tau_cert": None}
        if len(per_graph) == 1:
            c = per_graph[0].get("certificate")
        else:
            c = certified_delay([e["system"] for e in per_graph], min(finite), solver=solver)
        out = {"tau_star": min(finite), "tau_cert": c.tau if c is not None else 0.0}
        if jumping:
            out["tau_cert_jumping"] = certified_jump_delay(model, mats, min(finite), solver)
    return out


def margin_summary(scenario, solver: str = "auto", jumping: bool = False) -> dict:
    """τ* (the smallest over the schedule's graphs) and τ_cert (common to them, constant
    delay) of a scenario's network at its gains; with ``jumping`` also τ_cert,jump (a delay
    per link that may jump, :func:`jump_certificate`); cached per fleet, gains and schedule
    (a campaign evaluates many runs of one network).

    Returns:
        dict: tau_star [s] (None: no connected graph with a finite margin), tau_cert [s],
        tau_cert_jumping [s] (with ``jumping``, when certified at all).
    """
    from drake_mon.analysis import graphs

    net = scenario.network
    schedule = distinct(graphs.schedule_signal(net, scenario.names).adjacency)
    gains = tuple(sorted(dataclasses.asdict(scenario.coordination).items()))
    key = tuple(tuple(np.asarray(A, float).ravel().tolist()) for A in schedule)
    return dict(_margins_of(scenario.n, tuple(scenario.leaders), gains, key,
                            tuple(scenario.names), solver, bool(jumping)))


def delay_section(scenario) -> dict | None:
    """The delay flown against the delay margin of the scenario's network (None without
    a delay): a run's ``metrics["delay"]``. A random delay per message is judged by its
    bound ``max`` (``random`` true, its ``distribution``)."""
    config = scenario.network.delay
    tau = config.bound
    if tau == 0.0 and not config.random:
        return None
    m = margin_summary(scenario, jumping=config.random)
    jump = m.pop("tau_cert_jumping", None)
    out = {"delay": tau, "delivery": scenario.network.delivery, **m,
           "inside_certified_margin": bool(m["tau_cert"] is not None and tau <= m["tau_cert"]),
           "below_exact_margin": bool(m["tau_star"] is not None and tau < m["tau_star"])}
    if config.random:
        out.update(random=True, distribution=config.law, mean=config.mean,
                   tau_cert_jumping=jump,
                   inside_jumping_margin=bool(jump is not None and tau <= jump))
    return out


def delay_phrase(section: dict | None) -> str:
    """The verdict's words about the delay (empty without one).

    A random delay per message is compared by its bound with the margins of a *constant*
    delay (τ_k ≤ max < τ_cert: every constant delay the messages could have is certified)
    and with τ_cert,jump, the bound :func:`jump_certificate` certifies for a delay per link
    that jumps — what a random delay is, in the continuous-delivery model these margins are
    of (sampled delivery dead-reckons and is another system, as the phrase says)."""
    if section is None:
        return ""
    tau, cert, star = section["delay"], section["tau_cert"], section["tau_star"]
    margins = ("no delay margin (a graph of the schedule is disconnected)" if star is None
               else f"τ* = {star:.3g} s, not certified (fleet too large for the LMI)"
               if cert is None else f"τ_cert = {cert:.3g} s, τ* = {star:.3g} s")
    model = "" if section["delivery"] == "continuous" else \
        " (margins of the continuous-delivery model; sampled messages are dead-reckoned)"
    if section.get("random"):
        jump = section.get("tau_cert_jumping")
        where = ("inside the certified constant-delay margin"
                 if section["inside_certified_margin"]
                 else "beyond the exact constant-delay margin"
                 if not section["below_exact_margin"]
                 else "below the exact but not the certified constant-delay margin")
        law = section["distribution"] + (f", mean {section['mean']:.3g} s before truncation"
                                          if section.get("mean") is not None else "")
        head = (f"random delay per message 0 ≤ τ_k ≤ {tau:.3g} s ({law}) "
                f"flown (beyond the paper's assumption 2): its bound is {where} ({margins})")
        if jump is None:
            return head + "; a delay that jumps from message to message is not certified" \
                + model
        covered = ("inside" if section["inside_jumping_margin"] else "outside")
        return (f"{head}, and {covered} the margin certified for a delay per link that "
                f"jumps (τ_cert,jump = {jump:.3g} s){model}")
    where = ("inside the certified delay margin" if section["inside_certified_margin"]
             else "beyond the exact delay margin" if not section["below_exact_margin"]
             else "outside the certified delay margin")
    return f"delay τ = {tau:.3g} s flown (beyond the paper's assumption 2): {where} " \
           f"({margins}){model}"
