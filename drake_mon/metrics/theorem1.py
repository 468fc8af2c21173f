"""Theorem 1's assumptions and conditions on a run: the bounds (4), (5), (17), (18) from the
laws on the logged state (:func:`assumption_bounds`), the PE condition (9), the matrix
inequality (32) and the conditions (19), (20)
(:func:`drake_mon.analysis.theorem1.theorem1_of_run`), and the phrase the verdict gives for
what lay outside them."""

from __future__ import annotations

import numpy as np

from drake_mon.metrics.signals import gamma_ddot


def _bound(values, limit, t, names=None) -> dict:
    """The bound |values| ≤ limit over the run: whether it held, the worst value, when it
    happened (and for which vehicle), the fraction of time it was exceeded, the first time.
    A single sample (a run shorter than the transient, for the after-transient bounds) spans
    no time: its fraction is 1 when it is outside, else 0."""
    a = np.abs(np.asarray(values, float))
    k, i = (np.unravel_index(int(np.argmax(a)), a.shape) if a.ndim > 1
            else (int(np.argmax(a)), None))
    worst = float(a[k] if i is None else a[k, i])
    bad = a > limit + 1e-9
    rows = bad.any(axis=1) if a.ndim > 1 else bad
    span = float(t[-1] - t[0])
    fraction = (float(np.sum(rows * np.gradient(t)) / span) if len(t) > 1 and span > 0
                else float(np.mean(rows)))
    out = {"holds": not bool(rows.any()), "worst": worst, "limit": float(limit),
           "time": float(t[k]), "violated": bool(rows.any()),
           "worst_excess": max(worst - float(limit), 0.0),
           "time_fraction": fraction,
           "first_time": float(t[np.nonzero(rows)[0][0]]) if rows.any() else None}
    if i is not None and names is not None:
        out["vehicle"] = names[int(i)]
    return out


def assumption_bounds(log, scenario, gdd=None) -> dict:
    """bound_4, bound_5, bound_5_after_transient, bound_17, bound_18 of a run.

    From the laws on the logged state, one-sided at every event (:mod:`drake_mon.metrics.assumptions`;
    ``method`` "laws"): independent of ``log_rate``, and a jump of γ̇_d is a violation of (18)
    (``jump``: its largest size, when, how many). Where the laws cannot be evaluated on the log
    (``assumptions.applicable``), from the log's samples and central differences (``method``
    "finite differences of the log", with the reason)."""
    from drake_mon.metrics import assumptions

    c = scenario.coordination
    names = scenario.names
    why = assumptions.applicable(log, scenario)
    if not why:
        v = assumptions.law_values(log, scenario)
        tt = v["t"]
        # after the transient: from 10 s, or the last event of a shorter run (the log may
        # end between events: t_final = 1.25 s on a 10 Hz network ends after its last one)
        late = tt >= min(10.0, float(log.t[-1]), float(tt[-1]))
        out = {"bound_4": _bound(v["gamma_dot"] - 1.0, c.gamma_dot_max, tt, names),
               "bound_5": _bound(v["gamma_ddot"], c.gamma_ddot_max, tt, names),
               "bound_5_after_transient": _bound(v["gamma_ddot"][late], c.gamma_ddot_max,
                                                 tt[late], names),
               "bound_17": _bound(v["gamma_dot_d"] - 1.0, c.gamma_dot_d_max, tt),
               "bound_18": _bound(v["gamma_ddot_d"], c.gamma_ddot_d_max, tt)}
        jump = assumptions.jump_summary(*v["jumps"])
        out["bound_18"]["jump"] = jump
        if jump is not None:
            out["bound_18"].update(holds=False, violated=True)
            first = out["bound_18"]["first_time"]
            out["bound_18"]["first_time"] = (jump["first_time"] if first is None
                                             else min(first, jump["first_time"]))
        for b in out.values():
            b["method"] = "laws (Eq. 13, Eq. 23) at every event, one-sided"
        return out
    t = log.t
    gdd = gamma_ddot(log) if gdd is None else gdd
    transient = t >= min(10.0, t[-1])
    out = {"bound_4": _bound(log.gamma_dot - 1.0, c.gamma_dot_max, t, names),
           "bound_5": _bound(gdd, c.gamma_ddot_max, t, names),
           "bound_5_after_transient": _bound(gdd[transient], c.gamma_ddot_max, t[transient],
                                             names),
           "bound_17": _bound(log.gamma_dot_d - 1.0, c.gamma_dot_d_max, t),
           "bound_18": _bound(np.gradient(log.gamma_dot_d, t), c.gamma_ddot_d_max, t)}
    for b in out.values():
        b["method"] = f"finite differences of the log ({why})"
    out["bound_18"]["jump"] = None
    return out


