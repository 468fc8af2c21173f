"""The ``drake-mon`` command line: thin subcommands over the library.

Every subcommand ends a failure with one line ``drake-mon: error: <field or constraint>:
<message>`` on stderr and exit status 2, and leaves no partial files (see ``files.OutputDir``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_mon.errors import DrakeMonError


def _cmd_plan(args):
    from drake_mon.planning import plan, save_plan
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    result = plan(scenario)
    save_plan(result, scenario, args.output)
    r = result.report
    print(f"planned {result.n} vehicles in {result.solve_seconds:.3f} s "
          f"({result.solver}: {result.solver_status}); min separation "
          f"{r.min_separation:.3f} m; wrote {Path(args.output) / 'plan.npz'}")


def _plan_for(scenario, plan_path):
    from drake_mon.planning import load_plan, plan

    return (load_plan(plan_path), False) if plan_path else (plan(scenario), True)


def _cmd_run(args):
    from drake_mon import figures
    from drake_mon.files import OutputDir, write_json, write_npz
    from drake_mon.metrics import evaluate_mission
    from drake_mon.mission import simulate
    from drake_mon.planning import save_plan
    from drake_mon.scenario import load_scenario, scenario_to_dict

    scenario = load_scenario(args.scenario)
    the_plan, planned = _plan_for(scenario, args.plan)
    coordination = not args.no_coordination
    log = simulate(scenario, the_plan, seed=args.seed, coordination=coordination)
    result = evaluate_mission(log, the_plan, scenario)
    with OutputDir(args.output) as out:
        if planned:
            save_plan(the_plan, scenario, out)
        write_npz(out / "mission.npz", log.arrays())
        write_json(out / "mission.json", {
            "scenario": scenario_to_dict(scenario), "seed": int(log.seed),
            "coordination": coordination, "plan": "plan.npz" if planned else str(args.plan),
            "simulation_seconds": log.wall_seconds, "verdict": result["verdict"],
            "success": result["success"], "metrics": result})
        if not args.no_figures:
            nominal = (simulate(scenario, the_plan, seed=args.seed, coordination=False)
                       if coordination else None)
            figures.save_all(out, log, the_plan, scenario, log_nominal=nominal)
    worst = result["worst_miss_distance"]
    print(f"{scenario.name}: {result['verdict']} (worst intercept miss "
          f"{worst if worst is None else round(worst, 3)} m, min separation "
          f"{result['min_separation']:.3f} m, simulated in {log.wall_seconds:.2f} s); "
          f"wrote {args.output}/")


def _cmd_diagram(args):
    from drake_mon.diagram_picture import write_diagram_picture
    from drake_mon.mission import build_mission_diagram
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    the_plan, _ = _plan_for(scenario, args.plan)
    diagram, _ = build_mission_diagram(scenario, the_plan)
    output = Path(args.output) if args.output else Path(args.scenario).with_suffix(".svg")
    write_diagram_picture(diagram, output)
    print(f"wrote {output}")


def _cmd_verify(args):
    from drake_mon.analysis.verify import verify_command
    verify_command(args)


def _cmd_lmi32(args):
    from drake_mon.analysis.lmi32 import lmi32_command
    lmi32_command(args)


def _cmd_gain_map(args):
    from drake_mon.analysis.gain_map import gain_map_command
    gain_map_command(args)


def _cmd_animate(args):
    from drake_mon.animate import animate_command
    animate_command(args)


def _cmd_sweep(args):
    from drake_mon.campaign import sweep_command
    sweep_command(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-mon",
        description="Continuous monitoring of a moving target by multiple UAVs (Drake).")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("plan", help="solve Problem 1 and write DIR/plan.npz, DIR/plan.json")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser("run", help="plan (unless --plan), simulate, write mission files and figures")
    p.add_argument("scenario")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--plan", help="an existing plan.npz")
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--no-coordination", action="store_true",
                   help="fly the nominal timing γ_i(t) = t (the ablation of Fig. 6)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("diagram", help="write the mission diagram's Graphviz picture")
    p.add_argument("scenario")
    p.add_argument("-o", "--output", help="output file (.svg, .png or .dot); "
                   "default: next to the scenario, same name, .svg")
    p.add_argument("--plan", help="an existing plan.npz")
    p.set_defaults(func=_cmd_diagram)

    p = sub.add_parser("verify", help="PE condition, Theorem 1 and SDP/SOS certificates")
    p.add_argument("scenario")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--plan", help="an existing plan.npz (for the simulated bound)")
    p.set_defaults(func=_cmd_verify)

    p = sub.add_parser("lmi32", help="Appendix B's matrix inequality (32) as an SDP: is it "
                       "feasible, and with which λ_TC?")
    p.add_argument("--n", type=int, required=True, help="number of vehicles")
    p.add_argument("--leaders", type=int, required=True, help="number of leaders n_l")
    p.add_argument("--mu", type=float, required=True, help="μ of condition (9)")
    p.add_argument("--T", type=float, required=True, help="the window T of (9) [s]")
    p.add_argument("--a", type=float, help="coupling gain a [1/s²]")
    p.add_argument("--k", type=float, help="integral gain k [1/s²]")
    p.add_argument("--b", type=float, nargs="+", required=True, help="damping gain(s) b [1/s]")
    p.add_argument("--proof-gains", action="store_true",
                   help="Appendix B's a = b/n, k = γ̄_λ/(4bn) for each b")
    p.add_argument("--delta-fraction", type=float, nargs="*",
                   help="also test these δ, as fractions of the paper's limit (n_l/n)/(4b)")
    p.set_defaults(func=_cmd_lmi32)

    p = sub.add_parser("gain-map", help="where Theorem 1 ((32), (20)) covers the gains (a, b) "
                       "of each scenario's network")
    p.add_argument("scenarios", nargs="+", help="scenario YAML file(s)")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--grid", type=int, default=41, help="grid points per axis (default 41)")
    p.set_defaults(func=_cmd_gain_map)

    p = sub.add_parser("animate", help="mission.gif and mission.html from a mission log")
    p.add_argument("log", help="DIR/mission.npz")
    p.add_argument("-o", "--output", help="output directory (default: the log's)")
    p.set_defaults(func=_cmd_animate)

    p = sub.add_parser("sweep", help="a Monte-Carlo campaign")
    p.add_argument("campaign", help="campaign YAML file")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--scheduler", help="address of a Dask distributed scheduler")
    p.set_defaults(func=_cmd_sweep)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except DrakeMonError as e:
        print(f"drake-mon: error: {e}", file=sys.stderr)
        return e.exit_status
    except KeyboardInterrupt:
        print("drake-mon: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
