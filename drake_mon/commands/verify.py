"""``drake-mon verify SCENARIO.yaml -o DIR [--plan PLAN]``: DIR/verify.json,
DIR/verify_bound.png and DIR/verify_delay.png (decay rate against delay) from
:func:`drake_mon.analysis.verify.verify`."""

from __future__ import annotations

from pathlib import Path

from drake_mon.analysis.verify import VERDICTS, verify, write_delay_figure, write_figure
from drake_mon.util.files import OutputDir, write_json
from drake_mon.scenario import load_scenario


def verify_command(args) -> None:
    """Verifies ``args.scenario`` (with ``args.plan`` when given) into ``args.output``.

    Args:
        args: the parsed command line (``scenario``, ``output``, ``plan``).
    """
    scenario = load_scenario(args.scenario)
    plan = None
    if getattr(args, "plan", None):
        from drake_mon.planning import load_plan
        plan = load_plan(args.plan, scenario=scenario)
    report = verify(scenario, plan)
    with OutputDir(args.output) as out:
        fig = write_figure(report, out / "verify_bound.png")
        data = report.to_dict()
        data["figure"] = fig.name if fig else None
        delay_fig = write_delay_figure(report, out / "verify_delay.png")
        data["delay_figure"] = delay_fig.name if delay_fig else None
        write_json(out / "verify.json", data)

    def fmt(x):
        return "none" if x is None else f"{x:.4g}"

    print(f"verify {scenario.name}: {VERDICTS[report.verdict]}; μ = {fmt(report.mu)} "
          f"(T = {fmt(report.T)} s); (32) "
          f"{'feasible' if report.lmi_32_feasible else 'infeasible'}, λ_TC = "
          f"{fmt(report.lambda_tc)} 1/s; certified rate = {fmt(report.certified_rate)} 1/s; "
          f"exact rate = {fmt(report.exact_rate)} 1/s; "
          f"{_delay_words(report.delay_margin)}"
          + "".join(f"{f['phrase']}; " for f in report.faults)
          + f"wrote {Path(args.output) / 'verify.json'}")


def _delay_words(dm) -> str:
    if not dm or dm.get("ratio") is None:
        return ""
    return (f"delay margin τ* = {dm['tau_star']:.4g} s, certified {dm['tau_cert']:.4g} s "
            f"(ratio {dm['ratio']:.3g}); ")
