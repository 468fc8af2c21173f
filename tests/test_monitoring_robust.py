"""Monitoring that holds on missions nobody tuned (issue 20): relaxed windows, reachability
decided before solving (against a brute-force Dubins search), the drift trigger, the scenario
generator and oracle, and small generated missions flown with every reachable intercept met."""

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_mon import replanning
from drake_mon.metrics import monitoring
from drake_mon.util.errors import DrakeMonError, ScenarioError
from drake_mon.planning.check import check_plan, start_join_error
from drake_mon.planning.dubins import dubins_path
from drake_mon.planning.reach import intercept_window, leg_reachable
from drake_mon.replanning import Warp, anchor_on, solve_window

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import monitoring_scenarios as ms  # noqa: E402

from test_replanning import first_plan, scenario  # noqa: E402,F401 (long_watch, its plan)

V_MIN, V_MAX, W_MAX = 0.8, 3.0, 0.6


# ----- relaxed windows -----------------------------------------------------------------------
def test_relaxed_window_when_the_target_stops_before_an_intercept(scenario, first_plan):
    """The target stopped 3 s before uav1's intercept (T = 50 s): the fleet is at γ_a = 47 s
    but the target at T_0 = 44 s, so the intercept comes 6 s after the switch 3 m ahead —
    too close to fly at the plan's v_min with the join held. Hard: no plan. Relaxed: a plan
    that passes the dense check of the hard rows and the join, with uav1's planned miss."""
    anchor = anchor_on(first_plan, 47.0)
    warp = Warp(47.0, 44.0, 1.0)
    with pytest.raises(DrakeMonError, match="uav1"):
        solve_window(scenario, anchor, warp, [0, 0, 0])
    plan, rows, _, _ = solve_window(scenario, anchor, warp, [0, 0, 0], relaxed=True)
    assert plan.epsilon == scenario.planner.epsilon
    problem, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0])
    soft, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0], relaxed=True)
    cps = plan.control_points
    # the hard rows (the intercept heading soft: only within 90° of θ is a row)
    report = check_plan(soft, cps, scenario.planner.dense_samples, 1e-6)
    hard = {"speed_min", "speed_max", "turn_rate", "separation", "initial_position",
            "initial_heading", "intercept_heading", "continuity"}
    assert all(report.margins[g] >= -1e-6 for g in hard), report.margins
    report = check_plan(problem, cps, scenario.planner.dense_samples, 1e-6)
    assert report.margins["intercept_position"] < 0  # uav1 misses: the window was infeasible
    assert start_join_error(problem, cps) <= 1e-6
    miss = {r["vehicle"]: r["planned_miss"] for r in rows}
    assert set(miss) == {"uav1", "uav2", "uav3"} and rows[0]["index"] == 0
    # the planned miss is the plan's own: its position at the intercept's γ against p_t(T)
    (x, y), _, _ = plan.virtual_target(0, np.array([rows[0]["gamma"]]))
    target = problem.tasks[0].intercept.target
    assert miss["uav1"] == pytest.approx(math.hypot(x[0] - target[0], y[0] - target[1]),
                                         abs=1e-9)
    assert 0.5 < miss["uav1"] < 6.0  # more than ε, less than the 6 m the target is away
    assert miss["uav2"] < 1e-3 and miss["uav3"] < 1e-3  # the others keep their intercepts


def test_relaxed_window_gives_up_the_heading_it_cannot_meet_with_the_position(
        scenario, first_plan):
    """uav1's first intercept (T = 50 s) asked 1.5 rad off the heading the plan flies it at,
    4 s after the switch at γ = 46 s: the Dubins bound says no flight reaches that pose in
    less than 7.4 s (decided before solving). Relaxed, the heading is a penalized term: the
    plan passes the dense check of every hard group (limits, separation, the join, the
    heading within 90° of θ) and logs for each intercept a planned heading error equal to
    its own (the direction of its velocity there against θ); uav1 keeps its position
    (within ε) and gives up heading, where the relaxed window with the heading hard
    (``relax_heading_weight: 0``, as before) finds no plan on this grid."""
    from drake_mon.planning.check import _angle_error
    vehicles = list(scenario.vehicles)
    theta = scenario.intercept_headings()[0] + 1.5
    vehicles[0] = dataclasses.replace(vehicles[0], intercept_heading=theta)
    turned = dataclasses.replace(scenario, vehicles=vehicles)
    anchor, warp = anchor_on(first_plan, 46.0), Warp(46.0, 46.0, 1.0)
    with pytest.raises(ScenarioError, match=r"uav1 cannot be over its intercept 1"):
        solve_window(turned, anchor, warp, [0, 0, 0])
    plan, rows, _, _ = solve_window(turned, anchor, warp, [0, 0, 0], relaxed=True)
    problem, _ = replanning.window_problem(turned, anchor, warp, [0, 0, 0], relaxed=True)
    assert problem.heading_weight == turned.monitoring.relax_heading_weight == 25.0
    cps = plan.control_points
    report = check_plan(problem, cps, turned.planner.dense_samples, 1e-6)
    hard = {"speed_min", "speed_max", "turn_rate", "separation", "initial_position",
            "initial_heading", "intercept_heading", "continuity"}
    assert all(report.margins[g] >= -1e-6 for g in hard), report.margins
    assert start_join_error(problem, cps) <= 1e-6
    for i, r in enumerate(rows):  # the logged heading error is the plan's own
        _, (dx, dy), _ = plan.virtual_target(i, np.array([r["gamma"]]))
        own = _angle_error(math.atan2(dy[0], dx[0]), problem.tasks[i].intercept.heading)
        assert r["planned_heading_error"] == pytest.approx(own, abs=1e-9)
    err = {r["vehicle"]: r["planned_heading_error"] for r in rows}
    miss = {r["vehicle"]: r["planned_miss"] for r in rows}
    assert 0.5 < err["uav1"] < 0.5 * math.pi and miss["uav1"] < turned.planner.epsilon
    assert err["uav2"] < 0.05 and err["uav3"] < 0.05  # the others nearly keep theirs
    stiff = dataclasses.replace(turned, monitoring=dataclasses.replace(
        turned.monitoring, relax_heading_weight=0.0))
    with pytest.raises(DrakeMonError, match="uav1"):  # the SQP stalls with v_min broken
        solve_window(stiff, anchor, warp, [0, 0, 0], relaxed=True)


