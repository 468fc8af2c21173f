"""``drake-mon verify SCENARIO.yaml -o DIR [--plan PLAN]``: DIR/verify.json,
DIR/verify_bound.png and DIR/verify_delay.png (decay rate against delay) from
:func:`drake_mon.reports.verify.verify`."""

from __future__ import annotations

from pathlib import Path

from drake_mon.reports.verify import VERDICTS, verify
from drake_mon.viz.verify_figures import write_delay_figure, write_figure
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

    print(f"verify {scenario.name}: {summary_line(report)}; "
          f"{_delay_words(report.delay_margin)}"
          + "".join(f"{f['phrase']}; " for f in report.faults)
          + f"wrote {Path(args.output) / 'verify.json'}")


def summary_line(report) -> str:
    """What ``verify`` prints: the verdict, μ of (9), (32) with its λ_TC when feasible, the
    rate certified (and by what) and the exact rate — each only when there is one, so that
    nothing reads "none" while verify.json holds a number."""
    parts = [VERDICTS[report.verdict]]
    if report.mu is not None:
        parts.append(f"PE (9) μ = {report.mu:.4g} (T = {report.T:.4g} s)")
    parts.append(f"(32) feasible, λ_TC = {report.lambda_tc:.4g} 1/s" if report.lmi_32_feasible
                 else "(32) infeasible for these gains (no λ_TC)")
    if report.certified_rate is not None:
        kind = (report.certified_rate_kind or "").replace("_", " ")
        parts.append(f"certified {kind} rate {report.certified_rate:.4g} 1/s".replace("  ", " "))
    else:
        parts.append("no rate certified")
    if report.exact_rate is not None:
        parts.append(f"exact rate {report.exact_rate:.4g} 1/s")
    elif report.exact_mean_square_rate is not None:
        parts.append(f"exact mean square rate {report.exact_mean_square_rate:.4g} 1/s")
    return "; ".join(parts)


def _delay_words(dm) -> str:
    if not dm or dm.get("ratio") is None:
        return ""
    return (f"delay margin τ* = {dm['tau_star']:.4g} s, certified {dm['tau_cert']:.4g} s "
            f"(ratio {dm['ratio']:.3g}); ")
