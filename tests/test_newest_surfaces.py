"""Issue 36: bad input on the newest surfaces, and valid input they refused or crashed on.

* The probe's cases of issue 36 (``tests/probe_bad_input.py``, :func:`issue36_cases`: delays,
  reassignment, prediction, pace laws, solvers, log arrays, replan records, campaigns, and
  work bounded by its product) run here through ``cli.main`` in this process: one line
  ``drake-mon: error: …`` naming the field, exit status 2, nothing written.
* Valid values that were refused by rounding (6 × 26.6 s = 159.60000000000002 s against
  t_f = 159.6 s; a speed ramp ending at 0.1 + 0.2 s) or crashed (``rate_window`` and
  ``min_rate`` at their new bounds) now pass; the work of a delayed network is counted
  before it is built; a campaign can set a text field its base leaves null, and each run of a
  choice-draw campaign is judged on its own draw.
"""

from __future__ import annotations

import json
import logging

import pytest
import yaml

from drake_mon import cli
from drake_mon.scenario import (MAX_DELAY_WORK, MAX_TIME, MIN_FIT_SENSOR_PERIODS,
                                parse_scenario)
from drake_mon.util import tolerance
from drake_mon.util.errors import ScenarioError

import probe_bad_input as probe
from cli_inputs import paper, snapshot, write_files
from test_bad_files import MAX_LINE

CASES = {c.name: c for c in probe.issue36_cases() if c.in_process}


def test_the_probe_holds_at_least_60_cases_of_issue_36_on_every_surface():
    cases = probe.issue36_cases()
    assert len(cases) >= 60
    assert {c.family for c in cases} >= {"delay", "reassignment", "prediction", "pace law",
                                         "solver", "log array", "replan record", "work",
                                         "campaign"}
    everything = {x.name for x in probe.cases()}  # the probe runs them with the others
    assert all(c.name in everything for c in cases)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_on_the_newest_surfaces_one_line_exit_2_nothing_written(
        name, tmp_path, monkeypatch, capsys):
    case = CASES[name]
    write_files(tmp_path, case.files)
    before = snapshot(tmp_path)
    monkeypatch.chdir(tmp_path)
    status = cli.main(list(case.argv))
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert status == 2, err
    assert lines and lines[-1].startswith("drake-mon: error: "), err[:2000]
    assert len(lines) == 1 or (case.argv[0] == "sweep" and
                               all(not x.startswith("drake-mon: error") for x in lines[:-1])), err
    assert case.needle in lines[-1], lines[-1]
    assert len(lines[-1]) <= MAX_LINE
    assert snapshot(tmp_path) == before
    assert out == ""


def test_drake_log_lines_are_kept_off_stderr_and_quoted_by_a_stage_error(capsys):
    from drake_mon.util import drake_log
    from drake_mon.util.errors import StageError

    drake = logging.getLogger("drake")
    drake_log.keep_drake_log()
    drake_log.clear()
    try:
        drake.info("Clarabel returns NumericalError")
        drake.warning("IPOPT terminated after exceeding the maximum iteration limit.")
        assert capsys.readouterr().err == ""
        assert cli._report(StageError("planning", "RuntimeError: no")) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == ["drake-mon: error: planning: RuntimeError: no (Drake: IPOPT terminated "
                       "after exceeding the maximum iteration limit.)"]
        cli._report(ScenarioError("t_f", "must be > 0, got -1"))  # not a stage: as it was
        assert capsys.readouterr().err.strip() == "drake-mon: error: t_f: must be > 0, got -1"
    finally:
        drake.removeHandler(drake_log._KEEPER)
        drake.propagate = True
        drake_log.clear()


# ----------------------------------------------------------------------------------------
# Times computed from user numbers: one tolerance (drake_mon.util.tolerance)
# ----------------------------------------------------------------------------------------
def _six_vehicles():
    d = paper()
    while len(d["vehicles"]) < 6:
        v = dict(d["vehicles"][-1], name=f"uav{len(d['vehicles']) + 1}", leader=False)
        x, y = v["initial_position"]
        v["initial_position"] = [x - 10.0 * len(d["vehicles"]), y + 5.0]
        d["vehicles"].append(v)
    for v in d["vehicles"]:
        v.pop("intercept_time", None)
    d["delta"], d["t_f"] = 26.6, 159.6
    return d


def test_six_vehicles_at_delta_26_6_intercept_at_t_f_159_6():
    assert 6 * 26.6 == 159.60000000000002 and 6 * 26.6 > 159.6  # the rounding at stake
    s = parse_scenario(yaml.safe_dump(_six_vehicles()))
    times = s.intercept_times()
    assert times[-1] == 159.6 == s.t_f  # the last intercept is t_f itself
    assert times[:-1] == [(i + 1) * 26.6 for i in range(5)]  # the others untouched