def test_relaxed_problem_keeps_the_hard_rows_and_only_softens_the_intercepts(
        scenario, first_plan):
    anchor = anchor_on(first_plan, 30.0)
    hard, _ = replanning.window_problem(scenario, anchor, Warp(30.0, 30.0, 1.0), [0, 0, 0])
    soft, _ = replanning.window_problem(scenario, anchor, Warp(30.0, 30.0, 1.0), [0, 0, 0],
                                        relaxed=True)
    assert soft.limits == hard.limits and soft.d_safe == hard.d_safe
    assert soft.tasks is hard.tasks or all(
        a.intercept.time == b.intercept.time and a.intercept.heading == b.intercept.heading
        and np.array_equal(a.start_velocity, b.start_velocity)
        for a, b in zip(soft.tasks, hard.tasks))
    assert soft.breaks.tolist() == hard.breaks.tolist()
    assert soft.epsilon == replanning.RELAXED_RADIUS
    assert soft.intercept_weight == scenario.monitoring.relax_weight


def test_window_unreachable_before_solving_names_the_vehicle(scenario, first_plan):
    """uav1 has flown 2 s past its intercept place (T = 50 s) when the target turns out to
    be 5 s behind: the intercept comes 3 s after the switch, 2 m behind the vehicle. The
    straight-line check passes (2 m in 3 s), but turning around takes a circle of the plan's
    tightest radius: said before any solve, naming the vehicle and the time it needs."""
    anchor = anchor_on(first_plan, 52.0)
    with pytest.raises(ScenarioError, match=r"uav1 cannot be over its intercept 1 \(T = 50 s\)"
                                            r" 3.00 s after the switch: it needs at least"):
        solve_window(scenario, anchor, Warp(52.0, 47.0, 1.0), [0, 0, 0])


# ----- reachability against a brute-force Dubins search --------------------------------------
def brute_force(p0, h0, p1, h1, T, radii=400, loops=8):
    """Every constant-speed flight of a fine grid: a Dubins path of radius ρ (400 radii from
    v_min/ω to 10 v_max/ω) with k < 8 loiter circles of radius ρ, flown at v = ℓ/T:
    reachable when one has v ∈ [v_min, v_max] and ρω ≥ v. Returns (found, shortest ℓ)."""
    shortest = math.inf
    for rho in np.linspace(V_MIN / W_MAX, 10 * V_MAX / W_MAX, radii):
        L = dubins_path(p0, h0, p1, h1, rho).length
        shortest = min(shortest, L)
        for k in range(loops):
            v = (L + 2 * math.pi * k * rho) / T
            if V_MIN <= v <= V_MAX and rho * W_MAX >= v:
                return True, shortest
    return False, shortest


