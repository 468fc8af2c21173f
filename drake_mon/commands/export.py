"""``drake-mon export DIR/plan.npz --format waypoints -o OUT [--spacing S] [--origin LAT LON
ALT] [--acceptance-radius R]``: OUT/waypoints.csv (every vehicle's timed waypoints) and, with
``--origin``, OUT/<vehicle>.plan (a QGroundControl mission per vehicle) —
:mod:`drake_mon.planning.waypoints` (formats and the local frame)."""

from __future__ import annotations

import json
from pathlib import Path

from drake_mon.planning.io import load_plan
from drake_mon.planning.waypoints import qgc_plan, timed_waypoints, write_csv
from drake_mon.util.errors import DrakeMonError, FileFormatError
from drake_mon.util.files import OutputDir

FORMATS = ("waypoints",)


def vehicle_names(plan_path: Path, n: int) -> list:
    """The vehicles' names from the plan's sidecar (its scenario), else uav1 … uavn."""
    sidecar = plan_path.with_suffix(".json")
    try:
        vehicles = json.loads(sidecar.read_text(encoding="utf-8"))["scenario"]["vehicles"]
        names = [str(v["name"]) for v in vehicles]
        if len(names) == n:
            return names
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return [f"uav{i + 1}" for i in range(n)]


def check_origin(origin) -> None:
    """Raises DrakeMonError naming ``--origin`` for a latitude outside [−90, 90] or a
    longitude outside [−180, 180] degrees."""
    lat, lon, _ = origin
    if not -90.0 <= lat <= 90.0:
        raise DrakeMonError("--origin", f"the latitude must lie in [-90, 90] deg, got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise DrakeMonError("--origin", f"the longitude must lie in [-180, 180] deg, got {lon}")


def export_command(args):
    """Writes the plan ``args.plan`` as waypoints into ``args.output``."""
    path = Path(args.plan)
    if path.is_dir():
        path = path / "plan.npz"
    if not path.exists():
        raise FileFormatError(str(path), "no such file")
    if args.origin is not None:
        check_origin(args.origin)
    plan = load_plan(path)
    if args.spacing > plan.t_f:
        raise DrakeMonError("--spacing", f"must be ≤ the plan's t_f = {plan.t_f:g} s, got "
                            f"{args.spacing:g}")
    names = vehicle_names(path, plan.n)
    wp = timed_waypoints(plan, names, args.spacing)
    out = Path(args.output)
    with OutputDir(out) as stage:
        write_csv(wp, stage / "waypoints.csv")
        if args.origin is not None:
            for i, name in enumerate(names):
                data = qgc_plan(wp, i, args.origin, args.acceptance_radius)
                (stage / f"{name}.plan").write_text(json.dumps(data, indent=2),
                                                     encoding="utf-8")
    qgc = f" and {plan.n} QGroundControl .plan files" if args.origin is not None else ""
    print(f"wrote {out / 'waypoints.csv'} ({wp.t.shape[1]} waypoints per vehicle, every "
          f"{args.spacing:g} s){qgc}")
