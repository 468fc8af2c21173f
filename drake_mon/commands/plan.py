"""``drake-mon plan SCENARIO -o DIR``: Problem 1 solved, DIR/plan.npz and DIR/plan.json
(:func:`drake_mon.planning.plan`, :func:`drake_mon.planning.save_plan`)."""

from __future__ import annotations

from pathlib import Path

from drake_mon.commands.stages import load_scenario, plan_for


def plan_command(args):
    """Plans the scenario ``args.scenario`` (from ``args.warm_start`` when given) into
    ``args.output`` and prints one line: vehicles, solve time, solver status, separation.

    Args:
        args: the parsed command line (scenario, output, warm_start, workers).
    """
    from drake_mon.planning import save_plan

    scenario = load_scenario(args.scenario)
    result, _ = plan_for(scenario, None, warm_start=args.warm_start,
                         workers=args.workers or 1)
    save_plan(result, scenario, args.output)
    r = result.report
    print(f"planned {result.n} vehicles in {result.solve_seconds:.3f} s "
          f"({result.solver}: {result.solver_status}); min separation "
          f"{r.min_separation:.3f} m; wrote {Path(args.output) / 'plan.npz'}")
