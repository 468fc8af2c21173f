"""Benchmark: generated monitoring missions that lose a vehicle or a sensor (issue 37).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_faults.py [--seeds S …] [--json F]
        [--durations D …] [--pace-law L] [--estimator E]

For each seed (the first ten of :data:`monitoring_scenarios.SEEDS` by default) the
generated mission (:func:`monitoring_scenarios.generate`) is flown twice kinds of fault, at
the default settings:

* **a vehicle lost** at a seeded random clock time (``default_rng([seed, 37])``: the vehicle
  uniform over the fleet, the time uniform in [0.25, 0.6] of the watch); when it is the only
  leader, the first follower carries a sensor (``sensor: true``) and takes over. Every
  scheduled instant is judged against the **fault oracle** (:func:`fault_oracle`): before
  the loss the generator's oracle (each vehicle's own chain of legs); from the loss on, the
  vehicles left take the instants in time order, each instant going to the first vehicle
  left that can fly a leg to it from its pose in the run at the loss (or at its last
  witnessed instant after it)
  (:func:`drake_mon.planning.reach.leg_reachable`, the vehicles' own limits, the target's
  true future) — a witness that the instant was reachable by the fleet left; one with no
  such leg is unreachable. An instant is **met** when a vehicle still in the mission is
  within ε of the target then (the assigned one, or another: ``covered_by``); the
  goal: ≥ 99 % of the reachable instants met, 0 failed replans;
* **every leader's sensor lost** for D seconds (``--durations``, 10, 20 and 40 s by
  default) from a seeded random time in [0.25, 0.5] of the watch, no hand-over: the fleet
  flies on its estimators' prediction; the share of the reachable instants (the
  generator's oracle) met against D.

Figures are CPU seconds (``time.process_time``), with the load average; results go to
``--json`` after every run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import monitoring_scenarios as ms  # noqa: E402

FAULT_STREAM = 37
"""The seeded stream of the drawn faults: ``default_rng([seed, FAULT_STREAM])``."""


def _load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def lose_a_vehicle(scen, seed: int):
    """The scenario with one vehicle lost at a seeded time (module docstring) and the
    (vehicle index, time) drawn."""
    from drake_mon.scenario import FaultConfig, validate_scenario
    rng = np.random.default_rng([seed, FAULT_STREAM])
    victim = int(rng.integers(scen.n))
    watch = float(scen.monitoring.until)
    at = float(np.round(rng.uniform(0.25, 0.6) * watch, 1))
    vehicles = list(scen.vehicles)
    if scen.leaders == [victim]:
        j = scen.followers[0]
        vehicles[j] = dataclasses.replace(vehicles[j], sensor=True)
    out = dataclasses.replace(scen, vehicles=vehicles, faults=[
        FaultConfig(vehicle=scen.names[victim], at=at, kind="lost")])
    validate_scenario(out)
    return out, victim, at


def blind_the_leaders(scen, seed: int, duration: float):
    """The scenario with every leader's sensor lost for ``duration`` s from a seeded time."""
    from drake_mon.scenario import FaultConfig, validate_scenario
    rng = np.random.default_rng([seed, FAULT_STREAM, 1])
    at = float(np.round(rng.uniform(0.25, 0.5) * float(scen.monitoring.until), 1))
    out = dataclasses.replace(scen, faults=[
        FaultConfig(vehicle=scen.names[i], at=at, kind="sensor_lost", duration=float(duration))
        for i in scen.leaders])
    validate_scenario(out)
    return out, at


