"""Bad input of every family ends with one line naming the field, exit status 2 (130 for an
interrupt), no traceback and no files — checked on real ``drake-mon`` subprocesses — and
property-based mutations of the paper scenario validate, plan, or fail with one line."""

import math
import os
import signal
import subprocess
import sys
import warnings

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from drake_mon import cli
from drake_mon.util import interrupts
from drake_mon.util.errors import DrakeMonError, StageError, stage
from drake_mon.util.files import OutputDir, write_json
from drake_mon.scenario import parse_scenario

from cli_inputs import (PAPER_TEXT, ROOT, campaign, field_name, leaves, mutated, nan_plan,
                        offset_plan, paper, snapshot, write_files)

TIMEOUT = 300.0
"""Seconds a subprocess may take before it counts as hanging (generous for a loaded CI
machine; the failing cases end in about a second)."""

S = ("plan", "s.yaml", "-o", "out")
RUN = ("run", "s.yaml", "-o", "out", "--no-figures")
SWEEP = ("sweep", "c.yaml", "-o", "out", "--workers", "0")

# id: (family, argv, files, the field path the line must name)
CASES = {
    "nan_t_f": ("non-finite", S, {"s.yaml": mutated(["t_f"], math.nan)}, "t_f"),
    "inf_heading": ("non-finite", S,
                    {"s.yaml": mutated(["vehicles", 0, "initial_heading"], math.inf)},
                    "vehicles[0].initial_heading"),
    "nan_initial_offset_never_flies": (
        "non-finite", RUN,
        {"s.yaml": mutated(["vehicles", 0, "initial_pose_offset"], [math.nan, 0.0, 0.0])},
        "vehicles[0].initial_pose_offset[0]"),
    "nan_plan_file": ("non-finite", RUN + ("--plan", "plan.npz"),
                      {"s.yaml": paper(), "plan.npz": nan_plan}, "plan.npz"),
    "overflow_t_f": ("overflow", S, {"s.yaml": mutated(["t_f"], 1e308)}, "t_f"),
    "fault_of_an_unknown_vehicle": ("wrong value", RUN, {"s.yaml": mutated(
        ["faults"], [{"vehicle": "uav9", "at": 60.0, "kind": "lost"}])}, "faults[0].vehicle"),
    "fault_beyond_the_mission": ("wrong value", RUN, {"s.yaml": mutated(
        ["faults"], [{"vehicle": "uav2", "at": 1e5, "kind": "lost"}])}, "faults[0].at"),
    "faults_that_leave_no_vehicle": ("wrong value", RUN, {"s.yaml": mutated(
        ["faults"], [{"vehicle": v, "at": 60.0, "kind": "lost"}
                     for v in ("uav1", "uav2", "uav3")])}, "faults[2].vehicle"),
    "fault_of_an_unknown_kind": ("wrong value", RUN, {"s.yaml": mutated(
        ["faults"], [{"vehicle": "uav2", "at": 60.0, "kind": "tired"}])}, "faults[0].kind"),
    "sensor_lost_without_a_sensor": ("wrong value", RUN, {"s.yaml": mutated(
        ["faults"], [{"vehicle": "uav1", "at": 60.0, "kind": "sensor_lost"}])},
        "faults[0].kind"),
    "negative_delay": ("wrong value", RUN, {"s.yaml": mutated(["network", "delay"],
                                                             {"seconds": -0.1})},
                       "network.delay.seconds"),
    "delay_beyond_limit": ("wrong value", RUN, {"s.yaml": mutated(["network", "delay"],
                                                                 {"seconds": 60.0})},
                           "network.delay.seconds"),
    "delay_as_a_number": ("wrong type", RUN, {"s.yaml": mutated(["network", "delay"], 0.3)},
                          "network.delay"),
    "random_delay_unknown_distribution": (
        "wrong value", RUN, {"s.yaml": mutated(["network", "delay"],
                                               {"max": 0.3, "distribution": "gaussian"})},
        "network.delay.distribution"),
    "random_delay_negative_max": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"max": -0.1})}, "network.delay.max"),
    "random_delay_beyond_limit": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"max": 60.0})}, "network.delay.max"),
    "delay_both_seconds_and_max": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"seconds": 0.2, "max": 0.3})}, "network.delay.max"),
    "exponential_delay_without_mean": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"max": 0.5, "distribution": "exponential"})},
        "network.delay.mean"),
    "uniform_delay_with_a_mean": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"max": 0.5, "mean": 0.1})}, "network.delay.mean"),
    "exponential_delay_negative_mean": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"max": 0.5, "distribution": "exponential", "mean": -0.1})},
        "network.delay.mean"),
    "delay_distribution_without_max": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delay"], {"distribution": "uniform"})}, "network.delay.distribution"),
    "random_delay_continuous_too_large_to_replay": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "delivery"], "continuous", mutated(["network", "rate"], 1000.0, mutated(
            ["network", "delay"], {"max": 10.0})))}, "network.delay.max"),
    "random_delay_too_large_to_replay": ("wrong value", RUN, {"s.yaml": mutated(
        ["network", "rate"], 1000.0, mutated(["network", "delay"], {"max": 10.0}))},
        "network.delay.max"),
    "monitoring_until_before_t_f": ("wrong value", RUN, {"s.yaml": mutated(
        ["monitoring"], {"until": 100.0, "triggers": ["window"]})}, "monitoring.until"),
    "overflow_omega_max": ("overflow", S, {"s.yaml": mutated(["limits", "omega_max"], 1e308)},
                           "limits.omega_max"),
    "overflow_seed": ("overflow", RUN, {"s.yaml": mutated(["random_seed"], 2 ** 70)},
                      "random_seed"),
    "overflow_seed_option": ("overflow", RUN + ("--seed", str(2 ** 70)), {"s.yaml": paper()},
                             "--seed"),
    "type_degree": ("wrong type", S, {"s.yaml": mutated(["planner", "degree"], "seven")},
                    "planner.degree"),
    "type_vehicles_mapping": ("wrong type", S, {"s.yaml": mutated(["vehicles"], {"a": 1})},
                              "vehicles"),
    "type_string_for_number_in_list": (
        "wrong type", S, {"s.yaml": mutated(["vehicles", 2, "initial_position"], [0, "x"])},
        "vehicles[2].initial_position[1]"),
    "empty_file": ("wrong type", S, {"s.yaml": ""}, "s.yaml"),
    "unknown_key_at_depth": (
        "unknown key", S,
        {"s.yaml": mutated(["target", "path", "segments", 2, "twist"], 0.1)},
        "target.path.segments[2].twist"),
    "unknown_simulator_key": ("unknown key", RUN,
                              {"s.yaml": mutated(["simulator", "step"], 0.1)}, "simulator.step"),
    "unknown_campaign_key_at_depth": (
        "unknown key", SWEEP,
        {"s.yaml": paper(), "c.yaml": campaign(parameters=[
            {"field": "network.rate", "values": [5.0], "distribtion": "grid"}])},
        "parameters[0].distribtion"),
    "utf16_scenario": ("encoding", S, {"s.yaml": PAPER_TEXT.encode("utf-16")}, "s.yaml"),
    "random_bytes_diagram": (
        "encoding", ("diagram", "s.yaml", "-o", "out.svg"),
        {"s.yaml": bytes(np.random.default_rng(1).integers(0, 256, 2000, dtype=np.uint8))},
        "s.yaml"),
    "latin1_campaign": ("encoding", SWEEP,
                        {"s.yaml": paper(), "c.yaml": "name: caf\xe9\nbase: s.yaml\n".encode(
                            "latin-1")}, "c.yaml"),
    "duplicate_key": ("duplicate key", S,
                      {"s.yaml": PAPER_TEXT.replace("t_f: 150.0", "t_f: 150.0\nt_f: 20.0")},
                      "t_f"),
    "duplicate_key_at_depth": (
        "duplicate key", S,
        {"s.yaml": PAPER_TEXT.replace("  v_max: 3.0", "  v_max: 3.0\n  v_max: 2.0")},
        "limits.v_max"),
    "simulator_zero_step_hangs_no_more": (
        "simulator", RUN, {"s.yaml": mutated(["simulator", "max_step_size"], 0.0)},
        "simulator.max_step_size"),
    "simulator_tiny_step": ("simulator", RUN,
                            {"s.yaml": mutated(["simulator", "max_step_size"], 1e-12)},
                            "simulator.max_step_size"),
    "simulator_unknown_scheme": (
        "simulator", RUN, {"s.yaml": mutated(["simulator", "integration_scheme"], "rk9")},
        "simulator.integration_scheme"),
    "simulator_negative_accuracy": ("simulator", RUN,
                                    {"s.yaml": mutated(["simulator", "accuracy"], -1.0)},
                                    "simulator.accuracy"),
    "huge_linspace": ("size", SWEEP, {"s.yaml": paper(), "c.yaml": campaign(parameters=[
        {"field": "network.dropout_probability", "linspace": [0.0, 0.5, 10 ** 9]}])},
        "parameters[0].linspace"),
    "huge_grid_product": ("size", SWEEP, {"s.yaml": paper(), "c.yaml": campaign(
        runs=1000, parameters=[
            {"field": "network.dropout_probability", "linspace": [0.0, 0.5, 1000]},
            {"field": "coordination.a", "linspace": [1.0, 2.0, 1000]}])}, "runs"),
    "huge_planner_segments": ("size", S, {"s.yaml": mutated(["planner", "segments"], 10 ** 9)},
                              "planner.segments"),
    "plan_output_is_a_file": ("output", ("plan", "s.yaml", "-o", "taken"),
                              {"s.yaml": paper(), "taken": "precious\n"}, "-o"),
    "run_output_is_a_file": ("output", ("run", "s.yaml", "-o", "taken"),
                             {"s.yaml": paper(), "taken": "precious\n"}, "-o"),
    "sweep_output_below_a_file": ("output", ("sweep", "c.yaml", "-o", "taken/out"),
                                  {"s.yaml": paper(), "c.yaml": campaign(),
                                   "taken": "precious\n"}, "-o"),
    "campaign_base_missing": ("file", SWEEP, {"c.yaml": campaign(base="nope.yaml")}, "base"),
    "plan_of_another_fleet": (
        "file", RUN + ("--plan", "plan.npz"),
        {"s.yaml": mutated(["vehicles"], paper()["vehicles"][1:]), "plan.npz": offset_plan},
        "plan.npz"),
    # Validation cannot see this one: RK2 at 0.05 s is unstable with b = 10⁴ (a valid gain);
    # the simulation stage names the suspects.
    "simulation_blows_up": ("stage", RUN + ("--plan", "plan.npz"),
                            {"s.yaml": mutated(["coordination", "b"], 1e4),
                             "plan.npz": offset_plan}, "simulator.max_step_size"),
}


