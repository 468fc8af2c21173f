"""Benchmark: the replan windows' solves, captured from real runs and replayed (issue 33).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_solve.py capture --seeds S … --out F.pkl
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_solve.py replay F.pkl [--repeat R] [--json J]
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_window_solve.py guesses F.pkl J

``capture`` flies the generated monitoring missions of the seeds (``--generator``, default
the first one) at the default settings and keeps every window problem the Replanner hands to
:func:`drake_mon.planning.planner.solve_problem` (the posed problem and its keyword
arguments), as the run built it: the hard windows, the refined, relaxed and rotated retries
(and the offline first plan of each seed, which ``replay`` leaves out).

``replay`` solves every kept problem again, ``--repeat`` times in one process (each
problem's figure the least of its repeats), and reports per fleet size (3–4 UAVs, 5–6 UAVs)
the CPU seconds (``time.process_time``) of ``solve_problem`` — guess, cluster SQP solves and
dense check, what a replan's solve costs less the window's set-up — median / p95 / max, the
SQP iterations, the QP solves and the seconds in Clarabel, and how many solves ended in a
plan. With ``--against F.json`` (a replay's JSON from another tree or setting), it says for
how many problems the plans are equal bit for bit, and their largest control-point
difference [m]. The load average is printed with every figure.

``guesses`` asks whether a hard window's failure shows in its initial guess: the guess's
dense check against the outcome in a replay's JSON of the same capture.

Compare two trees or settings by replays run **in turn, several times** (``farm-bench
--vs`` alternates whole commands): measured here, the same replay's process time varies by up
to a quarter from run to run (50 solves, bit-identical plans: 12.2–15.4 s), so a CPU ratio
under ~1.3 from single runs says nothing. The plans' equality and the counts (iterations,
QP solves, outcomes) do not depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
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


def _load() -> str:
    return "%.2f %.2f %.2f" % os.getloadavg()


def capture(seeds, out_path, generator="first", t_final=None):
    """Flies each seed's mission and keeps every window problem solved (see the module
    docstring); written to ``out_path`` after every seed."""
    from drake_mon.mission import Mission
    from drake_mon.planning import plan
    import drake_mon.planning.planner as planner

    gen = GENERATORS[generator]
    kept, real = [], planner.solve_problem
    seed = None

    def keep(problem, scenario, **kwargs):
        kept.append({"seed": seed, "generator": generator, "problem": problem,
                     "kwargs": {k: v for k, v in kwargs.items() if k != "progress"}})
        return real(problem, scenario, **kwargs)

    planner.solve_problem = keep
    try:
        for seed in seeds:
            scenario = gen.scenario(seed)
            first = plan(scenario, progress=False)
            n0 = len(kept)
            w0 = time.perf_counter()
            Mission(scenario, first, t_final=t_final).run()
            print(f"seed {seed} (n = {scenario.n}): {len(kept) - n0} window solves, "
                  f"{time.perf_counter() - w0:.0f} s wall, load {_load()}", flush=True)
            with open(out_path, "wb") as f:
                pickle.dump(kept, f)
    finally:
        planner.solve_problem = real
    return kept


def solve_one(scenario, item):
    """One replay: {cpu, ok, iterations, qp, clarabel, cps, message}."""
    from drake_mon.planning.planner import solve_problem
    from drake_mon.util.errors import DrakeMonError
    from drake_mon.util.threads import one_blas_thread

    c0 = time.process_time()
    try:
        with one_blas_thread():
            out = solve_problem(item["problem"], scenario, **item["kwargs"])
        cpu = time.process_time() - c0
        rep = out.report
        return {"cpu": cpu, "ok": True, "iterations": int(rep.iterations),
                "clarabel": float(rep.timings.get("solver", 0.0)),
                "qp": int(rep.timings.get("qp_solves", 0)),
                "cps": np.asarray(out.control_points), "message": out.solver_status}
    except DrakeMonError as e:
        cpu = time.process_time() - c0
        cps = getattr(e, "control_points", None)
        return {"cpu": cpu, "ok": False, "iterations": None, "clarabel": None, "qp": None,
                "cps": None if cps is None else np.asarray(cps),
                "message": str(e).splitlines()[0][:160]}


def replan_windows(path) -> list:
    """The captured window solves of ``path`` (a :func:`capture` file), offline plans left
    out (a replan's solve bounds its trust region, :func:`drake_mon.replanning.solve.
    trust_radius`; the offline plan's does not)."""
    with open(path, "rb") as f:
        return [it for it in pickle.load(f) if "trust_radius" in it["kwargs"]]


def scenario_of(item, scenarios: dict):
    """The generated scenario a captured item was flown in (kept in ``scenarios``)."""
    key = (item["generator"], item["seed"])
    if key not in scenarios:
        scenarios[key] = GENERATORS[item["generator"]].scenario(item["seed"])
    return scenarios[key]


def replay(path, repeat=1, json_path=None, against=None, limit=None):
    items = replan_windows(path)
    if limit:
        items = items[:limit]
    scenarios = {}
    rows = []
    for j, item in enumerate(items):
        scen = scenario_of(item, scenarios)
        runs = [solve_one(scen, item) for _ in range(repeat)]
        best = min(runs, key=lambda r: r["cpu"])
        rows.append({"seed": item["seed"], "n": scen.n, "cpu": best["cpu"],
                     "cpus": [r["cpu"] for r in runs], "ok": best["ok"],
                     "iterations": best["iterations"], "qp": best["qp"],
                     "clarabel": best["clarabel"], "message": best["message"],
                     "cps": None if best["cps"] is None else best["cps"].tolist()})
        print(f"{j:4d} seed {item['seed']} n={scen.n} {'ok ' if best['ok'] else 'ERR'} "
              f"cpu {best['cpu']:.3f} s it={best['iterations']} qp={best['qp']}  "
              f"{best['message'][:70]}", flush=True)
    out = {"path": str(path), "repeat": repeat, "load_end": _load(), "rows": rows}
    out["table"] = table(rows, _read(against))
    print(out["table"])
    print("load", _load())
    if json_path:
        Path(json_path).write_text(json.dumps(out))
    return out


def guesses(path, replay_json):
    """Whether a hard window's failure shows in its initial guess: for each captured hard
    window (not relaxed), the guess's dense check (40 samples a segment) — its least speed
    margin against v_min [m/s] and its least separation margin [m] — grouped by how the
    window's replay (``replay_json``, the same capture) ended: converged, failed with
    ``speed_min`` or with ``separation`` violated, or otherwise. Prints a table."""
    from drake_mon.planning.check import check_plan
    from drake_mon.planning.guess import initial_guess
    from drake_mon.replanning.window import RELAXED_RADIUS

    rows = _read(replay_json)
    items = replan_windows(path)
    groups = {}
    for item, row in zip(items, rows):
        problem = item["problem"]
        if problem.epsilon >= RELAXED_RADIUS:
            continue
        margins = check_plan(problem, initial_guess(problem), 40, 1e-6).margins
        kind = ("converged" if row["ok"] else "speed_min" if "speed_min" in row["message"]
                else "separation" if "separation" in row["message"] else "other")
        groups.setdefault(kind, []).append((margins.get("speed_min", 0.0),
                                            margins.get("separation", np.inf)))
    lines = ["| hard windows that | windows | guess below v_min by > 0.05 / 0.2 m/s | "
             "guess within d_safe / by > 1 m |", "|---|---|---|---|"]
    for kind, values in sorted(groups.items()):
        v = np.array(values)
        lines.append(f"| {kind} | {len(v)} | {int((v[:, 0] < -0.05).sum())} / "
                     f"{int((v[:, 0] < -0.2).sum())} | {int((v[:, 1] < 0).sum())} / "
                     f"{int((v[:, 1] < -1).sum())} |")
    print("\n".join(lines))
    return groups


def _read(path):
    return None if path is None else json.loads(Path(path).read_text())["rows"]


def table(rows, other=None) -> str:
    lines = ["| fleet | solves | plans | CPU median / p95 / max [s] | over 0.5 s | "
             "iterations median / p95 | Clarabel share |",
             "|---|---|---|---|---|---|---|"]
    for label, sel in (("3–4 UAVs", lambda r: r["n"] <= 4), ("5–6 UAVs", lambda r: r["n"] >= 5),
                       ("all", lambda r: True)):
        sub = [r for r in rows if sel(r)]
        if not sub:
            continue
        cpu = np.array([r["cpu"] for r in sub])
        it = [r["iterations"] for r in sub if r["iterations"] is not None]
        clar = sum(r["clarabel"] or 0.0 for r in sub)
        lines.append(
            f"| {label} | {len(sub)} | {sum(r['ok'] for r in sub)} | "
            f"{np.median(cpu):.3f} / {np.percentile(cpu, 95):.3f} / {cpu.max():.3f} | "
            f"{int((cpu > 0.5).sum())} | "
            + (f"{np.median(it):.0f} / {np.percentile(it, 95):.0f}" if it else "–")
            + f" | {clar / cpu.sum():.2f} |")
    if other is not None and len(other) == len(rows):
        same, diffs, ok_change = 0, [], 0
        for a, b in zip(rows, other):
            ok_change += a["ok"] != b["ok"]
            if a["cps"] is None or b["cps"] is None:
                same += a["cps"] is None and b["cps"] is None
                continue
            A, B = np.asarray(a["cps"]), np.asarray(b["cps"])
            if A.shape != B.shape:
                continue
            d = float(np.abs(A - B).max())
            same += d == 0.0
            diffs.append(d)
        cpu_a = np.array([r["cpu"] for r in rows])
        cpu_b = np.array([r["cpu"] for r in other])
        lines.append(f"\nagainst the other replay: {same}/{len(rows)} plans equal bit for bit, "
                     f"largest control-point difference {max(diffs, default=0.0):.3g} m, "
                     f"{ok_change} outcomes changed; CPU ratio (this / other) median "
                     f"{np.median(cpu_a / cpu_b):.3f}, total {cpu_a.sum() / cpu_b.sum():.3f}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--seeds", type=int, nargs="+", required=True)
    c.add_argument("--generator", choices=sorted(GENERATORS), default="first")
    c.add_argument("--out", required=True)
    c.add_argument("--t-final", type=float, default=None)
    r = sub.add_parser("replay")
    r.add_argument("path")
    r.add_argument("--repeat", type=int, default=1)
    r.add_argument("--json", default=None)
    r.add_argument("--against", default=None, help="another replay's JSON")
    r.add_argument("--limit", type=int, default=None, help="the first L problems only")
    g = sub.add_parser("guesses", help="does a failure show in the guess? (guesses)")
    g.add_argument("path")
    g.add_argument("replay_json", help="a replay's JSON of the same capture")
    a = ap.parse_args(argv)
    if a.cmd == "capture":
        capture(a.seeds, a.out, a.generator, a.t_final)
    elif a.cmd == "guesses":
        guesses(a.path, a.replay_json)
    else:
        replay(a.path, a.repeat, a.json, a.against, a.limit)


if __name__ == "__main__":
    main()
