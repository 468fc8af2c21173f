"""What a progress bar costs a simulated run (issue 25): the paper mission flown with and
without its SimulationBar (a Simulator monitor, one clock read per step between redraws),
alternating in one process; medians. The bar draws to /dev/null, so the figure is its cost,
not the terminal's.

    python benchmarks/bench_progress.py [REPEATS]
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(repeats: int = 5) -> None:
    from drake_mon.mission import Mission
    from drake_mon.planning import plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    the_plan = plan(scenario, progress=False)
    times = {False: [], True: []}
    steps = None
    stderr = sys.stderr
    sys.stderr = open(os.devnull, "w")
    try:
        for _ in range(repeats):
            for on in (False, True):
                mission = Mission(scenario, the_plan, progress=on)
                t0 = time.perf_counter()
                mission.run()
                times[on].append(time.perf_counter() - t0)
                steps = mission.simulator.get_num_steps_taken()
    finally:
        sys.stderr.close()
        sys.stderr = stderr
    off, on = statistics.median(times[False]), statistics.median(times[True])
    print(f"paper mission, {steps} simulator steps, {repeats} runs each: without bar "
          f"{off:.3f} s, with bar {on:.3f} s (median), ratio {on / off:.3f}, "
          f"{(on - off) / steps * 1e6:.2f} µs per step; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
