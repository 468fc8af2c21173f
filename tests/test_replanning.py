"""Online replanning (drake_mon.replanning, drake_mon.systems.replanner): the monitoring
section, the re-anchored join, each trigger on constructed inputs, the long mission with and
without replanning (one run each, shared by a module-scoped fixture), a replan that cannot be
planned, and reproducibility."""

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_mon import replanning
from drake_mon.metrics import monitoring
from drake_mon.scenario.monitoring import without_replanning
from drake_mon.systems.warp_law import warp_law_block
from drake_mon.path import TargetModel
from drake_mon.util.errors import ScenarioError
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import Mission
from drake_mon.planning import load_plan
from drake_mon.planning.planner import solve_problem
from drake_mon.scenario import load_scenario, parse_scenario
from drake_mon.systems.block import SymbolicBlock
from drake_mon.planning.regions import plan_regions
from drake_mon.systems.plan_switch import switchable_reference_law
from drake_mon.systems.replanner import Replanner

ROOT = Path(__file__).resolve().parents[1]
LONG = ROOT / "diagrams" / "long_watch.yaml"
PAPER_PLAN = ROOT / "notebooks" / "plans" / "paper_3uav"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(LONG)


@pytest.fixture(scope="module")
def first_plan(scenario):
    from drake_mon.planning import plan
    return plan(scenario, progress=False)


@pytest.fixture(scope="module")
def long_runs(scenario, first_plan):
    """The long mission with replanning and without (the ablation)."""
    with_replans = Mission(scenario, first_plan).run()
    without = Mission(without_replanning(scenario), first_plan).run()
    return with_replans, without


# ----- the scenario section -------------------------------------------------------------------
def _with_monitoring(text_extra: str) -> str:
    base = LONG.read_text()
    head, _, tail = base.partition("monitoring:\n")
    rest = tail.split("log_rate:")[1]
    return head + "monitoring:\n" + text_extra + "log_rate:" + rest


@pytest.mark.parametrize("extra, field", [
    ("  until: 100.0\n", "monitoring.until"),
    ("  period: 20.0\n", "monitoring.period"),
    ("  triggers: [window, nope]\n", "monitoring.triggers[1]"),
    ("  replan: true\n  triggers: []\n", "monitoring.triggers"),
    ("  latency: -1.0\n", "monitoring.latency"),
    ("  min_rate: 0.9\n  max_rate: 0.95\n", "monitoring.max_rate"),
    ("  lead: 200.0\n", "monitoring.lead"),
    ("  repeat_heading: sideways\n", "monitoring.repeat_heading"),
    ("  segments: 20\n  max_segments: 8\n", "monitoring.segments"),
])
def test_monitoring_rules_name_the_field(extra, field):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(_with_monitoring(extra))
    assert e.value.where == field, str(e.value)


def test_schedule_repeats_every_n_delta(scenario):
    s = replanning.schedule(scenario)
    assert s == [[50.0, 200.0, 350.0, 500.0], [100.0, 250.0, 400.0, 550.0],
                 [150.0, 300.0, 450.0, 600.0]]
    # the repeated intercepts fly along the path there; the first keeps θ_i
    model = TargetModel(scenario.target)
    assert replanning.intercept_heading(scenario, model, 0, 0) == \
        scenario.intercept_headings()[0]
    s200 = model.nominal_abscissa(200.0)
    assert replanning.intercept_heading(scenario, model, 0, 1) == \
        pytest.approx(float(model.path.heading(s200)))


# ----- the tracker's switchable plan and the warp ----------------------------------------------
def test_switchable_reference_equals_the_plan():
    plan = load_plan(PAPER_PLAN)
    law = switchable_reference_law("r", plan.n, plan.degree)
    from drake_mon.systems.plan_switch import scale_law
    block = SymbolicBlock("r", law=law)
    scale = SymbolicBlock("s", law=scale_law("s", plan.n))
    ctx, sctx = block.CreateDefaultContext(), scale.CreateDefaultContext()
    regions = plan_regions(plan)
    scale.GetInputPort("plan_scale").FixValue(sctx, regions.scale)
    worst = 0.0
    for g in np.linspace(-20.0, 180.0, 81):  # before, on and after the plan
        gamma = np.array([g, g + 0.07, g - 0.05])
        scale.GetInputPort("gamma").FixValue(sctx, gamma)
        block.GetInputPort("virtual_time").FixValue(
            ctx, scale.GetOutputPort("virtual_time").Eval(sctx))
        block.GetInputPort("plan").FixValue(ctx, regions.window(regions.window_start(g)))
        y = block.GetOutputPort("reference").Eval(ctx)
        for i in range(3):
            (x, yy), (dx, dy), (ddx, ddy) = plan.virtual_target(i, np.array([gamma[i]]))
            ref = np.array([x[0], yy[0], dx[0], dy[0], ddx[0], ddy[0]])
            worst = max(worst, float(np.abs(ref - y[6 * i:6 * i + 6]).max()))
    assert worst < 1e-8


