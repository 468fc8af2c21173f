"""Writes benchmarks/scenarios/fifty_uav.yaml: twenty_uav's crossing-heavy schedule for 50 UAVs.

    .venv/bin/python benchmarks/scenarios/make_fifty_uav.py

Deterministic (no randomness): twenty_uav's scene with Δ = 5 s, t_f = 250 s, the last straight
of the road lengthened to keep the target on it, 50 starts 4 m apart abreast (nearest the road
first, alternating sides, so that the vehicles cross each other's paths to line up on the
road), each intercept heading the road's heading where the target is then.
"""

from pathlib import Path

import numpy as np
import yaml

from drake_mon.path import TargetModel
from drake_mon.scenario import load_scenario, scenario_from_dict, scenario_to_dict

HERE = Path(__file__).resolve().parent
N_VEHICLES, DELTA, SEGMENTS = 50, 5.0, 25

HEADER = """\
# Benchmark scenario: 50 UAVs fly over the target of the paper's scene every Δ = 5 s.
# Written by benchmarks/scenarios/make_fifty_uav.py from twenty_uav.yaml (chosen, for the
# planner benchmark, benchmarks/bench_planner.py):
# - twenty_uav's road (its last straight 150 m instead of 120 m: the target stays on it to
#   t_f), target and limits; t_f = 250 s, Δ = 5 s (the first intercept 10 m from the nearest
#   start: 2 m/s, under the pace-margin speed limit 2.3 m/s);
# - starts 4 m apart abreast just behind the target's start, the vehicles nearest the road
#   first, alternating sides (uav1 at y = +2, uav2 at −2, …, uav50 at −98), heading along the
#   road: the fleet crosses itself to line up on the road; each intercept heading is the
#   road's heading at the target's nominal position then (a fly-over along the road);
# - final poses free (after its fly-over a vehicle flies on); uav50 is the leader;
# - 25 segments of 10 s: the intercepts fall on every break and in the middle of every
#   segment (20 segments of twenty_uav's 7.5 s would not divide 250 s).
"""


def main():
    base = scenario_to_dict(load_scenario(HERE / "twenty_uav.yaml"))
    d = dict(base)
    d["name"] = "fifty_uav"
    d["description"] = "planner benchmark — 50 UAVs, 1 leader, Δ = 5 s."
    d["t_f"], d["delta"] = N_VEHICLES * DELTA, DELTA
    d["target"]["path"]["segments"][-1]["length"] = 150.0
    d["planner"]["segments"] = SEGMENTS
    target = TargetModel(scenario_from_dict(d).target)
    vehicles = []
    for i in range(N_VEHICLES):
        side = 1.0 if i % 2 == 0 else -1.0
        t = (i + 1) * DELTA
        s = target.nominal_abscissa(np.array([t]))
        heading = float(target.path.heading(s)[0])
        vehicles.append({"name": f"uav{i + 1}", "leader": i == N_VEHICLES - 1,
                         "initial_position": [-5.0, side * (2.0 + 4.0 * (i // 2))],
                         "initial_heading": 0.0, "intercept_heading": round(heading, 4)})
    d["vehicles"] = vehicles
    scenario_from_dict(d)  # validates
    out = HERE / "fifty_uav.yaml"
    out.write_text(HEADER + yaml.safe_dump(d, sort_keys=False, allow_unicode=True))
    print(out)


if __name__ == "__main__":
    main()
