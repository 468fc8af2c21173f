"""A hostile user's probe of the command line: ~340 malformed inputs to every subcommand.

Not part of the suite (run by hand; it takes a few minutes)::

    .venv/bin/python tests/probe_bad_input.py [--jobs 2] [--only NAME_PART] [-v]

Each case writes its input files into a fresh folder, runs ``python -m drake_mon.cli ...`` in a
subprocess and passes when the command ends as the README promises: exit status 2 (130 for
an interrupt), exactly one line on stderr of the form ``drake-mon: error: ...`` (or
``drake-mon: interrupted``) that names the field (the case's needle), no traceback, no new or
changed files in the output path, files already there intact, a line of at most MAX_LINE
characters, a peak memory of at most MAX_RSS_MB, and an end within the timeout (a hang
fails). The summary line counts the passes; ``-v`` prints every failure's stderr;
``--issue24`` runs only the cases of issue 24 (files read back, command-line numbers, work
bounds, long values), which tests/test_bad_files.py also runs in process.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cli_inputs import (PAPER_TEXT, campaign as _campaign, changed,  # noqa: E402
                        field_name as _path_name, good_log, good_plan, mutated, nan_plan, npz_claiming,
                        offset_plan, paper, snapshot, write_files)

TIMEOUT = 60.0
MAX_LINE = 700
"""Longest error line [characters] (values are quoted in at most ~80; errors clip the field
to 160 and the message to 480)."""
MAX_RSS_MB = 1500
"""Largest peak resident memory of a case [MB] (a Drake import alone is ~300 MB)."""


class Case:
    def __init__(self, name, family, argv, needle, files=None, exit_status=2,
                 interrupt_after=None, expect_output_absent=True, progress=False,
                 no_runs=False, in_process=False):
        self.name, self.family, self.argv, self.needle = name, family, argv, needle
        self.files = files or {}            # name -> bytes | str | dict (YAML) | callable(dir)
        self.exit_status = exit_status
        self.interrupt_after = interrupt_after   # seconds of child CPU time before SIGINT
        self.expect_output_absent = expect_output_absent
        self.progress = progress  # a sweep's progress lines may come before the last line
        self.no_runs = no_runs  # a sweep that must not have recorded any run
        self.in_process = in_process  # also run through cli.main by tests/test_bad_files.py


def scenario_case(name, family, path, value, needle=None, command="plan", extra=()):
    d = mutated(path, value) if path else value
    needle = needle if needle is not None else _path_name(path)
    out = "out" if command != "diagram" else "out.svg"
    return Case(name, family, [command, "s.yaml", "-o", out, *extra], needle, {"s.yaml": d})


def sweep_case(name, family, campaign, needle, scenario=None, raw=None):
    files = {"s.yaml": scenario if scenario is not None else paper()}
    files["c.yaml"] = raw if raw is not None else campaign
    return Case(name, family, ["sweep", "c.yaml", "-o", "out", "--workers", "0"], needle,
                files)


def _two_vehicle_plan():
    return {k: (v[:2] if np.ndim(v) and np.shape(v)[0] == 3 else v)
            for k, v in offset_plan().items()}


def _bad_mission_npz():
    return {"t": np.arange(3.0)}


def cases() -> list:
    C = []
    sc = scenario_case
    # --- non-finite and overflowing numbers -------------------------------------------------
    nonfinite = [
        (["t_f"], 1e308), (["t_f"], float("inf")), (["t_f"], float("nan")),
        (["delta"], float("nan")), (["d_safe"], float("inf")),
        (["vehicles", 0, "initial_heading"], float("inf")),
        (["vehicles", 0, "initial_heading"], float("nan")),
        (["vehicles", 0, "final_heading"], float("nan")),
        (["vehicles", 0, "final_heading"], float("inf")),
        (["vehicles", 0, "intercept_heading"], float("nan")),
        (["vehicles", 0, "intercept_time"], float("nan")),
        (["target", "path", "heading"], float("inf")),
        (["target", "path", "start"], [float("nan"), 0.0]),
        (["vehicles", 0, "initial_position"], [float("nan"), 0.0]),
        (["vehicles", 0, "final_position"], [1e308, 0.0]),
        (["limits", "omega_max"], 1e308), (["limits", "v_max"], 1e308),
        (["limits", "v_min"], float("nan")), (["coordination", "a"], float("inf")),
        (["coordination", "gamma_dot_max"], float("nan")),
        (["target", "nominal_speed"], 1e-308),
        (["target", "path", "segments", 0, "length"], 1e308),
        (["target", "path", "segments", 1, "curvature"], float("nan")),
        (["target", "path", "segments", 1, "curvature"], 1e308),
        (["target", "speed_changes", 0, "time"], float("nan")),
        (["target", "sensor_noise"], float("inf")),
        (["network", "edge_probability"], float("nan")),
        (["network", "dropout_probability"], float("nan")),
        (["planner", "epsilon"], float("inf")), (["planner", "tolerance"], float("nan")),
        (["vehicles", 0, "initial_gamma"], float("inf")),
        (["t_final"], float("nan")),
    ]
    for path, value in nonfinite:
        C.append(sc(f"nonfinite {_path_name(path)}={value}", "non-finite", path, value))
    run_nonfinite = [
        (["tracker", "k_x"], 1e308), (["target", "sensor_rate"], 1e308),
        (["network", "rate"], 1e308), (["log_rate"], 1e308),
        (["coordination", "kp"], 1e300),
        (["vehicles", 0, "initial_pose_offset"], [float("nan"), 0.0, 0.0]),
        (["vehicles", 0, "initial_pose_offset"], [1e308, 0.0, 0.0]),
        (["vehicles", 1, "initial_pose_offset"], [0.0, 0.0, float("inf")]),
    ]
    for path, value in run_nonfinite:
        C.append(sc(f"run nonfinite {_path_name(path)}={value}", "non-finite", path, value,
                    command="run", extra=["--no-figures"]))
    C.append(sc("verify NaN initial offset", "non-finite",
                ["vehicles", 0, "initial_pose_offset"], [float("nan"), 0.0, 0.0],
                command="verify"))
    C.append(sc("diagram NaN path start", "non-finite", ["target", "path", "start"],
                [float("nan"), 0.0], command="diagram"))
    # --- the simulator ------------------------------------------------------------------
    sim = [("max_step_size", 0.0), ("max_step_size", -1.0), ("max_step_size", float("nan")),
           ("max_step_size", 1e-12), ("integration_scheme", "bogus"), ("accuracy", -1.0),
           ("accuracy", float("nan")), ("target_realtime_rate", -1.0),
           ("start_time", 100.0), ("start_time", float("nan"))]
    for key, value in sim:
        C.append(sc(f"run simulator.{key}={value}", "simulator", ["simulator", key], value,
                    command="run", extra=["--no-figures"]))
    C.append(sc("verify simulator.max_step_size=0", "simulator",
                ["simulator", "max_step_size"], 0.0, command="verify"))
    C.append(sc("run simulator unknown key", "unknown key", ["simulator", "step"], 0.1,
                command="run", extra=["--no-figures"]))
    C.append(sc("simulator.max_step_size abc", "wrong type", ["simulator", "max_step_size"],
                "abc"))
    C.append(sc("simulator.use_error_control maybe", "wrong type",
                ["simulator", "use_error_control"], "maybe"))
    # --- seeds --------------------------------------------------------------------------
    C.append(sc("run seed 2^70", "seed", ["random_seed"], 2 ** 70, command="run",
                extra=["--no-figures"]))
    C.append(sc("plan seed 2^70", "seed", ["random_seed"], 2 ** 70))
    C.append(sc("verify seed 2^70", "seed", ["random_seed"], 2 ** 70, command="verify"))
    C.append(sc("seed -1", "seed", ["random_seed"], -1))
    C.append(sc("seed 1.5", "wrong type", ["random_seed"], 1.5))
    C.append(sc("seed seven", "wrong type", ["random_seed"], "seven"))
    for value in (str(2 ** 70), "-5", "abc"):
        C.append(Case(f"run --seed {value}", "seed",
                      ["run", "s.yaml", "-o", "out", "--no-figures", "--seed", value],
                      "--seed", {"s.yaml": paper()}))
    # --- wrong types --------------------------------------------------------------------
    wrong = [
        (["t_f"], "abc"), (["planner", "degree"], "seven"), (["planner", "degree"], 7.5),
        (["planner", "degree"], 10 ** 30), (["vehicles"], {"a": 1}), (["vehicles", 0], 5),
        (["vehicles", 0, "name"], 123), (["vehicles", 0, "leader"], "maybe"),
        (["limits"], 5), (["target", "path", "segments"], 3),
        (["target", "path", "start"], "origin"),
        (["vehicles", 0, "initial_position"], ["a", "b"]),
        (["planner", "solver"], 5), (["network", "topology"], 7),
        (["description"], [1, 2]), (["coordination"], [1, 2]),
        (["target", "speed_changes", 0], [1, 2, 3]),
        (["vehicles", 2, "initial_pose_offset"], "zero"),
        (["t_final"], True),
    ]
    for path, value in wrong:
        C.append(sc(f"type {_path_name(path)}={value!r}"[:80], "wrong type", path, value))
    C.append(sc("initial_position of length 3", "range", ["vehicles", 0, "initial_position"],
                [1.0, 2.0, 3.0]))
    C.append(sc("edge with one name", "range", ["network", "schedule"],
                [{"duration": 1.0, "edges": [["uav1"]]}], needle="network.schedule[0].edges[0]"))
    C.append(sc("edge naming nobody", "range", ["network", "schedule"],
                [{"duration": 1.0, "edges": [["uav1", "nobody"]]}],
                needle="network.schedule[0].edges[0]"))
    # --- unknown keys at depth ----------------------------------------------------------
    unknown = [
        (["bogus"], 1), (["target", "path", "segments", 2, "twist"], 0.1),
        (["vehicles", 1, "velocity"], 2.0), (["planner", "iterations"], 10),
        (["coordination", "Kp"], 0.3), (["target", "speed_changes", 0, "speeed"], 1.0),
    ]
    for path, value in unknown:
        C.append(sc(f"unknown {_path_name(path)}", "unknown key", path, value))
    C.append(sc("unknown network.schedule[0].weight", "unknown key", ["network", "schedule"],
                [{"duration": 1.0, "edges": [], "weight": 2}],
                needle="network.schedule[0].weight"))
    # --- encodings and file structure ---------------------------------------------------
    rng = np.random.default_rng(0)
    text = PAPER_TEXT
    files = {
        "random bytes": bytes(rng.integers(0, 256, 4000, dtype=np.uint8)),
        "UTF-16": text.encode("utf-16"),
        "Latin-1": text.replace("Section VI of the paper —", "Séction").encode("latin-1", errors="replace"),
        "empty": b"", "comment only": b"# nothing\n", "top-level list": b"- 1\n- 2\n",
        "top-level scalar": b"42\n", "syntax error": text.replace("v_max: 3.0", "v_max: [3.0").encode(),
        "tab indentation": text.replace("  v_max: 3.0", "\tv_max: 3.0").encode(),
        "NUL bytes": text.encode().replace(b"name: paper_3uav", b"name: pa\x00per"),
        "nested lists": b"t_f: " + b"[" * 100000 + b"]" * 100000 + b"\n",
        "alias bomb": ("_a: &a [x, x, x, x, x, x, x, x, x, x]\n"
                       + "".join(f"_{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p},"
                                 f" *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
                       + "description: *i\n").encode(),
        "python tag": text.replace("t_f: 150.0", "t_f: !!python/object:os.system ls").encode(),
        "huge file": b"# " + b"x" * (40 * 2 ** 20) + b"\n",
        "5000-digit integer": b"t_f: 1" + b"0" * 5000 + b"\n",
    }
    for kind, data in files.items():
        C.append(Case(f"plan {kind}", "encoding", ["plan", "s.yaml", "-o", "out"],
                      "description" if kind == "alias bomb" else "s.yaml", {"s.yaml": data}))
    for kind in ("random bytes", "UTF-16"):
        C.append(Case(f"diagram {kind}", "encoding", ["diagram", "s.yaml", "-o", "out.svg"],
                      "s.yaml", {"s.yaml": files[kind]}))
        C.append(Case(f"run {kind}", "encoding", ["run", "s.yaml", "-o", "out"], "s.yaml",
                      {"s.yaml": files[kind]}))
    C.append(Case("plan missing file", "file", ["plan", "nope.yaml", "-o", "out"], "nope.yaml"))
    C.append(Case("plan a directory", "file", ["plan", "d", "-o", "out"], "d",
                  {"d/x": "x"}))
    # --- duplicate keys -------------------------------------------------------------------
    C.append(Case("duplicate t_f", "duplicate key", ["plan", "s.yaml", "-o", "out"], "t_f",
                  {"s.yaml": text.replace("t_f: 150.0", "t_f: 150.0\nt_f: 20.0")}))
    C.append(Case("duplicate limits.v_max", "duplicate key", ["plan", "s.yaml", "-o", "out"],
                  "limits.v_max",
                  {"s.yaml": text.replace("  v_max: 3.0", "  v_max: 3.0\n  v_max: 2.0")}))
    C.append(Case("duplicate in a flow mapping", "duplicate key",
                  ["plan", "s.yaml", "-o", "out"], "target.path.segments[0].length",
                  {"s.yaml": text.replace("{length: 40.0, curvature: 0.0}",
                                          "{length: 40.0, curvature: 0.0, length: 4.0}", 1)}))
    # --- sizes ----------------------------------------------------------------------------
    sizes = [(["planner", "segments"], 10 ** 9), (["planner", "dense_samples"], 10 ** 12),
             (["planner", "elevation"], 10 ** 6), (["planner", "max_iterations"], 10 ** 30)]
    for path, value in sizes:
        C.append(sc(f"size {_path_name(path)}={value}", "size", path, value))
    C.append(sc("run t_f 1e9", "size", ["t_f"], 1e9, command="run", extra=["--no-figures"],
                needle="t_f"))
    C.append(sc("run t_final 1e9", "size", ["t_final"], 1e9, command="run",
                extra=["--no-figures"]))
    C.append(sc("verify t_final 1e9", "size", ["t_final"], 1e9, command="verify"))
    C.append(sc("run sensor_rate 1e7", "size", ["target", "sensor_rate"], 1e7, command="run",
                extra=["--no-figures"]))
    C.append(sc("run realtime 1e-9", "size", ["simulator", "target_realtime_rate"], 1e-9,
                command="run", extra=["--no-figures"]))
    # --- outputs --------------------------------------------------------------------------
    for command in ("plan", "run", "verify"):
        C.append(Case(f"{command} -o existing file", "output",
                      [command, "s.yaml", "-o", "taken"], "-o",
                      {"s.yaml": paper(), "taken": "precious\n"}))
    C.append(Case("plan -o below a file", "output", ["plan", "s.yaml", "-o", "taken/sub"],
                  "-o", {"s.yaml": paper(), "taken": "precious\n"}))
    C.append(Case("diagram -o existing directory", "output",
                  ["diagram", "s.yaml", "-o", "taken.svg"], "-o",
                  {"s.yaml": paper(), "taken.svg/keep": "precious\n"}))
    C.append(Case("sweep -o existing file", "output", ["sweep", "c.yaml", "-o", "taken"], "-o",
                  {"s.yaml": paper(), "c.yaml": _campaign(), "taken": "precious\n"}))
    C.append(Case("animate -o existing file", "output",
                  ["animate", "mission.npz", "-o", "taken"], "-o",
                  {"mission.npz": _bad_mission_npz, "taken": "precious\n"}))
    # --- other inputs: plans and logs ---------------------------------------------------
    C.append(Case("animate missing log", "file", ["animate", "nope.npz"], "nope.npz"))
    C.append(Case("animate a text file", "file", ["animate", "m.npz"], "m.npz",
                  {"m.npz": "not an npz\n"}))
    C.append(Case("animate a log without arrays", "file", ["animate", "mission.npz"],
                  "mission.npz", {"mission.npz": _bad_mission_npz}))
    C.append(Case("run --plan missing", "file",
                  ["run", "s.yaml", "-o", "out", "--plan", "nope.npz"], "nope.npz",
                  {"s.yaml": paper()}))
    C.append(Case("run --plan garbage", "file",
                  ["run", "s.yaml", "-o", "out", "--plan", "p.npz"], "p.npz",
                  {"s.yaml": paper(), "p.npz": b"\x00garbage"}))
    C.append(Case("run --plan with NaN", "non-finite",
                  ["run", "s.yaml", "-o", "out", "--no-figures", "--plan", "plan.npz"],
                  "plan.npz", {"s.yaml": paper(), "plan.npz": nan_plan}))
    C.append(Case("run --plan of 2 vehicles", "file",
                  ["run", "s.yaml", "-o", "out", "--no-figures", "--plan", "plan.npz"],
                  "plan", {"s.yaml": paper(), "plan.npz": _two_vehicle_plan}))
    C.append(Case("verify --plan with NaN", "non-finite",
                  ["verify", "s.yaml", "-o", "out", "--plan", "plan.npz"],
                  "plan.npz", {"s.yaml": paper(), "plan.npz": nan_plan}))
    # --- campaigns ------------------------------------------------------------------------
    sw = sweep_case
    lin = lambda spec: _campaign(parameters=[dict(field="network.dropout_probability", **spec)])  # noqa: E731
    C.append(sw("linspace of 1e9", "size", lin({"linspace": [0.0, 0.5, 10 ** 9]}),
                "parameters[0].linspace"))
    C.append(sw("runs 1e12", "size", _campaign(runs=10 ** 12), "runs"))
    C.append(sw("grid product too large", "size", _campaign(runs=100, parameters=[
        {"field": "network.dropout_probability", "linspace": [0.0, 0.5, 1000]},
        {"field": "coordination.a", "linspace": [1.0, 2.0, 1000]}]), "runs"))
    C.append(sw("linspace count inf", "non-finite", lin({"linspace": [0.0, 0.5, float("inf")]}),
                "parameters[0].linspace"))
    C.append(sw("linspace start nan", "non-finite", lin({"linspace": [float("nan"), 0.5, 3]}),
                "parameters[0].linspace"))
    C.append(sw("values nan", "non-finite", lin({"values": [0.1, float("nan")]}),
                "parameters[0].values"))
    C.append(sw("uniform low nan", "non-finite",
                lin({"distribution": "uniform", "low": float("nan"), "high": 0.5}),
                "parameters[0].low"))
    C.append(sw("normal std inf", "non-finite",
                _campaign(parameters=[{"field": "coordination.a", "distribution": "normal",
                                       "mean": 1.0, "std": float("inf")}]),
                "parameters[0].std"))
    C.append(sw("fixed nan", "non-finite", _campaign(fixed={"t_final": float("nan")}),
                "t_final"))
    C.append(sw("base missing", "file", _campaign(base="nope.yaml"), "base"))
    C.append(sw("base a directory", "file", _campaign(base="."), "base"))
    C.append(sw("base invalid", "file", _campaign(), "t_f",
                scenario=mutated(["t_f"], -1.0)))
    C.append(sw("base not UTF-8", "encoding", _campaign(), "base",
                scenario=files["UTF-16"]))
    C.append(sw("unknown field path", "unknown key",
                _campaign(parameters=[{"field": "network.rat", "values": [1.0]}]),
                "parameters[0].field"))
    C.append(sw("unknown key at depth", "unknown key",
                _campaign(parameters=[{"field": "network.rate", "values": [1.0],
                                       "distribtion": "grid"}]),
                "parameters[0].distribtion"))
    C.append(sw("unknown plot key", "unknown key", _campaign(plot={"xx": 1}), "plot.xx"))
    C.append(sw("runs abc", "wrong type", _campaign(runs="abc"), "runs"))
    C.append(sw("parameters a mapping", "wrong type", _campaign(parameters={"a": 1}),
                "parameters"))
    C.append(sw("values strings", "wrong type", lin({"values": ["x"]}),
                "parameters[0].values[0]"))
    C.append(sw("master_seed 2^70", "seed", _campaign(master_seed=2 ** 70), "master_seed"))
    C.append(sw("plot.bins 1e12", "size", _campaign(plot={"bins": 10 ** 12}), "plot.bins"))
    C.append(sw("mu_window inf", "non-finite", _campaign(plot={"mu_window": float("inf")}),
                "plot.mu_window"))
    C.append(sw("duplicate runs", "duplicate key", None, "runs",
                raw=yaml.safe_dump(_campaign()).replace("runs: 1", "runs: 1\nruns: 5")))
    C.append(sw("campaign random bytes", "encoding", None, "c.yaml", raw=files["random bytes"]))
    C.append(sw("campaign empty", "encoding", None, "c.yaml", raw=b""))
    C.append(Case("sweep missing campaign", "file", ["sweep", "nope.yaml", "-o", "out"],
                  "nope.yaml"))
    C.append(Case("sweep --workers -3", "range", ["sweep", "c.yaml", "-o", "out",
                                                  "--workers", "-3"], "--workers",
                  {"s.yaml": paper(), "c.yaml": _campaign()}))
    # --- interrupts -----------------------------------------------------------------------
    for after in (0.9, 1.3):
        C.append(Case(f"Ctrl-C while run plans ({after} s CPU)", "interrupt",
                      ["run", "s.yaml", "-o", "out"], "interrupted", {"s.yaml": paper()},
                      exit_status=130, interrupt_after=after))
    C.append(Case("Ctrl-C while plan plans", "interrupt", ["plan", "s.yaml", "-o", "out"],
                  "interrupted", {"s.yaml": paper()}, exit_status=130, interrupt_after=1.0))
    C.append(Case("Ctrl-C while run simulates", "interrupt",
                  ["run", "s.yaml", "-o", "out", "--plan", "plan.npz"], "interrupted",
                  {"s.yaml": paper(), "plan.npz": offset_plan}, exit_status=130,
                  interrupt_after=0.8))
    C.append(Case("Ctrl-C while sweep runs", "interrupt",
                  ["sweep", "c.yaml", "-o", "out", "--workers", "0"], "interrupted",
                  {"s.yaml": paper(), "c.yaml": _campaign(), "plan.npz": offset_plan},
                  exit_status=130, interrupt_after=2.5, expect_output_absent=False,
                  progress=True))
    C.append(Case("Ctrl-C while sweep plans", "interrupt",
                  ["sweep", "c.yaml", "-o", "out", "--workers", "0"], "interrupted",
                  {"s.yaml": paper(), "c.yaml": _campaign()}, exit_status=130,
                  interrupt_after=1.0, expect_output_absent=False, progress=True,
                  no_runs=True))
    C.append(Case("Ctrl-C while verify runs", "interrupt",
                  ["verify", "s.yaml", "-o", "out"], "interrupted", {"s.yaml": paper()},
                  exit_status=130, interrupt_after=1.0))
    return C + issue24_cases() + issue36_cases()


# ----------------------------------------------------------------------------------------
# Issue 24: plan files, mission logs, their sidecars, command-line numbers, work bounds,
# message lengths. Each case ends before any heavy work; ``in_process`` marks the ones
# tests/test_bad_files.py runs through cli.main in `make test`.
# ----------------------------------------------------------------------------------------
RUN_PLAN = ["run", "s.yaml", "-o", "out", "--no-figures", "--plan", "plan.npz"]
WARM = ["plan", "s.yaml", "-o", "out", "--warm-start", "plan.npz"]
BIG = "x" * (2 * 2 ** 20)
"""A 2 MiB string: no message may echo it whole."""
LONG = "y" * 20000
"""A 20 kB string, the same in process (PyYAML takes seconds to read 2 MiB)."""


def _plan_case(name, family, changes, needle, argv=RUN_PLAN, scenario=None, extra=None):
    files = {"s.yaml": scenario if scenario is not None else paper(),
             "plan.npz": changed(good_plan, **changes)}
    files.update(extra or {})
    return Case(name, family, argv, needle, files, in_process=True)


def _breaks(f):
    return lambda a: f(a["segment_breaks"].copy())


def _cp(f):
    return lambda a: f(a["control_points"].copy())


def _set(index, value):
    def f(x):
        x[index] = value
        return x
    return f


class lambda_bytes:
    """File content computed when the case is written (write_files: bytes)."""

    def __init__(self, make):
        self.make = make


def plan_file_cases() -> list:
    C = []
    for name in ("control_points", "segment_breaks", "t_f", "intercept_times",
                 "intercept_headings", "target_at_intercepts", "v_min", "v_max", "omega_max",
                 "d_safe", "epsilon", "solve_seconds"):
        C.append(_plan_case(f"plan file without {name}", "plan file", {name: None}, name))
    nan, inf = float("nan"), float("inf")
    broken = [
        ("control_points of text", {"control_points": lambda a: a["control_points"].astype(str)},
         "control_points"),
        ("control_points complex", {"control_points": lambda a: a["control_points"] + 0j},
         "control_points"),
        ("control_points 3-d", {"control_points": _cp(lambda x: x[0])}, "control_points"),
        ("zero segments", {"control_points": _cp(lambda x: x[:, :0]),
                           "segment_breaks": [0.0]}, "control_points"),
        ("degree 1", {"control_points": _cp(lambda x: x[:, :, :2])}, "control_points"),
        ("degree 25", {"control_points": _cp(lambda x: np.concatenate([x] * 4, axis=2)[:, :, :26])},
         "control_points"),
        ("last coordinate not 2", {"control_points": _cp(lambda x: np.concatenate([x, x[..., :1]], -1))},
         "control_points"),
        ("control point NaN", {"control_points": _cp(_set((1, 2, 3, 0), nan))}, "control_points"),
        ("control point inf", {"control_points": _cp(_set((0, 0, 0, 1), inf))}, "control_points"),
        ("control point 1e300", {"control_points": _cp(_set((2, 1, 1, 0), 1e300))},
         "control_points"),
        ("t_f of shape (2,)", {"t_f": [150.0, 150.0]}, "t_f"),
        ("t_f NaN", {"t_f": nan}, "t_f"), ("t_f -1", {"t_f": -1.0}, "t_f"),
        ("t_f 1e300", {"t_f": 1e300}, "t_f"), ("t_f text", {"t_f": "150"}, "t_f"),
        ("decreasing breaks", {"segment_breaks": _breaks(lambda b: b[[0, 1, 2, 4, 3, 5, 6]]
                                                          if b.size == 7 else b[::-1])},
         "segment_breaks"),
        ("breaks ending at 15 of 150", {"segment_breaks": _breaks(lambda b: b / 10)},
         "segment_breaks"),
        ("breaks from 1 s", {"segment_breaks": _breaks(lambda b: np.r_[1.0, b[1:]])},
         "segment_breaks"),
        ("zero-length segment", {"segment_breaks": _breaks(lambda b: np.r_[b[:3], b[2], b[4:]])},
         "segment_breaks"),
        ("one break too many", {"segment_breaks": _breaks(lambda b: np.r_[b, b[-1] + 1])},
         "segment_breaks"),
        ("breaks NaN", {"segment_breaks": _breaks(_set(2, nan))}, "segment_breaks"),
        ("intercept_times of 2", {"intercept_times": lambda a: a["intercept_times"][:2]},
         "intercept_times"),
        ("intercept beyond t_f", {"intercept_times": lambda a: a["intercept_times"] * 10},
         "intercept_times"),
        ("intercept heading NaN", {"intercept_headings": lambda a: a["intercept_headings"] * nan},
         "intercept_headings"),
        ("intercept heading 100 rad", {"intercept_headings": lambda a: a["intercept_headings"] + 100},
         "intercept_headings"),
        ("target_at_intercepts (3, 3)", {"target_at_intercepts": np.zeros((3, 3))},
         "target_at_intercepts"),
        ("v_min > v_max", {"v_min": 5.0}, "v_max"), ("v_min 0", {"v_min": 0.0}, "v_min"),
        ("v_max of shape (2,)", {"v_max": [3.0, 3.0]}, "v_max"),
        ("epsilon -1", {"epsilon": -1.0}, "epsilon"), ("omega_max 0", {"omega_max": 0.0},
                                                      "omega_max"),
        ("d_safe -1", {"d_safe": -1.0}, "d_safe"),
        ("solve_seconds NaN", {"solve_seconds": nan}, "solve_seconds"),
    ]
    for name, changes, needle in broken:
        C.append(_plan_case(f"plan file {name}", "plan file", changes, needle))
    for name, changes, needle in (broken[3], broken[4], broken[15], broken[26]):
        C.append(_plan_case(f"warm start {name[0]}", "plan file", changes, needle, argv=WARM))
    sidecars = [
        ("a JSON list", b"[1, 2]\n", "plan.json"), ("not UTF-8", "{\"solver\": \"caf\xe9\"}".encode("latin-1"),
                                                   "plan.json"),
        ("not JSON", b"{solver: 1", "plan.json"), ("empty", b"", "plan.json"),
        ("nested 10^5 deep", b"[" * 100000 + b"]" * 100000, "plan.json"),
        ("solver a number", b'{"solver": 5}', "plan.json: solver"),
        ("solver_status a list", b'{"solver_status": [1]}', "plan.json: solver_status"),
        ("report a list", b'{"report": []}', "plan.json: report"),
        ("report.margins a list", b'{"report": {"margins": [1]}}', "report.margins"),
        ("a margin a string", b'{"report": {"margins": {"speed_min": "x"}}}',
         "report.margins.speed_min"),
        ("report.iterations a string", b'{"report": {"iterations": "many"}}',
         "report.iterations"),
        ("planning_key a number", b'{"planning_key": 7}', "plan.json: planning_key"),
    ]
    for name, data, needle in sidecars:
        C.append(_plan_case(f"plan.json {name}", "plan sidecar", {}, needle,
                            extra={"plan.json": data}))
    C.append(_plan_case("warm start plan.json a list", "plan sidecar", {}, "plan.json",
                        argv=WARM, extra={"plan.json": b"[]"}))
    fits = [
        ("t_f 200 s", mutated(["t_f"], 200.0), "t_f"),
        ("limits.v_max 2.9", mutated(["limits", "v_max"], 2.9), "v_max"),
        ("limits.v_min 0.9", mutated(["limits", "v_min"], 0.9), "v_min"),
        ("limits.omega_max 0.5", mutated(["limits", "omega_max"], 0.5), "omega_max"),
        ("d_safe 2", mutated(["d_safe"], 2.0), "d_safe"),
        ("planner.epsilon 0.1", mutated(["planner", "epsilon"], 0.1), "epsilon"),
    ]
    for name, scenario, needle in fits:
        C.append(_plan_case(f"plan for another scenario: {name}", "plan fit", {},
                            f"plan.npz: {needle}", scenario=scenario))
    C.append(Case("plan file claiming 10¹² control points", "plan file", RUN_PLAN,
                  "plan.npz: control_points", {"s.yaml": paper(), "plan.npz": lambda_bytes(
                      lambda: npz_claiming(good_plan(), "control_points", (10 ** 6, 10 ** 5, 8, 2)))},
                  in_process=True))
    C.append(_plan_case("plan far beyond v_max", "plan fit",
                        {"control_points": _cp(lambda x: 5 * x)}, "plan.npz: control_points"))
    C.append(_plan_case("plan of 4 vehicles", "plan fit",
                        {k: (lambda a, k=k: np.concatenate([a[k], a[k][:1]]))
                         for k in ("control_points", "intercept_times", "intercept_headings",
                                   "target_at_intercepts")}, "plan.npz: control_points"))
    return C


def _log_case(name, family, changes, needle, record=None):
    files = {"mission.npz": changed(good_log, **changes)}
    if record is not None:
        files["mission.json"] = record
    return Case(name, family, ["animate", "mission.npz", "-o", "out"], needle, files,
                in_process=True)


def _old_adjacency(f) -> dict:
    """The changes that turn a log into one of the dense format written before the links per
    change (``graph_adjacency`` (M, n, n) instead of the links), then ``f`` of that adjacency."""
    def dense(arrays):
        from drake_mon.mission.log import adjacency_of_links
        return f(adjacency_of_links(arrays["graph_links"], arrays["graph_pairs"],
                                    arrays["gamma"].shape[1]))
    return {"graph_adjacency": dense, "graph_links": None, "graph_pairs": None}


def mission_log_cases() -> list:
    from cli_inputs import every_log_array
    C = []
    for name in ("t", "gamma", "gamma_dot", "chi_I", "gamma_dot_d", "gamma_t", "uav_state",
                 "uav_command", "target_position", "graph_times", "graph_pairs",
                 "graph_links", "leaders", "seed", "scenario"):
        C.append(_log_case(f"log without {name}", "mission log", {name: None}, name))
    nan, inf = float("nan"), float("inf")

    def whole(f):
        def make():
            return f(good_log())
        return make

    def with_all(f):
        return whole(lambda a: every_log_array(a, f))

    def a(name, f):
        return {name: lambda arrays: f(arrays[name].copy())}

    broken = [
        ("uav_state (K, n, 2)", a("uav_state", lambda x: x[..., :2]), "uav_state"),
        ("uav_command (K, n)", a("uav_command", lambda x: x[..., 0]), "uav_command"),
        ("gamma of 4 vehicles", a("gamma", lambda x: np.c_[x, x[:, :1]]), "gamma"),
        ("infinite last time", a("t", _set(-1, inf)), "t"),
        ("t decreasing", a("t", lambda x: x[::-1]), "t"),
        ("t repeated", a("t", _set(1, 0.0)), "t"), ("t text", a("t", lambda x: x.astype(str)), "t"),
        ("t negative", a("t", lambda x: x - 5), "t"),
        ("uav_state NaN", a("uav_state", _set((3, 1, 0), nan)), "uav_state"),
        ("chi_I inf", a("chi_I", _set((2, 0), inf)), "chi_I"),
        ("gamma_dot_d of (K, 2)", a("gamma_dot_d", lambda x: np.c_[x, x]), "gamma_dot_d"),
        ("target_position (K, 3)", a("target_position", lambda x: np.c_[x, x[:, :1]]),
         "target_position"),
        ("leaders out of range", {"leaders": np.array([5])}, "leaders"),
        ("leaders repeated", {"leaders": np.array([2, 2])}, "leaders"),
        ("leaders float", {"leaders": np.array([2.0])}, "leaders"),
        ("seed -1", {"seed": np.int64(-1)}, "seed"), ("seed of shape (2,)", {"seed": [1, 2]}, "seed"),
        ("scenario not JSON", {"scenario": np.asarray("{nope")}, "scenario"),
        ("scenario a JSON list", {"scenario": np.asarray("[1, 2]")}, "scenario"),
        ("scenario a number", {"scenario": np.float64(3.0)}, "scenario"),
        ("links hold 2", a("graph_links", lambda x: np.full(x.shape, 2.0)), "graph_links"),
        ("links of another pair count", a("graph_links", lambda x: x[:, :-1]), "graph_links"),
        ("pair out of range", a("graph_pairs", _set((0, 1), 7)), "graph_pairs"),
        ("pair reversed", a("graph_pairs", lambda x: x[:, ::-1]), "graph_pairs"),
        ("pair twice", a("graph_pairs", _set(1, (0, 1))), "graph_pairs"),
        ("pairs float", a("graph_pairs", lambda x: x.astype(float)), "graph_pairs"),
        ("old adjacency holds 2", _old_adjacency(lambda x: np.full_like(x, 2.0)),
         "graph_adjacency"),
        ("old adjacency asymmetric", _old_adjacency(lambda x: np.triu(np.ones_like(x))),
         "graph_adjacency"),
        ("graph_times decreasing", {"graph_times": np.array([0.0, 2.0, 1.0]),
                                    "graph_links": lambda arr: np.repeat(
                                        arr["graph_links"][:1], 3, axis=0)}, "graph_times"),
        ("graph_times beyond the log", {"graph_times": np.array([0.0, 99.0]),
                                        "graph_links": lambda arr: np.repeat(
                                            arr["graph_links"][:1], 2, axis=0)},
         "graph_times"),
        ("graph_times empty", {"graph_times": np.zeros(0),
                               "graph_links": lambda arr: arr["graph_links"][:0]},
         "graph_times"),
        ("warp of (K, 2)", {"warp": lambda arr: np.zeros((arr["t"].size, 2))}, "warp"),
        ("reference of (K, 5n)", {"reference": lambda arr: np.zeros((arr["t"].size, 15))},
         "reference"),
    ]
    for name, changes, needle in broken:
        C.append(_log_case(f"log {name}", "mission log", changes, needle))
    for name, make, needle in (
            ("zero-length log", with_all(lambda x: x[:0]), "t"),
            ("one-sample log", with_all(lambda x: x[:1]), "t"),
            ("all-NaN log", with_all(lambda x: x * nan if x.dtype.kind == "f" and x.ndim > 1
                                     else x), "gamma"),
    ):
        C.append(Case(f"log {name}", "mission log", ["animate", "mission.npz", "-o", "out"],
                      needle, {"mission.npz": make}, in_process=True))
    C.append(Case("log claiming 10¹⁰ samples", "mission log",
                  ["animate", "mission.npz", "-o", "out"], "mission.npz: uav_state",
                  {"mission.npz": lambda_bytes(lambda: npz_claiming(good_log(), "uav_state",
                                                                    (10 ** 10, 3, 3)))},
                  in_process=True))
    records = [
        ("a JSON list", b"[]", "mission.json"),
        ("not UTF-8", '{"plan": "caf\xe9"}'.encode("latin-1"), "mission.json"),
        ("not JSON", b"{", "mission.json"),
        ("replanning.records a string", b'{"replanning": {"records": "none"}}',
         "replanning.records"),
        ("replanning a list", b'{"replanning": []}', "mission.json: replanning"),
        ("a record a number", b'{"replanning": {"records": [1]}}', "replanning.records[0]"),
        ("scenario a list", b'{"scenario": []}', "mission.json: scenario"),
        ("plan a number", b'{"plan": 3}', "mission.json: plan"),
    ]
    for name, data, needle in records:
        C.append(_log_case(f"mission.json {name}", "mission sidecar", {}, needle, record=data))
    two = paper()
    two["vehicles"] = two["vehicles"][1:]
    import json as _json
    C.append(_log_case("mission.json of another fleet", "mission sidecar", {},
                       "mission.json: scenario",
                       record=_json.dumps({"scenario": _resolved(two)}).encode()))
    return C


def _resolved(data):
    """Plain scenario data as the program writes it (every field, defaults filled in)."""
    from drake_mon.scenario import parse_scenario, scenario_to_dict
    return scenario_to_dict(parse_scenario(yaml.safe_dump(data)))


LMI = ["lmi32", "--n", "3", "--leaders", "1", "--mu", "1", "--T", "1"]


def _lmi(argv_tail, needle, base=None):
    return Case(f"lmi32 {' '.join(argv_tail)}"[:80], "lmi32", (base or LMI) + argv_tail,
                needle, in_process=True)


def option_cases() -> list:
    C = []
    ak = ["--a", "1", "--k", "1"]
    lmi_base = ["lmi32", "--leaders", "1", "--mu", "1", "--T", "1", "--b", "1"] + ak
    for n in ("1e400", str(10 ** 30), "1", "abc", "3.5", "-2"):
        C.append(_lmi(["--n", n], "--n", base=lmi_base))
    C += [
        _lmi(["--b", "1"] + ak + ["--leaders", "0"], "--leaders"),
        _lmi(["--b", "1", "--a", "1", "--k", "1"], "--leaders",
             base=["lmi32", "--n", "3", "--leaders", "3", "--mu", "1", "--T", "1"]),
        _lmi(["--b", "1"] + ak, "--mu", base=["lmi32", "--n", "3", "--leaders", "1", "--mu",
                                              "0", "--T", "1"]),
        _lmi(["--b", "1"] + ak, "--mu", base=["lmi32", "--n", "3", "--leaders", "1", "--mu",
                                              "1.5", "--T", "1"]),
        _lmi(["--b", "1"] + ak, "--mu", base=["lmi32", "--n", "3", "--leaders", "1", "--mu",
                                              "nan", "--T", "1"]),
        _lmi(["--b", "1"] + ak, "--T", base=["lmi32", "--n", "3", "--leaders", "1", "--mu",
                                             "1", "--T", "inf"]),
        _lmi(["--b", "1"] + ak, "--T", base=["lmi32", "--n", "3", "--leaders", "1", "--mu",
                                             "1", "--T", "-1"]),
        _lmi(["--b", "1", "--a", "1e300", "--k", "1e-300"], "--a"),
        _lmi(["--b", "1", "--a", "1", "--k", "1e-300"], "--k"),
        _lmi(["--b", "1e-320"] + ak, "--b"), _lmi(["--b", "nan"] + ak, "--b"),
        _lmi(["--b", "1", "1e400"] + ak, "--b"),
        _lmi(["--b", "1"] + ak + ["--delta-fraction", "inf"], "--delta-fraction"),
        _lmi(["--b", "1"] + ak + ["--delta-fraction", "0"], "--delta-fraction"),
        _lmi(["--b", "1"] + ak + ["--delta-fraction", "-1"], "--delta-fraction"),
        _lmi(["--b"] + ["1"] * 101 + ak, "--b"),
        _lmi(["--b", "1", "--proof-gains", "--a", "1"], "--a/--k"),
        _lmi(["--b", "1"], "--a/--k"),
        _lmi(["--b", "1e-6", "--proof-gains"], "--mu",  # μ makes γ̄_λ underflow, not b
             base=["lmi32", "--n", "100", "--leaders", "1", "--mu", "1e-300", "--T", "1e6"]),
    ]
    for grid in ("1", str(10 ** 6), "1e3"):
        C.append(Case(f"gain-map --grid {grid}", "gain-map",
                      ["gain-map", "s.yaml", "-o", "out", "--grid", grid], "--grid",
                      {"s.yaml": paper()}, in_process=True))
    for workers in (str(10 ** 6), "1.5", "inf"):
        C.append(Case(f"sweep --workers {workers}", "range",
                      ["sweep", "c.yaml", "-o", "out", "--workers", workers], "--workers",
                      {"s.yaml": paper(), "c.yaml": _campaign()}, in_process=True))
    return C


def _monitoring(**fields):
    d = paper()
    d["monitoring"] = {"until": 1000.0, **fields}
    return d


def size_cases() -> list:
    C = []
    same = _monitoring(period=1e-6)
    for v in same["vehicles"]:
        v["intercept_time"] = 100.0
    C.append(scenario_case("monitoring.period 1e-6 (3·10⁹ intercepts)", "size", None, same,
                           needle="monitoring.period"))
    C.append(scenario_case("run monitoring.period 1e-6", "size", None, same,
                           needle="monitoring.period", command="run", extra=["--no-figures"]))
    C.append(scenario_case("monitoring.check_period beyond lead", "size", None,
                           _monitoring(check_period=30.0), needle="monitoring.check_period"))
    C.append(scenario_case("monitoring.check_period longer than the mission", "size", None,
                           _monitoring(check_period=5000.0), needle="monitoring.check_period"))
    C.append(scenario_case("monitoring.check_period 1e-3 for 1100 s", "size", None,
                           _monitoring(check_period=1e-3), needle="monitoring.check_period"))
    for c in C:
        c.in_process = True
    lin = lambda field, spec: _campaign(parameters=[dict(field=field, **spec)])  # noqa: E731
    C += [
        sweep_case("campaign monitoring.* on a base without monitoring", "campaign",
                   lin("monitoring.until", {"values": [700.0]}), "parameters[0].field"),
        sweep_case("campaign 10⁵-point grid, the last value invalid", "campaign",
                   lin("network.dropout_probability", {"linspace": [0.0, 1.0, 10 ** 5]}),
                   "parameters[0]"),
    ]
    for c in C[-2:]:
        c.in_process = True
    # Long values: 2 MiB by hand (PyYAML reads them for seconds), 20 kB in process.
    for size, text, in_process in (("2 MiB", BIG, False), ("20 kB", LONG, True)):
        named = mutated(["network", "schedule"], [{"duration": 1.0, "edges": [["uav1", text]]}])
        for case in (
                sweep_case(f"campaign field name of {size}", "message",
                           lin(text, {"values": [1.0]}), "parameters[0].field"),
                sweep_case(f"campaign fixed key of {size}", "message",
                           _campaign(fixed={text: 1.0}), "fixed"),
                scenario_case(f"edge naming a vehicle of {size}", "message", None, named,
                              needle="network.schedule[0].edges[0]"),
                scenario_case(f"t_f a string of {size}", "message", ["t_f"], text),
                scenario_case(f"vehicle name of {size} with a newline", "message",
                              ["vehicles", 0, "name"], text + "\n")):
            case.in_process = in_process
            C.append(case)
    return C


def issue24_cases() -> list:
    """The cases of issue 24 (all of them end before any heavy work)."""
    return plan_file_cases() + mission_log_cases() + option_cases() + size_cases()


def _delayed(delay, **network):
    d = paper()
    d["network"].update(network)
    d["network"]["delay"] = delay
    return d


def _monitored(**fields):
    d = _monitoring(until=600.0)
    d["monitoring"].update(fields)
    return d


def _replan_record(**fields):
    """A mission.json whose replanning records are ``fields`` (one dict per record)."""
    import json as _json
    records = [dict({"time": 10.0, "trigger": "window", "plan": 1, "switch_time": 10.5,
                     "outcome": "switched"}, **r) for r in fields.get("records", [{}])]
    for r in records:
        for k in [k for k, v in r.items() if v is _DROP]:
            del r[k]
    return _json.dumps({"replanning": {"records": records}}).encode()


_DROP = object()


def issue36_cases() -> list:
    """The cases of issue 36: the newest surfaces (delays, reassignment, prediction, pace
    laws, solvers, log arrays, replan records) and work bounded by its product. Every case
    but the solver's iteration limit ends in validation or reading (in process too)."""
    C = []
    sc = scenario_case
    delay = [
        ("seconds -1", {"seconds": -1.0}, "network.delay.seconds"),
        ("seconds 11", {"seconds": 11.0}, "network.delay.seconds"),
        ("seconds NaN", {"seconds": float("nan")}, "network.delay.seconds"),
        ("seconds text", {"seconds": "soon"}, "network.delay.seconds"),
        ("max -0.5", {"max": -0.5}, "network.delay.max"),
        ("max inf", {"max": float("inf")}, "network.delay.max"),
        ("max 20", {"max": 20.0}, "network.delay.max"),
        ("max and seconds", {"max": 1.0, "seconds": 1.0}, "network.delay.max"),
        ("distribution gaussian", {"max": 1.0, "distribution": "gaussian"},
         "network.delay.distribution"),
        ("distribution without max", {"distribution": "uniform"},
         "network.delay.distribution"),
        ("mean without max", {"mean": 1.0}, "network.delay.mean"),
        ("exponential without mean", {"max": 1.0, "distribution": "exponential"},
         "network.delay.mean"),
        ("mean 0", {"max": 1.0, "distribution": "exponential", "mean": 0.0},
         "network.delay.mean"),
        ("mean of a uniform delay", {"max": 1.0, "mean": 0.5}, "network.delay.mean"),
        ("unknown key", {"seconds": 1.0, "jitter": 0.1}, "network.delay.jitter"),
        ("a list", [1.0], "network.delay"),
    ]
    for name, value, needle in delay:
        C.append(sc(f"delay {name}", "delay", None, _delayed(value), needle=needle))
    work = [  # each factor within its bound, the product not (issue 36)
        ("constant 10 s on a 10⁴ Hz network", {"seconds": 10.0}, {"rate": 1e4}, 10.0, 3,
         "network.delay.seconds"),
        ("random 10 s on a 1000 Hz network of 2", {"max": 10.0}, {"rate": 1000.0}, 100.0, 2,
         "network.delay.max"),
        ("continuous constant 10 s at 1000 Hz", {"seconds": 10.0},
         {"rate": 1000.0, "delivery": "continuous"}, 20.0, 3, "network.delay.seconds"),
        ("continuous random 1 s at 1000 Hz", {"max": 1.0},
         {"rate": 1000.0, "delivery": "continuous"}, 100.0, 3, "network.delay.max"),
    ]
    for name, value, network, t_final, n, needle in work:
        d = _delayed(value, **network)
        d["t_final"] = t_final
        if n == 2:
            d["vehicles"] = d["vehicles"][1:]
        for command in ("plan", "run"):
            C.append(sc(f"{command} work: {name}", "work", None, d, needle=needle,
                        command=command, extra=["--no-figures"] if command == "run" else []))
    leaders = paper()
    for i, v in enumerate(leaders["vehicles"]):
        v["leader"] = i < 2
    leaders["target"]["sensor_rate"] = 5000.0
    leaders["t_final"] = 150.0
    C.append(sc("work: sensor samples × 2 leaders", "work", None, leaders,
                needle="target.sensor_rate"))
    C.append(sc("network.delivery instant", "delay", ["network", "delivery"], "instant"))
    monitoring = [
        ("reassign maybe", "reassign", "maybe", "reassignment"),
        ("reassign a list", "reassign", [True], "reassignment"),
        ("relax_weight 0", "relax_weight", 0.0, "reassignment"),
        ("relax_weight -1", "relax_weight", -1.0, "reassignment"),
        ("relax_weight 1e10", "relax_weight", 1e10, "reassignment"),
        ("relax_heading_weight NaN", "relax_heading_weight", float("nan"), "reassignment"),
        ("relax text", "relax", "soft", "reassignment"),
        ("skip_after_failure 3", "skip_after_failure", 3, "reassignment"),
        ("accept_stalled a list", "accept_stalled", [1], "reassignment"),
        ("max_segments 0", "max_segments", 0, "reassignment"),
        ("segments 20 > max_segments", "segments", 20, "reassignment"),
        ("repeat_heading back", "repeat_heading", "back", "reassignment"),
        ("lead 200 ≥ t_f", "lead", 200.0, "reassignment"),
        ("until 100 < t_f", "until", 100.0, "reassignment"),
        ("max_duration 10 < t_f", "max_duration", 10.0, "reassignment"),
        ("rate_window 1e-9", "rate_window", 1e-9, "prediction"),
        ("rate_window 0", "rate_window", 0.0, "prediction"),
        ("rate_window -1", "rate_window", -1.0, "prediction"),
        ("rate_window NaN", "rate_window", float("nan"), "prediction"),
        ("rate_window a string", "rate_window", "4 s", "prediction"),
        ("min_rate 1e-300", "min_rate", 1e-300, "prediction"),
        ("min_rate 0", "min_rate", 0.0, "prediction"),
        ("min_rate 1.5", "min_rate", 1.5, "prediction"),
        ("max_rate 11", "max_rate", 11.0, "prediction"),
        ("drift 0", "drift", 0.0, "prediction"),
        ("drift_share 1.5", "drift_share", 1.5, "prediction"),
        ("drift_sigmas -1", "drift_sigmas", -1.0, "prediction"),
        ("drift_sigmas 1e3", "drift_sigmas", 1e3, "prediction"),
    ]
    for name, key, value, family in monitoring:
        C.append(sc(f"monitoring.{name}", family, None, _monitored(**{key: value}),
                    needle=f"monitoring.{key}"))
    C.append(sc("monitoring.triggers [drift]", "reassignment", None,
                _monitored(triggers=["drift"]), needle="monitoring.triggers[0]"))
    C.append(sc("monitoring.triggers none", "reassignment", None, _monitored(triggers=[]),
                needle="monitoring.triggers"))
    C.append(sc("monitoring.max_rate below min_rate", "prediction", None,
                _monitored(min_rate=0.5, max_rate=1.0 - 0.6), needle="monitoring.max_rate"))
    C.append(sc("run monitoring.rate_window 1e-9", "prediction", None,
                _monitored(rate_window=1e-9), needle="monitoring.rate_window",
                command="run", extra=["--no-figures"]))
    C.append(sc("run monitoring.min_rate 1e-300", "prediction", None,
                _monitored(min_rate=1e-300), needle="monitoring.min_rate", command="run",
                extra=["--no-figures"]))
    C.append(sc("work: the rate fit of a 10⁶ s window at 100 checks/s", "work", None,
                _monitored(rate_window=1e6, check_period=0.01), needle="monitoring.rate_window"))
    pace = [("pace_law smooth", "pace_law", "smooth"), ("pace_bandwidth 0", "pace_bandwidth", 0.0),
            ("pace_bandwidth inf", "pace_bandwidth", float("inf")),
            ("gamma_dot_d_max 1", "gamma_dot_d_max", 1.0), ("kp -1", "kp", -1.0),
            ("ki NaN", "ki", float("nan")), ("pace_law a number", "pace_law", 2)]
    for name, key, value in pace:
        C.append(sc(f"coordination.{name}", "pace law", ["coordination", key], value))
    solver = [("solver cplex", "solver", "cplex"), ("ipopt_memory 0", "ipopt_memory", 0),
              ("ipopt_memory 1e4", "ipopt_memory", 10 ** 4),
              ("optimality_tolerance 0", "optimality_tolerance", 0.0),
              ("optimality_tolerance 2", "optimality_tolerance", 2.0),
              ("max_iterations 0", "max_iterations", 0),
              ("intercept_aim 0", "intercept_aim", 0.0),
              ("intercept_weight -1", "intercept_weight", -1.0)]
    for name, key, value in solver:
        C.append(sc(f"planner.{name}", "solver", ["planner", key], value))
    ipopt = mutated(["planner", "solver"], "ipopt_drake")
    ipopt["planner"]["max_iterations"] = 1
    C.append(sc("ipopt_drake stopped after 1 iteration", "solver", None, ipopt,
                needle="planner"))  # one line: Drake's WARNING kept off stderr
    log = [
        ("pace_state of 7 columns", {"pace_state": lambda arr: np.zeros((arr["t"].size, 7))},
         "pace_state"),
        ("pace_state of 4 columns", {"pace_state": lambda arr: np.zeros((arr["t"].size, 4))},
         "pace_state"),
        ("pace_state NaN", {"pace_state": lambda arr: np.full((arr["t"].size, 1), np.nan)},
         "pace_state"),
        ("pace_state 1-d", {"pace_state": lambda arr: np.zeros(arr["t"].size)}, "pace_state"),
        ("target_time (K, 2)", {"target_time": lambda arr: np.zeros((arr["t"].size, 2))},
         "target_time"),
        ("target_time inf", {"target_time": lambda arr: np.full((arr["t"].size, 3), np.inf)},
         "target_time"),
        ("warp (K, 4)", {"warp": lambda arr: np.zeros((arr["t"].size, 4))}, "warp"),
        ("reference text", {"reference": lambda arr: np.zeros((arr["t"].size, 18)).astype(str)},
         "reference"),
    ]
    for name, changes, needle in log:
        C.append(_log_case(f"log {name}", "log array", changes, needle))
    records = [
        ("without switch_time", [{"switch_time": _DROP}], "replanning.records[0].switch_time"),
        ("switch_time null", [{"switch_time": None}], "replanning.records[0].switch_time"),
        ("without trigger", [{"trigger": _DROP}], "replanning.records[0].trigger"),
        ("switch_time soon", [{"switch_time": "soon"}], "replanning.records[0].switch_time"),
        ("switch_time -5", [{"switch_time": -5.0}], "replanning.records[0].switch_time"),
        ("switch_time 1e300", [{"switch_time": 1e300}], "replanning.records[0].switch_time"),
        ("time later", [{"time": "later"}], "replanning.records[0].time"),
        ("outcome 5", [{"outcome": 5}], "replanning.records[0].outcome"),
        ("trigger 3", [{"trigger": 3}], "replanning.records[0].trigger"),
        ("the second broken", [{}, {"switch_time": _DROP}], "replanning.records[1].switch_time"),
    ]
    for name, recs, needle in records:
        C.append(_log_case(f"replan record {name}", "replan record", {}, needle,
                           record=_replan_record(records=recs)))
    lin = lambda **c: _campaign(**c)  # noqa: E731
    C += [
        sweep_case("campaign fixed_choices on a number field", "campaign",
                   lin(fixed_choices={"network.rate": "fast"}), "fixed_choices.network.rate"),
        sweep_case("campaign fixed_choices on no field", "campaign",
                   lin(fixed_choices={"network.bogus": "x"}), "fixed_choices.network.bogus"),
        sweep_case("campaign fixed_choices of a distribution unknown", "campaign",
                   lin(fixed={"network.delay.max": 1.0},
                       fixed_choices={"network.delay.distribution": "gaussian"}),
                   "fixed_choices: network.delay.distribution"),
        sweep_case("campaign fixed work: 10 s delay at 10⁴ Hz", "work",
                   lin(fixed={"network.delay.seconds": 10.0, "network.rate": 1e4,
                              "t_final": 10.0}), "network.delay.seconds"),
    ]
    for c in C:
        c.in_process = c.name != "ipopt_drake stopped after 1 iteration"
    return C