def test_the_pace_blend_fades_the_jump_of_a_switch():
    block = warp_law_block("w", 2, 1, blend=5.0)
    ctx = block.CreateDefaultContext()
    block.GetInputPort("warp").FixValue(ctx, replanning.Warp().vector())
    block.GetInputPort("gamma").FixValue(ctx, [0.0, 0.0])
    block.GetInputPort("gamma_t_sample").FixValue(ctx, [100.0, 1.0, 100.0])
    block.GetInputPort("pace_offset").FixValue(ctx, [2.0, 100.0])  # δ = 2 s at t_s = 100
    seen = []
    for t in (100.0, 102.5, 105.0, 107.0):
        ctx.SetTime(t)
        seen.append(block.GetOutputPort("gamma_t_sample").Eval(ctx)[0])
    np.testing.assert_allclose(seen, [100.0 + 2.0, 100.0 + 1.0, 100.0, 100.0])


def test_warp_maps_the_target_to_the_fleet_and_back():
    w = replanning.Warp(gamma0=210.0, T0=205.0, rate=0.8)
    assert w.fleet_time(w.target_time(250.0)) == pytest.approx(250.0)
    block = warp_law_block("w", 3, 1)
    ctx = block.CreateDefaultContext()
    block.GetInputPort("warp").FixValue(ctx, w.vector())
    block.GetInputPort("gamma_t_sample").FixValue(ctx, [207.0, 0.4, 12.5])
    block.GetInputPort("gamma").FixValue(ctx, [210.0, 215.0, 220.0])
    sample = block.GetOutputPort("gamma_t_sample").Eval(ctx)
    np.testing.assert_allclose(sample, [210.0 + 2.0 / 0.8, 0.4 / 0.8, 12.5])
    np.testing.assert_allclose(block.GetOutputPort("target_time").Eval(ctx),
                               [205.0, 209.0, 213.0])


# ----- the join ---------------------------------------------------------------------------------
@pytest.mark.parametrize("match_curvature", [True, False])
def test_a_replan_joins_the_plan_in_force(scenario, first_plan, match_curvature):
    gamma_a = 61.3
    anchor = replanning.anchor_on(first_plan, gamma_a)
    warp = replanning.Warp(gamma_a, gamma_a - 0.4, 1.1)
    problem, rows = replanning.window_problem(scenario, anchor, warp, [1, 0, 0],
                                              match_curvature=match_curvature)
    assert [r["index"] for r in rows] == [1, 0, 0]
    assert rows[0]["gamma"] == pytest.approx(gamma_a + (200.0 - (gamma_a - 0.4)) / 1.1)
    new = replanning.shifted(solve_problem(problem, scenario), gamma_a,
                             [t.intercept.target for t in problem.tasks])
    for i in range(scenario.n):
        for r, (name, tol) in enumerate((("position", 1e-6), ("velocity", 1e-6),
                                         ("acceleration", 1e-6))):
            got = new.evaluate([gamma_a], r)[i, 0]
            want = (anchor.position, anchor.velocity, anchor.acceleration)[r][i]
            if r == 2 and not match_curvature:
                continue
            assert np.linalg.norm(got - want) < tol * max(1.0, np.linalg.norm(want)), name
        # heading and speed follow from the velocity
        v = new.evaluate([gamma_a], 1)[i, 0]
        assert np.hypot(*v) == pytest.approx(np.hypot(*anchor.velocity[i]), rel=1e-6)
    # the intercepts sit where the warp puts them, within the planned aim
    for i, r in enumerate(rows):
        p = new.evaluate([r["gamma"]])[i, 0]
        target = TargetModel(scenario.target).nominal_position(r["time"])
        assert np.linalg.norm(p - target) <= scenario.planner.intercept_aim * \
            scenario.planner.epsilon + 1e-6


