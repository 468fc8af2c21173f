"""A scenario's delay margin, what verify reports: τ* and τ_cert of each graph of the
network's schedule, the certificate common to them, the decay rate against the delay; and
the same analysis begun in a forked process beside verify's other steps. Times in s.
"""

from __future__ import annotations

import math
import time

import numpy as np

from drake_mon.analysis.delay.certificates import (certified_delay, certified_jump_delay,
                                                   certified_rate)
from drake_mon.analysis.delay.model import delay_system
from drake_mon.analysis.delay.spectrum import delay_margin, exact_rate
from drake_mon.analysis.linalg import distinct
from drake_mon.util.threads import one_blas_thread


MAX_CERTIFIED_STATES = 8
"""verify's LK certificates up to this error dimension (3 vehicles: 7; measured: a 5-vehicle
LMI, 12 states, takes Clarabel seconds a solve here and a bisection dozens of solves); above
it, the exact margins only."""
TIME_VARYING_RATE = 0.5
"""|τ̇| ≤ μ of the time-varying-delay certificate verify reports (chosen: a delay that changes
by at most half a second per second)."""


def graph_margins(model, adjacencies, names, solver: str = "auto",
                  rel_tol: float = 5e-3, certify: bool = True) -> list[dict]:
    """τ*, τ_cert (constant delay, Wirtinger) and their ratio for each graph; graphs that a
    permutation of the followers (or of the leaders) maps onto an earlier one share its
    values (their delay systems are orthogonally similar).

    Returns:
        list of dicts: edges, connected, tau_star, omega, crossing_residual,
        exact_rate_below/above (at 0.95/1.05 τ*, the independent check), tau_cert, ratio
        and the DelaySystem under "system".
    """
    from drake_mon.analysis import graphs

    out = []
    for A in adjacencies:
        ds = delay_system(model, A)
        entry = {"edges": _edges(A, names), "connected": len(graphs.components(A)) == 1,
                 "system": ds}
        twin = next((e for e in out if _isomorphic(A, e["system"].adjacency, model.leaders)),
                    None)
        if twin is not None:
            entry.update({k: v for k, v in twin.items() if k not in entry})
        elif entry["connected"]:
            dm = delay_margin(ds)
            tau_star = dm["tau_star"]
            entry.update(tau_star=tau_star, omega=dm["omega"], crossing_residual=dm["residual"])
            if math.isfinite(tau_star) and tau_star > 0 and certify:  # (the cross-check)
                entry["exact_rate_below"] = exact_rate(ds, 0.95 * tau_star)
                entry["exact_rate_above"] = exact_rate(ds, 1.05 * tau_star)
            if math.isfinite(tau_star) and tau_star > 0 and certify:
                c = certified_delay([ds], tau_star, rel_tol=rel_tol, solver=solver)
                entry["tau_cert"] = c.tau if c is not None else 0.0
                entry["ratio"] = entry["tau_cert"] / tau_star
                entry["certificate"] = c
        out.append(entry)
    return out


def _isomorphic(A, B, leaders) -> bool:
    """Whether a permutation that maps leaders to leaders maps graph A onto B (n ≤ 7)."""
    import itertools

    n = len(A)
    if n > 7 or sorted(A.sum(axis=0)) != sorted(B.sum(axis=0)):
        return bool(np.array_equal(A, B))
    lead = set(leaders)
    for p in itertools.permutations(range(n)):
        if all((p[i] in lead) == (i in lead) for i in range(n)) and \
                np.array_equal(A[np.ix_(p, p)], B):
            return True
    return False