CASES = {
    # name: (start pose, intercept pose, T, expected)
    "direct": (([0.0, 0.0], 0.0), ([20.0, 5.0], 0.3), 12.0, True),
    "only with a loiter": (([0.0, 0.0], 0.0), ([5.0, 0.0], 0.0), 30.0, True),
    "not at all (too far)": (([0.0, 0.0], 0.0), ([100.0, 0.0], 0.0), 20.0, False),
    "not at all (behind, too soon)": (([0.0, 0.0], 0.0), ([-3.0, 0.0], 0.0), 3.0, False),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_reachability_matches_a_brute_force_dubins_search(name):
    (p0, h0), (p1, h1), T, expected = CASES[name]
    w = intercept_window(p0, h0, p1, h1, V_MIN, V_MAX, W_MAX)
    decided = w.decide(T)
    found, _ = brute_force(p0, h0, p1, h1, T)
    assert decided is expected
    if expected:
        assert found  # the brute force finds a flight too
    else:
        assert not found
        # and the bound is sound: no flight of the brute force arrives before it
        assert not brute_force(p0, h0, p1, h1, w.earliest_bound * 0.999)[0]


def test_loiter_case_needs_the_loiter():
    """5 m ahead with 30 s to lose: no Dubins path without a circle is slow enough."""
    w = intercept_window([0, 0], 0.0, [5, 0], 0.0, V_MIN, V_MAX, W_MAX)
    v, rho, k = w.witness(30.0)
    assert k >= 1 and V_MIN <= v <= V_MAX and rho * W_MAX >= v - 1e-12
    assert not brute_force([0, 0], 0.0, [5, 0], 0.0, 30.0, loops=1)[0]


def test_witness_guess_leg_loiters_at_one_speed_to_the_intercept_pose():
    """The guess option legs="witness" (benchmarks/bench_window_guess.py compares it with the
    default fit): a leg that must lose time is the constant-speed witness — it ends on the
    intercept's pose after exactly T at one speed inside the guess's range, longer than the
    Dubins path by whole loiter circles; a leg with no time to lose has no witness."""
    import types
    from drake_mon.planning import guess

    lim = types.SimpleNamespace(v_min=V_MIN, v_max=V_MAX, omega_max=W_MAX)
    problem = types.SimpleNamespace(limits=lim)
    span = V_MAX - V_MIN
    v_lo, v_hi = V_MIN + guess.SPEED_MARGIN * span, V_MAX - guess.SPEED_MARGIN * span
    chain, v = guess._witness_leg([0.0, 0.0], 0.0, [5.0, 0.0], 0.0, 30.0, problem, True)
    end, heading = chain.end_pose()
    assert np.allclose(end, [5.0, 0.0], atol=1e-6)
    assert math.remainder(heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    assert v == pytest.approx(chain.length / 30.0) and v_lo - 1e-9 <= v <= v_hi + 1e-9
    assert chain.length > dubins_path([0, 0], 0.0, [5, 0], 0.0, v / W_MAX).length + 1.0
    assert guess._witness_leg([0.0, 0.0], 0.0, [40.0, 0.0], 0.0, 20.0, problem, True) is None


def test_reachable_only_by_another_vehicle():
    """Two vehicles, one intercept 12 s away: the scheduled one 60 m off cannot make it (its
    earliest arrival is 20 s), the other 15 m off can; both decisions match the brute force."""
    pose, T = ([40.0, 0.0], 0.0), 12.0
    far = intercept_window([-20.0, 0.0], 0.0, *pose, V_MIN, V_MAX, W_MAX)
    near = intercept_window([25.0, 2.0], 0.0, *pose, V_MIN, V_MAX, W_MAX)
    assert far.decide(T) is False and far.earliest_bound == pytest.approx(20.0, rel=1e-6)
    assert near.decide(T) is True
    assert not brute_force([-20.0, 0.0], 0.0, *pose, T)[0]
    assert brute_force([25.0, 2.0], 0.0, *pose, T)[0]


def test_random_legs_agree_with_the_brute_force():
    """On 40 random legs the decisions that the bounds make agree with the brute force."""
    rng = np.random.default_rng(5)
    decided = 0
    for _ in range(40):
        p1 = rng.uniform(-30, 30, 2)
        h0, h1 = rng.uniform(-math.pi, math.pi, 2)
        T = float(rng.uniform(2, 40))
        verdict = intercept_window([0, 0], h0, p1, h1, V_MIN, V_MAX, W_MAX).decide(T)
        if verdict is None:
            continue
        decided += 1
        assert verdict == brute_force([0, 0], h0, p1, h1, T, radii=150)[0]
    assert decided >= 30


def test_leg_reachable_asks_the_planner_between_the_bounds(scenario):
    """A leg the bounds leave open (6 m ahead, 7 s: slower than the straight line at v_min
    would be, too short for a circle) is decided by a solve of that leg."""
    w = intercept_window([0, 0], 0.0, [6, 0], 0.0, V_MIN, V_MAX, W_MAX)
    assert w.decide(9.0) is None
    ok, how = leg_reachable([0, 0], 0.0, [6, 0], 0.0, 9.0, V_MIN, V_MAX, W_MAX, 0.5, scenario)
    assert how.startswith("planner")
    assert leg_reachable([0, 0], 0.0, [6, 0], 0.0, 9.0, V_MIN, V_MAX, W_MAX, 0.5, scenario,
                         use_planner=False) == (None, "undecided by the bounds")


# ----- the generator and the oracle ----------------------------------------------------------
def test_generated_scenarios_follow_the_issue_ranges():
    for seed in ms.SEEDS[:10]:
        s = ms.scenario(seed)
        assert ms.generate(seed) == ms.generate(seed)  # same seed, same scenario
        assert 3 <= s.n <= 6 and 1 <= len(s.leaders) <= 2
        assert 400.0 <= s.monitoring.until <= 600.0
        assert all(abs(p.curvature) <= 0.04 for p in s.target.path.segments)
        assert s.network.topology == "random" and 0.05 <= s.network.dropout_probability <= 0.25
        ch = s.target.speed_changes
        assert 2 <= len(ch) <= 6 and len(ch) % 2 == 0
        for a, b in zip(ch[0::2], ch[1::2]):
            assert b.speed == 1.0 and a.time >= s.t_f
            slow, stop, sprint = 0.5 <= a.speed <= 0.9, a.speed < 1e-5, 1.1 <= a.speed <= 1.4
            assert slow or stop or sprint
            held = b.time - a.time - a.ramp
            assert (10 <= held <= 40) if stop else (20 <= held <= 100)


def test_oracle_true_clock_times_and_verdicts():
    s = ms.scenario(ms.SEEDS[0])
    from drake_mon.path import TargetModel
    model = TargetModel(s.target)
    rows = ms.oracle(s)
    assert len(rows) == sum(len(x) for x in replanning.schedule(s))
    for r in rows:
        # the true target is at the intercept's nominal place at the clock time given
        s_true = float(model.true.distance(np.float64(r["clock_time"])))
        assert s_true == pytest.approx(r["scheduled_time"] * s.target.nominal_speed, abs=1e-6)
    assert all(r["reachable"] for r in rows)  # 3 m/s vehicles, a ≤ 1.4 m/s target


# ----- small generated missions --------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("seed", ms.SMALL_SEEDS)
def test_small_generated_mission_meets_every_reachable_intercept(seed):
    import bench_monitoring as bm
    r = bm.run_seed(seed, small=True)
    assert "first_plan_error" not in r
    assert r["intercepts"]["missed"] == 0, r["missed"]
    assert r["intercepts"]["not reached"] == 0
    assert r["intercepts"]["met"] == r["reachable"] == r["scheduled"]
    assert r["failed"] == 0, r["failures"]
    assert r["min_separation"] >= r["d_safe"]


def test_two_intercepts_at_one_place_and_time_switch_relaxed(scenario, first_plan):
    """period = 100 s puts uav1's second intercept (150 s) on uav3's first, at the same place
    and time: no window keeps them d_safe apart with hard intercepts (test_replanning's
    failure cases). Relaxed, the replan switches: the plan keeps the separation, the two
    intercepts share the miss (together ≥ d_safe: the vehicles are that far apart), and the record
    names them with their planned misses and the hard window's failure. With reassignment on
    (the default) the fleet does better: one vehicle takes both instants (same place, same
    time) and the window plans no miss — given the iterations: within the replan's budget
    (35 × n SQP iterations) the hard window (no refined retry: it fails on separation) and the
    relaxed one fit, the reassigned retry does not, and the relaxed plan flies."""
    from drake_mon.mission import Mission
    import drake_mon.systems.replan_solve as module
    bad = dataclasses.replace(scenario, monitoring=dataclasses.replace(
        scenario.monitoring, period=100.0, triggers=["window"], holdoff=10.0))
    log = Mission(bad, first_plan, t_final=60.0).run()
    rec = log.replans[0]
    assert rec["outcome"] == "switched" and rec["relaxed"] and not rec["fallback"], rec
    assert [(s["relaxed"], s["refine"]) for s in rec["solves"]] == [(False, 1), (True, 2)]
    roomy = module.REPLAN_ITERATIONS
    module.REPLAN_ITERATIONS = 1000
    try:
        log = Mission(bad, first_plan, t_final=60.0).run()
    finally:
        module.REPLAN_ITERATIONS = roomy
    rec = log.replans[0]
    assert rec["outcome"] == "switched" and not rec["relaxed"], rec
    (move,) = rec["reassigned"]
    assert (move["scheduled"], move["time"], move["to"]) == ("uav3", 150.0, "uav1")
    assert move["decided_by"] == "solve" and move["from_planned_miss"] > 0.5
    assert move["planned_miss"] < 1e-3
    bad = dataclasses.replace(bad, monitoring=dataclasses.replace(bad.monitoring,
                                                                  reassign=False))
    log = Mission(bad, first_plan, t_final=60.0).run()
    rec = log.replans[0]
    assert rec["outcome"] in ("switched", "planned") and rec["relaxed"]
    assert "separation" in rec["relaxed"]["first_failure"]
    miss = rec["relaxed"]["planned_miss"]
    assert set(miss) == {"uav1[1]", "uav2[0]", "uav3[0]"}
    heading = rec["relaxed"]["planned_heading_error"]  # soft too, within 90° of θ
    assert set(heading) == set(miss) and all(0.0 <= e < 0.5 * math.pi for e in heading.values())
    d_safe = bad.d_safe
    assert miss["uav1[1]"] + miss["uav3[0]"] >= d_safe - 1e-3
    assert miss["uav2[0]"] < 1e-3
    assert replanning.summary(log.replans)["failed"] == 0
    assert replanning.replans_json(log.replans)["records"][0]["relaxed"] == rec["relaxed"]


# ----- the drift trigger ---------------------------------------------------------------------
def _replanner_stream(scenario, plan, gamma, rate, t_end):
    """A Replanner alone, its leader's sample a target at γ̂_t = 20 + rate·t measured every
    0.1 s ([γ̂_k, r̂_k = rate, t_k]), simulated to t_end; returns its records."""
    from pydrake.systems.analysis import Simulator
    from drake_mon.systems.replanner import Replanner
    system = Replanner(scenario, plan)
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    system.GetInputPort("gamma").FixValue(ctx, np.asarray(gamma, float))
    system.GetInputPort("gamma_dot").FixValue(ctx, np.ones(scenario.n))
    system.GetInputPort("saturated").FixValue(ctx, np.zeros(1))
    port = system.GetInputPort("gamma_t_sample")
    for k in range(int(round(t_end / 0.1)) + 1):
        t_k = 0.1 * k
        port.FixValue(ctx, np.array([20.0 + rate * t_k, rate, t_k]))
        sim.AdvanceTo(t_k + 0.05)
    return system.records


def test_drift_trigger_fires_when_the_measured_rate_moves_the_next_intercept(scenario,
                                                                              first_plan):
    """The fleet at γ = 20 s under the identity warp; the leader measures the target from
    γ̂_t = 20 s on at a steady rate. At the planned rate (1.0) nothing triggers; slowed to
    0.9, uav1's intercept 30 s ahead comes 3.3 s later — beyond max(drift = 1 s,
    0.2 × 0.25 × 30 s = 1.5 s) + 3 standard errors of the arrival (long_watch's sensor,
    σ = 0.05 m: after 2 s of samples σ_r = 0.018, 3 × 30 s × σ_r/0.9² = 2.0 s, not yet;
    at 2.2 s σ_r = 0.0157, 1.74 s): a drift replan at 2.2 s, planned at the fitted rate. At
    0.97 (0.93 s later) it is absorbed."""
    from test_replanning import _with
    c = _with(scenario, triggers=["coordination"], holdoff=0.0, drift=1.0, drift_share=0.2,
              gamma_error=100.0)
    assert c.monitoring.rate_window == 4.0 and c.target.sensor_noise == 0.05
    g = [20.0] * 3
    for rate, fires in ((1.0, False), (0.97, False), (0.9, True)):
        records = _replanner_stream(c, first_plan, g, rate, 3.0)
        triggers = [r["trigger"] for r in records]
        assert (triggers[:1] == ["drift"]) is fires, (rate, triggers)
        if fires:
            assert records[0]["time"] == pytest.approx(2.2)
            assert records[0]["rate"] == pytest.approx(0.9, abs=1e-9)


def test_an_instant_is_covered_by_whichever_vehicle_is_over_the_target():
    """monitoring.covered: the nearest vehicle at that clock time, within ε or not."""
    from types import SimpleNamespace
    t = np.array([0.0, 1.0, 2.0])
    target = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    uav = np.zeros((3, 2, 3))
    uav[:, 0, :2] = target + [0.0, 3.0]  # the scheduled vehicle 3 m off
    uav[:, 1, :2] = target + [0.3, 0.0]  # another one 0.3 m ahead of the target
    log = SimpleNamespace(t=t, uav_state=uav, target_position=target, n=2)
    assert monitoring.covered(log, 1.5, 0.5, ["a", "b"]) == {
        "fleet_miss": pytest.approx(0.3), "covered_by": "b"}
    assert monitoring.covered(log, 1.5, 0.2, ["a", "b"])["covered_by"] is None
    assert monitoring.covered(log, None, 0.5, ["a", "b"]) == {"fleet_miss": None,
                                                              "covered_by": None}


def test_a_refined_window_has_twice_the_segments(scenario, first_plan):
    anchor = anchor_on(first_plan, 30.0)
    warp = Warp(30.0, 30.0, 1.0)
    base, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0])
    fine, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0], refine=2)
    assert fine.segments == 2 * base.segments and fine.t_f == base.t_f
    # and segments stay shorter than 3/4 of the time to the nearest intercept (20 s here)
    assert base.h <= replanning.NEAR_SEGMENT * 20.0 + 1e-9