# ----- each trigger on constructed inputs -------------------------------------------------------
def _replanner_run(scenario, plan, gamma, saturated, sample, t_end):
    """A Replanner alone with fixed inputs, simulated to t_end; returns its records."""
    system = Replanner(scenario, plan)
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    system.GetInputPort("gamma").FixValue(ctx, np.asarray(gamma, float))
    system.GetInputPort("gamma_dot").FixValue(ctx, np.ones(scenario.n))
    system.GetInputPort("gamma_t_sample").FixValue(ctx, np.asarray(sample, float))
    system.GetInputPort("saturated").FixValue(ctx, np.asarray(saturated, float))
    sim.AdvanceTo(t_end)
    return system.records


def _with(scenario, **monitoring):
    return dataclasses.replace(scenario, monitoring=dataclasses.replace(
        scenario.monitoring, **monitoring))


def test_window_trigger_fires_when_a_vehicle_passed_its_intercept(scenario, first_plan):
    quiet = _with(scenario, triggers=["window"])
    g = [30.0, 30.0, 30.0]
    assert _replanner_run(quiet, first_plan, g, [0.0], [30.0, 1.0, 0.0], 6.0) == []
    g = [50.2, 50.2, 50.2]  # uav1 past its intercept at 50 s
    records = _replanner_run(quiet, first_plan, g, [0.0], [50.2, 1.0, 0.0], 0.05)
    assert [r["trigger"] for r in records] == ["window"]
    assert records[0]["time"] == 0.0
    assert [x["index"] for x in records[0]["intercepts"]] == [1, 0, 0]


def test_window_trigger_fires_before_the_window_runs_out(scenario, first_plan):
    early = _with(scenario, triggers=["window"], lead=140.0)  # window [0, 150]
    assert _replanner_run(early, first_plan, [9.0] * 3, [0.0], [9.0, 1.0, 0.0], 3.0) == []
    records = _replanner_run(early, first_plan, [10.05] * 3, [0.0], [10.05, 1.0, 0.0], 0.05)
    assert [r["trigger"] for r in records] == ["window"]


def test_saturation_trigger_fires_after_saturation_time(scenario, first_plan):
    c = scenario.monitoring  # saturation_time 4 s
    # (drift off: the constructed sample is a stopped target, which the drift trigger catches)
    coordination = _with(scenario, triggers=["coordination"], holdoff=0.0, drift=None)
    g = [20.0] * 3
    assert _replanner_run(coordination, first_plan, g, [0.0], [20.0, 0.0, 0.0], 9.0) == []
    records = _replanner_run(coordination, first_plan, g, [-1.0], [20.0, 0.0, 0.0], 9.0)
    assert records[0]["trigger"] == "saturation"
    assert records[0]["time"] == pytest.approx(c.saturation_time)


def test_gamma_error_trigger_fires_beyond_its_threshold(scenario, first_plan):
    c = scenario.monitoring  # gamma_error 0.75 s, holdoff 8 s
    # (drift off: the constructed sample is a stopped target, which the drift trigger catches)
    coordination = _with(scenario, triggers=["coordination"], drift=None)
    g = [20.0] * 3
    below = [20.0 + 0.9 * c.gamma_error, 0.0, 0.0]  # the target held 0.68 s ahead
    assert _replanner_run(coordination, first_plan, g, [0.0], below, 9.0) == []
    above = [20.0 + 1.1 * c.gamma_error, 0.0, 0.0]
    records = _replanner_run(coordination, first_plan, g, [0.0], above, 9.0)
    assert records[0]["trigger"] == "gamma_error"
    assert records[0]["time"] == pytest.approx(c.holdoff)  # armed after the holdoff


def test_a_trigger_waits_while_an_intercept_is_imminent(scenario, first_plan):
    quiet = _with(scenario, triggers=["window"], lead=140.0)
    g = [48.5] * 3  # uav1's intercept at 50 s is 1.5 s ahead (< min_lead = 3 s)
    assert _replanner_run(quiet, first_plan, g, [0.0], [48.5, 1.0, 0.0], 2.0) == []
    # the same trigger with the intercept 5 s ahead (> min_lead) fires at once
    records = _replanner_run(quiet, first_plan, [45.0] * 3, [0.0], [45.0, 1.0, 0.0], 0.05)
    assert [r["trigger"] for r in records] == ["window"] and records[0]["time"] == 0.0


