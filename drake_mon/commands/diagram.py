"""``drake-mon diagram SCENARIO [-o OUT]``: the mission's Drake diagram drawn by Graphviz
(:func:`drake_mon.viz.diagram_picture.write_diagram_picture`) to OUT (.svg, .png or .dot)."""

from __future__ import annotations

from pathlib import Path

from drake_mon.commands.stages import load_scenario, plan_for
from drake_mon.util.errors import stage

DIAGRAM_SUFFIXES = (".svg", ".png", ".dot")
"""The picture formats ``-o`` may name."""


def diagram_output(args) -> Path:
    """Where the picture goes: ``-o``, else out/<scenario name>.svg under the current
    directory — never beside the scenario, where it would overwrite a committed picture
    (diagrams/paper_3uav.svg)."""
    return (Path(args.output) if args.output
            else Path("out") / Path(args.scenario).with_suffix(".svg").name)


def diagram_command(args, output: Path):
    """Builds the mission diagram of ``args.scenario`` (with the plan of ``args.plan``, or
    one planned here) and draws it to ``output`` (its path already checked).

    Args:
        args: the parsed command line (scenario, plan).
        output: the picture's path.
    """
    from drake_mon.viz.diagram_picture import write_diagram_picture
    from drake_mon.mission import build_mission_diagram

    scenario = load_scenario(args.scenario)
    the_plan, _ = plan_for(scenario, args.plan)
    with stage("diagram", "the plan and the scenario's gains"):
        diagram, _ = build_mission_diagram(scenario, the_plan)
    write_diagram_picture(diagram, output)
    print(f"wrote {output}")
