"""Benchmark: continuous monitoring on generated missions nobody tuned (issue 20).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_monitoring.py [--seeds S …] [--json F]

For each seed of :data:`monitoring_scenarios.SEEDS` (30 fixed seeds; ``--seeds`` picks some)
it generates the scenario (:func:`monitoring_scenarios.generate`), plans the first window,
flies the whole monitoring mission with replanning at the default settings (``Mission.run``,
as ``drake-mon run`` does) and judges every scheduled intercept against the oracle
(:func:`monitoring_scenarios.oracle`: the target's true future says which were reachable at
all). Per scenario and in total:

* intercepts **met** (within ε), **missed** (reachable by the oracle, flown, not met),
  **unreachable** (the oracle cannot meet it: reported apart, never counted as met or missed),
  **not reached** (the run ended before the vehicle's virtual time got there);
* replans **switched** (hard intercepts), **relaxed** (switched to a relaxed plan),
  **failed**, and intercepts **reassigned** (to another vehicle by a replan that switched:
  ``replanning.summary``'s count of the records' ``reassigned`` moves);
* the least separation (against d_safe), the replan solve times (median / p95 / max, CPU —
  ``time.process_time``, which the other jobs on a shared machine do not inflate — and wall,
  by fleet size), the run's wall and CPU time;
* replans that flew the **fallback** (issue 33) and replans **late**: the solve's CPU time
  (``time.process_time``, the fallback and the assignment included) beyond the latency the
  run grants it (``monitoring.latency``), counted per fleet size;
* per change of the target's speed, the delay to the first replan after it.

The load average is printed with every scenario. Results are written as JSON (``--json``)
after every scenario, so a run cut short keeps what it measured.
"""

from __future__ import annotations

import argparse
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
import monitoring_scenarios_paired as paired  # noqa: E402

GENERATORS = {"first": ms, "paired": paired}
"""``--generator``: the issue-20 generator or the paired-events one (issue 32)."""


KEEP = object()
"""``--miss-share`` not given: the generated scenario's own setting."""


def _share(text: str):
    """``--miss-share``'s value: a share of ε, or None for "none"/"null" (the trigger off)."""
    return None if text.lower() in ("none", "null") else float(text)


def _load():
    return "%.2f %.2f %.2f" % os.getloadavg()


def judge(scenario, log, oracle_rows):
    """The per-intercept verdicts of a run with the oracle's: a list of dicts (the records of
    :func:`drake_mon.metrics.monitoring.intercepts` plus ``reachable``, ``clock_time``,
    ``witness`` (the oracle's vehicle for the instant, when it names one) and ``verdict``:
    met / missed / unreachable / not reached). Counted per scheduled instant: an instant is
    met when some vehicle still in the mission is within ε of the target then
    (``covered_by``), the assigned one or another. With faults (issue 37) the instants of a
    vehicle lost before them are marked by :func:`drake_mon.metrics.faults.mark_lost` and a
    lost vehicle covers nothing (:func:`~drake_mon.metrics.faults.present`); a reachable
    instant lost with its vehicle is missed. The one judge of both benchmarks
    (bench_faults.py judges with it)."""
    from drake_mon.metrics import monitoring
    from drake_mon.metrics.faults import mark_lost, present

    here = present(log, scenario)
    out = []
    for rec, o in zip(mark_lost(monitoring.intercepts(log, scenario), scenario), oracle_rows):
        assert (rec["vehicle"], rec["index"]) == (o["vehicle"], o["index"])
        cover = rec.get("covered_by")
        if cover and rec["time"] is not None:  # a lost vehicle covers nothing
            k = min(int(np.searchsorted(log.t, rec["time"])), len(log.t) - 1)
            cover = cover if here[k, scenario.names.index(cover)] else None
        if rec["outcome"] == "intercepted" or cover:
            verdict = "met"
        elif not o["reachable"]:
            verdict = "unreachable"
        elif rec["outcome"] == "not reached":
            verdict = "not reached"
        else:
            verdict = "missed"
        out.append({**rec, "reachable": o["reachable"], "clock_time": o["clock_time"],
                    "witness": o.get("by"), "verdict": verdict})
    return out


def event_delays(scenario, records) -> list:
    """Per change of the target's speed (each event's start and end), the clock seconds from
    the start of its ramp to the first replan triggered after it (None: none before the next
    change)."""
    starts = [float(c.time) for c in scenario.target.speed_changes]
    out = []
    for j, t0 in enumerate(starts):
        t1 = starts[j + 1] if j + 1 < len(starts) else float("inf")
        after = [r["time"] for r in records if t0 <= r["time"] < t1]
        out.append(min(after) - t0 if after else None)
    return out