# ----- the long mission --------------------------------------------------------------------------
def test_long_watch_meets_every_intercept_with_replanning(scenario, long_runs, first_plan):
    log, _ = long_runs
    result = evaluate_mission(log, first_plan, scenario)
    inter = result.intercepts
    assert len(inter) == 12
    assert all(x["outcome"] == "intercepted" for x in inter), [
        (x["vehicle"], x["index"], x["miss_distance"]) for x in inter]
    assert max(x["miss_distance"] for x in inter) <= scenario.planner.epsilon
    assert result.min_separation >= scenario.d_safe
    assert result.success
    # the run lasts past 600 s of clock time, until the last intercept is passed
    assert log.t[-1] >= 600.0 and log.ending.reason == "schedule passed"
    # both triggers replanned, and every replan switched in this run
    summary = result.replanning
    assert summary["failed"] == 0 and summary["switched"] == summary["replans"]
    assert {"window", "gamma_error"} <= set(summary["triggers"])


def test_long_watch_misses_by_far_more_than_epsilon_without(scenario, long_runs, first_plan):
    _, log = long_runs
    inter = monitoring.intercepts(log, scenario)
    eps = scenario.planner.epsilon
    first = [x for x in inter if x["index"] == 0]
    later = [x for x in inter if x["index"] > 0]
    assert all(x["outcome"] == "intercepted" for x in first)  # the first plan's own
    reached = [x for x in later if x["miss_distance"] is not None]
    assert reached and min(x["miss_distance"] for x in reached) > 10 * eps
    assert log.replans == []


def test_the_join_is_continuous_in_the_flown_reference(long_runs):
    """At every switch the trackers' reference moves by no more than its speed allows in
    one log step (no jump of the virtual target)."""
    log, _ = long_runs
    ref = log.reference.reshape(len(log.t), log.n, 6)
    dt = log.t[1] - log.t[0]
    warp = log.warp
    # κ of the reference in its virtual time: (x'y'' − y'x'')/‖p'‖³ [1/m]
    kappa = ((ref[:, :, 2] * ref[:, :, 5] - ref[:, :, 3] * ref[:, :, 4])
             / np.linalg.norm(ref[:, :, 2:4], axis=2) ** 3)
    switched = [r for r in log.replans if r["outcome"] == "switched"]
    assert switched
    for r in switched:
        # The sample at t_s is logged before the switch at t_s takes effect: the switch lies
        # between samples k and k + 1.
        k = int(np.searchsorted(log.t, r["switch_time"] - 1e-9))
        assert log.t[k] == pytest.approx(r["switch_time"])
        assert np.any(warp[k + 1] != warp[k]) and np.all(warp[k] == warp[k - 1])
        step = np.linalg.norm(ref[k + 1, :, :2] - ref[k, :, :2], axis=1)
        speed = np.linalg.norm(ref[k, :, 2:4], axis=1) * np.abs(log.gamma_dot[k])
        assert np.all(step <= speed * dt * 1.05 + 1e-3), (r["switch_time"], step, speed * dt)
        dv = np.linalg.norm(ref[k + 1, :, 2:4] - ref[k, :, 2:4], axis=1)
        assert np.all(dv <= 0.02), (r["switch_time"], dv)
        # C²: the curvature steps little more at the switch than between the samples around
        # it (measured ≤ 2.6e-3 1/m; a vehicle flying a straight continuation behind the
        # anchor stepped by 0.017–0.052 1/m and then stayed flat). Around: before it and,
        # since C² leaves the curvature's rate free at the join, after it (issue 20: the
        # relaxed plan at t = 560.5 s turns uav3 at κ' ≈ 0.6 1/(m s) from the switch on,
        # 0.030 1/m per sample, continuously: 0.031, 0.028, 0.025 after)
        before = np.abs(np.diff(kappa[k - 5:k + 1], axis=0)).max(axis=0)
        after = np.abs(np.diff(kappa[k + 1:k + 4], axis=0)).max(axis=0)
        jump = np.abs(kappa[k + 1] - kappa[k])
        assert np.all(jump <= 3 * np.maximum(before, after) + 5e-3), (
            r["switch_time"], jump, before, after)
        # the pace law fades to the new warp (pace_blend): γ̇_d does not step at a switch
        assert abs(log.gamma_dot_d[k + 1] - log.gamma_dot_d[k]) <= 0.01, r["switch_time"]


def test_latency_is_the_configured_bound(scenario, long_runs):
    log, _ = long_runs
    for r in log.replans:
        assert r["latency"] == pytest.approx(scenario.monitoring.latency)
        assert r["switch_time"] == pytest.approx(r["time"] + scenario.monitoring.latency)
        assert r["late"] is (r["solve_seconds"] > r["latency"])