# ----- reassignment: the fleet, not the vehicle, watches the target ---------------------------
REASSIGN = """
name: reassign
description: uav2 starts 50 m behind; the target runs 30 % fast from t = 21 s for 20 s, so
  uav2 cannot be over it at T = 40 s, and uav1, which flew T = 20 s, can.
t_f: 60.0
delta: 20.0
random_seed: 3
vehicles:
  - {name: uav1, initial_position: [-5.0, 4.0], initial_heading: 0.0, intercept_heading: 0.0}
  - {name: uav2, initial_position: [-50.0, 0.0], initial_heading: 0.0, intercept_heading: 0.0}
  - {name: uav3, leader: true, initial_position: [-10.0, -4.0], initial_heading: 0.0,
     intercept_heading: 0.0}
limits: {v_min: 0.8, v_max: 3.0, omega_max: 0.6}
target:
  path: {start: [0.0, 0.0], heading: 0.0, segments: [{length: 400.0, curvature: 0.0}]}
  speed_changes:
    - {time: 21.0, speed: 1.3, ramp: 1.0}
    - {time: 41.0, speed: 1.0, ramp: 1.0}
  sensor_noise: 0.0
planner: {degree: 7, segments: 6, elevation: 4, epsilon: 0.5}
network: {rate: 10.0, topology: schedule, schedule: [], dropout_probability: 0.0}
monitoring: {until: 120.0, replan: true, triggers: [window, coordination]}
simulator: {integration_scheme: runge_kutta2, max_step_size: 0.05, use_error_control: false}
"""


