"""Issue 38: monitoring missions in wind, Dubins and fixed-wing (benchmarks/RESULTS.md).

    PYTHONPATH=$PWD nice -n 5 .venv/bin/python benchmarks/bench_wind.py [--seeds K] [--json F]

* **Intercepts in wind.** The paper mission and the single-pass missions generated from the
  seeds of benchmarks/monitoring_scenarios.py (their monitoring section dropped: one plan on
  [0, t_f], vehicle i over the target at iΔ) in a steady wind of 0.5 v_min from a direction
  drawn from the seed, with gusts (σ = 0.1 m/s, L = 50 m), for each vehicle model: the share
  of intercepts within ε with the wind-aware plan and with the still-air plan. A mission whose
  plan cannot be made (a required position out of reach over the air, or the solver) counts
  its intercepts as not met, and is listed.
* **Tracking.** The fixed-wing model's tracking error ‖p_i(γ_i) − p̂_i‖ against the Dubins
  car's on the same missions and plans (after 20 s, once the initial offsets are taken up):
  medians of the per-run median and maximum.
* **Cost per step.** CPU per evaluation of the vehicles' derivatives (EvalTimeDerivatives of
  the block alone) for the Dubins car in still air, in wind and the fixed-wing model at
  n = 3, 30, 100, and the whole paper mission's CPU seconds for each.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from drake_mon.metrics import intercepts, tracking_error  # noqa: E402
from drake_mon.mission import simulate  # noqa: E402
from drake_mon.planning.planner import plan as make_plan  # noqa: E402
from drake_mon.scenario import load_scenario, scenario_from_dict  # noqa: E402
from drake_mon.scenario.flight import FixedWingConfig, WindConfig  # noqa: E402
from drake_mon.util.errors import DrakeMonError  # noqa: E402

GUSTS = dict(gust_intensity=0.1, gust_length_scale=50.0)
WIND_FRACTION = 0.5


def missions(seeds):
    """(name, scenario, wind direction [rad]) of the paper mission and the generated ones."""
    from monitoring_scenarios import generate
    paper = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    out = [("paper_3uav", paper, float(np.random.default_rng(38).uniform(-math.pi, math.pi)))]
    for seed in seeds:
        data = generate(seed)
        data.pop("monitoring")
        data["name"] = f"single_{seed}"
        direction = float(np.random.default_rng([38, seed]).uniform(-math.pi, math.pi))
        out.append((data["name"], scenario_from_dict(data), direction))
    return out


def fly(scenario, plan):
    log = simulate(scenario, plan, reuse=False)
    met = sum(r["outcome"] == "intercepted" for r in intercepts(log, plan, scenario))
    e = tracking_error(log, plan)[log.t > 20.0]
    return met, float(np.median(e)), float(e.max()), log.wall_seconds


def intercept_study(seeds, plannings=("aware", "unaware")) -> dict:
    rows = []
    for name, base, direction in missions(seeds):
        speed = WIND_FRACTION * base.limits.v_min
        for planning in plannings:
            wind = WindConfig(speed=speed, direction=direction, planning=planning, **GUSTS)
            scen = dataclasses.replace(base, wind=wind)
            t0 = time.process_time()
            try:
                plan = make_plan(scen, progress=False)
                error = None
            except DrakeMonError as e:
                plan, error = None, str(e)
            plan_cpu = time.process_time() - t0
            for model in ("dubins", "fixed_wing"):
                s = dataclasses.replace(scen, vehicle_model=model)
                row = {"mission": name, "n": s.n, "direction": direction,
                       "planning": planning, "model": model, "plan_cpu": plan_cpu,
                       "error": error, "met": 0,
                       "status": None if plan is None else plan.solver_status}
                if plan is not None:
                    met, med, mx, _ = fly(s, plan)
                    row.update(met=met, tracking_median=med, tracking_max=mx)
                rows.append(row)
                print(json.dumps(row), flush=True)
    return {"rows": rows}


def block_costs(repeats: int = 2000) -> dict:
    from drake_mon.systems.fixed_wing import FixedWingUav
    from drake_mon.systems.uav import Uav, UavInWind
    out = {}
    for n in (3, 30, 100):
        rng = np.random.default_rng(n)
        blocks = {"dubins": Uav("u", n), "dubins_in_wind": UavInWind("u", n),
                  "fixed_wing": FixedWingUav("u", n, FixedWingConfig())}
        for name, b in blocks.items():
            ctx = b.CreateDefaultContext()
            if name == "fixed_wing":
                b.set_states(ctx, np.column_stack([rng.normal(size=(n, 3)),
                                                   0.1 * rng.normal(size=n),
                                                   1.5 + rng.uniform(size=n)]))
                b.GetInputPort("autopilot_command").FixValue(ctx, rng.normal(size=2 * n))
            else:
                b.set_poses(ctx, rng.normal(size=(n, 3)))
                b.GetInputPort("command").FixValue(ctx, rng.normal(size=2 * n))
            if name != "dubins":
                b.GetInputPort("wind").FixValue(ctx, rng.normal(size=2 * n))
            best = []
            for _ in range(5):
                t0 = time.process_time()
                for _ in range(repeats):
                    ctx.SetTime(ctx.get_time() + 1e-9)  # invalidate the cache
                    b.EvalTimeDerivatives(ctx)
                best.append((time.process_time() - t0) / repeats)
            out[f"{name}@{n}"] = float(np.median(best)) * 1e6  # µs per evaluation
    paper = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    plan = make_plan(paper, progress=False)
    wind = WindConfig(speed=0.4, direction=1.0, planning="unaware", **GUSTS)
    for label, s in (("mission_dubins", paper),
                     ("mission_dubins_in_wind", dataclasses.replace(paper, wind=wind)),
                     ("mission_fixed_wing", dataclasses.replace(paper, wind=wind,
                                                                vehicle_model="fixed_wing"))):
        cpu = []
        for _ in range(3):
            t0 = time.process_time()
            simulate(s, plan, reuse=False)
            cpu.append(time.process_time() - t0)
        out[label] = float(np.median(cpu))
    return out


def summarize(rows) -> dict:
    out = {}
    for model in ("dubins", "fixed_wing"):
        for planning in ("aware", "unaware"):
            sel = [r for r in rows if r["model"] == model and r["planning"] == planning]
            if not sel:
                continue
            total = sum(r["n"] for r in sel)
            met = sum(r["met"] for r in sel)
            flown = [r for r in sel if r["error"] is None]
            out[f"{model}/{planning}"] = {
                "met": met, "intercepts": total, "share": met / total,
                "flown_share": (sum(r["met"] for r in flown) / max(sum(r["n"] for r in flown), 1)),
                "not_planned": [r["mission"] for r in sel if r["error"] is not None],
                "still_air_margin": [r["mission"] for r in sel
                                     if "still-air pace margin" in (r["status"] or "")],
                "tracking_median": float(np.median([r["tracking_median"] for r in flown])),
                "tracking_max_median": float(np.median([r["tracking_max"] for r in flown]))}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=30, help="generated missions (≤ 30)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--costs-only", action="store_true")
    ap.add_argument("--planning", choices=("aware", "unaware"), nargs="+",
                    default=["aware", "unaware"])
    args = ap.parse_args(argv)
    from monitoring_scenarios import SEEDS
    result = {"load": os.getloadavg()}
    if not args.costs_only:
        study = intercept_study(SEEDS[:args.seeds], args.planning)
        result.update(study, summary=summarize(study["rows"]))
        print(json.dumps(result["summary"], indent=1))
    result["costs"] = block_costs()
    result["load_end"] = os.getloadavg()
    print(json.dumps(result["costs"], indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
