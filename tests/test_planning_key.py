"""What a plan depends on (drake_mon.planning.key) and its files (drake_mon.planning.io).

The key is checked against ``build_problem`` itself: every field of the scenario is changed in
turn; a field the key leaves out must leave Problem 1 unchanged, and a field the key holds
must change Problem 1 (or be a ``planner`` option, which the solver reads, or part of the
target's road, which is kept whole although the target drives only part of it by t_f).
"""

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from drake_mon.planning.io import load_plan, load_plan_for, save_plan, stored_planning_key
from drake_mon.planning.key import planning_inputs, planning_key
from drake_mon.planning.problem import build_problem
from drake_mon.planning.reference import offset_path_plan
from drake_mon.scenario import load_scenario, scenario_from_dict, scenario_to_dict

from cli_inputs import leaves

PAPER = "diagrams/paper_3uav.yaml"
PAPER_ABS = str(Path(__file__).resolve().parents[1] / PAPER)


def _changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value + 0.01 * (abs(value) + 1.0)
    return value + "_x"


def _set(scenario, path, value):
    """A copy of the typed ``scenario`` with the field at ``path`` set (not validated)."""
    out = copy.deepcopy(scenario)
    node = out
    for tok in path[:-1]:
        node = node[tok] if isinstance(tok, int) else getattr(node, tok)
    if isinstance(path[-1], int):
        node[path[-1]] = value
    else:
        setattr(node, path[-1], value)
    return out


def _same(a, b) -> bool:
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(_same(getattr(a, f.name), getattr(b, f.name))
                                          for f in dataclasses.fields(a))
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def _problem(scenario):
    try:
        return build_problem(scenario)
    except Exception as e:  # noqa: BLE001 - another outcome is another problem
        return repr(e)


def _name(path) -> str:
    return ".".join(str(t) for t in path)


def _check_every_field(scenario):
    """Asserts, for every field, key changed ⟺ Problem 1 changed (or a planner option);
    returns (names of fields in the key, names of fields outside it)."""
    base_key, base_problem = planning_key(scenario), build_problem(scenario)
    inside, outside = [], []
    for path, value in leaves(scenario_to_dict(scenario)):
        if path[0] == "simulator":
            continue  # Drake's SimulatorConfig: checked below as a whole
        other = _set(scenario, path, _changed(value))
        key_changed = planning_key(other) != base_key
        problem_changed = not _same(_problem(other), base_problem)
        if path[0] == "planner":
            assert key_changed, f"{_name(path)}: a planner option must change the key"
        elif path[:2] == ("target", "path") and key_changed:
            pass  # the whole road is in the key, though Problem 1 reads only the part driven
        else:
            assert key_changed == problem_changed, (
                f"{_name(path)}: key {'changed' if key_changed else 'unchanged'}, Problem 1 "
                f"{'changed' if problem_changed else 'unchanged'}")
        (inside if key_changed else outside).append(_name(path))
    return inside, outside


def test_the_key_holds_exactly_the_fields_problem_1_reads():
    scenario = load_scenario(PAPER)
    inside, outside = _check_every_field(scenario)
    assert len(inside) + len(outside) > 80
    for name in ("t_f", "d_safe", "delta", "random_seed", "limits.v_max", "limits.omega_max",
                 "target.nominal_speed", "target.path.heading", "vehicles.0.initial_position.0",
                 "vehicles.2.name", "coordination.gamma_dot_max", "planner.solver",
                 "planner.degree"):
        assert name in inside, name
    for name in ("name", "description", "log_rate", "coordination.a",
                 "coordination.b", "coordination.k", "coordination.kp", "coordination.ki",
                 "coordination.gamma_ddot_max", "coordination.gamma_dot_d_max",
                 "tracker.k_x", "network.rate", "network.dropout_probability",
                 "target.sensor_noise", "target.speed_changes.0.time",
                 "vehicles.0.initial_gamma", "vehicles.0.initial_pose_offset.2",
                 "vehicles.2.leader"):
        assert name in outside, name
    other = copy.deepcopy(scenario)
    other.simulator.max_step_size *= 2.0
    other.simulator.integration_scheme = "runge_kutta2"
    assert planning_key(other) == planning_key(scenario)


def test_given_intercepts_and_no_pace_margin_drop_delta_seed_and_gamma_dot_max():
    scenario = load_scenario(PAPER)
    for i, v in enumerate(scenario.vehicles):
        v.intercept_time = 40.0 * (i + 1)
        v.intercept_heading = 0.1 * i
    scenario.planner.pace_margin = False
    inside, outside = _check_every_field(scenario)
    for name in ("delta", "random_seed", "coordination.gamma_dot_max"):
        assert name in outside, name
    assert "vehicles.1.intercept_time" in inside and "planner.pace_margin" in inside


