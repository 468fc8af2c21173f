"""Benchmark: simulating the mission diagram, against two numpy peers.

    .venv/bin/python benchmarks/bench_simulation.py [--runs 3] [--sizes 3 10 30 100 300]
                                                    [--plan P] [--old-fleet] [--engine E]
                                                    [--pace-law L]

For each fleet size it runs the Drake diagram (``Mission``: built, run, then re-armed with
``Mission.reset`` and run again) and the two peers of ``scipy_peer`` (the same closed loop as
one vectorized numpy right-hand side, integrated by ``solve_ivp`` RK45 at rtol 1e-6 restarted
at every update — the weak peer — and by fixed-step RK2 at the log step, the diagram's own
integrator and step — the strong peer), each ``--runs`` times, in one fresh subprocess per
size (the engines in the same process, alternating, so that all see the same load), and
reports the median wall time of a fresh simulation (``Mission(...)`` + ``run()``: building
the diagram, simulating, collecting the log), of the build alone, of a re-run of the built
diagram (``reset`` + ``run``, bit for bit the fresh run's log: checked), of the integration
alone (``AdvanceTo``), Drake's counters (derivative evaluations, steps, discrete updates,
publishes), the ratios Drake/peer, the peak resident memory, and how far the logs are apart.
The machine's load average is printed beside each row. ``--engine`` chooses the diagram's
per-vehicle blocks (``drake_mon.mission.ENGINES``, default auto), ``--pace-law`` the
leaders' pace law (``coordination.pace_law``, default the paper scenario's). The peers call the
mission's own law functions (``scipy_peer``), so they fly whatever law and engine are chosen;
the benchmark exits with status 1, naming the sizes, when the fixed-step peer's position gap
to the diagram exceeds ``scipy_peer.GAP_LIMIT`` (1e-6 m).

n = 3 is the paper scenario with its plan (``--plan``, default the stored
tests/fixtures/paper_plan.npz). Larger fleets widen it into a formation that is flyable
(:func:`fleet_plan`): three lanes 2.5 m apart, rows 3 m apart along the road, each vehicle on
the optimizer-free reference plan (``drake_mon.planning.reference``) of its lane, shifted
back along the road by its row's distance; one leader in ten; each vehicle linked to the
vehicles two places either side of it in the fleet's order (a ring of neighbours), 20 %
dropouts. ``--old-fleet`` flies the previous benchmark's fleet instead (lanes 3 m apart side
by side, up to 3(n − 1) m off a road with 33 m bends: offset curves with cusps, vehicles on
their command limits).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LANES = (-2.5, 0.0, 2.5)  # [m] lateral offsets of the formation's lanes
ROW = 3.0  # [m] distance between the formation's rows along the road


def fleet_scenario(n: int, old: bool = False, pace_law: str | None = None):
    """The paper scenario (n = 3) or its widening to n vehicles (see the module docstring),
    flying ``pace_law`` (default: the paper scenario's)."""
    from drake_mon.scenario import GraphEpoch, VehicleConfig, load_scenario
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    s.t_final = s.t_f  # one fixed span for both engines (by default a run follows γ past t_f)
    if pace_law is not None:
        s.coordination.pace_law = pace_law
    if n == 3:
        return s
    vehicles = []
    for i in range(n):
        vehicles.append(VehicleConfig(
            name=f"uav{i + 1}", leader=(i % 10 == 0),
            initial_position=[-12.0, 3.0 * i], initial_heading=0.0,
            intercept_time=s.t_f * (i + 1) / n, initial_gamma=0.1 * ((i % 5) - 2) / 2,
            initial_pose_offset=[0.5, -0.5, 0.05] if old else [0.2, -0.2, 0.02]))
    s.vehicles = vehicles
    s.name = f"fleet_{n}"
    if not old:
        names = [v.name for v in vehicles]
        edges = [[names[i], names[(i + d) % n]] for i in range(n) for d in (1, 2)
                 if (i + d) % n != i]
        s.network.schedule = [GraphEpoch(duration=1.0, edges=edges)]
    return s


def fleet_plan(scenario, old: bool = False):
    """The formation's plan: vehicle i in lane i mod 3, row i div 3 (see the docstring)."""
    import numpy as np
    from drake_mon.planning.reference import offset_path_plan
    from drake_mon.scenario import PathSegment
    n = scenario.n
    if old:
        return offset_path_plan(scenario, offsets=3.0 * np.arange(n))
    lanes = np.array([LANES[i % len(LANES)] for i in range(n)])
    plan = offset_path_plan(scenario, offsets=lanes)  # row 0; the other rows shifted back
    control_points = plan.control_points.copy()
    for row in range(1, (n + len(LANES) - 1) // len(LANES)):
        lag = ROW * row
        # The same road begun `lag` metres earlier: path'(s) = path(s − lag).
        shifted = copy.deepcopy(scenario)
        path = shifted.target.path
        path.start = [path.start[0] - lag * np.cos(path.heading),
                      path.start[1] - lag * np.sin(path.heading)]
        path.segments = [PathSegment(length=lag, curvature=0.0)] + list(path.segments)
        members = [i for i in range(n) if i // len(LANES) == row]
        shifted.vehicles = [scenario.vehicles[i] for i in members]
        control_points[members] = offset_path_plan(shifted, offsets=lanes[members]).control_points
    return dataclasses.replace(plan, control_points=control_points)


def plan_limits(plan):
    """(min speed, max speed, max |turn rate|) of the plan flown at the nominal pace, by
    dense sampling."""
    import numpy as np
    t = np.linspace(0.0, plan.t_f, 20001)
    d = plan.evaluate(t, 1)
    dd = plan.evaluate(t, 2)
    speed = np.hypot(d[..., 0], d[..., 1])
    turn = (d[..., 0] * dd[..., 1] - d[..., 1] * dd[..., 0]) / speed ** 2
    return float(speed.min()), float(speed.max()), float(np.abs(turn).max())


def one(n: int, runs: int, plan_path=None, old: bool = False, engine: str = "auto",
        pace_law: str | None = None, rk45: bool = True) -> dict:
    """Runs in a subprocess: ``runs`` simulations of size n with each engine, alternating."""
    import numpy as np
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from drake_mon.mission import Mission, resolve_engine
    from drake_mon.planning.plan import Plan
    from scipy_peer import simulate_rk2, simulate_scipy
    s = fleet_scenario(n, old, pace_law)
    if n == 3:
        path = plan_path or ROOT / "tests" / "fixtures" / "paper_plan.npz"
        the_plan = Plan.from_arrays(dict(np.load(path)))
    else:
        the_plan = fleet_plan(s, old)
    walls = {"drake": [], "build": [], "rerun": [], "scipy": [], "rk2": []}
    cpus = {"drake": [], "rerun": [], "rk2": []}
    integrate, counters, drake_log, scipy_log = [], {}, None, None
    rerun_identical = True
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        mission = Mission(s, the_plan, engine=engine)
        walls["build"].append(time.perf_counter() - w0)
        log = mission.run()
        walls["drake"].append(time.perf_counter() - w0)
        cpus["drake"].append(time.process_time() - c0)
        integrate.append(log.wall_seconds)
        w0, c0 = time.perf_counter(), time.process_time()
        mission.reset()
        again = mission.run()
        walls["rerun"].append(time.perf_counter() - w0)
        cpus["rerun"].append(time.process_time() - c0)
        rerun_identical &= all(np.array_equal(getattr(log, k), getattr(again, k))
                               for k in ("t", "uav_state", "uav_command", "gamma", "gamma_dot"))
        integrator = mission.simulator.get_integrator()
        counters = {"derivative_evaluations": integrator.get_num_derivative_evaluations(),
                    "steps": integrator.get_num_steps_taken(),
                    "discrete_updates": mission.simulator.get_num_discrete_updates(),
                    "publishes": mission.simulator.get_num_publishes(),
                    "systems": len(mission.diagram.GetSystems())}
        drake_log = log
        del mission
        w0 = time.perf_counter()
        scipy_log = simulate_scipy(s, the_plan) if rk45 else None
        walls["scipy"].append(time.perf_counter() - w0 if rk45 else float("nan"))
        w0, c0 = time.perf_counter(), time.process_time()
        rk2_log = simulate_rk2(s, the_plan)
        walls["rk2"].append(time.perf_counter() - w0)
        cpus["rk2"].append(time.process_time() - c0)
    gap = (float(np.max(np.abs(drake_log.uav_state[..., :2] - scipy_log["uav_state"][..., :2])))
           if rk45 else float("nan"))
    rk2_gap = float(np.max(np.abs(drake_log.uav_state[..., :2] - rk2_log["uav_state"][..., :2])))
    gamma_gap = (float(np.max(np.abs(drake_log.gamma - scipy_log["gamma"]))) if rk45
                 else float("nan"))
    command = drake_log.uav_command
    lim = s.limits
    after = drake_log.t >= 10.0
    saturated = ((command[..., 0] <= lim.v_min + 1e-9) | (command[..., 0] >= lim.v_max - 1e-9)
                 | (np.abs(command[..., 1]) >= lim.omega_max - 1e-9))
    v_lo, v_hi, w_hi = plan_limits(the_plan)
    return {"n": n, "engine": resolve_engine(engine, n), "pace_law": s.coordination.pace_law,
            "drake_s": statistics.median(walls["drake"]),
            "build_s": statistics.median(walls["build"]),
            "rerun_s": statistics.median(walls["rerun"]), "rerun_identical": rerun_identical,
            "drake_integrate_s": statistics.median(integrate),
            "scipy_s": statistics.median(walls["scipy"]),
            "rk2_s": statistics.median(walls["rk2"]), "all": walls, "counters": counters,
            "cpu_s": {k: statistics.median(v) for k, v in cpus.items()},
            "max_position_gap_rk2_m": rk2_gap,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "max_position_gap_m": gap, "max_gamma_gap_s": gamma_gap,
            "saturated_fraction_after_10s": float(saturated[after].mean()),
            "plan_speed": [v_lo, v_hi], "plan_turn_rate_max": w_hi,
            "limits": [lim.v_min, lim.v_max, lim.omega_max]}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 30, 100, 300])
    parser.add_argument("--engine", default="auto", help="the diagram's per-vehicle blocks")
    parser.add_argument("--pace-law", help="coordination.pace_law (default: the scenario's)")
    parser.add_argument("--no-rk45", action="store_true", help="skip the RK45 (weak) peer")
    parser.add_argument("--one", type=int, metavar="N")
    parser.add_argument("--plan", help="plan.npz of the paper scenario "
                        "(default: tests/fixtures/paper_plan.npz)")
    parser.add_argument("--old-fleet", action="store_true",
                        help="the previous benchmark's side-by-side fleet")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.runs, args.plan, args.old_fleet, args.engine,
                             args.pace_law, not args.no_rk45)))
        return
    rows = []
    for n in args.sizes:
        load = os.getloadavg()[0]
        extra = (["--plan", args.plan] if args.plan else []) + (
            ["--old-fleet"] if args.old_fleet else []) + ["--engine", args.engine] + (
            ["--pace-law", args.pace_law] if args.pace_law else []) + (
            ["--no-rk45"] if args.no_rk45 else [])
        proc = subprocess.run([sys.executable, __file__, "--one", str(n), "--runs",
                               str(args.runs)] + extra, capture_output=True, text=True,
                              check=True)
        row = json.loads(proc.stdout.strip().splitlines()[-1])
        row["load_before"], row["load_after"] = load, os.getloadavg()[0]
        row["ratio"] = row["drake_s"] / row["scipy_s"]
        row["ratio_rk2"] = row["drake_s"] / row["rk2_s"]
        row["ratio_rk2_rerun"] = row["rerun_s"] / row["rk2_s"]
        cpu = row["cpu_s"]
        row["cpu_ratio_rk2"] = cpu["drake"] / cpu["rk2"]
        row["cpu_ratio_rk2_rerun"] = cpu["rerun"] / cpu["rk2"]
        rows.append(row)
        print(json.dumps(row), flush=True)
    print("\n| n | engine | Drake fresh [s] | build [s] | AdvanceTo [s] | re-run [s] | "
          "numpy RK2 [s] | scipy RK45 [s] | Drake/RK2 (fresh, re-run) | Drake/RK45 | "
          "gap to RK2 [m] | gap to RK45 [m] | peak RSS [MB] | load (1 min) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['n']} | {r['engine']} | {r['drake_s']:.3f} | {r['build_s']:.3f} | "
              f"{r['drake_integrate_s']:.3f} | {r['rerun_s']:.3f}"
              f"{'' if r['rerun_identical'] else ' (NOT identical)'} | {r['rk2_s']:.3f} | "
              f"{r['scipy_s']:.3f} | {r['ratio_rk2']:.2f}, {r['ratio_rk2_rerun']:.2f} | "
              f"{r['ratio']:.2f} | {r['max_position_gap_rk2_m']:.1e} | "
              f"{r['max_position_gap_m']:.1e} | {r['peak_rss_mb']:.0f} | "
              f"{r['load_before']:.1f}–{r['load_after']:.1f} |")
    print("\n| n | engine | Drake fresh [CPU s] | re-run [CPU s] | numpy RK2 [CPU s] | "
          "Drake/RK2 CPU (fresh, re-run) | gap to RK2 [m] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        cpu = r["cpu_s"]
        print(f"| {r['n']} | {r['engine']} | {cpu['drake']:.3f} | {cpu['rerun']:.3f} | "
              f"{cpu['rk2']:.3f} | {r['cpu_ratio_rk2']:.2f}, {r['cpu_ratio_rk2_rerun']:.2f} | "
              f"{r['max_position_gap_rk2_m']:.1e} |")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from scipy_peer import GAP_LIMIT
    drifted = [r["n"] for r in rows if not r["max_position_gap_rk2_m"] <= GAP_LIMIT]
    if drifted:
        print(f"FAILED: the fixed-step peer's position gap to the diagram exceeds "
              f"{GAP_LIMIT:g} m at n = {drifted}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
