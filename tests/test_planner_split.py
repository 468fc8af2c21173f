"""Clusters that stay small (planning/clusters.py): the obstacle rows of a fixed plan, the
priority sweep of a large cluster, and the dense pair check as the judge of the rounds."""

import numpy as np
import pytest
import yaml

from drake_mon.util.errors import PlanningError
from drake_mon.planning import clusters, planner
from drake_mon.planning.check import check_plan
from drake_mon.planning.clusters import pair_distances, plan_by_clusters, priority
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.nlp import build_row_program
from drake_mon.planning.problem import build_problem
from drake_mon.scenario import load_scenario, parse_scenario

PAPER = "diagrams/paper_3uav.yaml"


def test_obstacle_rows_are_the_separation_rows_with_one_plan_fixed():
    """Vehicle 0's rows against vehicle 1's fixed plan equal the coupled program's
    separation rows of the pair at the same point, value and Jacobian (vehicle 0's part)."""
    problem = build_problem(load_scenario(PAPER))
    rng = np.random.default_rng(1)
    cps = initial_guess(problem) + rng.normal(0.0, 0.3, (problem.n, problem.segments,
                                                         problem.degree + 1, 2))
    segs = (0, 2, 3)
    coupled = build_row_program(problem, [0, 1], [(0, 1, segs)])
    alone = build_row_program(problem, [0], obstacles=[(0, 1, segs)], fixed=cps)
    sep, obs = coupled.rows[1], alone.rows[1]
    assert obs.group == "obstacle" and obs.blocks == len(segs)
    assert obs.labels[0] == "separation[uav1-uav2 (fixed), 0]"
    v_c, J_c = sep.values(coupled.pack(cps))
    v_o, J_o = obs.values(alone.pack(cps))
    np.testing.assert_allclose(v_o, v_c, rtol=1e-12, atol=1e-12)
    V = obs.idx.shape[1]
    np.testing.assert_allclose(J_o, J_c[:, :, :V], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(obs.lo, sep.lo)


def test_priority_is_the_intercept_order():
    problem = build_problem(load_scenario("benchmarks/scenarios/ten_uav.yaml"))
    order = priority(problem, range(problem.n))
    times = [problem.tasks[i].intercept.time for i in order]
    assert times == sorted(times) and sorted(order) == list(range(problem.n))


def _near_miss():
    """Two vehicles flying head-on along parallel lines 1 m apart at 3 m/s, passing each
    other in the middle of a 50 s segment, between two of the rounds' coarse samples (40 per
    segment: 0.64 s, 3.8 m from the pass) and well inside d_safe = 1.5 m."""
    d = yaml.safe_load(open(PAPER))
    d["t_f"], d["delta"] = 100.0, 50.0
    d["vehicles"] = [dict(d["vehicles"][0]), dict(d["vehicles"][2])]
    for v in d["vehicles"]:
        v.pop("final_position", None)
        v.pop("final_heading", None)
    d["planner"].update(segments=2, degree=6)
    problem = build_problem(parse_scenario(yaml.safe_dump(d)))
    N = problem.degree
    s = np.linspace(0.0, 1.0, N + 1)[:, None]
    a0 = np.array([-75.0, 0.0]) + s * [150.0, 0.0]
    b0 = np.array([75.0, 1.0]) + s * [-150.0, 0.0]
    cps = np.zeros((2, 2, N + 1, 2))
    cps[0, 0], cps[1, 0] = a0, b0
    cps[0, 1], cps[1, 1] = a0 + [150.0, 0.0], b0 - [150.0, 0.0]
    return problem, cps


def _stub(separate: bool, calls: list):
    """A cluster solver that keeps every plan, except that a coupled solve (or one with
    obstacles) moves the second vehicle 5 m aside when ``separate``."""
    def solve(vehicles, pairs, cps, obstacles=(), max_iterations=None):
        calls.append((tuple(vehicles), tuple(pairs), tuple(obstacles)))
        out = cps.copy()
        if separate and (pairs or obstacles):
            out[1, :, :, 1] += 5.0
        return out, 1, "converged"
    return solve


def test_the_judge_catches_a_near_miss_between_coarse_samples():
    problem, cps = _near_miss()
    bound = problem.d_safe + problem.separation_margin
    dense = pair_distances(problem, cps, 20000)[0, 1].min()
    assert pair_distances(problem, cps)[0, 1].min() > bound + 1.0  # the coarse rounds miss it
    assert dense < problem.d_safe
    # Without the judge the rounds see nothing to couple ...
    calls = []
    out, log = plan_by_clusters(problem, cps, _stub(True, calls), 1e-6)
    assert all(len(c.vehicles) == 1 for c in log)
    assert not check_plan(problem, out, 20000, 1e-6).feasible
    # ... with it they couple the pair on the segment of the pass and separate it.
    calls = []
    out, log = plan_by_clusters(problem, cps, _stub(True, calls), 1e-6,
                                judge=lambda c: pair_distances(problem, c, 20000))
    coupled = [c for c in log if len(c.vehicles) == 2]
    assert len(coupled) == 1 and 0 in coupled[0].pairs[0][2]
    assert pair_distances(problem, out, 20000)[0, 1].min() >= bound


def test_the_planner_never_accepts_a_plan_the_check_rejects(monkeypatch):
    """A cluster solver that reports success but never separates the near-miss pair: the
    rounds couple it (the judge), re-solve, find it still too near, and the planner raises,
    naming the separation violated at the returned point."""
    problem, cps = _near_miss()
    calls = []
    monkeypatch.setattr(planner, "_cluster_solver", lambda *a: _stub(False, calls))
    scenario = load_scenario(PAPER)
    with pytest.raises(PlanningError) as info:
        planner.solve_problem(problem, scenario, start=cps)
    assert "separation (uav1-uav3" in str(info.value)
    assert any(len(v) == 2 for v, _, _ in calls)  # the judge coupled the pair


def test_a_large_cluster_is_solved_by_the_priority_sweep():
    """Forced split (clusters of more than 1 vehicle split, a window of 2) on the paper's
    coupled pair uav1-uav2: the second in priority order is solved with the first's plan as
    an obstacle or both in one window, never more than the window, and the plan passes the
    dense check at a cost within 5 % of the coupled solve's."""
    from drake_mon.planning import plan

    scenario = load_scenario(PAPER)
    coupled = plan(scenario, progress=False)
    saved = clusters.MAX_COUPLED, clusters.PRIORITY_WINDOW
    try:
        clusters.MAX_COUPLED, clusters.PRIORITY_WINDOW = 1, 1
        split = plan(scenario, progress=False)
    finally:
        clusters.MAX_COUPLED, clusters.PRIORITY_WINDOW = saved
    assert split.report.feasible, split.report.margins
    assert split.report.min_separation >= scenario.d_safe
    sweep = [c for c in split.report.clusters if c["obstacles"]]
    assert sweep and all(len(c["vehicles"]) == 1 for c in split.report.clusters)
    assert sweep[0]["vehicles"] == ["uav2"] and sweep[0]["obstacles"][0][1] == "uav1"
    from drake_mon.planning import linear
    Q = linear.acceleration_cost(build_problem(scenario))
    cost = [float(sum(c.reshape(-1) @ Q @ c.reshape(-1) for c in p.control_points))
            for p in (coupled, split)]
    assert cost[1] <= 1.05 * cost[0], cost


@pytest.mark.slow
def test_twenty_uav_with_split_clusters_passes_the_dense_pair_check():
    """twenty_uav (one 18-vehicle cluster when coupled): the default splits it; the plan
    passes the dense check of every group, no solved program has more than
    MAX_COUPLED vehicles, and every pair keeps d_safe at 20000 samples."""
    from drake_mon.planning import plan

    scenario = load_scenario("benchmarks/scenarios/twenty_uav.yaml")
    p = plan(scenario, progress=False)
    assert p.report.feasible, p.report.margins
    assert max(len(c["vehicles"]) for c in p.report.clusters) <= clusters.MAX_COUPLED
    assert any(c["obstacles"] for c in p.report.clusters)
    problem = build_problem(scenario)
    d = pair_distances(problem, p.control_points, 20000)
    assert d.min() >= scenario.d_safe


def _sweep_case(monkeypatch, fails):
    """A 5-vehicle cluster in priority order 0 … 4 with windows of 2, coupled along
    0-1-2-3-4 and 2-4; vehicle 2 is nearest to 3 (1 m), then 4 (2 m), then 1 (6 m), 0 far.
    ``fails(members)`` says which window solves fail. Returns the windows solved, in order,
    and what the sweep returned."""
    from types import SimpleNamespace
    n = 5
    problem = SimpleNamespace(n=n, segments=1, tasks=[
        SimpleNamespace(intercept=SimpleNamespace(time=10.0 * (i + 1))) for i in range(n)])
    d = np.full((n, n, 1), 50.0)
    for (i, j), dist in {(0, 1): 6.0, (1, 2): 6.0, (2, 3): 1.0, (2, 4): 2.0,
                         (3, 4): 4.0}.items():
        d[i, j] = d[j, i] = dist
    monkeypatch.setattr(clusters, "pair_distances", lambda *a, **k: d)
    monkeypatch.setattr(clusters, "_near_segments", lambda *a, **k: {})
    coupled = {(0, 1): {0}, (1, 2): {0}, (2, 3): {0}, (2, 4): {0}, (3, 4): {0}}
    solved = []

    def run(members, pairs, obstacles=(), strict=True):
        solved.append(tuple(members))
        return not fails(members)

    done = clusters._priority_sweep(problem, run, list(range(n)), coupled, set(range(n)), 2,
                                    lambda: None, 1.5)
    return solved, done


def test_a_failing_window_grows_by_its_nearest_coupled_vehicles_only(monkeypatch):
    """The window (1, 2) cannot be solved without vehicle 3 (constructed): it is solved
    again grown by its nearest coupled vehicle, 3 (not 4, 0 or the whole cluster), and the
    sweep goes on."""
    monkeypatch.setattr(clusters, "GROW", 1)
    solved, done = _sweep_case(monkeypatch, lambda m: 2 in m and 3 not in m)
    assert done
    assert solved == [(0, 1), (1, 2), (1, 2, 3), (2, 3), (3, 4)]


def test_a_window_that_fails_however_grown_gives_up_at_max_coupled(monkeypatch):
    """Grown two at a time up to MAX_COUPLED = 4 vehicles, nearest first (3 and 4, then
    room for none), the window still fails: the sweep gives up (the caller solves the
    cluster as one program)."""
    monkeypatch.setattr(clusters, "MAX_COUPLED", 4)
    solved, done = _sweep_case(monkeypatch, lambda m: 2 in m)
    assert not done
    assert solved == [(0, 1), (1, 2), (1, 2, 3, 4)]


def test_a_window_stalled_at_a_feasible_point_is_taken(monkeypatch):
    """The near-miss pair split into windows of one vehicle: the second's window solve
    (against the first's plan) ends "stalled" at a feasible point and separates it. With
    ``window_accepts`` that point is taken (logged ``accepted``) and the cluster is not solved
    as one program; without, the window is discarded and the pair is solved coupled."""
    problem, cps = _near_miss()
    monkeypatch.setattr(clusters, "PRIORITY_WINDOW", 1)

    def solve(vehicles, pairs, cps, obstacles=(), max_iterations=None):
        out = cps.copy()
        if pairs or obstacles:
            out[1, :, :, 1] += 5.0
        return out, 1, "stalled" if obstacles else "converged"

    judge = lambda c: pair_distances(problem, c, 20000)  # noqa: E731
    for accepts, coupled_solves in ((True, 0), (False, 1)):
        out, log = plan_by_clusters(problem, cps, solve, 1e-6, max_coupled=1, judge=judge,
                                    succeeded=lambda status: status == "converged",
                                    window_accepts=(lambda status: status == "stalled")
                                    if accepts else (lambda status: False))
        windows = [c for c in log if c.obstacles]
        assert windows and windows[0].accepted == accepts and windows[0].discarded != accepts
        assert sum(len(c.vehicles) == 2 for c in log) == coupled_solves
        assert pair_distances(problem, out, 20000)[0, 1].min() >= problem.d_safe


def test_window_solves_are_capped_and_a_capped_feasible_window_is_taken(monkeypatch):
    """The near-miss pair split into windows of one vehicle: the window's solve is asked for
    at most WINDOW_ITERATIONS iterations, the vehicles' solves alone for no cap; a window
    that ends at its cap ("iteration limit") at a feasible point is taken (``accepted``) and
    the pair is not solved coupled."""
    problem, cps = _near_miss()
    monkeypatch.setattr(clusters, "PRIORITY_WINDOW", 1)
    caps = []

    def solve(vehicles, pairs, cps, obstacles=(), max_iterations=None):
        caps.append((bool(obstacles), max_iterations))
        out = cps.copy()
        if pairs or obstacles:
            out[1, :, :, 1] += 5.0
        return out, 1, "iteration limit" if obstacles else "converged"

    out, log = plan_by_clusters(problem, cps, solve, 1e-6, max_coupled=1,
                                judge=lambda c: pair_distances(problem, c, 20000),
                                succeeded=lambda status: status == "converged",
                                window_accepts=lambda status: status in
                                planner.ACCEPTABLE_FAILURES)
    assert (True, clusters.WINDOW_ITERATIONS) in caps
    assert all(cap is None for window, cap in caps if not window)
    windows = [c for c in log if c.obstacles]
    assert windows[0].accepted and not any(len(c.vehicles) == 2 for c in log)
    assert pair_distances(problem, out, 20000)[0, 1].min() >= problem.d_safe


def test_a_capped_sqp_window_is_taken_only_at_a_feasible_point(monkeypatch):
    """The paper's coupled pair split into windows of one vehicle with a cap of 1 SQP
    iteration: every window solve stops at its cap (iterations ≤ 1), and the plan passes the
    dense check whatever was taken, discarded or solved coupled after."""
    from drake_mon.planning import plan

    monkeypatch.setattr(clusters, "MAX_COUPLED", 1)
    monkeypatch.setattr(clusters, "PRIORITY_WINDOW", 1)
    monkeypatch.setattr(clusters, "WINDOW_ITERATIONS", 1)
    scenario = load_scenario(PAPER)
    p = plan(scenario, progress=False)
    windows = [c for c in p.report.clusters if c["obstacles"]]
    assert windows and all(c["iterations"] <= 1 for c in windows)
    assert all(c["status"] in ("converged", "iteration limit", "stalled") for c in windows)
    assert p.report.feasible and p.report.min_separation >= scenario.d_safe
