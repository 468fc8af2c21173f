"""`drake-mon plan`: bad input ends with one line naming the field or constraint, exit status
2, no traceback and no files in the output directory; a good scenario writes the plan."""

import json

import numpy as np
import pytest
import yaml

from drake_mon import cli
from drake_mon.planning import Plan

PAPER = "diagrams/paper_3uav.yaml"


def _paper():
    with open(PAPER) as f:
        return yaml.safe_load(f)


def _small():
    """A 2-UAV scenario that plans in a few iterations (for the success path of the CLI)."""
    d = _paper()
    d["name"] = "small"
    d["t_f"], d["delta"] = 40.0, 20.0
    d["vehicles"] = [
        {"name": "a", "initial_position": [-12.0, 3.0], "initial_heading": 0.0,
         "intercept_heading": 0.0, "final_position": [50.0, 3.0], "final_heading": 0.0},
        {"name": "b", "leader": True, "initial_position": [-12.0, -3.0],
         "initial_heading": 0.0, "intercept_heading": 0.2},
    ]
    d["planner"].update(segments=2, degree=6, solver="ipopt")
    d["network"]["schedule"] = []
    return d


def _run(tmp_path, data, capsys):
    path = tmp_path / "scenario.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    out = tmp_path / "out"
    status = cli.main(["plan", str(path), "-o", str(out)])
    captured = capsys.readouterr()
    return status, captured.err, out


def _bad(mutate):
    d = _paper()
    mutate(d)
    return d


BAD = {
    "unknown_key": (lambda d: d.update(bogus_key=1), "bogus_key"),
    "negative_speed": (lambda d: d["limits"].update(v_min=-1.0), "limits.v_min"),
    "v_min_not_below_v_max": (lambda d: d["limits"].update(v_min=3.0, v_max=3.0),
                              "limits.v_max"),
    "intercept_beyond_t_f": (lambda d: d["vehicles"][0].update(intercept_time=200.0),
                             "vehicles[0].intercept_time"),
    "all_leaders": (lambda d: [v.update(leader=True) for v in d["vehicles"]], "n_l < n"),
    "degree_too_small": (lambda d: d["planner"].update(degree=2), "planner.degree"),
    "unreachable_intercept": (lambda d: d["vehicles"][1].update(
        initial_position=[-400.0, 0.0]), "vehicles[1].intercept_time"),
    "unreachable_final": (lambda d: d["vehicles"][0].update(
        final_position=[600.0, 60.0]), "vehicles[0].final_position"),
    "empty_pace_range": (lambda d: d["limits"].update(v_min=2.0, v_max=2.5), "limits"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_one_line_exit_2_no_files(case, tmp_path, capsys):
    mutate, needle = BAD[case]
    status, err, out = _run(tmp_path, _bad(mutate), capsys)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("drake-mon: error: ")
    assert needle in lines[0]
    assert "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != "scenario.yaml"]
    assert leftovers in ([], ["out"])


def test_unreachable_names_the_vehicle(tmp_path, capsys):
    _, err, _ = _run(tmp_path, _bad(BAD["unreachable_intercept"][0]), capsys)
    assert "uav2" in err and "unreachable" in err


def test_solver_failure_exit_2_no_files(tmp_path, capsys):
    d = _small()
    d["planner"]["max_iterations"] = 1
    status, err, out = _run(tmp_path, d, capsys)
    assert status == 2
    assert "IPOPT failed" in err and "violated at the returned point" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())


def test_plan_writes_npz_and_json(tmp_path, capsys):
    status, err, out = _run(tmp_path, _small(), capsys)
    assert status == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "plan.npz"]
    with np.load(out / "plan.npz") as f:
        assert sorted(f.files) == sorted(Plan.ARRAYS)
        assert f["control_points"].shape == (2, 2, 7, 2)
    meta = json.loads((out / "plan.json").read_text())
    assert meta["solver"] == "ipopt" and meta["report"]["feasible"]
    assert meta["scenario"]["name"] == "small"


def test_plan_with_a_warm_start(tmp_path):
    """`drake-mon plan --warm-start` starts from a stored plan and writes the same plan."""
    import json
    import subprocess
    import sys
    cold, warm = tmp_path / "cold", tmp_path / "warm"
    for out, extra in ((cold, []), (warm, ["--warm-start", str(tmp_path / "cold" / "plan.npz")])):
        proc = subprocess.run([sys.executable, "-m", "drake_mon.cli", "plan",
                               "diagrams/paper_3uav.yaml", "-o", str(out), *extra],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    a, b = (json.loads((d / "plan.json").read_text())["report"] for d in (cold, warm))
    assert b["feasible"] and b["timings"]["warm_start"] == 1.0
    assert b["iterations"] < a["iterations"]
    assert [c["vehicles"] for c in b["clusters"]][0] == ["uav1", "uav2"]