def test_key_of_plain_data_and_typed_scenario_agree():
    scenario = load_scenario(PAPER)
    data = scenario_to_dict(scenario)
    assert planning_key(data) == planning_key(scenario)
    assert planning_key(scenario_from_dict(data)) == planning_key(scenario)
    data["t_f"] = 150  # an integer is the same number
    assert planning_key(data) == planning_key(scenario)
    assert planning_inputs(data)["t_f"] == 150.0
    assert len(planning_key(data)) == 16 and int(planning_key(data), 16) >= 0


def test_plan_files_record_the_key_and_load_only_for_the_same_key(tmp_path):
    scenario = load_scenario(PAPER)
    p = offset_path_plan(scenario)
    npz = save_plan(p, scenario, tmp_path / "a")
    assert npz == tmp_path / "a" / "plan.npz"
    assert sorted(f.name for f in (tmp_path / "a").iterdir()) == ["plan.json", "plan.npz"]
    meta = json.loads((tmp_path / "a" / "plan.json").read_text())
    assert meta["planning_key"] == planning_key(scenario) == stored_planning_key(tmp_path / "a")
    assert meta["scenario"] == json.loads(json.dumps(scenario_to_dict(scenario)))
    assert meta["drake_mon_version"] and meta["arrays"] == list(p.ARRAYS)
    online = copy.deepcopy(scenario)
    online.coordination.a = 3.0
    online.vehicles[0].initial_gamma = 0.5
    again = load_plan_for(tmp_path / "a", online)
    assert again is not None
    np.testing.assert_array_equal(again.control_points, p.control_points)
    replanned = copy.deepcopy(scenario)
    replanned.limits.v_max = 3.2
    assert load_plan_for(tmp_path / "a", replanned) is None
    assert load_plan_for(tmp_path / "missing", scenario) is None
    # Plain data is written as given, with the same key.
    save_plan(p, scenario_to_dict(scenario), tmp_path / "b")
    assert stored_planning_key(tmp_path / "b" / "plan.npz") == planning_key(scenario)
    np.testing.assert_array_equal(load_plan(tmp_path / "b").control_points, p.control_points)


def test_a_plan_without_a_key_is_no_stored_plan(tmp_path):
    scenario = load_scenario(PAPER)
    save_plan(offset_path_plan(scenario), scenario, tmp_path)
    meta = json.loads((tmp_path / "plan.json").read_text())
    del meta["planning_key"]
    (tmp_path / "plan.json").write_text(json.dumps(meta))
    assert stored_planning_key(tmp_path) is None
    assert load_plan_for(tmp_path, scenario) is None
    assert load_plan(tmp_path).n == scenario.n  # still a plan


@pytest.mark.parametrize("field", ["coordination.a", "tracker.k_x"])
def test_campaign_plan_cache_is_written_by_planning_io(tmp_path, monkeypatch, field):
    """The campaign's cached plans are save_plan's files: scenario, key and version."""
    from drake_mon.campaign import run_campaign

    (tmp_path / "c.yaml").write_text(
        f"name: c\nbase: {PAPER_ABS}\nfixed: {{t_final: 15.0}}\nparameters:\n"
        f"  - field: {field}\n    values: [0.5, 0.6]\nruns: 1\nmaster_seed: 1\n")
    import drake_mon.campaign.plans as plans
    calls = []

    def fake_plan_task(task):
        calls.append(1)
        p = offset_path_plan(scenario_from_dict(task["scenario"]))
        return {"status": "ok", "arrays": p.arrays(), "solver": "reference",
                "solver_status": "ok", "report": p.report.to_dict()}

    monkeypatch.setattr(plans, "plan_task", fake_plan_task)
    result = run_campaign(tmp_path / "c.yaml", tmp_path / "out", workers=0, progress=False)
    assert len(calls) == 1 and result.n_runs == 2
    (key,) = {row["plan_key"] for row in result.rows}
    meta = json.loads((tmp_path / "out" / "plans" / key / "plan.json").read_text())
    assert meta["planning_key"] == key and meta["drake_mon_version"]
    assert meta["solver"] == "reference"



def test_the_monitoring_section_is_outside_the_first_plans_key():
    """A monitoring scenario: the first plan is Problem 1 on [0, t_f]; the monitoring fields
    steer only the replans (each solves its own window), so the key leaves them out and
    every other field is still judged against build_problem."""
    scenario = load_scenario("diagrams/long_watch.yaml")
    inside, outside = _check_every_field(scenario)
    monitoring = [f for f in inside + outside if f.startswith("monitoring.")]
    assert len(monitoring) >= 15
    assert all(f in outside for f in monitoring), [f for f in monitoring if f in inside]
    assert "t_f" in inside and "planner.epsilon" in inside