def stop_replans(scenario, records) -> list:
    """Per stop of the target (a speed change to below 1 mm/s, until the next change starts):
    [its start, its length [s], replans triggered in it, replans per 10 s]."""
    changes = list(scenario.target.speed_changes)
    out = []
    for j, c in enumerate(changes):
        if c.speed >= 1e-3:
            continue
        end = changes[j + 1].time if j + 1 < len(changes) else float("inf")
        start = c.time + c.ramp
        count = sum(start <= r["time"] < end for r in records)
        length = end - start
        out.append([start, length, count, 10.0 * count / length if length > 0 else 0.0])
    return out


def timing_errors(scenario, log, verdicts) -> list:
    """|τ_i − T_true| [s] at each judged intercept (τ_i = T_ik then; T_true = the target's true
    arc length over the nominal speed)."""
    from drake_mon.path import TargetModel

    model = TargetModel(scenario.target)
    v = float(scenario.target.nominal_speed)
    return [abs(float(x["scheduled_time"]) - float(model.true.distance(np.float64(x["time"])))
                / v) for x in verdicts if x.get("time") is not None
            and x["verdict"] in ("met", "missed")]


def run_seed(seed: int, small: bool = False, sensor_noise: float | None = None,
             overrides: dict | None = None, generator=ms) -> dict:
    from drake_mon import replanning
    from drake_mon.metrics import pairwise_distances
    from drake_mon.mission import Mission
    from drake_mon.planning import plan

    scenario = generator.scenario(seed, small)
    import dataclasses
    for section, fields in (overrides or {}).items():  # --pace-law, --estimator
        scenario = dataclasses.replace(scenario, **{section: dataclasses.replace(
            getattr(scenario, section), **fields)})
    if sensor_noise is not None:  # a noisier sensor than the generator's (issue 20b)
        import dataclasses
        scenario = dataclasses.replace(scenario, target=dataclasses.replace(
            scenario.target, sensor_noise=float(sensor_noise)))
    out = {"seed": seed, "n": scenario.n, "leaders": len(scenario.leaders),
           "description": scenario.description, "load_before": _load()}
    w0, c0 = time.perf_counter(), time.process_time()
    oracle_rows = ms.oracle(scenario)
    out["oracle_seconds"] = time.perf_counter() - w0
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        first = plan(scenario, progress=False)
    except Exception as e:  # noqa: BLE001 - a first plan that fails is a result
        out.update(first_plan_error=str(e), load_after=_load())
        return out
    w1, c1 = time.perf_counter(), time.process_time()
    log = Mission(scenario, first).run()
    w2, c2 = time.perf_counter(), time.process_time()
    verdicts = judge(scenario, log, oracle_rows)
    rec = log.replans or []
    d, _ = pairwise_distances(log)
    counts = {v: sum(x["verdict"] == v for x in verdicts)
              for v in ("met", "missed", "unreachable", "not reached")}
    misses = [x["miss_distance"] for x in verdicts if x["verdict"] == "missed"]
    solve = [r["solve_seconds"] for r in rec if r.get("solve_seconds") is not None]
    solve_cpu = [r["solve_cpu_seconds"] for r in rec
                 if r.get("solve_cpu_seconds") is not None]
    out.update(
        first_plan_seconds=w1 - w0, run_wall=w2 - w1, run_cpu=c2 - c1, t_end=float(log.t[-1]),
        intercepts=counts, scheduled=len(verdicts), reachable=sum(x["reachable"]
                                                                   for x in verdicts),
        worst_miss=max(misses) if misses else None,
        missed=[{k: x[k] for k in ("vehicle", "index", "scheduled_time", "miss_distance",
                                   "closest_approach")} for x in verdicts
                if x["verdict"] in ("missed", "not reached")],
        replans=len(rec),
        triggers={k: sum(r["trigger"] == k for r in rec)
                  for k in sorted({r["trigger"] for r in rec})},
        switched=sum(r["outcome"] == "switched" and not r.get("relaxed")
                     and not r.get("fallback") for r in rec),
        relaxed=sum(r["outcome"] == "switched" and bool(r.get("relaxed")) for r in rec),
        failed=sum(r["outcome"] == "failed" for r in rec),
        fallback=sum(r["outcome"] == "switched" and bool(r.get("fallback")) for r in rec),
        # late: the solve's CPU time beyond the latency it was granted (failures too)
        late_cpu=sum((r.get("solve_cpu_seconds") or 0.0) > scenario.monitoring.latency
                     for r in rec),
        late_wall=sum((r.get("solve_seconds") or 0.0) > scenario.monitoring.latency
                      for r in rec),
        reassigned=replanning.summary(rec)["reassigned"],
        reassignments=[{"time": r["time"], **{k: m.get(k) for k in (
            "scheduled", "index", "from", "to", "decided_by", "time_to_go", "from_earliest",
            "to_earliest", "from_planned_miss", "planned_miss")}}
            for r in rec if r["outcome"] == "switched" for m in r.get("reassigned") or ()],
        covered_by_another=sum(x["verdict"] == "met" and x["outcome"] != "intercepted"
                               for x in verdicts),
        failures=[{"time": r["time"], "message": r["message"]} for r in rec
                  if r["outcome"] == "failed"],
        event_replan_delay=event_delays(scenario, rec),
        stop_replans=stop_replans(scenario, rec),
        timing_errors=timing_errors(scenario, log, verdicts),
        solve_seconds=solve, solve_cpu_seconds=solve_cpu, min_separation=float(d.min()),
        d_safe=float(scenario.d_safe),
        load_after=_load())
    return out