def fault_oracle(scen, victim: int, at: float, log) -> list[dict]:
    """Per scheduled instant (in the order of :func:`monitoring_scenarios.oracle`): whether
    the fleet could have met it, the vehicle ``victim`` lost at clock time ``at`` (module
    docstring), the legs of the vehicles left starting at their poses in ``log`` (the run
    flown) at ``at``: what they could do once the loss had happened, not what a fleet that
    knew of it in advance could. Rows: the generator's, with ``reachable``, ``how`` and
    ``by`` (the witness's vehicle) from the loss on."""
    from drake_mon import replanning
    from drake_mon.path import TargetModel
    from drake_mon.planning.reach import leg_reachable

    rows = ms.oracle(scen)
    model = TargetModel(scen.target)
    lim = scen.limits
    eps = float(scen.planner.epsilon)
    left = [j for j in range(scen.n) if j != victim]
    k_at = min(int(np.searchsorted(log.t, at)), len(log.t) - 1)
    last = {j: (float(log.t[k_at]), np.asarray(log.uav_state[k_at, j, :2], float),
                float(log.uav_state[k_at, j, 2])) for j in left}
    later = sorted((r for r in rows if r["clock_time"] >= at), key=lambda r: r["clock_time"])
    for r in later:
        i, k = scen.names.index(r["vehicle"]), r["index"]
        p = np.asarray(model.nominal_position(r["scheduled_time"]), float).reshape(2)
        th = replanning.intercept_heading(scen, model, i, k)
        r.update(reachable=False, how="no vehicle left has a leg to it", by=None)
        for j in sorted(left, key=lambda j: last[j][0]):  # the one with the most time first
            t0, q0, h0 = last[j]
            ok, how = leg_reachable(q0, h0, p, th, r["clock_time"] - t0, lim.v_min, lim.v_max,
                                    lim.omega_max, eps, scen)
            if ok:
                r.update(reachable=True, how=how, by=scen.names[j])
                last[j] = (r["clock_time"], p, th)
                break
    return rows


def judge(scen, log, rows) -> list[dict]:
    """Each instant's verdict: the one judge of the monitoring benchmarks
    (:func:`bench_monitoring.judge`: met when a vehicle still in the mission is within ε
    then; an instant lost with its vehicle is missed when it was reachable)."""
    import bench_monitoring
    return bench_monitoring.judge(scen, log, rows)


def fly(scen, rows, extra) -> dict:
    """Plans and flies ``scen`` and judges it against ``rows`` (the oracle's, or a function
    of the log that gives them)."""
    from drake_mon.mission import Mission
    from drake_mon.planning import plan

    out = dict(extra, n=scen.n, leaders=len(scen.leaders), load_before=_load())
    c0 = time.process_time()
    try:
        first = plan(scen, progress=False)
    except Exception as e:  # noqa: BLE001 - a first plan that fails is a result
        return dict(out, first_plan_error=str(e))
    c1 = time.process_time()
    log = Mission(scen, first).run()
    c2 = time.process_time()
    verdicts = judge(scen, log, rows(log) if callable(rows) else rows)
    rec = log.replans or []
    counts = {v: sum(x["verdict"] == v for x in verdicts)
              for v in ("met", "missed", "unreachable", "not reached")}
    return dict(out, plan_cpu=c1 - c0, run_cpu=c2 - c1, intercepts=counts,
                reachable=sum(x["reachable"] for x in verdicts),
                failed=sum(r["outcome"] == "failed" for r in rec), replans=len(rec),
                lost_replans=[{"time": r["time"], "outcome": r["outcome"], "lost": r["lost"],
                               "fallback": r.get("fallback") is not None}
                              for r in rec if r.get("lost")],
                failures=[{k: r.get(k) for k in ("time", "trigger", "message")}
                          for r in rec if r["outcome"] == "failed"],
                missed=[{k: x.get(k) for k in ("vehicle", "index", "scheduled_time", "assigned",
                                               "witness", "outcome", "miss_distance")}
                        for x in verdicts if x["verdict"] in ("missed", "not reached")],
                handover=[f for f in (log.faults or []) if f["kind"] == "handover"],
                load_after=_load())