# ----- a replan that cannot be planned -----------------------------------------------------------
def test_an_infeasible_window_flies_the_fallback(scenario, first_plan):
    # period = 100 s: uav1's second intercept (150 s) is uav3's first, at the same place and
    # time: no window can keep them d_safe apart, so every replan flies the fallback.
    bad = _with(scenario, period=100.0, triggers=["window"], holdoff=10.0,
                skip_after_failure=False, relax=False)
    bad = dataclasses.replace(bad, planner=dataclasses.replace(bad.planner,
                                                               max_iterations=40))
    mission = Mission(bad, first_plan, t_final=105.0)
    log = mission.run()
    assert log.replans and not any(r["outcome"] == "failed" for r in log.replans)
    assert log.replans[0]["time"] == pytest.approx(50.0, abs=bad.monitoring.check_period + 0.1)
    for r in log.replans:
        assert r["outcome"] == "switched" and r["fallback"] is not None
        assert r["message"].startswith("planner: ")
        assert "SQP failed" in r["message"] and "separation" in r["message"]
        assert r["fallback"]["min_separation"] >= bad.d_safe
    # it backs off: holdoff, then twice, four times the holdoff
    gaps = np.diff([r["time"] for r in log.replans])
    np.testing.assert_allclose(gaps, 10.0 * 2.0 ** np.arange(len(gaps)), atol=0.11)
    # every fallback is the plan in force continued: the fleet flew the first plan's curves
    ref = log.reference.reshape(len(log.t), log.n, 6)
    for i in range(log.n):
        (x, y), _, _ = first_plan.virtual_target(i, log.gamma[:, i])
        assert np.max(np.hypot(ref[:, i, 0] - x, ref[:, i, 1] - y)) < 1e-8
    flown = mission.handles.replanner.plans
    assert len(flown) == len(log.replans) + 1
    for plan, _, _ in flown[1:]:
        assert plan.solver == "fallback" and plan.report.feasible
        assert plan.report.min_separation >= bad.d_safe
    # and uav2 still meets its intercept at 100 s on it
    inter = [x for x in monitoring.intercepts(log, bad) if x["scheduled_time"] == 100.0]
    assert inter[0]["outcome"] == "intercepted"
    assert replanning.summary(log.replans)["fallback"] == len(log.replans)


# ----- reproducibility ---------------------------------------------------------------------------
def test_same_seed_same_log(scenario, first_plan):
    logs = [Mission(scenario, first_plan, t_final=110.0).run() for _ in range(2)]
    a, b = (lg.arrays() for lg in logs)
    assert a.keys() == b.keys() and "target_time" in a
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k
    # The log is bit for bit; of the records, what the machine measured is left out: the
    # solve's wall and CPU seconds, their timings and ``late`` (wall > latency), a wall-clock
    # observation that flips with the machine's load (the flown log does not depend on it
    # unless ``measured_latency`` is on).
    wall_clock = ("solve_seconds", "solve_cpu_seconds", "timings", "late")
    strip = [[{k: v for k, v in r.items() if k not in wall_clock} for r in lg.replans]
             for lg in logs]
    assert len(strip[0]) == 2 and pickle.dumps(strip[0]) == pickle.dumps(strip[1])


def _solves_taking(monkeypatch, seconds):
    """The Replanner's solves, each reporting ``seconds`` of wall time (the plan is real)."""
    import drake_mon.systems.replan_solve as module
    real = module.solve_window

    def timed(*args, **kwargs):
        plan, rows, _, cpu = real(*args, **kwargs)
        return plan, rows, float(seconds), cpu

    monkeypatch.setattr(module, "solve_window", timed)


@pytest.mark.parametrize("seconds, late", [(1.23, True), (0.31, False)])
def test_a_solve_slower_than_its_latency_is_flagged_late(scenario, first_plan, monkeypatch,
                                                         seconds, late):
    _solves_taking(monkeypatch, seconds)
    fixed = _with(scenario, triggers=["window"])  # latency 0.5 s
    log = Mission(fixed, first_plan, t_final=52.0).run()
    (r,) = log.replans
    assert r["latency"] == pytest.approx(0.5)  # the switch keeps the configured latency
    assert r["switch_time"] == pytest.approx(r["time"] + 0.5)
    # the solve's seconds and those of the decisions before it (fallback, assignment): a
    # 1.23-s solve is late whatever they cost; a 0.31-s one by their (wall) time only
    assert r["solve_seconds"] >= seconds and r["outcome"] == "switched"
    assert r["late"] is (r["solve_seconds"] > 0.5)
    if late:
        assert r["late"] is True
    assert replanning.summary(log.replans)["late"] == int(r["late"])