@pytest.fixture(scope="module")
def reassign_scenario():
    from drake_mon.scenario import parse_scenario
    return parse_scenario(REASSIGN)


def test_the_rotation_shifts_from_the_reassigned_instant_on():
    from drake_mon.replanning.rotation import Rotation
    rot = Rotation([20.0, 40.0, 60.0], 60.0)  # instants 20, 40, 60, 80, …: uav1, 2, 3, 1, …
    assert rot.time([0, 1, 4]).tolist() == [20.0, 40.0, 100.0]
    assert [rot.owner(m) for m in range(6)] == [0, 1, 2, 0, 1, 2]
    assert rot.scheduled(4) == (1, 1) and rot.instant(1, 1) == 4
    assert rot.count(120.0) == 6 and rot.count(119.0) == 5
    moved = rot.reassign(1, 0)  # T = 40 s to uav1: then uav2 at 60 s, uav3 at 80 s, …
    assert [moved.owner(m) for m in range(7)] == [0, 0, 1, 2, 0, 1, 2]
    assert moved.scheduled(1) == (1, 0)  # the instant is still uav2's intercept 0
    assert moved.next_owned(1, 1) == 2 and moved.next_owned(0, 1) == 1
    assert moved.owned(2, 120.0) == [3] and moved.owned(0, 120.0) == [0, 1, 4]
    # next instants: uav1 had passed T = 20 s (next 3), uav2 and uav3 were on 1 and 2
    assert moved.renumber([3, 1, 2], 1).tolist() == [1, 2, 3]
    # a later reassignment from an earlier instant replaces the shift after it
    again = moved.reassign(4, 2).reassign(2, 2)
    assert again.shifts == ((0, 0), (1, 2), (2, 0)) and again.owner(2) == 2
    # and the verdict replays what the replans that switched logged, in order
    scen = type("S", (), {"intercept_times": lambda self: [20.0, 40.0, 60.0],
                          "monitoring_period": lambda self: 60.0,
                          "names": ["uav1", "uav2", "uav3"]})()
    records = [{"outcome": "failed", "reassigned": [{"instant": 2, "to": "uav1"}]},
               {"outcome": "switched", "reassigned": [{"instant": 1, "to": "uav1"}]},
               {"outcome": "switched", "reassigned": None}]
    assert Rotation.replay(scen, records).shifts == moved.shifts


