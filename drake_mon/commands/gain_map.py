"""``drake-mon gain-map SCENARIO.yaml [SCENARIO.yaml …] -o DIR [--grid N]``: DIR/gain_map.png
and DIR/gain_map.json from :mod:`drake_mon.analysis.gain_map`."""

from __future__ import annotations

from pathlib import Path

from drake_mon.analysis.gain_map import plot_gain_maps, scenario_gain_maps
from drake_mon.util.errors import DrakeMonError, ScenarioError
from drake_mon.util.files import OutputDir, write_json
from drake_mon.scenario import load_scenario


def gain_map_command(args):
    """Maps each scenario's (a, b) plane into ``args.output``.

    Args:
        args: the parsed command line (scenarios, output, grid).
    """
    if not 2 <= args.grid <= 400:
        raise DrakeMonError("--grid", f"must be between 2 and 400 points per axis, got {args.grid}")
    scenarios = [load_scenario(p) for p in args.scenarios]
    rows = []
    for s in scenarios:
        try:
            rows.append(scenario_gain_maps(s, grid=args.grid))
        except ValueError as e:
            raise ScenarioError("network", str(e)) from None
    with OutputDir(args.output) as out:
        plot_gain_maps(rows, out / "gain_map.png")
        write_json(out / "gain_map.json", {"maps": [[m.summary() for m in row] for row in rows]})
    for row in rows:
        own = row[0]
        print(f"{own.scenario}: (32) feasible at {int(own.feasible.sum())} of "
              f"{own.feasible.size} (a, b) at k = {own.k:g} (k_sup = {own.k_sup:.3g}); "
              + "; ".join(f"at k = {m.k:.3g}: {int(m.feasible.sum())}, (20) at "
                          f"{int(m.condition_20.sum())}" for m in row[1:]))
    print(f"wrote {Path(args.output) / 'gain_map.png'}")