def _pct(values, q):
    return float(np.percentile(values, q)) if values else float("nan")


def table(results) -> str:
    """The RESULTS.md table: one row per scenario and the total."""
    head = ("| seed | n (leaders) | met / reachable | missed | unreachable | not reached | "
            "replans switched / relaxed / fallback / failed | late (CPU) | reassigned | "
            "least sep. [m] | solve CPU median / p95 / max [s] | run wall / CPU [s] | load |")
    lines = [head, "|" + "---|" * 13]
    tot = {"met": 0, "reach": 0, "missed": 0, "unr": 0, "nr": 0, "sw": 0, "rel": 0, "fail": 0,
           "re": 0, "fb": 0, "late": 0, "rep": 0}
    late = {}
    solves = {}
    for r in results:
        if "first_plan_error" in r:
            lines.append(f"| {r['seed']} | {r['n']} ({r['leaders']}) | first plan failed: "
                         f"{r['first_plan_error'][:80]} |" + " |" * 10)
            continue
        c = r["intercepts"]
        s = r.get("solve_cpu_seconds") or r["solve_seconds"]
        solves.setdefault("3–4" if r["n"] <= 4 else str(r["n"]), []).extend(s)
        size = "3–4" if r["n"] <= 4 else "5–6"
        lr = late.setdefault(size, [0, 0])
        if "late_cpu" not in r:  # a result file of an older run: its CPU times (0.5 s)
            r["late_cpu"] = sum(x > 0.5 for x in r.get("solve_cpu_seconds") or ())
        lr[0] += r["late_cpu"]
        lr[1] += r["replans"]
        tot["fb"] += r.get("fallback", 0)
        tot["late"] += r["late_cpu"]
        tot["rep"] += r["replans"]
        tot["met"] += c["met"]
        tot["reach"] += r["reachable"]
        tot["missed"] += c["missed"]
        tot["unr"] += c["unreachable"]
        tot["nr"] += c["not reached"]
        tot["sw"] += r["switched"]
        tot["rel"] += r["relaxed"]
        tot["fail"] += r["failed"]
        tot["re"] += r["reassigned"]
        lines.append(
            f"| {r['seed']} | {r['n']} ({r['leaders']}) | {c['met']} / {r['reachable']} | "
            f"{c['missed']} | {c['unreachable']} | {c['not reached']} | {r['switched']} / "
            f"{r['relaxed']} / {r.get('fallback', 0)} / {r['failed']} | "
            f"{r.get('late_cpu', '–')} | {r['reassigned']} | "
            f"{r['min_separation']:.2f} | {_pct(s, 50):.3f} / {_pct(s, 95):.3f} / "
            f"{max(s) if s else float('nan'):.3f}{'' if r.get('solve_cpu_seconds') else ' (wall)'}"
            f" | {r['run_wall']:.1f} / {r['run_cpu']:.1f} | "
            f"{r['load_before'].split()[0]} |")
    share = 100.0 * tot["met"] / max(tot["reach"], 1)
    allsolve = [x for v in solves.values() for x in v]
    lines.append(
        f"| **total** | {len(results)} runs | **{tot['met']} / {tot['reach']} "
        f"({share:.1f} %)** | {tot['missed']} | {tot['unr']} | {tot['nr']} | {tot['sw']} / "
        f"{tot['rel']} / {tot['fb']} / **{tot['fail']}** | {tot['late']} / {tot['rep']} | "
        f"{tot['re']} | "
        f"{min((r['min_separation'] for r in results if 'min_separation' in r), default=float('nan')):.2f} | "
        f"{_pct(allsolve, 50):.3f} / {_pct(allsolve, 95):.3f} / "
        f"{max(allsolve) if allsolve else float('nan'):.3f} | | |")
    by = "; ".join(f"{k} UAVs: median {_pct(v, 50):.3f} s, p95 {_pct(v, 95):.3f} s "
                   f"({len(v)} solves)" for k, v in sorted(solves.items()))
    by += "\n\nReplans late (solve CPU > the latency): " + "; ".join(
        f"{k} UAVs {a} of {b} ({100.0 * a / max(b, 1):.1f} %)" for k, (a, b) in sorted(
            late.items()))
    kind = "CPU" if all(r.get("solve_cpu_seconds") for r in results
                        if "first_plan_error" not in r) else "CPU, wall where marked"
    errs = [x for r in results for x in r.get("timing_errors", [])]
    stops = [s for r in results for s in r.get("stop_replans", [])]
    extra = ""
    if errs:
        extra += (f"\n|τ_i − T_true| at the judged intercepts: median {_pct(errs, 50):.3f} s, "
                  f"p95 {_pct(errs, 95):.3f} s, max {max(errs):.3f} s ({len(errs)}).")
    if stops:
        extra += (f"\nReplans during a stop: {sum(s[2] for s in stops)} in "
                  f"{sum(s[1] for s in stops):.0f} s of {len(stops)} stops, at most "
                  f"{max(s[3] for s in stops):.2f} per 10 s.")
    return ("\n".join(lines) + f"\n\nReplan solve time ({kind}) by fleet size: " + by + "\n"
            + extra + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generator", choices=sorted(GENERATORS), default="first",
                    help="which generator's missions (default: monitoring_scenarios)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="default: the generator's 30 SEEDS")
    ap.add_argument("--small", action="store_true", help="the short missions of the tests")
    ap.add_argument("--json", help="write the results here (after every scenario)")
    ap.add_argument("--table", help="read results from this JSON and print the table only")
    ap.add_argument("--pace-law", default=None, help="override coordination.pace_law")
    ap.add_argument("--estimator", default=None, help="override target.estimator")
    ap.add_argument("--miss-share", type=_share, default=KEEP,
                    help="set monitoring.miss_share (the predicted_miss trigger and stops "
                         "as holds), 'none' for off (default: the scenario's, 0.5)")
    ap.add_argument("--sensor-noise", type=float, default=None,
                    help="override the generated target.sensor_noise [m] (default 0.05)")
    args = ap.parse_args(argv)
    if args.table:
        print(table(json.loads(Path(args.table).read_text())))
        return
    generator = GENERATORS[args.generator]
    results = []
    for seed in args.seeds or list(generator.SEEDS):
        overrides = {}
        if args.pace_law:
            overrides["coordination"] = {"pace_law": args.pace_law}
        if args.estimator:
            overrides["target"] = {"estimator": args.estimator}
        if args.miss_share is not KEEP:
            overrides["monitoring"] = {"miss_share": args.miss_share}
        r = run_seed(seed, args.small, args.sensor_noise, overrides, generator)
        results.append(r)
        if "first_plan_error" in r:
            print(f"seed {seed}: first plan failed: {r['first_plan_error']}", flush=True)
        else:
            c = r["intercepts"]
            print(f"seed {seed} ({r['n']} UAVs): met {c['met']}/{r['reachable']} reachable, "
                  f"missed {c['missed']}, unreachable {c['unreachable']}, not reached "
                  f"{c['not reached']}; replans {r['switched']}/{r['relaxed']}/"
                  f"{r['fallback']}/{r['failed']} (switched/relaxed/fallback/failed) by "
                  f"{r['triggers']}, stops "
                  f"{[tuple(round(x, 2) for x in st) for st in r['stop_replans']]}, late (CPU) "
                  f"{r['late_cpu']}, reassigned {r['reassigned']}; least sep "
                  f"{r['min_separation']:.2f} m; run {r['run_wall']:.1f} s wall "
                  f"{r['run_cpu']:.1f} s CPU; load {r['load_before']} → {r['load_after']}",
                  flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(results, indent=1, default=float))
    print()
    print(table(results))


if __name__ == "__main__":
    main()
