"""Benchmark (issue 26): communication delay on the paper network.

    .venv/bin/python benchmarks/bench_delay.py [--runs 3]

Prints, with the machine's load (``os.getloadavg``):

1. τ_cert/τ* on the paper network's fixed graphs (the complete graph of its schedule and the
   connected graphs its dropouts leave), constant delay (Wirtinger) and |τ̇| ≤ 0.5 (Jensen);
2. the coordination loop simulated at delays below τ_cert: the measured decay rate of
   ‖e − e_∞‖ against the certified and the exact rate; at 1.2 τ*: the measured (negative) rate;
3. ``delay_analysis`` of the paper scenario (what verify adds): wall and CPU time, median of
   ``--runs``; and the whole ``verify`` once;
4. a paper mission with a 0.3 s delay (sampled and continuous delivery) against the same
   mission without delay, in the same process: wall-time ratio;
5. a paper mission with a random delay per message, uniform on [0, 0.5 s], against the
   constant 0.3 s delay, each delivery, same process: wall and CPU time, medians
   (``--random-only`` runs just this part).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def load():
    return "load %.2f %.2f %.2f" % os.getloadavg()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--random-only", action="store_true")
    args = parser.parse_args()
    if args.random_only:
        return random_delay(args.runs)

    from drake_mon.analysis import delay as dl
    from drake_mon.analysis import graphs
    from drake_mon.analysis.error_dynamics import model_for
    from drake_mon.scenario import DelayConfig, load_scenario

    paper = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    model = model_for(paper)
    complete = np.ones((3, 3)) - np.eye(3)
    print("1. τ_cert/τ* on the paper network's fixed graphs;", load())
    fixed = [A for A, _ in graphs.enumerate_graphs(complete, 0.8)
             if len(graphs.components(A)) == 1]
    for row in dl.graph_margins(model, fixed, paper.names):
        tv = dl.certified_delay([row["system"]], row["tau_star"], mu=0.5, rel_tol=0.02, lo=0.05)
        edges = ", ".join("–".join(e) for e in row["edges"])
        print(f"   {edges:34} τ* = {row['tau_star']:.4f} s  τ_cert = {row['tau_cert']:.4f} s "
              f"(ratio {row['ratio']:.3f});  |τ̇| ≤ 0.5: {tv.tau:.4f} s "
              f"(ratio {tv.tau / row['tau_star']:.3f})")

    print("2. simulation (coordination loop, continuous delivery, complete graph);", load())
    ds = dl.delay_system(model, complete)
    tau_star = dl.delay_margin(ds)["tau_star"]
    tau_cert = dl.certified_delay([ds], tau_star).tau
    s = dataclasses.replace(paper, network=dataclasses.replace(
        paper.network, dropout_probability=0.0, delivery="continuous"))
    for tau in (0.1, 0.3, 0.5, 0.7, 0.9, 0.99 * tau_cert, 1.2 * tau_star):
        t, _, e, _ = dl.simulate_coordination(s, delay=tau, t_end=80.0,
                                              gamma0=[0.3, -0.2, 0.0], accuracy=1e-8)
        dev = np.linalg.norm(e - dl.settled_error(ds, tau), axis=1)
        late = (t > 15.0) & (dev > 1e-9)
        rate = -np.polyfit(t[late], np.log(dev[late]), 1)[0]
        exact = dl.exact_rate(ds, tau)
        cert = dl.certified_rate([ds], tau, exact, fractions=tuple(np.linspace(1, 0.05, 20))) \
            if tau <= tau_cert else None
        print(f"   τ = {tau:.4f} s: measured {rate:+.5f} 1/s, exact {exact:+.5f} 1/s, "
              f"certified {'—' if cert is None else f'{cert:.5f}'} 1/s")

    print(f"3. delay_analysis of the paper scenario, {args.runs} runs;", load())
    walls, cpus = [], []
    for _ in range(args.runs):
        dl._margins_of.cache_clear()
        w, c = time.perf_counter(), time.process_time()
        out = dl.delay_analysis(paper)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    print(f"   wall median {statistics.median(walls):.2f} s (runs {', '.join(f'{x:.2f}' for x in walls)}), "
          f"CPU median {statistics.median(cpus):.2f} s; τ* = {out['tau_star']:.4f} s, "
          f"τ_cert = {out['tau_cert']:.4f} s, ratio {out['ratio']:.3f}; {load()}")
    from drake_mon.reports.verify import verify
    w, c = time.perf_counter(), time.process_time()
    report = verify(paper)
    print(f"   whole verify: wall {time.perf_counter() - w:.2f} s, CPU "
          f"{time.process_time() - c:.2f} s; steps {report.timing_seconds}; {load()}")

    print("4. paper mission, 0.3 s delay vs none (same process);", load())
    from drake_mon.mission import simulate
    from drake_mon.planning import plan
    p = plan(paper)
    for delivery in ("sampled", "continuous"):
        base = dataclasses.replace(paper, network=dataclasses.replace(paper.network,
                                                                      delivery=delivery))
        delayed = dataclasses.replace(base, network=dataclasses.replace(
            base.network, delay=DelayConfig(seconds=0.3)))
        times = {"none": [], "0.3 s": []}
        for _ in range(args.runs):
            for key, sc in (("none", base), ("0.3 s", delayed)):
                w = time.perf_counter()
                simulate(sc, p)
                times[key].append(time.perf_counter() - w)
        a, b = statistics.median(times["none"]), statistics.median(times["0.3 s"])
        print(f"   {delivery}: no delay {a:.2f} s, 0.3 s delay {b:.2f} s (×{b / a:.2f}); "
              f"{load()}")
    random_delay(args.runs)


def random_delay(runs: int):
    """Part 5: a random delay per message against a constant one (module docstring)."""
    from drake_mon.mission import simulate
    from drake_mon.planning import plan
    from drake_mon.scenario import DelayConfig, load_scenario

    paper = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    p = plan(paper)
    print("5. paper mission, random delay τ_k ≤ 0.5 s (uniform) vs constant 0.3 s (same "
          "process);", load())
    for delivery in ("sampled", "continuous"):
        runs_of = {}
        for key, delay in (("constant 0.3 s", DelayConfig(seconds=0.3)),
                           ("random ≤ 0.5 s", DelayConfig(max=0.5))):
            runs_of[key] = dataclasses.replace(paper, network=dataclasses.replace(
                paper.network, delivery=delivery, delay=delay))
        wall = {k: [] for k in runs_of}
        cpu = {k: [] for k in runs_of}
        for _ in range(runs):
            for key, sc in runs_of.items():
                w, c = time.perf_counter(), time.process_time()
                simulate(sc, p)
                wall[key].append(time.perf_counter() - w)
                cpu[key].append(time.process_time() - c)
        (a, b), (ca, cb) = ([statistics.median(x[k]) for k in runs_of] for x in (wall, cpu))
        print(f"   {delivery}: constant {a:.2f} s (CPU {ca:.2f}), random {b:.2f} s "
              f"(CPU {cb:.2f}): ×{b / a:.2f} wall, ×{cb / ca:.2f} CPU; {load()}")


if __name__ == "__main__":
    main()