def _env():
    return dict(os.environ, MPLBACKEND="Agg", PYTHONWARNINGS="default",
                PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _drake_mon(argv, cwd, prelude=""):
    """A real ``drake-mon`` process (``python -c`` with an optional prelude, then main)."""
    code = prelude + "import sys\nfrom drake_mon.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    return subprocess.Popen([sys.executable, "-c", code, *argv], cwd=cwd, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc):
    """stderr of ``proc`` once it ended; fails the test if it did not end in TIMEOUT s."""
    try:
        return proc.communicate(timeout=TIMEOUT)[1]
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"no end after {TIMEOUT:.0f} s")


def _assert_one_line(err: str, head: str, needle: str):
    lines = err.strip().splitlines()
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    assert lines[0].startswith(head), err
    assert needle in lines[0], err


def test_every_family_is_in_the_table():
    families = {family for family, *_ in CASES.values()}
    assert families >= {"non-finite", "overflow", "wrong type", "unknown key", "encoding",
                        "duplicate key", "simulator", "size", "output", "file", "stage"}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_one_line_exit_2_no_files(case, tmp_path):
    family, argv, files, needle = CASES[case]
    write_files(tmp_path, files)
    before = snapshot(tmp_path)
    proc = _drake_mon(argv, tmp_path)
    err = _finish(proc)
    assert proc.returncode == 2, err
    _assert_one_line(err, "drake-mon: error: ", needle)
    assert snapshot(tmp_path) == before  # nothing written, nothing damaged