@pytest.mark.parametrize("seconds, latency", [(1.23, 1.3), (0.31, 0.5)])
def test_measured_latency_switches_when_the_solve_is_done(scenario, first_plan, monkeypatch,
                                                          seconds, latency):
    """A solve longer than the configured latency: the switch waits for it (on the check
    grid, 0.1 s); a shorter one switches at the configured latency."""
    _solves_taking(monkeypatch, seconds)
    measured = _with(scenario, measured_latency=True, triggers=["window"])
    log = Mission(measured, first_plan, t_final=52.0).run()
    (r,) = log.replans
    # the solve's seconds and those of the decisions before it (fallback, assignment)
    assert r["solve_seconds"] >= seconds
    if r["solve_seconds"] > 0.5:
        latency = 0.1 * np.ceil(r["solve_seconds"] / 0.1 - 1e-9)
    assert r["latency"] == pytest.approx(latency)
    assert r["switch_time"] == pytest.approx(r["time"] + latency)
    assert r["late"] is False and r["outcome"] == "switched"


def test_without_coordination_the_record_says_the_replanner_did_not_fly(scenario, first_plan):
    from drake_mon.mission.files import _replanning_section
    on = Mission(scenario, first_plan, t_final=52.0).run()
    off = Mission(scenario, first_plan, t_final=52.0, coordination=False).run()
    assert on.replans and _replanning_section(scenario, on)["replanning"]["active"] is True
    section = _replanning_section(scenario, off)["replanning"]
    assert section["active"] is False and section["replans"] == 0


# ----- failed replans: stalled-but-feasible, and the cascade breaker -----------------------------
def _window(scenario, first_plan, gamma_a=61.3):
    anchor = replanning.anchor_on(first_plan, gamma_a)
    warp = replanning.Warp(gamma_a, gamma_a - 0.4, 1.1)
    return replanning.window_problem(scenario, anchor, warp, [1, 0, 0])[0]


def _stalled_at_start(monkeypatch):
    """solve_sqp replaced by one that returns its start point with status "stalled"."""
    from drake_mon.planning import planner, sqp

    def fake(program, z0, options=None, callback=None, multipliers=None):
        return sqp.SqpResult(z=np.array(z0, float), cost=0.0, violation=0.0, iterations=1,
                             qp_solves=1, status="stalled", qp_seconds=0.0,
                             multipliers=[np.zeros((len(z0), 1))])

    monkeypatch.setattr(planner, "solve_sqp", fake)


def test_a_stalled_replan_is_accepted_only_when_the_check_passes(scenario, first_plan,
                                                                  monkeypatch):
    from drake_mon.util.errors import PlanningError

    problem = _window(scenario, first_plan)
    good = solve_problem(problem, scenario).control_points  # converged: feasible
    _stalled_at_start(monkeypatch)
    # a stalled solve at a feasible point: refused by default, accepted for replans
    with pytest.raises(PlanningError, match="status stalled"):
        solve_problem(problem, scenario, start=good)
    plan = solve_problem(problem, scenario, start=good, accept_stalled=True)
    assert plan.solver_status == "stalled (accepted: the dense check passes)"
    assert plan.report.feasible
    np.testing.assert_array_equal(plan.control_points, good)
    # ... never at an infeasible one: uav2 flown on uav1's curve (separation 0)
    bad = good.copy()
    bad[1] = good[0]
    with pytest.raises(PlanningError, match="separation"):
        solve_problem(problem, scenario, start=bad, accept_stalled=True)
    # ... nor when the join is broken (a start velocity the dense check does not see)
    task = problem.tasks[0]
    moved = dataclasses.replace(problem, tasks=(dataclasses.replace(
        task, start_velocity=task.start_velocity * 1.05),) + problem.tasks[1:])
    with pytest.raises(PlanningError, match="status stalled"):
        solve_problem(moved, scenario, start=good, accept_stalled=True)


