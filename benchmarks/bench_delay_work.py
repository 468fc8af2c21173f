"""The cost of a delayed network per unit of the work ``Scenario.delay_work`` counts (issue 36).

The paper mission (t_final = 10 s, 1000 Hz network) with a constant and a random delay, each
against the same mission without delay in the same process (the peer): CPU seconds of
``simulate`` (``time.process_time``, median of 3), the extra over the peer, and that extra
per 10⁹ units of work. ``MAX_DELAY_WORK`` = 10⁹ is set from these figures.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_delay_work.py
"""

from __future__ import annotations

import os
import statistics
import time

import yaml

from drake_mon.mission import simulate
from drake_mon.planning import plan
from drake_mon.scenario import parse_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = [("no delay", None), ("constant 1 s", {"seconds": 1.0}),
         ("constant 2 s", {"seconds": 2.0}), ("random max 0.5 s", {"max": 0.5}),
         ("random max 1 s", {"max": 1.0})]


def main(repeats: int = 3) -> None:
    base = yaml.safe_load(open(os.path.join(ROOT, "diagrams", "paper_3uav.yaml")))
    base["t_final"] = 10.0
    base["network"]["rate"] = 1000.0
    the_plan = plan(parse_scenario(yaml.safe_dump(base)))
    peer = None
    print(f"load {os.getloadavg()[0]:.1f}")
    for name, delay in CASES:
        d = yaml.safe_load(yaml.safe_dump(base))
        if delay:
            d["network"]["delay"] = delay
        s = parse_scenario(yaml.safe_dump(d))
        work = s.delay_work()[0]
        cpu = []
        for _ in range(repeats):
            t = time.process_time()
            simulate(s, the_plan)
            cpu.append(time.process_time() - t)
        med = statistics.median(cpu)
        peer = med if peer is None else peer
        extra = med - peer
        per = extra / work * 1e9 if work else float("nan")
        print(f"{name:18s} work {work:9.3g}  CPU {med:6.2f} s  ({med / peer:5.2f}× the peer)"
              f"  extra {extra:5.2f} s  = {per:5.2f} s per 10⁹")


if __name__ == "__main__":
    main()
