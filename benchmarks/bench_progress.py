"""What a progress bar costs a simulated run (issue 25).

1. Per step: a trivial diagram (an integrator, RK2 at 1 ms) advanced 20 s with no monitor, with
   the bar's monitor (:meth:`drake_mon.util.progress.SimulationBar.monitor` through
   :func:`drake_mon.mission.horizon.watched`), alternating; medians of µs per step.
2. Whole mission: the paper mission flown with and without its bar, alternating in one
   process; medians. The bar draws to /dev/null, so the figure is its cost, not the terminal's.

Times are CPU seconds of this process (``time.process_time``): on the shared machine the wall
time of one run varies by 2× with the load, its CPU time far less.

    python benchmarks/bench_progress.py [REPEATS]
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def per_step(repeats: int) -> dict:
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, Integrator

    from drake_mon.mission.horizon import watched
    from drake_mon.util.progress import SimulationBar

    def simulator():
        b = DiagramBuilder()
        s = b.AddSystem(ConstantVectorSource([1.0]))
        i = b.AddSystem(Integrator(1))
        b.Connect(s.get_output_port(), i.get_input_port())
        sim = Simulator(b.Build())
        ResetIntegratorFromFlags(sim, "runge_kutta2", 1e-3)
        sim.Initialize()
        return sim

    out = {"none": [], "bar": []}
    for _ in range(repeats):
        for kind in out:
            sim = simulator()
            bar = SimulationBar(20.0, enabled=kind == "bar")
            t0 = time.process_time()
            with watched(sim, bar.monitor if bar.active else None):
                sim.AdvanceTo(20.0)
            out[kind].append((time.process_time() - t0) / sim.get_num_steps_taken() * 1e6)
            bar.close()
    return {k: statistics.median(v) for k, v in out.items()}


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
        step = per_step(repeats)
        for _ in range(repeats):
            for on in (False, True):
                mission = Mission(scenario, the_plan)
                t0 = time.process_time()
                mission.run(progress=on)
                times[on].append(time.process_time() - t0)
                steps = mission.simulator.get_num_steps_taken()
    finally:
        sys.stderr.close()
        sys.stderr = stderr
    print(f"per step (RK2, 20 000 steps, {repeats} runs each): no monitor {step['none']:.2f} µs, "
          f"with the bar's monitor {step['bar']:.2f} µs: {step['bar'] - step['none']:.2f} µs "
          f"a step; load {os.getloadavg()[0]:.1f}")
    off, on = statistics.median(times[False]), statistics.median(times[True])
    print(f"paper mission, {steps} simulator steps, {repeats} runs each: without bar "
          f"{off:.3f} s, with bar {on:.3f} s (median), ratio {on / off:.3f}, "
          f"{(on - off) / steps * 1e6:.2f} µs per step; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
