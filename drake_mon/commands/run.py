"""``drake-mon run SCENARIO -o DIR``: plan (or read ``--plan``), simulate, judge; DIR/plan.npz
when planned here, DIR/mission.npz and DIR/mission.json, and Figs. 3–8 unless
``--no-figures``; one line: :func:`headline`, the verdict, the simulation's wall time."""

from __future__ import annotations

from drake_mon.commands.stages import load_scenario, plan_for, simulate


def run_command(args):
    """Runs the mission of ``args.scenario`` into ``args.output``.

    Args:
        args: the parsed command line (scenario, output, plan, seed, no_coordination,
            no_replanning, no_figures).
    """
    scenario = load_scenario(args.scenario)  # bad input fails before matplotlib loads

    from drake_mon.util.files import OutputDir
    from drake_mon.metrics import evaluate_mission
    from drake_mon.mission.files import save_mission
    from drake_mon.planning import save_plan

    the_plan, planned = plan_for(scenario, args.plan)
    if args.no_replanning and scenario.monitoring is not None:
        from drake_mon.scenario.monitoring import without_replanning
        scenario = without_replanning(scenario)
    log = simulate(scenario, the_plan, seed=args.seed, coordination=not args.no_coordination)
    result = evaluate_mission(log, the_plan, scenario)
    with OutputDir(args.output) as out:
        if planned:
            save_plan(the_plan, scenario, out)
        save_mission(out, scenario, log, result,
                     plan_ref="plan.npz" if planned else str(args.plan))
        if not args.no_figures:
            save_figures(out, scenario, the_plan, log)
    print(f"{scenario.name}: {headline(result)}; {result.verdict}; simulated in "
          f"{log.wall_seconds:.2f} s, wrote {args.output}/")


def save_figures(out, scenario, the_plan, log) -> None:
    """Figs. 3–8 of the run in ``out``; Fig. 6 compares a coordinated single-pass run with the
    same mission flown without coordination (γ_i(t) = t, the run's seed), simulated here."""
    from drake_mon.viz import figures

    nominal = (simulate(scenario, the_plan, seed=log.seed, coordination=False)
               if log.coordination and scenario.monitoring is None else None)
    figures.save_all(out, log, the_plan, scenario, log_nominal=nominal)


def headline(result) -> str:
    """What ``run`` says first: how many scheduled intercepts were made, the worst miss of
    those reached and the least separation, e.g. ``12/12 intercepted, worst miss 0.228 m,
    min separation 2.991 m`` (``0/3 intercepted, 3 not reached, …`` names no miss)."""
    counts = result.intercept_counts
    total = sum(counts.values())
    parts = [f"{counts.get('intercepted', 0)}/{total} intercepted"]
    parts += [f"{counts[k]} {k}" for k in ("missed", "not reached") if counts.get(k)]
    if result.worst_miss_distance is not None:
        parts.append(f"worst miss {result.worst_miss_distance:.3f} m")
    parts.append(f"min separation {result.min_separation:.3f} m")
    return ", ".join(parts)