def test_the_run_ends_on_the_shifted_schedule(reassign_scenario):
    """Each vehicle's last instant up to ``until`` + Δ/4; a vehicle the shift leaves without
    one has nothing to wait for."""
    from drake_mon.replanning.rotation import Rotation
    s = dataclasses.replace(reassign_scenario, monitoring=dataclasses.replace(
        reassign_scenario.monitoring, until=60.0))
    assert replanning.final_goal(s).tolist() == [25.0, 45.0, 65.0]
    moved = Rotation.of(s).reassign(1, 0)  # uav1 flies 20 and 40 s, uav2 60 s, uav3 none
    assert replanning.schedule(s, moved) == [[20.0, 40.0], [60.0], []]
    assert replanning.final_goal(s, moved).tolist() == [45.0, 65.0, -math.inf]


def _anchor(positions, speed=1.5):
    p = np.asarray(positions, float)
    v = np.tile([speed, 0.0], (len(p), 1))
    return replanning.Anchor(25.0, p, v, np.zeros_like(p))


def test_the_assignment_rule_on_constructed_reachability(reassign_scenario):
    """The straight road: instant T is at (T, 0) heading 0; the window starts at γ_a = T_0 =
    25 s (rate 1), so T = 40 s comes 15 s after the join, 60 s after 35 s, 80 s after 55 s.
    uav2 (on T = 40 s) is 60 m short of it: no flight gets there in 15 s even at its own
    v_max (3 m/s). uav1 (next: T = 80 s) and uav3 (T = 60 s) can, and uav2 can fly either
    later instant: the linear assignment on the bounds gives T = 40 s to another vehicle
    before any solve, uav3 keeps T = 60 s (the keep bonus) and uav2 takes T = 80 s."""
    s = reassign_scenario
    warp = Warp(25.0, 25.0, 1.0)
    rot = replanning.Rotation.of(s)
    nexts = [3, 1, 2]
    anchor = _anchor([[18.0, 4.0], [-20.0, 0.0], [22.0, -4.0]])
    t, w = replanning.instant_window(s, anchor, warp, rot, 1, 1, s.limits)
    assert t == pytest.approx(15.0) and w.earliest_bound > 19.0  # ≈ 59.5 m / 3 m/s
    bounds = replanning.Assignment(s, anchor, warp, rot).bounds([1, 2, 3])
    assert bounds["tier"].tolist() == [[0, 0, 0], [3, 0, 0], [0, 0, 0]]
    new, renumbered, moves = replanning.assign(s, anchor, warp, rot, nexts)
    m = moves[0]
    assert (m["instant"], m["scheduled"], m["index"], m["time"]) == (1, "uav2", 0, 40.0)
    assert m["from"] == "uav2" and m["to"] == "uav1" and m["decided_by"] == "assignment"
    assert m["time_to_go"] == pytest.approx(15.0)
    assert m["to_earliest"] <= m["time_to_go"] and "not at all" in m["reason"]
    assert [new.owner(x) for x in range(1, 4)] == [0, 2, 1]
    assert renumbered.tolist() == [1, 3, 2]
    # every shift is logged: the verdict's replay rebuilds the rotation
    records = [{"outcome": "switched", "trigger": "window", "reassigned": moves}]
    assert replanning.Rotation.replay(s, records).shifts == new.shifts
    assert replanning.summary(records)["reassigned"] == sum(
        x["from"] != x["to"] for x in moves) == 2
    # the window then plans the new owners
    _, rows = replanning.window_problem(s, anchor, warp, renumbered, rotation=new)
    assert [(r["vehicle"], r["scheduled"], r["index"], r["time"]) for r in rows] == [
        ("uav1", "uav2", 0, 40.0), ("uav2", "uav1", 1, 80.0), ("uav3", "uav3", 0, 60.0)]

    # late only under the window's limits (the pace margin: 2.31 m/s), not at its own
    # (3 m/s): tier 2, moved before solving too (it used to wait for a relaxed solve)
    near = _anchor([[18.0, 4.0], [0.0, 0.0], [22.0, -4.0]])
    t2, w2 = replanning.instant_window(s, near, warp, rot, 1, 1)
    assert t2 < w2.earliest_bound
    tiers = replanning.Assignment(s, near, warp, rot).bounds([1, 2, 3])["tier"]
    assert tiers[1, 0] == 2
    moved = replanning.assign(s, near, warp, rot, nexts)
    assert moved[0].owner(1) != 1 and moved[2][0]["from"] == "uav2"

    # uav2 so far behind that it can make none of them: nothing moves (it keeps its own)
    far = _anchor([[18.0, 4.0], [-150.0, 0.0], [22.0, -4.0]])
    same, kept, none = replanning.assign(s, far, warp, rot, nexts)
    assert none == [] and same is rot and kept.tolist() == nexts

    # the only vehicle that can make T = 40 s gets it: uav1 and uav2 far behind
    only = _anchor([[-30.0, 4.0], [-20.0, 0.0], [22.0, -4.0]])
    b = replanning.Assignment(s, only, warp, rot).bounds([1, 2, 3])
    assert [b["tier"][v, 0] for v in range(3)] == [3, 3, 0]
    new, renumbered, moves = replanning.assign(s, only, warp, rot, nexts)
    assert new.owner(1) == 2
    _, rows = replanning.window_problem(s, only, warp, renumbered, rotation=new)
    assert {r["vehicle"]: r["time"] for r in rows}["uav3"] == 40.0

    # free means between intercepts: at γ_a = 15 s uav1 still has T = 20 s ahead and uav2
    # T = 40 s, so neither takes uav3's T = 60 s, however far behind uav3 is
    early = replanning.Anchor(15.0, np.array([[10.0, 4.0], [20.0, 0.0], [-100.0, -4.0]]),
                              np.tile([1.5, 0.0], (3, 1)), np.zeros((3, 2)))
    warp15 = Warp(15.0, 15.0, 1.0)
    t3, w3 = replanning.instant_window(s, early, warp15, rot, 2, 2, s.limits)
    assert t3 < w3.earliest_bound  # uav3 cannot make it
    assert replanning.assign(s, early, warp15, rot, [0, 1, 2])[2] == []


