"""Why the Drake diagram and the scipy peer parted by 0.37–0.48 m on the old wide fleet.

    .venv/bin/python benchmarks/peer_gap.py [--n 30] [--old-fleet | --formation]

Flies one fleet four ways — the Drake diagram with the shipped integrator (fixed-step RK2 at
the 0.05 s log step) and with a ten times smaller step, the scipy peer at its benchmark
tolerance (RK45, rtol 1e-6) and at a hundred times tighter one (rtol 1e-8) — and
prints the largest position gap between each pair, and how much of the time the vehicles'
commands sit on their limits. If the two finer integrations agree better than the shipped ones, neither
implementation is wrong; the gap between the shipped ones then measures how strongly the
closed loop amplifies integration error on that plan.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_simulation import fleet_plan, fleet_scenario  # noqa: E402


def main():
    from pydrake.systems.analysis import SimulatorConfig

    from drake_mon.mission import simulate
    from scipy_peer import simulate_scipy

    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=30)
    parser.add_argument("--formation", action="store_true",
                        help="the flyable formation of bench_simulation (default: the old fleet)")
    args = parser.parse_args()
    old = not args.formation
    s = fleet_scenario(args.n, old)
    plan = fleet_plan(s, old)
    runs = {"drake RK2 0.05 s": simulate(s, plan).uav_state}
    tight = fleet_scenario(args.n, old)
    tight.simulator = SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=0.005,
                                      use_error_control=False)
    log = simulate(tight, plan)
    runs["drake RK2 0.005 s"] = log.uav_state
    runs["scipy RK45 1e-6"] = simulate_scipy(s, plan)["uav_state"]
    runs["scipy RK45 1e-8"] = simulate_scipy(s, plan, rtol=1e-8, atol=1e-10)["uav_state"]
    lim = s.limits
    v, w = log.uav_command[..., 0], log.uav_command[..., 1]
    on_limit = (v <= lim.v_min + 1e-9) | (v >= lim.v_max - 1e-9) | (np.abs(w) >= lim.omega_max - 1e-9)
    print(f"n = {args.n}, {'old side-by-side fleet' if old else 'formation'}: commands on a "
          f"limit {100 * on_limit.mean():.1f} % of the time (after 10 s: "
          f"{100 * on_limit[log.t >= 10].mean():.1f} %)")
    names = list(runs)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            gap = np.max(np.abs(runs[a][..., :2] - runs[b][..., :2]))
            print(f"  {a:20s} vs {b:20s}: max position gap {gap:.2e} m")


if __name__ == "__main__":
    main()
