"""Benchmark: the free-final-heading Dubins words in the planner's initial guess (issue 28).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_free_heading.py [--runs 3]

The guess flies a free-heading Dubins path only on a leg whose end has a position and no
heading: a vehicle with ``final_position`` and no ``final_heading``. No shipped scenario has
one (every final position there comes with a heading, and the replans end on intercepts, whose
headings are fixed, or with a free end position), so the shipped plans and replans are
unchanged by the CC words. This benchmark plans variants of the paper and 5-UAV scenarios with
the final headings dropped (the final positions kept), in one warm process, alternating the
guess's free-heading words between CS only (the code before issue 28, as the peer) and CS + CC
(the current code), and reports per variant: the free-heading legs and how many of them get a
CC word, the guess legs' total length, plan() wall and CPU time, SQP iterations, cost and
feasibility (medians over the runs). The machine's load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"paper_3uav": ROOT / "diagrams/paper_3uav.yaml",
             "five_uav": ROOT / "diagrams/five_uav_two_leaders.yaml"}


def free_final(path, seed=None, family="near"):
    """The scenario with every vehicle's final heading left free. ``seed`` None: the final
    positions kept; otherwise each vehicle's final position is drawn (numpy
    ``default_rng([28, seed])``) at a uniform bearing from its intercept point, at a distance

    * ``near``: within two guess turning radii v/ω (v the middle cruise speed, ω =
      TURN_FRACTION·ω_max), uniform over the disc: the short free-heading legs where CC words
      are shortest, which the guess must lengthen a great deal (loiter);
    * ``short``: 0.5–0.95 × v_lo·T (v_lo the guess's slowest cruise speed, T = t_f − the
      intercept time): legs a little too short, lengthened by wider free-heading turns (whose
      end point then lies within two of the wider radii).
    """
    import math

    import numpy as np

    from drake_mon.planning import guess
    from drake_mon.planning.problem import build_problem
    from drake_mon.scenario import load_scenario
    scenario = load_scenario(path)
    for v in scenario.vehicles:
        v.final_heading = None
    if seed is not None:
        problem = build_problem(scenario)
        lim = problem.limits
        radius = 0.5 * (lim.v_min + lim.v_max) / (guess.TURN_FRACTION * lim.omega_max)
        v_lo = lim.v_min + guess.SPEED_MARGIN * (lim.v_max - lim.v_min)
        rng = np.random.default_rng([28, seed])
        for v, task in zip(scenario.vehicles, problem.tasks):
            if family == "near":
                d = 2.0 * radius * math.sqrt(rng.uniform())
            else:
                d = rng.uniform(0.5, 0.95) * v_lo * (scenario.t_f - task.intercept.time)
            phi = rng.uniform(-math.pi, math.pi)
            v.final_position = [float(task.intercept.target[0] + d * math.cos(phi)),
                                float(task.intercept.target[1] + d * math.sin(phi))]
    return scenario


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=3, help="seeded variants per family")
    ap.add_argument("--families", nargs="*", default=["near", "short"])
    args = ap.parse_args(argv)
    from drake_mon.util.errors import PlanningError
    from drake_mon.planning import dubins, guess, linear, plan
    from drake_mon.planning.problem import build_problem
    from drake_mon.scenario import load_scenario

    both = dubins._free_heading_words

    def cs_only(*a):
        return [w for w in both(*a) if w[1][0] == 0.0]

    legs = {}
    real_path = guess.dubins_path

    def counting(p0, h0, p1, h1, r):
        chain = real_path(p0, h0, p1, h1, r)
        if h1 is None:
            legs.setdefault("free", []).append(chain)
        return chain

    plan(load_scenario(SCENARIOS["paper_3uav"]), progress=False)  # a warm process
    print(f"load average before: {os.getloadavg()}")
    cases = [(name, path, None, None) for name, path in SCENARIOS.items()]
    cases += [(name, path, seed, family) for family in args.families
              for name, path in SCENARIOS.items() for seed in range(args.seeds)]
    for name, path, seed, family in cases:
        out = {}
        for words, label in ((cs_only, "CS only (before)"), (both, "CS + CC")):
            dubins._free_heading_words = words
            guess.dubins_path = counting
            legs.clear()
            guess.initial_guess(build_problem(free_final(path, seed, family)))
            guess.dubins_path = real_path
            free = legs.get("free", [])
            cc = sum(1 for c in free if len(c.pieces) == 2 and c.pieces[1][0] != 0.0)
            out[label] = {"free": len(free), "cc": cc,
                          "length": sum(c.length for c in free), "runs": []}
        for r in range(args.runs):
            order = list(out) if r % 2 == 0 else list(out)[::-1]
            for label in order:
                dubins._free_heading_words = cs_only if label.startswith("CS only") else both
                c0, t0 = time.process_time(), time.perf_counter()
                try:
                    result = plan(free_final(path, seed, family), progress=False)
                except PlanningError as e:
                    out[label]["runs"].append((time.perf_counter() - t0,
                                               time.process_time() - c0, math.nan, math.nan,
                                               "failed: " + str(e).split(";")[0][-60:]))
                    continue
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                problem = build_problem(free_final(path, seed, family))
                Q = linear.acceleration_cost(problem)
                cost = float(sum(c.reshape(-1) @ Q @ c.reshape(-1)
                                 for c in result.control_points))
                out[label]["runs"].append((wall, cpu, result.report.iterations, cost,
                                           bool(result.report.feasible)))
        dubins._free_heading_words = both
        for label, o in out.items():
            med = lambda k: statistics.median(run[k] for run in o["runs"])  # noqa: E731
            where = "final positions kept" if seed is None else f"{family}, seed {seed}"
            print(f"{name} free final heading, {where} | {label}: free-heading legs {o['free']} "
                  f"({o['cc']} CC), their length {o['length']:.2f} m | plan() "
                  f"{med(0):.3f} s wall, {med(1):.3f} s CPU, iterations {med(2):.0f}, "
                  f"cost {med(3):.4f}, feasible {sorted(set(run[4] for run in o['runs']))}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
