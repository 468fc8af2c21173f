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