def test_a_skipped_intercept_is_replaced_by_the_next_one(scenario, first_plan):
    gamma_a = 61.3
    anchor = replanning.anchor_on(first_plan, gamma_a)
    warp = replanning.Warp(gamma_a, gamma_a, 1.0)
    _, rows = replanning.window_problem(scenario, anchor, warp, [1, 0, 0])
    _, skipped = replanning.window_problem(scenario, anchor, warp, [1, 0, 0], skip=(1,))
    assert [r["index"] for r in rows] == [1, 0, 0]
    assert [r["index"] for r in skipped] == [1, 1, 0]
    period = scenario.monitoring_period()
    assert skipped[1]["time"] == pytest.approx(rows[1]["time"] + period)
    assert skipped[0] == rows[0] and skipped[2] == rows[2]
    # the Replanner gives up the intercept that comes first after the anchor
    # (the Replanner counts instants of the rotation: vehicle i's intercept k is k·n + i)
    system = Replanner(scenario, first_plan)
    assert system._nearest(warp, gamma_a, np.array([3.0, 1.0, 2.0])) == 1  # uav2 at 100 s
    assert system._nearest(warp, gamma_a, np.array([3.0, 4.0, 2.0])) == 2  # uav3 at 150 s


def test_a_repeated_failure_gives_up_one_intercept_and_switches(scenario, first_plan):
    # The infeasible schedule above (uav1's second intercept is uav3's first), with the
    # cascade breaker: after a fallback, a window that fails again gives up the next
    # intercept of the vehicle nearest to it; once uav2 has passed its 100-s intercept that
    # is uav1 or uav3 at 150 s, and giving it up leaves a feasible window.
    bad = _with(scenario, period=100.0, triggers=["window"], holdoff=10.0, relax=False)
    bad = dataclasses.replace(bad, planner=dataclasses.replace(bad.planner,
                                                               max_iterations=40))
    log = Mission(bad, first_plan, t_final=125.0).run()
    before, last = log.replans[:-1], log.replans[-1]
    assert len(before) >= 2 and all(r["fallback"] for r in before)
    assert last["outcome"] in ("switched", "planned") and last["time"] > 100.0
    assert last["fallback"] is None
    skipped = last["skipped"]
    assert skipped["vehicle"] in ("uav1", "uav3")
    # the window with every intercept: the pair kept apart, or one of them too late already
    assert ("separation" in skipped["first_failure"]
            or "unreachable: uav" in skipped["first_failure"]), skipped["first_failure"]
    planned = {x["vehicle"]: x["index"] for x in last["intercepts"]}
    assert planned[skipped["vehicle"]] == skipped["index"] + 1
    # the first failure is never retried with a skip (no failure before it)
    assert log.replans[0]["skipped"] is None
    assert replanning.replans_json(log.replans)["records"][-1]["skipped"] == skipped


def test_the_replanners_view_of_the_target_is_the_pace_laws(scenario, first_plan):
    """One law, one place: what the Replanner's gamma_error trigger judges (and the offset it
    sets at a switch) is what the warp block hands PacePI, fade included."""
    n_l = len(scenario.leaders)
    system = Replanner(scenario, first_plan)
    ctx = system.CreateDefaultContext()
    sample = np.tile([203.0, 0.8, 199.5], n_l)  # γ̂_k, r̂_k, t_k per leader
    system.GetInputPort("gamma_t_sample").FixValue(ctx, sample)
    warp = replanning.Warp(180.0, 190.0, 0.9)
    offset = np.concatenate([np.linspace(0.3, -0.2, n_l), [200.0]])  # δ_ℓ, t_s
    ctx.get_mutable_discrete_state(system._offset_state).SetFromVector(offset)
    block = warp_law_block("w", scenario.n, n_l, blend=scenario.monitoring.pace_blend)
    bctx = block.CreateDefaultContext()
    block.GetInputPort("gamma_t_sample").FixValue(bctx, sample)
    block.GetInputPort("warp").FixValue(bctx, warp.vector())
    block.GetInputPort("gamma").FixValue(bctx, np.zeros(scenario.n))
    block.GetInputPort("pace_offset").FixValue(bctx, offset)
    for t in (200.0, 201.5, 204.0, 207.0):
        bctx.SetTime(t)
        mapped = np.array(block.GetOutputPort("gamma_t_sample").Eval(bctx)).reshape(-1, 3)
        # the pace law's estimate: the mapped sample dead-reckoned at its mapped rate
        seen_by_pace = mapped[:, 0] + mapped[:, 1] * (t - mapped[:, 2])
        view = system._view(ctx, t, warp, ctx.get_discrete_state())
        np.testing.assert_allclose(view, seen_by_pace, rtol=0, atol=1e-9)
    # and without the offset, the plain map through the warp
    fleet = warp.fleet_time(203.0 + 0.8 * (207.0 - 199.5))
    np.testing.assert_allclose(system._view(ctx, 207.0, warp, None), fleet, atol=1e-12)