def test_the_linear_assignment_is_the_least_cost_one_and_can_exclude_a_vehicle():
    """assign_instants against every permutation (the brute force), and a vehicle excluded
    (lost): its instant goes to the one vehicle free for it, one instant stays unassigned."""
    import itertools
    from drake_mon.planning.assignment import TIER_COST, assign_instants, tiers
    rng = np.random.default_rng(5)
    for _ in range(20):
        k = 4
        t = np.sort(rng.uniform(5.0, 60.0, k))
        own = rng.uniform(0.0, 50.0, (k, k))
        win = own * rng.uniform(1.0, 1.4, (k, k))
        flown = win * rng.uniform(1.0, 1.2, (k, k))
        sure = (t[None, :] >= flown) & (rng.uniform(size=(k, k)) < 0.7)
        cur = rng.permutation(k)
        d = assign_instants(t, own, win, flown, sure, cur)
        tier = tiers(t, own, win, sure)
        slack = np.clip((t[None, :] - flown) / 10.0, -1, 1)
        cost = np.asarray(TIER_COST)[tier] - 0.1 * slack
        cost[cur, np.arange(k)] -= 1.5
        brute = min(sum(cost[p[x], x] for x in range(k)) for p in itertools.permutations(range(k)))
        assert d.cost == pytest.approx(brute)
        assert sorted(d.owner.tolist()) == list(range(k))
    # three instants, three vehicles; vehicle 0 lost: vehicle 1 is the only one for instant 0
    t = np.array([10.0, 30.0, 50.0])
    own = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 5.0], [40.0, 20.0, 20.0]])
    sure = t[None, :] >= own + 1.0
    d = assign_instants(t, own, own, own + 1.0, sure, current=[0, 1, 2], exclude=[0])
    assert d.owner[0] == 1 and d.owner.tolist().count(-1) == 1 and 0 not in d.owner
    assert d.tier[0] == 0