def _peak_rss_mb(pid: int, last: float) -> float:
    """VmHWM of a running process [MB] (``last`` when it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return max(last, int(line.split()[1]) / 1024)
    except (OSError, ValueError, IndexError):
        pass
    return last


def _cpu_seconds(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def run_case(case: Case, python: str, env: dict) -> dict:
    with tempfile.TemporaryDirectory(prefix="probe_") as tmp:
        d = Path(tmp)
        write_files(d, case.files)
        before = snapshot(d)
        start = time.perf_counter()
        proc = subprocess.Popen([python, "-m", "drake_mon.cli", *case.argv], cwd=d, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        peak = 0.0
        if case.interrupt_after is not None:
            while proc.poll() is None and _cpu_seconds(proc.pid) < case.interrupt_after:
                time.sleep(0.02)
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        watching = [True]

        def watch():  # the peak memory, sampled until the process ends
            nonlocal peak
            while watching[0] and proc.poll() is None:
                peak = _peak_rss_mb(proc.pid, peak)
                time.sleep(0.05)

        import threading
        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        try:
            out, err = proc.communicate(timeout=TIMEOUT)
            hang = False
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            hang = True
        watching[0] = False
        watcher.join()
        seconds = time.perf_counter() - start
        after = snapshot(d)
    err = err.decode(errors="replace")
    lines = err.strip().splitlines()
    problems = []
    if hang:
        problems.append(f"no end after {TIMEOUT:.0f} s")
    elif proc.returncode != case.exit_status:
        problems.append(f"exit {proc.returncode}")
    if "Traceback" in err:
        problems.append("traceback")
    if len(lines) != 1 and not (case.progress and lines):
        problems.append(f"{len(lines)} stderr lines")
    head = "drake-mon: interrupted" if case.exit_status == 130 else "drake-mon: error: "
    if not lines or not lines[-1].startswith(head):
        problems.append("not the one-line form")
    if case.needle not in err:
        problems.append(f"does not name {case.needle[:60]!r}")
    if lines and len(lines[-1]) > MAX_LINE:
        problems.append(f"a line of {len(lines[-1])} characters")
    if peak > MAX_RSS_MB:
        problems.append(f"peak memory {peak:.0f} MB")
    changed = sorted(k for k in set(before) | set(after)
                     if before.get(k) != after.get(k) and not k.startswith("out/runs")
                     and not (not case.expect_output_absent and k.startswith("out")))
    if case.no_runs and any(k.startswith("out/runs/run_") for k in after):
        problems.append("recorded runs")
    damaged = [k for k in before if before[k] != after.get(k)]
    if damaged:
        problems.append(f"damaged {damaged}")
    elif changed:
        problems.append(f"wrote {changed[:3]}")
    return {"name": case.name, "family": case.family, "ok": not problems,
            "problems": problems, "stderr": err, "seconds": seconds,
            "exit": proc.returncode, "peak_mb": peak}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default="")
    ap.add_argument("--issue24", action="store_true", help="only the cases of issue 24")
    ap.add_argument("--issue36", action="store_true", help="only the cases of issue 36")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--source", help="a source tree to put first on PYTHONPATH")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--show", action="store_true", help="print every case's last stderr line")
    args = ap.parse_args(argv)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONWARNINGS="default")
    if args.source:
        env["PYTHONPATH"] = str(Path(args.source).resolve())
    pool = (issue24_cases() if args.issue24 else issue36_cases() if args.issue36
            else cases())
    selected = [c for c in pool if args.only in c.name]
    with cf.ThreadPoolExecutor(args.jobs) as ex:
        results = list(ex.map(lambda c: run_case(c, args.python, env), selected))
    by_family = {}
    for r in results:
        fam = by_family.setdefault(r["family"], [0, 0])
        fam[0] += r["ok"]
        fam[1] += 1
        if not r["ok"]:
            print(f"FAIL {r['name']}: {', '.join(r['problems'])} ({r['seconds']:.1f} s)")
            if args.verbose:
                tail = r["stderr"].strip().splitlines()[-3:]
                for line in tail:
                    print(f"    | {line[:200]}")
    if args.show:
        for r in results:
            last = (r["stderr"].strip().splitlines() or [""])[-1]
            print(f"{'ok  ' if r['ok'] else 'FAIL'} {r['name'][:40]:40s} {r['exit']:>3} {last[:170]}")
    for fam, (ok, n) in sorted(by_family.items()):
        print(f"  {fam}: {ok}/{n}")
    passed = sum(r["ok"] for r in results)
    if results:
        seconds = sorted(r["seconds"] for r in results)
        peaks = sorted(r["peak_mb"] for r in results)
        print(f"seconds per case: median {seconds[len(seconds) // 2]:.1f}, longest "
              f"{seconds[-1]:.1f}; peak memory: median {peaks[len(peaks) // 2]:.0f} MB, largest "
              f"{peaks[-1]:.0f} MB")
    print(f"{passed} of {len(results)} inputs end as promised "
          f"({len(results) - passed} do not)")
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