def _theorem1_section(log, scenario, x_tc0, bounds) -> dict:
    """Theorem 1's assumptions and conditions for this run, keyed by equation number."""
    from drake_mon.analysis.theorem1 import condition_20_for_no_gains, theorem1_of_run

    c = scenario.coordination
    conditions = {"(4)": dict(bounds["bound_4"], what="|γ̇_i − 1| ≤ γ̇_i,max"),
                  "(5)": dict(bounds["bound_5"], what="|γ̈_i| ≤ γ̈_i,max"),
                  "(17)": dict(bounds["bound_17"], what="|γ̇_d − 1| ≤ γ̇_d,max"),
                  "(18)": dict(bounds["bound_18"], what="|γ̈_d| ≤ γ̈_d,max")}
    pe, th = theorem1_of_run(log, scenario, x_tc0)
    conditions["(9)"] = {"holds": bool(pe["mu"] > 0), "worst": pe["mu"], "T": pe["T"],
                         "time": None, "what": "μ(T) > 0 on the recorded graphs",
                         "reason": pe["reason"] or ""}
    conditions["(19)"] = {"holds": bool(c.gamma_dot_d_max < c.gamma_dot_max),
                          "worst": c.gamma_dot_d_max, "limit": c.gamma_dot_max, "time": None,
                          "what": "γ̇_d,max < γ̇_i,max"}
    what20 = ("max(‖x_TC(0)‖, γ̈_d,max) < min((γ̇_i,max − γ̇_d,max)/(κ₁ + κ₂), "
              "γ̈_i,max/(3bκ₁ + 3bκ₂ + 1))")
    if th is None:
        necessary = condition_20_for_no_gains(x_tc0, c.gamma_dot_max, c.gamma_dot_d_max,
                                              c.gamma_ddot_d_max)
        conditions["(32)"] = {"holds": False, "time": None, "what": "(32) feasible",
                              "evaluated": False, "reason": "(9) fails on the recorded graphs"}
        conditions["(20)"] = {"holds": False, "worst": max(x_tc0, c.gamma_ddot_d_max),
                              "limit": None, "time": 0.0, "what": what20,
                              "reason": "; ".join(filter(None, [necessary,
                                                                "no κ₁, κ₂: (9) fails"])),
                              "necessary": necessary}
    else:
        conditions["(32)"] = {"holds": th.lmi.feasible, "time": None, "what": "(32) feasible",
                              "lambda_tc": th.lambda_tc, "delta": th.delta,
                              "reason": th.lmi.reason}
        conditions["(20)"] = {"holds": th.condition_20, "worst": th.condition_20_lhs,
                              "limit": th.condition_20_rhs, "time": 0.0, "what": what20,
                              "kappa1": th.kappa1, "kappa2": th.kappa2,
                              "reason": th.condition_20_reason,
                              "necessary": th.condition_20_necessary}
    return {"inside": all(v["holds"] for v in conditions.values()), "mu": pe["mu"],
            "T": pe["T"], "conditions": conditions}


_SYMBOL = {"(4)": "|γ̇ − 1|", "(5)": "|γ̈|", "(17)": "|γ̇_d − 1|", "(18)": "|γ̈_d|"}


def _outside(key, cond) -> str:
    """One short phrase for a condition that failed (the JSON has the details)."""
    if key == "(18)" and cond.get("jump"):
        j = cond["jump"]
        return (f"(18) γ̇_d jumps (by up to {j['size']:.3g} at t = {j['time']:.1f} s, "
                f"{j['count']} jumps, the first at t = {j['first_time']:.2f} s)")
    if key in _SYMBOL:
        who = f" ({cond['vehicle']})" if "vehicle" in cond else ""
        return (f"{key} {_SYMBOL[key]} = {cond['worst']:.3g} > {cond['limit']:g} at "
                f"t = {cond['time']:.1f} s{who}")
    if key == "(9)":
        return "(9) μ = 0 on the recorded graphs"
    if key == "(19)":
        return f"(19) γ̇_d,max = {cond['worst']:g} ≥ γ̇_i,max = {cond['limit']:g}"
    if key == "(32)":
        return ("(32) infeasible for these gains" if cond.get("evaluated", True)
                else "(32) not evaluated ((9) fails)")
    necessary = cond.get("necessary", "")
    if necessary.startswith("(20) fails for every gain"):
        return "(20) fails for every gain"
    if necessary:
        return "(20) fails for every a, k at this b"
    if cond.get("limit") is None:
        return "(20) has no κ₁, κ₂"
    return f"(20) max(‖x_TC(0)‖, γ̈_d,max) = {cond['worst']:.3g} ≥ {cond['limit']:.3g}"


def _theorem1_verdict(log, scenario, x_tc0, bounds, diverged):
    """Theorem 1's section (None without coordination or after divergence) and its phrase."""
    if log.coordination and not diverged:
        th = _theorem1_section(log, scenario, x_tc0, bounds)
        order = sorted(th["conditions"], key=lambda key: int(key.strip("()")))
        outside = [_outside(k, th["conditions"][k]) for k in order
                   if not th["conditions"][k]["holds"]]
        return th, ("inside Theorem 1's assumptions and conditions" if not outside
                    else "outside Theorem 1: " + "; ".join(outside))
    return None, ("Theorem 1 does not apply (no coordination)" if not log.coordination
                  else "Theorem 1 not evaluated (the simulation diverged)")