def test_six_vehicles_at_delta_26_6_plan(tmp_path, capsys):
    write_files(tmp_path, {"s.yaml": _six_vehicles()})
    assert cli.main(["plan", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "out")]) == 0
    import numpy as np
    times = np.load(tmp_path / "out" / "plan.npz")["intercept_times"]
    assert times[-1] == 159.6


def test_a_ramp_ending_at_point_one_plus_point_two_is_followed_at_point_three():
    d = paper()
    d["target"]["speed_changes"] = [{"time": 0.1, "speed": 1.2, "ramp": 0.2},
                                    {"time": 0.3, "speed": 1.0, "ramp": 1.0}]
    assert 0.1 + 0.2 > 0.3
    parse_scenario(yaml.safe_dump(d))
    d["target"]["speed_changes"][1]["time"] = 0.29  # a real overlap is still refused
    with pytest.raises(ScenarioError, match=r"target.speed_changes\[1\].time"):
        parse_scenario(yaml.safe_dump(d))


def test_an_intercept_beyond_t_f_by_more_than_the_tolerance_is_refused():
    d = paper()
    d["vehicles"][2]["intercept_time"] = 150.0 * (1 + 1e-6)
    with pytest.raises(ScenarioError, match=r"vehicles\[2\].intercept_time"):
        parse_scenario(yaml.safe_dump(d))
    d["vehicles"][2]["intercept_time"] = 150.0 * (1 + 1e-12)
    assert parse_scenario(yaml.safe_dump(d)).intercept_times()[2] == 150.0


def test_the_tolerance_functions():
    assert tolerance.le(159.60000000000002, 159.6) and not tolerance.le(159.7, 159.6)
    assert tolerance.ge(0.3, 0.1 + 0.2) and not tolerance.ge(0.29, 0.3)
    assert tolerance.same(1e6 * (1 + 1e-10), 1e6) and not tolerance.same(1.0, 1.0 + 1e-8)
    assert tolerance.floor_count(0.3, 0.1) == 3 and tolerance.ceil_count(0.3, 0.1) == 3
    assert tolerance.floor_count(0.35, 0.1) == 3 and tolerance.ceil_count(0.35, 0.1) == 4


# ----------------------------------------------------------------------------------------
# Bounds at which valid values crashed, and the work of a delayed network
# ----------------------------------------------------------------------------------------
def _monitored(**fields):
    d = paper()
    d["monitoring"] = {"until": 600.0, **fields}
    return d


def test_rate_window_at_two_sensor_periods_passes_and_below_is_refused_with_its_reason():
    shortest = MIN_FIT_SENSOR_PERIODS / paper()["target"]["sensor_rate"]
    parse_scenario(yaml.safe_dump(_monitored(rate_window=shortest)))
    with pytest.raises(ScenarioError, match="rate fit has no slope"):
        parse_scenario(yaml.safe_dump(_monitored(rate_window=shortest * 0.99)))
    # without the drift trigger the window is not used, and not bounded by the sensor
    parse_scenario(yaml.safe_dump(_monitored(rate_window=1e-9, drift=None)))


def test_min_rate_is_bounded_by_the_window_a_stopped_target_stretches():
    period = 150.0  # nΔ of the paper scenario
    parse_scenario(yaml.safe_dump(_monitored(min_rate=period / MAX_TIME)))
    with pytest.raises(ScenarioError, match=r"monitoring.min_rate: .*stretches a window"):
        parse_scenario(yaml.safe_dump(_monitored(min_rate=1e-300)))


def test_rate_fit_at_two_sensor_periods_has_a_slope():
    from drake_mon.replanning.prediction import RateFit

    fit = RateFit(0.2, 0.01)
    for k in range(5):
        for leader in range(3):  # three leaders sampling at the same times
            fit.add(leader, 0.1 * k, 0.5 * 0.1 * k)
    assert fit.estimate().rate == pytest.approx(0.5)


def _delayed(delay, t_final, rate, n=3, **network):
    d = paper()
    d["network"].update(rate=rate, delay=delay, **network)
    d["t_final"] = t_final
    if n == 2:
        d["vehicles"] = d["vehicles"][1:]
    return yaml.safe_dump(d)


