"""Issue 24: every file and argument drake_mon reads is checked like a scenario.

* The probe's cases of plan files, mission logs, their sidecars, command-line numbers, work
  bounds and long values (``tests/probe_bad_input.py``, ``in_process``) run here through
  ``cli.main`` in this process (a subprocess costs a Drake import each): one line
  ``drake-mon: error: …`` naming the file and field, exit status 2, nothing written, a line of
  bounded length.
* Each loader is fed files broken one field at a time, generated from a good file: every
  array removed, given another dtype, another number of dimensions, another size, a NaN;
  every rule of :mod:`drake_mon.planning.plan_file` and :func:`drake_mon.mission.log.check_log_arrays`
  names the array at fault.
* The plan-fit policy (refused), the bounded command-line types, the work counted before it
  is allocated, the campaign's in-place check (same verdict as validating each setting whole)
  and the clipped messages.
"""

import copy
import json
import math

import numpy as np
import pytest
import yaml

from drake_mon import cli
from drake_mon.util.errors import DrakeMonError, FileFormatError, ScenarioError
from drake_mon.mission.log import ARRAYS as LOG_ARRAYS, MONITORING_ARRAYS, check_log_arrays
from drake_mon.planning.plan import Plan
from drake_mon.planning.plan_file import check_plan_arrays, check_plan_fits, check_plan_sidecar

import probe_bad_input as probe
from cli_inputs import (PAPER, ROOT, campaign, good_log, good_plan, mutated, paper, snapshot,
                        write_files)

MAX_LINE = DrakeMonError.MAX_WHERE + DrakeMonError.MAX_MESSAGE + 40
"""Longest error line: the clipped field and message and "drake-mon: error: "."""

CASES = {c.name: c for c in probe.issue24_cases() if c.in_process}


def test_the_probe_holds_at_least_80_cases_of_issue_24_and_the_docs_count_them():
    assert len(probe.issue24_cases()) >= 80
    assert len(CASES) >= 80
    readme = " ".join((ROOT / "docs" / "development.md").read_text().split())
    assert f"feeds {len(probe.cases())} malformed inputs" in readme
    assert f"{len(probe.issue24_cases())} of them (issue 24)" in readme
    assert {c.family for c in CASES.values()} >= {
        "plan file", "plan sidecar", "plan fit", "mission log", "mission sidecar", "lmi32",
        "gain-map", "size", "campaign", "message"}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_file_or_option_one_line_exit_2_nothing_written(name, tmp_path, monkeypatch,
                                                            capsys):
    case = CASES[name]
    write_files(tmp_path, case.files)
    before = snapshot(tmp_path)
    monkeypatch.chdir(tmp_path)
    status = cli.main(list(case.argv))
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith("drake-mon: error: "), err[:2000]
    assert case.needle in lines[0], lines[0]
    assert len(lines[0]) <= MAX_LINE, len(lines[0])
    assert snapshot(tmp_path) == before  # nothing written, nothing damaged
    assert out == ""