# ----- the window solve's numerics and the failed-window memory (issue 33) ---------------------
def test_a_failed_solve_reports_the_dense_checks_violations_at_its_returned_point(
        scenario, first_plan):
    """The infeasible window (two intercepts at one place and time): the SQP cannot succeed;
    what the error names is the dense check at the point it returns, and that point is the
    solve's best iterate, inside the trust region's reach (no iterate hundreds of m/s off)."""
    from drake_mon.planning.check import check_plan, describe_violations
    from drake_mon.planning.planner import check_tolerance
    from drake_mon.util.errors import PlanningError

    bad = _with(scenario, period=100.0)
    bad = dataclasses.replace(bad, planner=dataclasses.replace(bad.planner,
                                                               max_iterations=40))
    anchor = replanning.anchor_on(first_plan, 50.6)
    problem, _ = replanning.window_problem(bad, anchor, replanning.Warp(50.6, 50.6, 1.0),
                                           [1, 1, 0])
    with pytest.raises(PlanningError) as e:
        solve_problem(problem, bad, accept_stalled=True,
                      trust_radius=replanning.trust_radius(problem))
    err = e.value
    tol = check_tolerance(problem, bad.planner.tolerance)
    again = check_plan(problem, err.control_points, bad.planner.dense_samples, tol)
    assert again.margins == err.report.margins
    assert describe_violations(again) in str(err)
    assert "separation" in again.violated()
    # the best iterate: the limits kept within a small fraction of their size
    assert again.margins["speed_max"] > -0.1 * problem.limits.v_max
    assert again.margins["speed_min"] > -0.1 * problem.limits.v_min


def test_no_window_is_solved_twice_unchanged(scenario, first_plan, monkeypatch):
    """The Replanner's memory of failed windows: the same window (plan in force, next
    instants, rotation, skip, relaxed, refine) raises its failure again without a solve."""
    import drake_mon.systems.replan_solve as module
    calls = []
    real = module.solve_window

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, "solve_window", counted)
    bad = _with(scenario, period=100.0, triggers=["window"], holdoff=10.0)
    bad = dataclasses.replace(bad, planner=dataclasses.replace(bad.planner,
                                                               max_iterations=40))
    system = Replanner(bad, first_plan)
    system.records.append({})
    anchor = replanning.anchor_on(first_plan, 50.6)
    warp = replanning.Warp(50.6, 50.6, 1.0)
    rot = system._rotations[0]
    from drake_mon.util.errors import DrakeMonError
    with pytest.raises(DrakeMonError):
        system._window(bad, anchor, warp, np.array([3.0, 1.0, 2.0]), rotation=rot)
    assert len(calls) == 1
    with pytest.raises(DrakeMonError, match="the same window failed before"):
        system._window(bad, anchor, warp, np.array([3.0, 1.0, 2.0]), rotation=rot)
    assert len(calls) == 1
    # a changed window is solved (another refinement)
    with pytest.raises(DrakeMonError):
        system._window(bad, anchor, warp, np.array([3.0, 1.0, 2.0]), rotation=rot, refine=2)
    assert len(calls) == 2
    # and in a run, every solve of every replan is a different window
    log = Mission(bad, first_plan, t_final=125.0).run()
    keys = [(s["plan"], tuple(s["nexts"]), tuple(s["skip"]), s["relaxed"], s["refine"])
            for r in log.replans for s in r.get("solves", [])]
    assert len(keys) > len(log.replans) and len(keys) == len(set(keys))


def test_an_unreachable_window_names_the_run_not_a_scenario_field():
    """A replan window's reachability failure (what a relaxed replan's ``first_failure``
    keeps) reads in the run's own times — the fleet's virtual time γ and the intercept's
    target time — and names the window, not ``vehicles[i].intercept_time``, a field of the
    first plan the user may never have set."""
    from drake_mon.replanning import Anchor, Warp, window_problem

    scenario = load_scenario(LONG)
    n = scenario.n
    far = Anchor(gamma=120.0, position=np.full((n, 2), 5000.0),
                 velocity=np.tile([1.0, 0.0], (n, 1)), acceleration=np.zeros((n, 2)))
    with pytest.raises(ScenarioError) as e:
        window_problem(scenario, far, Warp(), [1] * n)
    assert e.value.where == "replan window from γ = 120.0 s"
    assert "vehicles[" not in str(e.value)
    assert e.value.message.startswith("unreachable: uav1 cannot fly from its reference at "
                                      "the join at γ = 120.0 s to its intercept #2 (target "
                                      "time 200.0 s)")
    assert "at γ = 200.0 s" in e.value.message