# A profile hook that reports, on stdout, when the main thread calls into a C function of
# the given name (a solver's Solve, the Simulator's AdvanceTo): the test then sends SIGINT
# from outside while the process is inside it.
HOOK = """
import sys
def _watch(frame, event, arg, _name={name!r}):
    if event == "c_call" and getattr(arg, "__name__", "") == _name:
        sys.setprofile(None)
        print("inside", _name, flush=True)
sys.setprofile(_watch)
"""


@pytest.mark.parametrize("where, argv", [
    ("Solve", ("run", "s.yaml", "-o", "out")),
    ("AdvanceTo", ("run", "s.yaml", "-o", "out", "--plan", "plan.npz")),
])
def test_interrupt_in_the_solver_or_simulator_exit_130_no_files(where, argv, tmp_path):
    write_files(tmp_path, {"s.yaml": paper(), "plan.npz": offset_plan})
    before = snapshot(tmp_path)
    proc = _drake_mon(argv, tmp_path, prelude=HOOK.format(name=where))
    line = proc.stdout.readline()
    assert line.strip() == f"inside {where}", (line, proc.stderr.read())
    proc.send_signal(signal.SIGINT)
    err = _finish(proc)
    assert proc.returncode == 130, err
    _assert_one_line(err, "drake-mon: interrupted", "interrupted")
    assert snapshot(tmp_path) == before  # no output folder, no staging folder left