# ----------------------------------------------------------------------------------------
# Loaders fed files broken one field at a time
# ----------------------------------------------------------------------------------------
def _variants(arrays):
    """(array name, how it is broken, the arrays) for each array of a good file: removed,
    as text, with one more dimension, with one item fewer along its first axis (0-d: a
    shape (2,)), and (for float arrays) with a NaN."""
    for name, a in arrays.items():
        def with_(value, name=name):
            out = {k: v.copy() for k, v in arrays.items()}
            if value is None:
                del out[name]
            else:
                out[name] = np.asarray(value)
            return out
        yield name, "missing", with_(None)
        if a.dtype.kind != "U":
            yield name, "text", with_(a.astype(str))
        yield name, "one more dimension", with_(a[None])
        yield name, "one item fewer" if a.ndim else "shape (2,)", with_(
            a[:-1] if a.ndim else np.stack([a, a]))
        if a.dtype.kind == "f" and a.size:
            bad = a.copy()
            bad.flat[a.size // 2] = math.nan
            yield name, "NaN", with_(bad)


NAN_ALLOWED = {"chi_I", "gamma_t", *MONITORING_ARRAYS} - {"pace_state"}
"""Arrays of a log where NaN is a value (followers' χ_I, the leaders' estimate before the
first sample)."""


def test_good_files_pass():
    check_plan_arrays(good_plan(), "plan.npz")
    assert isinstance(check_log_arrays(good_log(), "mission.npz"), dict)


@pytest.mark.parametrize("name, how, arrays", list(_variants(good_plan())),
                         ids=lambda v: v if isinstance(v, str) else "")
def test_plan_file_broken_in_one_field_is_refused_naming_it(name, how, arrays):
    with pytest.raises(FileFormatError) as e:
        check_plan_arrays(arrays, "d/plan.npz")
    assert name in str(e.value) and str(e.value).startswith("d/plan.npz"), str(e.value)
    assert "\n" not in str(e.value)


def test_plan_breaks_must_span_zero_to_t_f():
    arrays = good_plan()
    arrays["segment_breaks"] = arrays["segment_breaks"].copy()
    arrays["segment_breaks"][3], arrays["segment_breaks"][4] = arrays["segment_breaks"][4], \
        arrays["segment_breaks"][3]
    with pytest.raises(FileFormatError) as e:
        check_plan_arrays(arrays, "plan.npz")
    assert str(e.value).startswith("plan.npz: segment_breaks: must increase from 0 to 150 s, "
                                   "got ") and str(e.value).endswith("at index 4")
    arrays = good_plan()
    arrays["segment_breaks"] = arrays["segment_breaks"] / 10
    with pytest.raises(FileFormatError, match=r"segment_breaks: must increase from 0 to 150 "
                       r"s, got 15\.0 at index"):
        check_plan_arrays(arrays, "plan.npz")


@pytest.mark.parametrize("name, how, arrays", list(_variants(good_log())),
                         ids=lambda v: v if isinstance(v, str) else "")
def test_mission_log_broken_in_one_field_is_refused_naming_it(name, how, arrays):
    if how == "missing" and name == "pace_state":
        check_log_arrays(arrays, "mission.npz")  # optional: a log written before it existed
        return
    if how == "NaN" and name in NAN_ALLOWED:
        check_log_arrays(arrays, "mission.npz")  # a NaN there is a value
        return
    with pytest.raises(FileFormatError) as e:
        check_log_arrays(arrays, "d/mission.npz")
    text = str(e.value)
    assert text.startswith("d/mission.npz") and "\n" not in text
    # a missing K-array or one of another length can be named by the first array it
    # disagrees with; every other break names the array itself
    if how == "one item fewer" and name in ("t", "gamma"):
        assert "mission.npz: " in text
    else:
        assert name in text, text


def test_log_of_more_vehicles_in_gamma_names_the_disagreement():
    arrays = good_log()
    arrays["gamma"] = np.c_[arrays["gamma"], arrays["gamma"][:, :1]]
    with pytest.raises(FileFormatError, match=r"mission.npz: gamma_dot: must have shape "
                       r"\(K, n\) with n = 4 \(from gamma\), got 3 for n"):
        check_log_arrays(arrays, "mission.npz")


def test_all_arrays_of_the_log_are_checked():
    assert set(LOG_ARRAYS) | set(MONITORING_ARRAYS) >= set(good_log())


# ----------------------------------------------------------------------------------------
# Sidecars
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("meta, where", [
    ({"solver": 1}, "solver"), ({"solver_status": None, "report": []}, "report"),
    ({"report": {"margins": {"speed_min": "x"}}}, "report.margins.speed_min"),
    ({"report": {"worst": {"separation": 3}}}, "report.worst.separation"),
    ({"report": {"clusters": {}}}, "report.clusters"),
    ({"planning_key": ["a"]}, "planning_key"),
])
def test_plan_sidecar_keys_are_typed(meta, where):
    with pytest.raises(FileFormatError) as e:
        check_plan_sidecar(meta, "plan.json")
    assert e.value.where == f"plan.json: {where}"


def test_a_written_plan_sidecar_reads_back(tmp_path):
    from drake_mon.planning import load_plan, save_plan
    from drake_mon.scenario import load_scenario
    scenario = load_scenario(PAPER)
    plan = Plan.from_arrays(good_plan(), solver="offset", solver_status="ok")
    save_plan(plan, scenario, tmp_path)
    again = load_plan(tmp_path, scenario=scenario)
    assert again.solver == "offset" and again.solver_status == "ok"
    np.testing.assert_array_equal(again.control_points, plan.control_points)


# ----------------------------------------------------------------------------------------
# A valid plan that does not fit the scenario: refused
# ----------------------------------------------------------------------------------------
def _scenario(path=None, value=None):
    from drake_mon.scenario import parse_scenario
    return parse_scenario(yaml.safe_dump(mutated(path, value) if path else paper()))


@pytest.mark.parametrize("path, value, array", [
    (["t_f"], 200.0, "t_f"), (["limits", "v_max"], 2.9, "v_max"),
    (["limits", "v_min"], 0.9, "v_min"), (["limits", "omega_max"], 0.5, "omega_max"),
    (["d_safe"], 2.0, "d_safe"), (["planner", "epsilon"], 0.1, "epsilon"),
])
def test_a_plan_for_another_scenario_is_refused(path, value, array):
    plan = Plan.from_arrays(good_plan())
    check_plan_fits(plan, _scenario(), "plan.npz")  # its own scenario: flown
    with pytest.raises(FileFormatError) as e:
        check_plan_fits(plan, _scenario(path, value), "plan.npz")
    assert e.value.where == f"plan.npz: {array}"
    assert "plan it anew" in e.value.message


def test_a_plan_far_beyond_v_max_is_refused_and_one_within_the_slack_flown():
    from drake_mon.planning.plan_file import SPEED_SLACK
    arrays = good_plan()
    plan = Plan.from_arrays(arrays)
    scenario = _scenario()
    speed = np.linalg.norm(plan.evaluate(np.linspace(0, 150, 2001), derivative=1), axis=-1)
    top = speed.max()
    assert top <= scenario.limits.v_max * SPEED_SLACK
    check_plan_fits(plan, scenario, "plan.npz")
    within = dict(arrays, control_points=arrays["control_points"] * 1.05 *
                  scenario.limits.v_max / top)  # the fastest sample at 1.05 v_max: flown
    check_plan_fits(Plan.from_arrays(within), scenario, "plan.npz")
    # scaled about the origin so that the fastest sample is 1.5 v_max: refused
    factor = 1.5 * scenario.limits.v_max / top
    arrays["control_points"] = arrays["control_points"] * factor
    with pytest.raises(FileFormatError, match=r"plan.npz: control_points: vehicle uav\d flies "
                       r"at [\d.]+ m/s at t = [\d.]+ s, beyond 1.1 × limits.v_max = 3.3 m/s"):
        check_plan_fits(Plan.from_arrays(arrays), scenario, "plan.npz")


def test_a_warm_start_of_another_scenario_is_still_read(tmp_path):
    from drake_mon.planning import load_plan
    from drake_mon.util.files import write_npz
    arrays = good_plan()
    arrays["v_max"] = np.asarray(5.0)  # wider limits than the paper's: fine as a guess
    write_npz(tmp_path / "plan.npz", arrays)
    assert load_plan(tmp_path / "plan.npz").v_max == 5.0
    with pytest.raises(FileFormatError, match="v_max"):
        load_plan(tmp_path / "plan.npz", scenario=_scenario())


# ----------------------------------------------------------------------------------------
# Command-line numbers
# ----------------------------------------------------------------------------------------
def test_cli_time_bound_is_the_scenarios():
    from drake_mon.scenario import MAX_TIME
    assert cli.MAX_TIME == MAX_TIME


@pytest.mark.parametrize("kind, bounds, text, message", [
    (float, {"gt": 0, "le": 1}, "nan", "must be a finite number, got nan"),
    (float, {"gt": 0, "le": 1}, "1e400", "must be a finite number, got 1e400"),
    (float, {"gt": 0, "le": 1}, "0", "must lie in (0, 1], got 0"),
    (float, {"ge": 1e-9, "le": 1e4}, "1e-320", "must lie in [10⁻⁹, 10⁴], got 1e-320"),
    (int, {"ge": 2, "le": 100}, "1e3", "must be an integer, got '1e3'"),
    (int, {"ge": 2, "le": 100}, str(10 ** 400), "must lie in [2, 100], got " + "1" + "0" * 38
     + "…"),
    (float, {}, "x" * 5000, "must be a number, got '" + "x" * 39 + "…'"),
])
def test_bounded_option_types_read_numbers_like_scenario_fields(kind, bounds, text, message):
    import argparse
    with pytest.raises(argparse.ArgumentTypeError) as e:
        cli.bounded(kind, **bounds)(text)
    assert str(e.value) == message


def test_bounded_option_types_pass_good_numbers():
    assert cli.bounded(int, ge=0, le=10)("7") == 7
    assert cli.bounded(ge=1e-6, le=1e4)("2.5e-3") == 2.5e-3


def test_lmi32_refuses_gains_whose_rate_bound_underflows(capsys):
    # every number in range, γ̄_λ = μ r/(1 + rT)² below any float the SDP can use: μ is
    # what makes it so (with μ = 1 it is 1e-12), and the line names --mu
    argv = ["lmi32", "--n", "100", "--leaders", "1", "--mu", "1e-300", "--T", "1e6",
            "--proof-gains", "--b", "1e-6"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("drake-mon: error: --mu: γ̄_λ = ") and "not a positive finite" in err


# ----------------------------------------------------------------------------------------
# Work counted before it is allocated
# ----------------------------------------------------------------------------------------
def _monitoring(**fields):
    d = paper()
    d["monitoring"] = {"until": 1000.0, **fields}
    return d


def test_monitoring_intercepts_are_counted_before_they_are_scheduled():
    from drake_mon.scenario import MAX_INTERCEPTS, parse_scenario
    d = _monitoring(period=1e-6)
    for v in d["vehicles"]:
        v["intercept_time"] = 100.0
    with pytest.raises(ScenarioError) as e:
        parse_scenario(yaml.safe_dump(d))
    assert e.value.where == "monitoring.period"
    assert "would schedule 2.7e+09 intercepts" in e.value.message
    # at the limit: accepted (3 vehicles, (1000 − 100)/period + 1 each)
    d["monitoring"]["period"] = 900.0 / (MAX_INTERCEPTS / 3 - 1)
    parse_scenario(yaml.safe_dump(d))


@pytest.mark.parametrize("check_period, phrase", [
    (30.0, "must be ≤ monitoring.lead = 20 s"), (5000.0, "must be ≤ monitoring.lead"),
    (1e-3, "would check 1.45e+06 times in 1446 s")])
def test_monitoring_checks_are_counted_and_bounded_by_the_lead(check_period, phrase):
    from drake_mon.scenario import parse_scenario
    with pytest.raises(ScenarioError) as e:
        parse_scenario(yaml.safe_dump(_monitoring(check_period=check_period)))
    assert e.value.where == "monitoring.check_period" and phrase in e.value.message


def test_campaign_settings_checked_in_place_agree_with_validating_each_whole(tmp_path):
    """The in-place check (ChangeValidator) against a deep copy validated whole, for
    fields the scenario's top rules read (t_final, initial_gamma) and ones they do not."""
    from drake_mon.campaign.fields import expand_field, field_tokens, set_field
    from drake_mon.scenario import scenario_from_dict, scenario_to_dict
    from drake_mon.scenario.validation import ChangeValidator, validate
    base = scenario_from_dict(scenario_to_dict(_scenario()))
    data = scenario_to_dict(base)
    cases = [("t_final", [20.0, 4.9e4, 5.1e4, -1.0]),
             ("network.dropout_probability", [0.0, 0.99, 1.0, math.nan]),
             ("vehicles[*].initial_gamma", [0.0, 9e5, 2e6]),
             ("coordination.b", [1.0, 1e4, 2e4, 0.0]),
             ("simulator.max_step_size", [0.05, 1e-9, 0.0]),
             ("planner.segments", [6.0, 10 ** 5, 0.0])]
    for field, values in cases:
        paths = [field_tokens(p) for p in expand_field(data, field, field)]
        work = copy.deepcopy(base)
        checker = ChangeValidator(work)
        for value in values:
            whole = copy.deepcopy(base)
            try:
                for p in paths:
                    set_field(whole, p, value)
                validate(whole)
                expected = None
            except ScenarioError as e:
                expected = (e.where, e.message)
            old = [_get(work, p) for p in paths]
            try:
                def apply():
                    for p in paths:
                        set_field(work, p, value)
                checker.check(paths, apply)
                got = None
            except ScenarioError as e:
                got = (e.where, e.message)
            finally:
                for p, v in zip(paths, old):
                    set_field(work, p, v, exact=True)
            assert got == expected, (field, value)
        validate(work)  # undone


def _get(obj, tokens):
    from drake_mon.campaign.fields import get_field
    return get_field(obj, tokens)


def test_a_null_base_section_is_named(tmp_path):
    from drake_mon.campaign.schema import load_campaign
    write_files(tmp_path, {"s.yaml": paper(), "c.yaml": campaign(parameters=[
        {"field": "monitoring.until", "values": [700.0]}])})
    with pytest.raises(ScenarioError) as e:
        load_campaign(tmp_path / "c.yaml")
    assert e.value.where == "parameters[0].field"
    assert "the base scenario has no monitoring section (it is null)" in e.value.message


# ----------------------------------------------------------------------------------------
# Messages of bounded length
# ----------------------------------------------------------------------------------------
def test_long_fields_and_messages_are_clipped_in_the_middle():
    e = ScenarioError("a" * 1000, "must be " + "b" * 5000 + " got 3")
    assert len(e.where) == DrakeMonError.MAX_WHERE and "…" in e.where
    assert len(e.message) == DrakeMonError.MAX_MESSAGE and e.message.endswith(" got 3")
    short = ScenarioError("t_f", "must be > 0 s, got -1")
    assert str(short) == "t_f: must be > 0 s, got -1"


def test_sidecar_json_is_read_as_utf8_objects(tmp_path):
    from drake_mon.scenario.file_fields import sidecar
    (tmp_path / "a.json").write_bytes(json.dumps({"x": "é"}).encode())
    assert sidecar(tmp_path / "a.json") == {"x": "é"}
    (tmp_path / "b.json").write_bytes(b'"just a string"')
    with pytest.raises(FileFormatError, match="must be a JSON object .*, got a string"):
        sidecar(tmp_path / "b.json")
    (tmp_path / "c.json").write_bytes(b'{"x": "\xe9"}')
    with pytest.raises(FileFormatError, match="must be UTF-8 text .*, got byte 0xe9 at offset 7"):
        sidecar(tmp_path / "c.json")
