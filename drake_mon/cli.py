"""The ``drake-mon`` command line: thin subcommands over the library.

Every subcommand ends a failure with one line on stderr and leaves no partial files (see
``files.OutputDir``):

* bad input (a file, a field, an option) or a stage that fails on input that passed
  validation: ``drake-mon: error: FIELD.PATH: what is wrong, got VALUE``, exit status 2 (the
  stage's message names the fields most likely at fault);
* Ctrl-C anywhere, solver callbacks included: ``drake-mon: interrupted``, exit status 130
  (SIGTERM: ``drake-mon: terminated``, 143) — see :mod:`drake_mon.util.interrupts`;
* a bug: ``drake-mon: internal error: ...``, exit status 1 (``DRAKE_MON_TRACEBACK=1`` shows
  the traceback instead).

Inputs and output paths are checked before anything is computed.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path

from drake_mon.util import interrupts
from drake_mon.util.errors import DrakeMonError, one_line, stage

MAX_TIME = 1e6
"""Largest time of an option [s] (drake_mon.scenario.MAX_TIME, not imported here: parsing
stays free of Drake)."""

PLANNING_SUSPECTS = ("planner.solver, planner.max_iterations, planner.tolerance, the vehicles' "
                     "positions and headings, limits")
SIMULATION_SUSPECTS = ("simulator.integration_scheme, simulator.max_step_size, "
                       "simulator.accuracy, the coordination and tracker gains")


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors as one line (``drake-mon: error: ...``, exit 2): the
    subcommand named once (``drake-mon: error: run: the following arguments are required:
    scenario``), never the program twice."""

    def error(self, message):
        where = self.prog.removeprefix("drake-mon").strip()
        if not where:  # the top level: no command, or an unknown one
            choices = ", ".join(_COMMANDS)
            if "required: COMMAND" in message:
                message = f"give a command: {choices}"
            raise DrakeMonError("", f"{message} (see drake-mon --help)")
        raise DrakeMonError(where, f"{message} (see {self.prog} --help)")


def _seed(text: str) -> int:
    from drake_mon.scenario import MAX_SEED

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must lie in [0, 2⁶³ - 1], got {text}")
    return value


MAX_WORKERS = 1024
"""Most local worker processes of ``sweep --workers``."""
LMI_MAX_VEHICLES = 100
"""Largest ``lmi32 --n`` (the SDP's matrices grow as n²; 100 vehicles take seconds)."""
LMI_MIN_GAIN, LMI_MAX_GAIN = 1e-9, 1e4
"""Range of ``lmi32 --a, --k, --b``: at most the scenario's gain bound (10⁴); at least 10⁻⁹,
the order of the SDP solvers' tolerances, below which a gain cannot be told from 0 (and
10⁻³²⁰, a subnormal, made γ̄_λ NaN)."""
LMI_MAX_DELTA_FRACTION = 1e3
"""Largest ``lmi32 --delta-fraction`` (a multiple of the paper's δ limit)."""
MAX_VALUES_PER_OPTION = 100
"""Most values of an option that takes several (``lmi32 --b``, ``--delta-fraction``)."""


def bounded(kind=float, *, gt=None, ge=None, lt=None, le=None, unit: str = ""):
    """An argparse ``type`` that reads a number like a scenario field: an integer (``kind``
    int: no fraction, no exponent) or a finite float, within the bounds; the error names
    the option (argparse prefixes it) and quotes the text in at most ~40 characters."""
    from drake_mon.scenario.validation import interval

    def parse(text: str):
        shown = text if len(text) <= 40 else text[:39] + "…"
        try:
            value = int(text) if kind is int else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be {'an integer' if kind is int else 'a number'}, got {shown!r}") \
                from None
        if kind is float and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {shown}")
        if not ((gt is None or value > gt) and (ge is None or value >= ge)
                and (lt is None or value < lt) and (le is None or value <= le)):
            raise argparse.ArgumentTypeError(f"{interval(gt, ge, lt, le, unit)}, got {shown}")
        return value

    parse.__name__ = "integer" if kind is int else "number"
    return parse


_workers = bounded(int, ge=0, le=MAX_WORKERS)


class _AtMost(argparse.Action):
    """Stores the values of an ``nargs`` option, at most :data:`MAX_VALUES_PER_OPTION`."""

    def __call__(self, parser, namespace, values, option_string=None):
        if len(values) > MAX_VALUES_PER_OPTION:
            parser.error(f"argument {option_string}: at most {MAX_VALUES_PER_OPTION} values, "
                         f"got {len(values)}")
        setattr(namespace, self.dest, values)