CURVE_FRACTIONS = (0.01, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
"""The delays of ``curve`` as fractions of τ_cert: from next to no delay (the certificate
needs τ > 0) to τ_cert, denser near it, where the rate falls to 0."""


def delay_analysis(scenario, solver: str = "auto",
                   curve_fractions=CURVE_FRACTIONS) -> dict:
    """The delay margin of a scenario's network at its coordination gains: the exact τ* and
    the certified τ_cert of each graph of the schedule, the certificate common to the
    schedule's graphs (arbitrary switching among them), and the decay rate against τ (exact:
    the slowest graph's rightmost root; certified: the common functional's rate).

    Returns:
        dict (floats, lists and strings only).
    """
    with one_blas_thread():
        return _delay_analysis(scenario, solver, curve_fractions)


BACKGROUND_STATES = 40
"""Networks of at least this many error states have their :func:`delay_analysis` begun in a
forked process by :func:`start_delay_analysis` (verify's other steps go on meanwhile on the
second core); smaller ones take less than a process's start."""


_FORKED = None
"""(scenario, solver) of the analysis being forked (a Scenario does not pickle: the pool's
process reads it from its copy of this module)."""


def _forked_analysis() -> dict:
    return delay_analysis(*_FORKED)


class StartedAnalysis:
    """:func:`delay_analysis` of one scenario, running in a forked process or (``pool``
    None) computed when :meth:`result` is first called."""

    def __init__(self, scenario, solver, pool=None):
        self._args, self._pool, self._value = (scenario, solver), pool, None
        self._pending = (pool.apply_async(_forked_analysis) if pool is not None else None)

    def result(self) -> dict:
        """The analysis's dict (the same, bit for bit, wherever it ran)."""
        if self._value is None:
            if self._pending is not None:
                try:
                    self._value = self._pending.get()
                finally:
                    self.cancel()
            else:
                self._value = delay_analysis(*self._args)
        return self._value

    def cancel(self) -> None:
        """Ends the process (if any) without waiting for it."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = self._pending = None


def start_delay_analysis(scenario, n_error: int, solver: str = "auto") -> StartedAnalysis:
    """:func:`delay_analysis` begun: in a forked process when the error dimension ``n_error``
    is at least :data:`BACKGROUND_STATES`, the machine has two cores or more and this process
    may fork (not a daemonic pool worker); else computed on :meth:`StartedAnalysis.result`."""
    import multiprocessing
    import os

    global _FORKED
    if (n_error < BACKGROUND_STATES or (os.cpu_count() or 1) < 2
            or "fork" not in multiprocessing.get_all_start_methods()
            or multiprocessing.current_process().daemon):
        return StartedAnalysis(scenario, solver)
    _FORKED = (scenario, solver)
    try:
        pool = multiprocessing.get_context("fork").Pool(1)
    except OSError:
        return StartedAnalysis(scenario, solver)
    finally:
        _FORKED = None
    return StartedAnalysis(scenario, solver, pool)


def _delay_analysis(scenario, solver, curve_fractions):
    from drake_mon.analysis import graphs
    from drake_mon.analysis.error_dynamics import model_for

    start = time.perf_counter()
    model = model_for(scenario)
    net = scenario.network
    schedule = distinct(graphs.schedule_signal(net, scenario.names).adjacency)
    certify = model.n_error <= MAX_CERTIFIED_STATES
    per_graph = graph_margins(model, schedule, scenario.names, solver, certify=certify)
    flown = float(net.delay.bound)
    out = {"model": "continuous delivery: the neighbours' γ_j(t − τ) (drake_mon.analysis.delay)",
           "delay_flown": flown,
           "delay_distribution": net.delay.law if net.delay.random else None,
           "graphs": [{k: v for k, v in e.items() if k not in ("system", "certificate")}
                      for e in per_graph]}
    connected = all(e["connected"] for e in per_graph)
    finite = [e["tau_star"] for e in per_graph if math.isfinite(e.get("tau_star", math.inf))]
    if not connected or not finite:
        out.update(tau_star=min(finite, default=None), tau_cert=0.0, ratio=None,
                   inside_certified_margin=flown == 0.0,
                   message=("a graph of the schedule is disconnected: no delay is certified "
                            "under arbitrary switching" if not connected else
                            "no graph of the schedule has a finite delay margin"))
        out["seconds"] = time.perf_counter() - start
        return out
    systems = [e["system"] for e in per_graph]
    hi = min(finite)
    if not certify:
        out.update(tau_star=hi, tau_cert=None, ratio=None,
                   inside_certified_margin=flown == 0.0,
                   message=f"error dimension {model.n_error} > {MAX_CERTIFIED_STATES}: exact "
                           "margins only, no LK certificate")
        out["seconds"] = time.perf_counter() - start
        return out
    if len(systems) == 1:
        c = per_graph[0].get("certificate")
    else:
        c = certified_delay(systems, hi, solver=solver)
    out.update(tau_star=hi, tau_cert=c.tau if c is not None else 0.0,
               certificate_margin=c.margin if c is not None else None,
               solver=c.solver if c is not None else None)
    out["ratio"] = out["tau_cert"] / hi
    tv = certified_delay(systems, hi, mu=TIME_VARYING_RATE, rel_tol=0.05, lo=0.1,
                         solver=solver)
    out["tau_cert_time_varying"] = tv.tau if tv is not None else 0.0
    out["time_varying_rate"] = TIME_VARYING_RATE
    out["tau_cert_jumping"] = certified_jump_delay(model, schedule, hi, solver)
    out["inside_certified_margin"] = bool(flown <= out["tau_cert"])
    out["exact_rate_flown"] = min(exact_rate(ds, flown) for ds in systems)
    taus = np.asarray(curve_fractions, float) * out["tau_cert"] if c is not None else []
    exact = [min(exact_rate(ds, t) for ds in systems) for t in taus]
    out["curve"] = {"tau": [float(t) for t in taus], "exact_rate": exact,
                    "certified_rate": [certified_rate(systems, t, max(x, 1e-6), solver=solver)
                                       for t, x in zip(taus, exact)]}
    out["seconds"] = time.perf_counter() - start
    return out


def _edges(A, names) -> list:
    i, j = np.nonzero(np.triu(A))
    return [[names[a], names[b]] for a, b in zip(i, j)]
