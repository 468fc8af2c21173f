"""Clusters that do not interact solved side by side (planning/clusters.py, ``workers``): the
plan is the serial one bit for bit, a failing solve stops the batch where the serial order
stops, and one worker (or no fork) is the serial order itself."""

import dataclasses
import multiprocessing

import numpy as np
import pytest

from drake_mon.planning import clusters, linear
from drake_mon.planning.clusters import plan_by_clusters
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.planner import plan
from drake_mon.planning.problem import build_problem
from drake_mon.scenario import load_scenario

PAPER = "diagrams/paper_3uav.yaml"


def _cost(problem, control_points) -> float:
    Q = linear.acceleration_cost(problem)
    return float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in control_points))


def _same_plan(a, b):
    np.testing.assert_array_equal(a.control_points, b.control_points)
    assert a.solver_status == b.solver_status
    assert a.report.iterations == b.report.iterations
    keys = ("vehicles", "pairs", "iterations", "status", "obstacles", "discarded", "accepted")
    assert [{k: c[k] for k in keys} for c in a.report.clusters] == \
        [{k: c[k] for k in keys} for c in b.report.clusters]


def test_the_paper_plan_is_the_same_bit_for_bit_at_any_number_of_workers():
    """The paper's three vehicles are first solved alone (one batch of three, in a pool with
    2 or 3 workers), then uav1-uav2 coupled: the same control points, statuses, iterations
    and log at 1, 2 and 3 workers, and the cost the serial plan has."""
    scenario = load_scenario(PAPER)
    serial = plan(scenario, progress=False)
    for workers in (2, 3):
        _same_plan(plan(scenario, progress=False, workers=workers), serial)
    singles = [c for c in serial.report.clusters if len(c["vehicles"]) == 1]
    assert len(singles) == 3
    problem = build_problem(scenario)
    assert _cost(problem, serial.control_points) == pytest.approx(3.0615, abs=1e-4)


@pytest.mark.slow
def test_ten_uav_rounds_with_two_clusters_in_one_batch_are_the_serial_plan():
    """ten_uav's first round re-solves two clusters (uav3–uav7 and uav8-uav9) in one batch:
    at 2 workers they are solved side by side, and the plan, its log and its cost equal the
    serial plan's bit for bit; the plan passes the dense check."""
    scenario = load_scenario("benchmarks/scenarios/ten_uav.yaml")
    serial = plan(scenario, progress=False)
    parallel = plan(scenario, progress=False, workers=2)
    _same_plan(parallel, serial)
    sizes = [len(c["vehicles"]) for c in serial.report.clusters]
    assert sizes[:10] == [1] * 10 and sizes[10:12] == [5, 2]
    assert parallel.report.feasible
    problem = build_problem(scenario)
    assert _cost(problem, parallel.control_points) == _cost(problem, serial.control_points)


def _stateful_stub(fail=()):
    """A cluster solver with state like the SQP's multipliers: each solve of a vehicle moves
    it by an amount that depends on how often it was solved before (``export``/``merge``
    carry the counts out of a pool process); a solve of a cluster in ``fail`` fails."""
    counts = {}

    def solve(vehicles, pairs, cps, obstacles=()):
        out = cps.copy()
        for i in vehicles:
            counts[i] = counts.get(i, 0) + 1
            out[i, :, :, 1] += 0.75 * counts[i] * (1 if i % 2 else -1)
        return out, len(vehicles), "failed" if tuple(vehicles) in fail else "converged"

    solve.export = lambda vehicles: {i: counts[i] for i in vehicles}
    solve.merge = counts.update
    return solve


def _four_abreast():
    """Four vehicles of the paper's problem started on top of each other in pairs (0 on 1,
    2 on 3), the pairs far apart: two clusters re-solved in one round."""
    scenario = load_scenario(PAPER)
    problem = build_problem(scenario)
    guess = initial_guess(problem)
    tasks = problem.tasks
    problem = dataclasses.replace(problem, n=4, tasks=(tasks[0], tasks[0], tasks[1], tasks[1]))
    cps = np.stack([guess[0], guess[0] + 0.1, guess[1] + 200.0, guess[1] + 200.1])
    return problem, cps


@pytest.mark.parametrize("fail", [(), ((2, 3),), ((0, 1),)])
def test_a_round_batch_in_a_pool_is_the_serial_order(fail, monkeypatch):
    """Two coupled clusters solved in one batch: with 2 workers the control points and the
    log equal the serial ones (the solver's state merged back: the second solve of a vehicle
    moves it further than the first); a strict solve that fails stops the rounds at the same
    solve (the clusters after it in order are not taken)."""
    problem, cps = _four_abreast()
    pools = []
    get_context = multiprocessing.get_context
    monkeypatch.setattr(multiprocessing, "get_context",
                        lambda method: pools.append(method) or get_context(method))
    runs = []
    for workers in (1, 2):
        out, log = plan_by_clusters(problem, cps, _stateful_stub(fail), 1e-6,
                                    succeeded=lambda status: status == "converged",
                                    workers=workers)
        runs.append((out, [(c.vehicles, c.pairs, c.iterations, c.status) for c in log]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    assert pools == ["fork", "fork"]  # the four alone, then the two pairs, each in a pool
    batch = [v for v, *_ in runs[0][1] if len(v) == 2]
    assert batch[:2] == ([(0, 1)] if (0, 1) in fail else [(0, 1), (2, 3)])
    assert runs[0][1][-1][3] == ("failed" if fail else "converged")


def test_one_worker_or_no_fork_never_starts_a_pool(monkeypatch):
    """With 1 worker, in a daemonic process (a campaign's pool worker) or where a pool cannot
    be had, the batch runs in this process: the same plan, and no process is started."""
    problem, cps = _four_abreast()
    expected, _ = plan_by_clusters(problem, cps, _stateful_stub(), 1e-6)

    def no_pool(*args, **kwargs):
        raise AssertionError("a pool was started")

    monkeypatch.setattr(multiprocessing, "get_context", no_pool)
    out, _ = plan_by_clusters(problem, cps, _stateful_stub(), 1e-6, workers=1)
    np.testing.assert_array_equal(out, expected)
    monkeypatch.setattr(clusters, "_can_fork", lambda: False)
    out, _ = plan_by_clusters(problem, cps, _stateful_stub(), 1e-6, workers=2)
    np.testing.assert_array_equal(out, expected)
    monkeypatch.undo()

    class Refused:
        def Pool(self, *args, **kwargs):
            raise OSError("no processes")

    monkeypatch.setattr(multiprocessing, "get_context", lambda method: Refused())
    out, _ = plan_by_clusters(problem, cps, _stateful_stub(), 1e-6, workers=2)
    np.testing.assert_array_equal(out, expected)


def test_a_daemonic_process_cannot_fork(monkeypatch):
    monkeypatch.setattr(multiprocessing.current_process(), "daemon", True, raising=False)
    assert not clusters._can_fork()