def test_an_interrupt_caught_by_a_callee_still_publishes_nothing(tmp_path):
    with interrupts.installed():
        with pytest.raises(KeyboardInterrupt):
            with OutputDir(tmp_path / "out") as out:
                write_json(out / "a.json", {"a": 1})
                try:
                    os.kill(os.getpid(), signal.SIGINT)  # as Drake does: caught, rewrapped
                except KeyboardInterrupt:
                    pass
        assert interrupts.pending()
    assert not interrupts.pending()
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_stage_names_itself_and_its_suspects():
    with pytest.raises(StageError) as e:
        with stage("simulation", "simulator.max_step_size"):
            raise RuntimeError("Integrator error:\n  step too small")
    assert str(e.value) == ("simulation: RuntimeError: Integrator error: step too small (most "
                            "likely at fault: simulator.max_step_size)")
    with pytest.raises(TypeError):  # a bug is not bad input
        with stage("simulation", "x"):
            raise TypeError("bug")


# ----------------------------------------------------------------------------------------
# Property-based: mutations of the paper scenario's numeric fields
# ----------------------------------------------------------------------------------------
LEAVES = [path for path, value in leaves(paper())
          if isinstance(value, (int, float)) and not isinstance(value, bool)]


HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-2 ** 80, max_value=2 ** 80),
    st.sampled_from([0, -1, 5e-324, 1e308, -1e308, "abc", "", None, True, [], {"a": 1}]))


def _not_a_finite_number(value) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return True
    return isinstance(value, float) and not math.isfinite(value)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(LEAVES), value=HOSTILE)
def test_one_hostile_number_is_valid_or_named(path, value):
    text = yaml.safe_dump(mutated(list(path), value), sort_keys=False, allow_unicode=True)
    try:
        parse_scenario(text)
    except DrakeMonError as e:
        assert "\n" not in str(e)
        if _not_a_finite_number(value):  # a type or finiteness error names this very field
            assert e.where == field_name(path), (e, value)
        return
    assert value is None or not _not_a_finite_number(value), value  # None: an Optional field


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(LEAVES), HOSTILE), min_size=2, max_size=4))
def test_several_hostile_numbers_raise_only_one_line_errors(mutations):
    d = paper()
    for path, value in mutations:
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    try:
        parse_scenario(yaml.safe_dump(d, sort_keys=False, allow_unicode=True))
    except DrakeMonError as e:
        assert "\n" not in str(e) and e.where


PLAUSIBLE = st.one_of(st.floats(min_value=0.25, max_value=4.0), st.just(-1.0), st.just(0.0))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(LEAVES), factor=PLAUSIBLE)
def test_a_scaled_field_plans_or_fails_with_one_line(path, factor, tmp_path_factory, capsys):
    node = paper()
    for key in path:
        node = node[key]
    value = node * factor
    if isinstance(node, int):
        value = int(round(value))
    d = mutated(list(path), value)
    d["planner"]["max_iterations"] = 3  # cheap: the guess, the program and a few iterations
    d["planner"]["dense_samples"] = 10 ** 4
    tmp = tmp_path_factory.mktemp("plan")
    (tmp / "s.yaml").write_text(yaml.safe_dump(d, sort_keys=False, allow_unicode=True))
    with warnings.catch_warnings(record=True) as caught:  # e.g. numpy's overflow warnings
        warnings.simplefilter("always")
        status = cli.main(["plan", str(tmp / "s.yaml"), "-o", str(tmp / "out")])
    err = capsys.readouterr().err
    assert status in (0, 2), err
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], caught
    if status == 0:
        assert sorted(p.name for p in (tmp / "out").iterdir()) == ["plan.json", "plan.npz"]
    else:
        _assert_one_line(err, "drake-mon: error: ", ":")
        assert not (tmp / "out").exists()


def test_a_sweep_interrupted_while_planning_records_no_run(tmp_path):
    # The interrupted plan comes back from the worker as an error ("... SNOPT costs and
    # constraints: KeyboardInterrupt"): recorded, it would be kept as every run's result.
    write_files(tmp_path, {"s.yaml": paper(), "c.yaml": campaign()})
    proc = _drake_mon(("sweep", "c.yaml", "-o", "out", "--workers", "0"), tmp_path,
                      prelude=HOOK.format(name="Solve"))
    assert proc.stdout.readline().strip() == "inside Solve", proc.stderr.read()
    proc.send_signal(signal.SIGINT)
    err = _finish(proc)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "drake-mon: interrupted"
    assert not list((tmp_path / "out" / "runs").glob("run_*")), "an interrupt was recorded"