def table(results) -> str:
    """The RESULTS.md tables of ``results`` (the JSON this script writes)."""
    lines = ["| seed | n (leaders) | lost | at [s] | met / reachable | missed | unreachable | "
             "not reached | failed replans | hand-over | run CPU [s] | load |",
             "|" + "---|" * 12]
    tot = [0, 0, 0]
    for r in results.get("lost", []):
        if "first_plan_error" in r:
            lines.append(f"| {r['seed']} | {r['n']} | first plan failed |" + " |" * 9)
            continue
        c = r["intercepts"]
        tot[0] += c["met"]
        tot[1] += r["reachable"]
        tot[2] += r["failed"]
        hand = ", ".join(f"{h['to']}" for h in r.get("handover") or []) or "—"
        lines.append(f"| {r['seed']} | {r['n']} ({r['leaders']}) | {r['lost']} | {r['at']:g} | "
                     f"{c['met']} / {r['reachable']} | {c['missed']} | {c['unreachable']} | "
                     f"{c['not reached']} | {r['failed']} | {hand} | {r['run_cpu']:.1f} | "
                     f"{r['load_before'].split()[0]} |")
    share = 100.0 * tot[0] / max(tot[1], 1)
    lines.append(f"| **total** | {len(results.get('lost', []))} runs | | | **{tot[0]} / "
                 f"{tot[1]} ({share:.1f} %)** | | | | **{tot[2]}** | | | |")
    out = "\n".join(lines) + "\n"
    rows = results.get("sensor", [])
    if rows:
        by = {}
        for r in rows:
            if "intercepts" in r:
                b = by.setdefault(r["duration"], [0, 0, 0, 0])
                b[0] += r["intercepts"]["met"]
                b[1] += r["reachable"]
                b[2] += r["failed"]
                b[3] += 1
        out += ("\n| every leader's sensor lost for [s] | runs | met / reachable | share | "
                "failed replans |\n|---|---|---|---|---|\n")
        for d in sorted(by):
            m, n, f, k = by[d]
            out += f"| {d:g} | {k} | {m} / {n} | {100.0 * m / max(n, 1):.1f} % | {f} |\n"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=list(ms.SEEDS[:10]))
    ap.add_argument("--durations", type=float, nargs="*", default=[10.0, 20.0, 40.0])
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--pace-law", default=None, help="override coordination.pace_law")
    ap.add_argument("--estimator", default=None, help="override target.estimator")
    ap.add_argument("--no-sensor", action="store_true", help="skip the sensor runs")
    ap.add_argument("--no-lost", action="store_true", help="skip the lost-vehicle runs")
    ap.add_argument("--table", type=Path, nargs="*", default=None,
                    help="print the RESULTS.md tables of these JSON files and stop")
    args = ap.parse_args(argv)
    if args.table:
        merged = {"lost": [], "sensor": []}
        for path in args.table:
            data = json.loads(path.read_text())
            for k in merged:
                merged[k] += data.get(k, [])
        print(table(merged))
        return 0
    results = {"lost": [], "sensor": []}

    def save():
        if args.json:
            args.json.write_text(json.dumps(results, indent=1, default=str))

    for seed in args.seeds:
        base = ms.scenario(seed)
        if args.pace_law:
            base = dataclasses.replace(base, coordination=dataclasses.replace(
                base.coordination, pace_law=args.pace_law))
        if args.estimator:
            base = dataclasses.replace(base, target=dataclasses.replace(
                base.target, estimator=args.estimator))
        if not args.no_lost:
            scen, victim, at = lose_a_vehicle(base, seed)
            r = fly(scen, lambda log: fault_oracle(base, victim, at, log),
                    {"seed": seed, "lost": scen.names[victim], "at": at})
            results["lost"].append(r)
            print(json.dumps({k: r.get(k) for k in ("seed", "n", "lost", "at", "intercepts",
                                                     "reachable", "failed", "run_cpu",
                                                     "load_before")}), flush=True)
            save()
        if args.no_sensor:
            continue
        rows = ms.oracle(base)
        for d in args.durations:
            scen, at = blind_the_leaders(base, seed, d)
            r = fly(scen, rows, {"seed": seed, "duration": d, "at": at})
            results["sensor"].append(r)
            print(json.dumps({k: r.get(k) for k in ("seed", "duration", "at", "intercepts",
                                                     "reachable", "failed", "run_cpu")}),
                  flush=True)
            save()
    return 0


if __name__ == "__main__":
    sys.exit(main())
