"""benchmarks/bench_window_solve.py's judgement of two replays (issue 33): which plans are
equal bit for bit, the largest control-point difference, the outcomes that changed."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_window_solve as bench  # noqa: E402


def _row(n, cpu, cps, ok=True, iterations=10):
    return {"n": n, "cpu": cpu, "ok": ok, "iterations": iterations if ok else None,
            "qp": 12, "clarabel": 0.4 * cpu, "message": "converged", "cps": cps}


def test_two_replays_are_compared_plan_by_plan():
    this = [_row(3, 0.2, [[1.0, 2.0]]), _row(5, 0.6, [[1.0, 2.5]]), _row(6, 0.9, None, ok=False)]
    other = [_row(3, 0.4, [[1.0, 2.0]]), _row(5, 0.6, [[1.0, 2.0]]), _row(6, 0.9, [[0.0, 0.0]])]
    text = bench.table(this, other)
    assert "| 3–4 UAVs | 1 | 1 | 0.200 / 0.200 / 0.200 | 0 |" in text
    assert "| 5–6 UAVs | 2 | 1 | 0.750 / 0.885 / 0.900 | 2 |" in text
    assert "1/3 plans equal bit for bit" in text
    assert "largest control-point difference 0.5 m" in text
    assert "1 outcomes changed" in text
    assert "total 0.895" in text  # (0.2 + 0.6 + 0.9) / (0.4 + 0.6 + 0.9)


def test_the_guesses_are_grouped_by_how_their_window_ended(tmp_path):
    """``guesses``: each hard window's guess checked densely, grouped by the replay's outcome
    (the relaxed retries and offline plans left out)."""
    import dataclasses
    import json
    import pickle

    from drake_mon import replanning
    from drake_mon.planning import plan
    from drake_mon.planning.check import check_plan
    from drake_mon.planning.guess import initial_guess
    from drake_mon.scenario import load_scenario

    scenario = load_scenario(ROOT / "diagrams" / "long_watch.yaml")
    first = plan(scenario, progress=False)
    anchor = replanning.anchor_on(first, 20.0)
    hard, _ = replanning.window_problem(scenario, anchor, replanning.Warp(20.0, 20.0, 1.05),
                                        [0, 0, 0])
    relaxed = dataclasses.replace(hard, epsilon=replanning.RELAXED_RADIUS)
    kw = {"trust_radius": 10.0}
    items = [{"problem": first, "kwargs": {}},  # the offline plan: no trust region
             {"problem": hard, "kwargs": kw}, {"problem": relaxed, "kwargs": kw},
             {"problem": hard, "kwargs": kw}]
    (tmp_path / "w.pkl").write_bytes(pickle.dumps(items))
    rows = [{"ok": True, "message": "converged"}, {"ok": False, "message": "x"},
            {"ok": False, "message": "planner: … violated at the returned point: speed_min"}]
    (tmp_path / "r.json").write_text(json.dumps({"rows": rows}))
    groups = bench.guesses(tmp_path / "w.pkl", tmp_path / "r.json")
    assert sorted(groups) == ["converged", "speed_min"]  # the relaxed retry left out
    want = check_plan(hard, initial_guess(hard), 40, 1e-6).margins["speed_min"]
    assert groups["converged"][0][0] == want == groups["speed_min"][0][0]