def check_output_dir(path, option: str = "-o") -> Path:
    """Raises DrakeMonError naming ``option`` unless ``path`` is a folder or can be made one
    (checked before any work, so that a typo does not cost a whole run)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise DrakeMonError(option, f"exists and is not a directory, got {path}")
    _check_parent(path, option)
    return path


def check_output_file(path, option: str = "-o", suffixes=None) -> Path:
    path = Path(path)
    if path.is_dir():
        raise DrakeMonError(option, f"is a directory, not a file, got {path}")
    if suffixes and path.suffix.lower() not in suffixes:
        raise DrakeMonError(option, f"must end in {', '.join(suffixes)}, got {path}")
    _check_parent(path, option)
    return path


def _check_parent(path: Path, option: str) -> None:
    ancestor = path.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise DrakeMonError(option, f"{ancestor} is a file, so it cannot hold {path}")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise DrakeMonError(option, f"cannot write in {ancestor}, got {path}")


def _load_scenario(path):
    from drake_mon.scenario import load_scenario
    return load_scenario(path)


def _plan_for(scenario, plan_path, warm_start=None):
    """(plan, planned): the plan of ``--plan`` (checked against the scenario) or a new one
    (from the plan file ``warm_start`` when given)."""
    from drake_mon.planning import load_plan, plan

    if plan_path:
        return load_plan(plan_path, scenario=scenario), False
    from drake_mon.util import progress

    start = None if warm_start is None else load_plan(warm_start)
    with stage("planning", PLANNING_SUSPECTS):
        return plan(scenario, warm_start=start, progress=progress.enabled()), True


def _simulate(scenario, the_plan, **kwargs):
    from drake_mon.mission import simulate

    with stage("simulation", SIMULATION_SUSPECTS):
        return simulate(scenario, the_plan, **kwargs)


def _cmd_plan(args):
    from drake_mon.planning import save_plan

    check_output_dir(args.output)
    scenario = _load_scenario(args.scenario)
    result, _ = _plan_for(scenario, None, warm_start=args.warm_start)
    save_plan(result, scenario, args.output)
    r = result.report
    print(f"planned {result.n} vehicles in {result.solve_seconds:.3f} s "
          f"({result.solver}: {result.solver_status}); min separation "
          f"{r.min_separation:.3f} m; wrote {Path(args.output) / 'plan.npz'}")


def _cmd_run(args):
    check_output_dir(args.output)
    scenario = _load_scenario(args.scenario)  # bad input fails before matplotlib loads

    from drake_mon.util.files import OutputDir
    from drake_mon.metrics import evaluate_mission
    from drake_mon.mission.files import save_mission
    from drake_mon.planning import save_plan

    the_plan, planned = _plan_for(scenario, args.plan)
    if args.no_replanning and scenario.monitoring is not None:
        from drake_mon.mission.replanning import without_replanning
        scenario = without_replanning(scenario)
    log = _simulate(scenario, the_plan, seed=args.seed, coordination=not args.no_coordination)
    result = evaluate_mission(log, the_plan, scenario)
    with OutputDir(args.output) as out:
        if planned:
            save_plan(the_plan, scenario, out)
        save_mission(out, scenario, log, result,
                     plan_ref="plan.npz" if planned else str(args.plan))
        if not args.no_figures:
            _save_figures(out, scenario, the_plan, log)
    print(f"{scenario.name}: {headline(result)}; {result.verdict}; simulated in "
          f"{log.wall_seconds:.2f} s, wrote {args.output}/")


def _save_figures(out, scenario, the_plan, log) -> None:
    """Figs. 3–8 of the run in ``out``; Fig. 6 compares a coordinated single-pass run with the
    same mission flown without coordination (γ_i(t) = t, the run's seed), simulated here."""
    from drake_mon.viz import figures

    nominal = (_simulate(scenario, the_plan, seed=log.seed, coordination=False)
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


DIAGRAM_SUFFIXES = (".svg", ".png", ".dot")


def _cmd_diagram(args):
    from drake_mon.viz.diagram_picture import write_diagram_picture
    from drake_mon.mission import build_mission_diagram

    # Default: out/<scenario name>.svg under the current directory — never beside the
    # scenario, where it would overwrite a committed picture (diagrams/paper_3uav.svg).
    output = (Path(args.output) if args.output
              else Path("out") / Path(args.scenario).with_suffix(".svg").name)
    check_output_file(output, suffixes=DIAGRAM_SUFFIXES)
    scenario = _load_scenario(args.scenario)
    the_plan, _ = _plan_for(scenario, args.plan)
    with stage("diagram", "the plan and the scenario's gains"):
        diagram, _ = build_mission_diagram(scenario, the_plan)
    write_diagram_picture(diagram, output)
    print(f"wrote {output}")


def _cmd_verify(args):
    from drake_mon.commands.verify import verify_command

    check_output_dir(args.output)
    with stage("verification", "network, coordination, simulator.integration_scheme, "
               "simulator.max_step_size"):
        verify_command(args)


def _cmd_lmi32(args):
    from drake_mon.commands.lmi32 import lmi32_command
    lmi32_command(args)


def _cmd_gain_map(args):
    from drake_mon.commands.gain_map import gain_map_command
    gain_map_command(args)


def _cmd_animate(args):
    from drake_mon.commands.animate import animate_command

    if getattr(args, "output", None):
        check_output_dir(args.output)
    animate_command(args)


def _cmd_export(args):
    from drake_mon.commands.export import export_command

    check_output_dir(args.output)
    export_command(args)


def _cmd_sweep(args):
    from drake_mon.commands.sweep import sweep_command

    check_output_dir(args.output)
    sweep_command(args)


_COMMANDS = ("plan", "run", "diagram", "verify", "lmi32", "gain-map", "animate", "export",
             "sweep")
"""The subcommands, in the order of ``drake-mon --help``."""

SCENARIO_HELP = "the scenario YAML file (docs/scenarios.md)"
PLAN_HELP = "fly (or draw) this plan.npz instead of planning (it must be the scenario's plan)"


def version_text() -> str:
    """``drake-mon --version``: this package's version and Drake's (from the installed
    distributions' metadata, without importing Drake)."""
    from importlib import metadata

    from drake_mon import __version__

    try:
        drake = metadata.version("drake")
    except metadata.PackageNotFoundError:
        drake = "not installed"
    return (f"drake-mon {__version__} (drake {drake}, Python "
            f"{'.'.join(map(str, sys.version_info[:3]))})")


def build_parser() -> argparse.ArgumentParser:
    """The ``drake-mon`` parser: every subcommand and every argument with its help."""
    parser = _Parser(
        prog="drake-mon",
        description="Continuous monitoring of a moving target by multiple UAVs (Drake). "
        "`drake-mon COMMAND --help` documents each command; docs/cli.md all of them.")
    parser.add_argument("--version", action="version", version=version_text(),
                        help="print drake-mon's, Drake's and Python's versions and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                metavar="COMMAND")
    # Every subcommand that can take more than a few seconds draws progress on stderr when
    # stderr is a terminal; --progress draws it anyway (a log file, a CI job).
    slow = _Parser(add_help=False)
    slow.add_argument("--progress", action="store_true",
                      help="show progress on stderr even when it is not a terminal "
                      "(default: only on a terminal)")
    _plan_parser(sub, slow)
    _run_parser(sub, slow)
    _diagram_parser(sub, slow)
    _verify_parser(sub, slow)
    _lmi32_parser(sub)
    _gain_map_parser(sub, slow)
    _animate_parser(sub, slow)
    _export_parser(sub, slow)
    _sweep_parser(sub, slow)
    return parser


def _plan_parser(sub, slow) -> None:
    p = sub.add_parser("plan", parents=[slow],
                       help="solve Problem 1 and write DIR/plan.npz, DIR/plan.json")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (made when missing): plan.npz, plan.json")
    p.add_argument("--warm-start", metavar="PLAN", help="start from this plan.npz (a plan of a "
                   "nearby scenario) instead of the initial guess")
    p.set_defaults(func=_cmd_plan)


def _run_parser(sub, slow) -> None:
    p = sub.add_parser("run", parents=[slow],
                       help="plan (unless --plan), simulate, write mission files and figures")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (made when missing): mission.npz, mission.json, "
                   "the figures, and plan.npz/plan.json when it planned")
    p.add_argument("--plan", metavar="PLAN", help=PLAN_HELP)
    p.add_argument("--seed", type=_seed, help="random seed in [0, 2⁶³ - 1] of the sensor "
                   "noise and the network (default: the scenario's random_seed)")
    p.add_argument("--no-coordination", action="store_true",
                   help="fly the nominal timing γ_i(t) = t (the ablation of Fig. 6)")
    p.add_argument("--no-replanning", action="store_true",
                   help="with a monitoring section: fly the first plan only (the ablation of "
                   "online replanning)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_cmd_run)


def _diagram_parser(sub, slow) -> None:
    p = sub.add_parser("diagram", parents=[slow],
                       help="write the mission diagram's Graphviz picture")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("-o", "--output", metavar="FILE", help="output file (.svg, .png or .dot); "
                   "default: out/SCENARIO.svg in the current directory")
    p.add_argument("--plan", metavar="PLAN", help=PLAN_HELP)
    p.set_defaults(func=_cmd_diagram)


def _verify_parser(sub, slow) -> None:
    p = sub.add_parser("verify", parents=[slow],
                       help="PE condition, Theorem 1 and SDP/SOS certificates")
    p.add_argument("scenario", help=SCENARIO_HELP)
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (made when missing): verify.json, "
                   "verify_bound.png, verify_delay.png")
    p.add_argument("--plan", metavar="PLAN",
                   help="fly this plan.npz for the simulated bound instead of planning")
    p.set_defaults(func=_cmd_verify)


def _lmi32_parser(sub) -> None:
    p = sub.add_parser(
        "lmi32", help="Appendix B's matrix inequality (32) as an SDP: is it feasible, and "
        "with which λ_TC?",
        usage="drake-mon lmi32 [-h] --n N --leaders NL --mu MU --T T "
        "(--a A --k K | --proof-gains) --b B [B ...] [--delta-fraction F ...]",
        description="Give the gains a and k (--a and --k, both), or --proof-gains to take "
        "Appendix B's a = b/n, k = γ̄_λ/(4bn) for each b.")
    gain = bounded(ge=LMI_MIN_GAIN, le=LMI_MAX_GAIN)
    p.add_argument("--n", type=bounded(int, ge=2, le=LMI_MAX_VEHICLES), required=True,
                   help=f"number of vehicles (2 … {LMI_MAX_VEHICLES})")
    p.add_argument("--leaders", metavar="NL", type=bounded(int, ge=1, le=LMI_MAX_VEHICLES - 1),
                   required=True, help="number of leaders n_l (1 ≤ n_l < n)")
    p.add_argument("--mu", type=bounded(gt=0, le=1), required=True,
                   help="μ of condition (9), in (0, 1]")
    p.add_argument("--T", type=bounded(gt=0, le=MAX_TIME, unit="s"), required=True,
                   help="the window T of (9) [s]")
    p.add_argument("--a", type=gain, help="coupling gain a [1/s²] (10⁻⁹ … 10⁴); required, "
                   "with --k, unless --proof-gains")
    p.add_argument("--k", type=gain, help="integral gain k [1/s²] (10⁻⁹ … 10⁴); required, "
                   "with --a, unless --proof-gains")
    p.add_argument("--b", type=gain, nargs="+", action=_AtMost, required=True,
                   help="damping gain(s) b [1/s] (10⁻⁹ … 10⁴), one block of lines each")
    p.add_argument("--proof-gains", action="store_true",
                   help="Appendix B's a = b/n, k = γ̄_λ/(4bn) for each b (instead of --a, --k)")
    p.add_argument("--delta-fraction", metavar="F", type=bounded(gt=0, le=LMI_MAX_DELTA_FRACTION),
                   nargs="*", action=_AtMost,
                   help="also test these δ, as fractions of the paper's limit (n_l/n)/(4b)")
    p.set_defaults(func=_cmd_lmi32)


def _gain_map_parser(sub, slow) -> None:
    p = sub.add_parser("gain-map", parents=[slow],
                       help="where Theorem 1 ((32), (20)) covers the gains (a, b) "
                       "of each scenario's network")
    p.add_argument("scenarios", nargs="+", metavar="scenario",
                   help="scenario YAML file(s), one map each")
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (made when missing): gain_map.png, gain_map.json")
    p.add_argument("--grid", type=bounded(int, ge=2, le=400), default=41,
                   help="grid points per axis, 2 … 400 (default 41)")
    p.set_defaults(func=_cmd_gain_map)


def _animate_parser(sub, slow) -> None:
    p = sub.add_parser("animate", parents=[slow],
                       help="mission.gif and mission.html from a mission log")
    p.add_argument("log", help="DIR/mission.npz, written by `drake-mon run`")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="output directory (default: the log's)")
    p.set_defaults(func=_cmd_animate)


def _export_parser(sub, slow) -> None:
    p = sub.add_parser("export", help="a plan as timed waypoints (CSV) and QGroundControl "
                       ".plan missions")
    p.add_argument("plan", help="DIR/plan.npz (or DIR), written by `drake-mon plan` or `run`")
    p.add_argument("--format", choices=("waypoints",), required=True,
                   help="what to write: `waypoints` (waypoints.csv, and .plan files with "
                   "--origin)")
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory (waypoints.csv, uavN.plan)")
    p.add_argument("--spacing", type=bounded(gt=0, le=MAX_TIME, unit="s"), default=1.0,
                   help="time between waypoints [s] (default 1)")
    p.add_argument("--origin", type=bounded(ge=-1e5, le=1e5), nargs=3,
                   metavar=("LAT", "LON", "ALT"),
                   help="geodetic origin of the local frame (x east, y north): latitude, "
                   "longitude [deg], altitude above home [m]; writes the .plan files")
    p.add_argument("--acceptance-radius", type=bounded(gt=0, le=1e4, unit="m"), default=1.0,
                   help="waypoint acceptance radius of the .plan files [m] (default 1)")
    p.set_defaults(func=_cmd_export)


def _sweep_parser(sub, slow) -> None:
    p = sub.add_parser("sweep", parents=[slow], help="a Monte-Carlo campaign")
    p.add_argument("campaign", help="campaign YAML file (docs/campaigns.md)")
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="output directory: runs/, plans/, summary.csv (a re-run resumes)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_workers, default=None,
                       help=f"local worker processes, 0 … {MAX_WORKERS} (0: in this process; "
                       "default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a Dask distributed scheduler (instead of --workers)")
    p.set_defaults(func=_cmd_sweep)