@pytest.fixture(scope="module")
def reassign_runs(reassign_scenario):
    """The reassignment mission flown with reassignment and without (seconds each)."""
    from drake_mon.mission import Mission
    from drake_mon.planning import plan
    s = reassign_scenario
    first = plan(s, progress=False)
    on = Mission(s, first)
    log_on = on.run()
    off = dataclasses.replace(s, monitoring=dataclasses.replace(s.monitoring, reassign=False))
    return s, on, log_on, Mission(off, first).run()


def test_reassignment_the_other_vehicle_meets_the_intercept(reassign_runs):
    from drake_mon.replanning.rotation import Rotation
    s, mission, log, _ = reassign_runs
    eps = s.planner.epsilon
    replans = [r for r in log.replans if r["outcome"] == "switched" and r["reassigned"]]
    assert len(replans) == 1
    t, moves = replans[0]["time"], replans[0]["reassigned"]
    assert 21.0 < t < 30.0  # after the sprint was measured, before T = 40 s came
    move = moves[0]
    assert (move["instant"], move["scheduled"], move["index"], move["from"]) == \
        (1, "uav2", 0, "uav2")
    # late by the window's limits, not by uav2's own (tier 2): moved by the assignment,
    # before any solve, and the window planned with hard intercepts
    assert move["decided_by"] == "assignment" and replans[0]["relaxed"] is None
    assert move["from_earliest"] > move["time_to_go"] >= move["to_earliest"]
    assert "only beyond the window's limits" in move["reason"]
    verdict = {(x["vehicle"], x["index"]): x for x in monitoring.intercepts(log, s)}
    x = verdict[("uav2", 0)]
    assert x["assigned"] == move["to"] != "uav2"
    assert x["outcome"] == "intercepted" and x["miss_distance"] <= eps
    assert x["covered_by"] == move["to"]
    # every instant met by the vehicle it was assigned to, as the rotation replayed says
    flown = Rotation.replay(s, log.replans)
    order = ["uav1", "uav2", "uav3"]
    for (name, k), rec in verdict.items():
        assert rec["assigned"] == order[flown.owner(3 * k + order.index(name))]
        assert rec["outcome"] == "intercepted" and rec["miss_distance"] <= eps, rec
        assert rec["covered_by"] == rec["assigned"]
    # the run ended on the shifted schedule: each vehicle past its own last instant by Δ/4
    goal = replanning.final_goal(s, flown)
    assert mission.handles.replanner.goal.tolist() == goal.tolist()
    assert log.ending.reason == "schedule passed"
    assert (log.target_time[-1] >= goal - 1e-9).all()
    assert not (log.target_time[-3] >= goal).all()


def test_without_reassignment_that_instant_is_missed(reassign_runs):
    s, _, _, log = reassign_runs
    assert replanning.summary(log.replans)["reassigned"] == 0
    assert all(not r["reassigned"] for r in log.replans)
    x = {(x["vehicle"], x["index"]): x for x in monitoring.intercepts(log, s)}[("uav2", 0)]
    assert x["assigned"] == "uav2" and x["outcome"] == "missed"
    assert x["miss_distance"] > 2 * s.planner.epsilon and x["covered_by"] is None


def test_reassign_is_a_validated_switch():
    from drake_mon.scenario import parse_scenario
    from drake_mon.util.errors import DrakeMonError as Error
    assert parse_scenario(REASSIGN).monitoring.reassign is True
    with pytest.raises(Error, match="monitoring.reassign"):
        parse_scenario(REASSIGN.replace("replan: true", "replan: true, reassign: 3"))


def test_a_lost_vehicle_has_no_instant_to_assign(reassign_scenario):
    """uav2 lost from instant 1 (T = 40 s): its next instant is GONE, which is no instant of
    the window. uav1 and uav3 are 40–45 m behind the road's start, so T = 40 s (15 s after
    the join) is beyond both and one instant is left to the solve; the assignment gives
    only real instants (GONE given to uav3 once shifted the rotation at instant 2⁴⁰, and
    every later :meth:`~drake_mon.replanning.rotation.Rotation.next_owned` counted up to it)."""
    from drake_mon.replanning.rotation import GONE, Rotation
    s = reassign_scenario
    rot = Rotation.of(s).without(1, 1)
    nexts = rot.renumber([3, 1, 2], 1)
    assert nexts.tolist() == [2, GONE, 1]
    anchor = _anchor([[-20.0, 4.0], [-20.0, 0.0], [-25.0, -4.0]])
    new, renumbered, moves = replanning.assign(s, anchor, Warp(25.0, 25.0, 1.0), rot, nexts,
                                               exclude=(1,))
    assert all(m["instant"] < GONE for m in moves)
    assert all(start < GONE for start, _ in new.shifts)
    assert renumbered.tolist() == [2, GONE, 1]
