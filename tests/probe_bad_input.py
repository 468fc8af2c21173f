"""A hostile user's probe of the command line: ~180 malformed inputs to every subcommand.

Not part of the suite (run by hand; it takes a few minutes)::

    .venv/bin/python tests/probe_bad_input.py [--jobs 2] [--only NAME_PART] [-v]

Each case writes its input files into a fresh folder, runs ``python -m drake_mon.cli ...`` in a
subprocess and passes when the command ends as the README promises: exit status 2 (130 for
an interrupt), exactly one line on stderr of the form ``drake-mon: error: ...`` (or
``drake-mon: interrupted``) that names the field (the case's needle), no traceback, no new or
changed files in the output path, files already there intact, and an end within the timeout
(a hang fails). The summary line counts the passes; ``-v`` prints every failure's stderr.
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
from cli_inputs import (PAPER_TEXT, campaign as _campaign, field_name as _path_name,  # noqa: E402
                        mutated, nan_plan, offset_plan, paper, snapshot, write_files)

TIMEOUT = 60.0


class Case:
    def __init__(self, name, family, argv, needle, files=None, exit_status=2,
                 interrupt_after=None, expect_output_absent=True, progress=False,
                 no_runs=False):
        self.name, self.family, self.argv, self.needle = name, family, argv, needle
        self.files = files or {}            # name -> bytes | str | dict (YAML) | callable(dir)
        self.exit_status = exit_status
        self.interrupt_after = interrupt_after   # seconds of child CPU time before SIGINT
        self.expect_output_absent = expect_output_absent
        self.progress = progress  # a sweep's progress lines may come before the last line
        self.no_runs = no_runs  # a sweep that must not have recorded any run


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
    return C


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
        if case.interrupt_after is not None:
            while proc.poll() is None and _cpu_seconds(proc.pid) < case.interrupt_after:
                time.sleep(0.02)
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=TIMEOUT)
            hang = False
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            hang = True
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
        problems.append(f"does not name {case.needle!r}")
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
            "exit": proc.returncode}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default="")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--source", help="a source tree to put first on PYTHONPATH")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--show", action="store_true", help="print every case's last stderr line")
    args = ap.parse_args(argv)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONWARNINGS="default")
    if args.source:
        env["PYTHONPATH"] = str(Path(args.source).resolve())
    selected = [c for c in cases() if args.only in c.name]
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
    print(f"{passed} of {len(results)} inputs end as promised "
          f"({len(results) - passed} do not)")
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