def _say(text: str) -> None:
    """One line on stderr, whatever the text holds (control characters escaped)."""
    line = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # stderr closed
        pass


def _output_locked(args):
    """The lock of the command's ``-o`` (:func:`drake_mon.util.files.output_lock`): two
    commands writing one output path are refused, not mixed. A sweep's folder has its own
    lock (:class:`drake_mon.campaign.folder.Folder`), which keeps it through a resume."""
    import contextlib

    output = getattr(args, "output", None)
    if not output or args.command == "sweep":
        return contextlib.nullcontext()
    if args.command == "diagram":
        check_output_file(output, suffixes=DIAGRAM_SUFFIXES)
    else:
        check_output_dir(output)
    from drake_mon.util.files import output_lock
    return output_lock(output)


def main(argv=None) -> int:
    with interrupts.installed():
        if not os.environ.get("DRAKE_MON_TRACEBACK"):  # Drake's lines: see _report
            from drake_mon.util import drake_log
            drake_log.clear()
            drake_log.keep_drake_log()
        try:
            args = build_parser().parse_args(argv)
            from drake_mon.util import progress
            progress.configure(True if getattr(args, "progress", False) else None)
            with _output_locked(args):
                args.func(args)
            interrupts.check()  # an interrupt that a callee caught is still an interrupt
            return 0
        except BaseException as e:  # noqa: BLE001 - every way out ends with one line
            return _report(e)


