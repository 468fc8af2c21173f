"""Classify each missed reachable intercept of generated seeds by its dominant cause (issue 20).

For each missed intercept (not covered by another vehicle) of ``monitoring_scenarios.scenario(seed)``,
flown once with the default settings, it prints the decomposition at the judged instant t
(vehicle i's τ_i = T): the true clock time t* at which the target is at T, the leaders' estimate
error γ̂_t − true, the leaders' τ − true (the pace error), τ_i − τ_leaders (coordination), the
tracking error, the last switched replan before t, and a class:

  (a) planned   the last plan switched before t was relaxed with a planned miss of it > ε;
  (d) late      a plan switched less than ``LATE`` s before t (it moved the intercept late);
  (e) failed    a failed replan in the ``LOOK`` s before t and no switch after it;
  (b) pace      |τ_leaders − true| > ``PACE`` s with the estimate right (|γ̂ − true| < PACE/2):
                the pace law did not hold the leaders on their estimate (e.g. saturated on a
                warp planned at a wrong rate);
  (g) estimate  |γ̂ − true| ≥ PACE/2: the leaders' estimate itself was off;
  (c) coord     |τ_i − τ_leaders| > ``PACE`` s;
  (f) other     none of these (tracking: the vehicle off its plan).

Usage (from a worktree root): ``.venv/bin/python benchmarks/classify_misses.py 2020 2017 [--json F]``.
"""
import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
import numpy as np  # noqa: E402

import monitoring_scenarios as ms  # noqa: E402
from drake_mon.mission import Mission  # noqa: E402
from drake_mon.metrics import monitoring  # noqa: E402
from drake_mon.path import TargetModel  # noqa: E402
from drake_mon.planning import plan  # noqa: E402

PACE = 0.3   # [s] virtual-time error that, at ~2 m/s, is ~0.6 m: above ε's share
LATE = 3.0   # [s] a switch this close before the judged instant
LOOK = 20.0  # [s] a failure this long before


def classify(seed):
    sc = ms.scenario(seed)
    model = TargetModel(sc.target)
    log = Mission(sc, plan(sc, progress=False)).run()
    te = monitoring.tracking_error(log)
    L = [sc.names.index(x) if isinstance(x, str) else int(x) for x in sc.leaders]
    vnom = float(sc.target.nominal_speed)
    true_tau = np.array([float(model.true.distance(np.float64(t))) for t in log.t]) / vnom
    eps = float(sc.planner.epsilon)
    out = []
    for r in monitoring.intercepts(log, sc):
        if r["outcome"] == "intercepted" or r["time"] is None or r.get("covered_by"):
            continue
        i = sc.names.index(r.get("assigned") or r["vehicle"])
        t, T = r["time"], r["scheduled_time"]
        ts = ms.true_clock_time(model, T)
        f = lambda a: float(np.interp(t, log.t, a))  # noqa: E731
        tau_lead = float(np.mean([f(log.target_time[:, l]) for l in L]))
        est = f(log.gamma_t) - f(true_tau)
        pace = tau_lead - f(true_tau)
        coord = f(log.target_time[:, i]) - tau_lead
        key = f"{r['vehicle']}[{r['index']}]"
        before = [x for x in log.replans if x["time"] < t]
        sw = [x for x in before if x["outcome"] == "switched" and x.get("switch_time") is not None
              and x["switch_time"] <= t]
        last = sw[-1] if sw else None
        fails = [x for x in before if x["outcome"] == "failed" and x["time"] > t - LOOK
                 and (last is None or x["time"] > last["time"])]
        pm = ((last or {}).get("relaxed") or {}).get("planned_miss", {}).get(key)
        if pm is not None and pm > eps:
            cls = "a"
        elif last is not None and t - last["switch_time"] < LATE:
            cls = "d"
        elif fails:
            cls = "e"
        elif abs(est) >= PACE / 2 and abs(pace) > PACE:
            cls = "g"
        elif abs(pace) > PACE:
            cls = "b"
        elif abs(coord) > PACE:
            cls = "c"
        else:
            cls = "f"
        # the rate planned vs the true rate over the 30 s before t
        k0, k1 = np.searchsorted(log.t, [t - 30.0, t])
        warp_rate = 1.0 / np.asarray(log.warp)[k0:k1, 2] if log.warp is not None else None
        true_rate = np.gradient(true_tau[k0:k1], log.t[k0:k1])
        rate_gap = float(np.max(np.abs(warp_rate - true_rate))) if warp_rate is not None else None
        row = dict(seed=seed, intercept=f"{r['vehicle']}#{r['index']}", flown_by=sc.names[i], T=T,
                   miss=r["miss_distance"], t_minus_tstar=t - ts, estimate_error=est,
                   pace_error=pace, coordination_error=coord, tracking=f(te[:, i]),
                   last_switch=None if last is None else
                   dict(time=last["time"], switch=last["switch_time"], trigger=last["trigger"],
                        rate=last.get("rate"), relaxed=bool(last.get("relaxed")),
                        planned_miss=pm),
                   failures_before=len(fails), max_rate_gap_30s=rate_gap, cls=cls)
        out.append(row)
        ls = row["last_switch"] or {}
        print(f"seed {seed} {row['intercept']} by {row['flown_by']} T={T:.1f} miss={row['miss']:.2f} "
              f"t-t*={row['t_minus_tstar']:+.2f} est={est:+.3f} pace={pace:+.3f} coord={coord:+.3f} "
              f"track={row['tracking']:.2f} | last switch {ls.get('time')}->{ls.get('switch')} "
              f"{ls.get('trigger')} rate={ls.get('rate')} relaxed={ls.get('relaxed')} pm={pm} "
              f"fails={len(fails)} rategap={rate_gap} => ({cls})", flush=True)
    print(f"seed {seed}: replans", [(round(x['time'], 1), x['trigger'][:4], x['outcome'][:3],
                                     'R' if x.get('relaxed') else '') for x in log.replans], flush=True)
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("--json")
    a = ap.parse_args()
    rows = [row for s in a.seeds for row in classify(s)]
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1, default=float))