@pytest.mark.parametrize("delay, t_final, rate, n, network, work", [
    # constant: updates × (⌊τ/h⌋ + 1) messages × (3n + 1) values
    ({"seconds": 10.0}, 10.0, 1e4, 3, {}, 1e5 * 100001 * 10),
    ({"seconds": 1.0}, 10.0, 1000.0, 3, {}, 1e4 * 1001 * 10),
    # random: receive ticks × 2n(n − 1) · 2n(M + 1)
    ({"max": 10.0}, 100.0, 1000.0, 2, {}, 1e5 * (2 * 2 * 1 * 2 * 2 * 10001)),
    ({"max": 1.0}, 10.0, 1000.0, 3, {}, 1e4 * (2 * 3 * 2 * 2 * 3 * 1001)),
    # continuous constant: sample ticks (q = 10 per update at 10 Hz) × its delay line
    ({"seconds": 1.0}, 10.0, 10.0, 3, {"delivery": "continuous"}, 1000 * 101 * 10),
])
def test_delay_work_is_the_product_of_its_factors(delay, t_final, rate, n, network, work):
    text = _delayed(delay, t_final, rate, n, **network)
    if work <= MAX_DELAY_WORK:
        assert parse_scenario(text).delay_work()[0] == pytest.approx(work)
    else:
        with pytest.raises(ScenarioError, match=r"network.delay.(seconds|max): the delayed "
                           r"network would cost .* value operations") as e:
            parse_scenario(text)
        assert f"{work:.3g}" in str(e.value)
        for factor in ("network.rate", "network.delay"):
            assert factor in str(e.value)


def test_shipped_scenarios_are_within_the_work_bounds():
    from drake_mon.scenario import load_scenario
    from cli_inputs import ROOT

    for path in sorted((ROOT / "diagrams").glob("*.yaml")):
        if not path.name.startswith("campaign"):
            assert load_scenario(path).delay_work()[0] <= MAX_DELAY_WORK


# ----------------------------------------------------------------------------------------
# Records trusted on read
# ----------------------------------------------------------------------------------------
def test_a_whole_replan_record_reads(tmp_path):
    from drake_mon.mission.files import read_mission_record

    (tmp_path / "mission.json").write_bytes(probe._replan_record(records=[
        {}, {"outcome": "failed", "switch_time": None, "trigger": "drift"}]))
    rec = read_mission_record(tmp_path)
    assert [r["outcome"] for r in rec["replanning"]["records"]] == ["switched", "failed"]


# ----------------------------------------------------------------------------------------
# Campaigns
# ----------------------------------------------------------------------------------------
def _sweep_files(tmp_path, campaign):
    write_files(tmp_path, {"s.yaml": paper(), "c.yaml": campaign})


def test_fixed_choices_sets_a_text_field_the_base_leaves_null(tmp_path, monkeypatch):
    from drake_mon.campaign.fields import base_scenario_dict
    from drake_mon.campaign.schema import load_campaign

    monkeypatch.chdir(tmp_path)
    _sweep_files(tmp_path, {"name": "c", "base": "s.yaml",
                            "fixed": {"network.delay.max": 0.5, "network.delay.mean": 0.2},
                            "fixed_choices": {"network.delay.distribution": "exponential"},
                            "parameters": [{"field": "coordination.a", "values": [1.75]}]})
    base = base_scenario_dict(load_campaign("c.yaml"))
    assert base["network"]["delay"] == {"seconds": 0.0, "max": 0.5,
                                        "distribution": "exponential", "mean": 0.2}
    assert paper()["network"].get("delay") is None  # the base left it unset


def test_each_run_of_a_choice_draw_is_judged_on_its_own_draw(tmp_path, monkeypatch, capsys):
    from drake_mon.campaign.runs import expand_runs
    from drake_mon.campaign.schema import load_campaign

    monkeypatch.chdir(tmp_path)
    c = {"name": "c", "base": "s.yaml", "runs": 6, "master_seed": 2,
         "fixed": {"t_final": 3.0},
         "parameters": [{"field": "network.delay.max", "distribution": "choice",
                         "values": [20.0, 1.0]}]}
    _sweep_files(tmp_path, c)
    draws = [r.params["network.delay.max"] for r in expand_runs(load_campaign("c.yaml"))]
    assert draws[0] == 20.0 and 1.0 in draws  # the first run of the plan key is invalid
    assert cli.main(["sweep", "c.yaml", "-o", "out", "--workers", "0"]) == 2
    for i, draw in enumerate(draws):
        record = json.loads((tmp_path / "out" / "runs" / f"run_{i:06d}.json").read_text())
        assert record["params"]["network.delay.max"] == draw
        if draw == 20.0:
            assert record["status"] == "error"
            assert record["error"] == ("ScenarioError: network.delay.max: must lie in [0, 10] "
                                       "s, got 20.0")
        else:
            assert record["status"] == "ok", record.get("error")
    capsys.readouterr()