def _drake_said(e) -> str:
    """Drake's newest warning, for a stage that failed inside Drake (its lines are kept off
    stderr: :mod:`drake_mon.util.drake_log`)."""
    from drake_mon.util.errors import StageError

    if not isinstance(e, StageError):
        return ""
    from drake_mon.util import drake_log
    said = drake_log.last_warning()
    return f" (Drake: {said})" if said else ""


def _report(e: BaseException) -> int:
    if interrupts.pending() or isinstance(e, KeyboardInterrupt):
        if interrupts.signal_received() == signal.SIGTERM:
            _say("drake-mon: terminated")
            return 128 + signal.SIGTERM
        _say("drake-mon: interrupted")
        return 130
    if isinstance(e, SystemExit):  # --help, --version
        return e.code if isinstance(e.code, int) else 0
    if isinstance(e, DrakeMonError):
        _say(f"drake-mon: error: {e}{_drake_said(e)}")
        return e.exit_status
    if isinstance(e, BrokenPipeError):  # stdout closed early (`drake-mon ... | head -1`)
        try:  # as the Python docs advise: no second error when stdout is flushed at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 128 + signal.SIGPIPE
    if isinstance(e, OSError):  # the machine, not the input: a full disk, a permission
        what = e.strerror or one_line(e) or type(e).__name__
        where = f"{e.filename}: " if e.filename is not None else ""
        _say(f"drake-mon: error: {where}{what}")
        return 2
    if isinstance(e, MemoryError):
        _say("drake-mon: error: out of memory")
        return 2
    if os.environ.get("DRAKE_MON_TRACEBACK"):
        raise e
    _say(f"drake-mon: internal error: {type(e).__name__}: {one_line(e)} (a bug in drake_mon; "
         "run with DRAKE_MON_TRACEBACK=1 for the traceback)")
    return 1


if __name__ == "__main__":
    sys.exit(main())
