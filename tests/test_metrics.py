"""The monitor: intercepts judged at the instant γ_i = iΔ, one ‖x_TC‖, and a verdict that keeps
the mission's requirements apart from Theorem 1's assumptions and conditions."""

import copy
import math
from types import SimpleNamespace

import numpy as np
import pytest

from drake_mon import metrics
from drake_mon.analysis.error_dynamics import model_for
from drake_mon.mission import simulate
from drake_mon.mission.log import MissionLog
from drake_mon.scenario import load_scenario

from reference_plan import offset_path_plan


def _crossing_log(offset, v_uav=2.0, v_target=1.0, T=50.0):
    """A hand-made log: the target drives along the x axis at v_target; the UAV flies its plan
    p(γ) = (v_target·T, v_uav·(γ − T)), across the road at γ = T, with a virtual time running
    ``offset`` seconds ahead of the clock (γ(t) = t + offset): it crosses at t = T − offset,
    while the target gets there at t = T."""
    t = np.arange(0.0, 100.0 + 1e-9, 0.05)
    K = len(t)
    uav = np.zeros((K, 1, 3))
    uav[:, 0, 0] = v_target * T
    uav[:, 0, 1] = v_uav * (t + offset - T)
    uav[:, 0, 2] = math.pi / 2
    log = MissionLog(t=t, gamma=(t + offset)[:, None], gamma_dot=np.ones((K, 1)),
                     chi_I=np.full((K, 1), np.nan), gamma_dot_d=np.ones(K), gamma_t=t.copy(),
                     uav_state=uav, uav_command=np.zeros((K, 1, 2)),
                     target_position=np.stack([v_target * t, np.zeros(K)], axis=1),
                     graph_times=np.zeros(1),
                     **MissionLog.graph_of_adjacency(np.zeros((1, 1, 1))),
                     leaders=np.array([0]), seed=0, scenario={},
                     coordination=False)
    plan = SimpleNamespace(intercept_times=np.array([T]),
                           intercept_headings=np.array([math.pi / 2]), epsilon=0.5)
    scenario = SimpleNamespace(delta=T, names=["uav1"])
    return log, plan, scenario


@pytest.mark.parametrize("offset", [0.0, 0.8, -1.5])
def test_intercept_miss_is_the_distance_at_the_instant_not_the_closest_approach(offset):
    log, plan, scenario = _crossing_log(offset)
    (x,) = metrics.intercepts(log, plan, scenario)
    # γ reaches 50 at t = 50 − offset: the UAV is over the road, the target |offset|·1 m/s away.
    assert x["time"] == pytest.approx(50.0 - offset, abs=1e-9)
    assert x["miss_distance"] == pytest.approx(abs(offset), abs=1e-9)
    # The closest approach of the two straight-line motions hides part of the timing error:
    # |offset|·v_t·v_u/√(v_u² + v_t²) = 0.894|offset|.
    assert x["closest_approach"]["distance"] == pytest.approx(
        abs(offset) * 2.0 / math.sqrt(5.0), abs=1e-6)
    if offset:
        assert x["miss_distance"] > x["closest_approach"]["distance"] + 0.1 * abs(offset)
    assert x["outcome"] == ("intercepted" if abs(offset) <= 0.5 else "missed")
    assert x["heading_error"] == pytest.approx(0.0, abs=1e-12)


def test_intercept_not_reached_is_its_own_outcome():
    log, plan, scenario = _crossing_log(-60.0)  # γ ends at 40 < 50
    (x,) = metrics.intercepts(log, plan, scenario)
    assert x["outcome"] == "not reached"
    assert x["time"] is None and x["miss_distance"] is None and x["heading_error"] is None
    # No instant, so no distance of any kind: one taken at the scheduled clock time would
    # measure the schedule, and read as a miss.
    assert x["closest_approach"] is None
    assert x["gamma_end"] == pytest.approx(40.0)


@pytest.fixture(scope="module")
def paper():
    return load_scenario("diagrams/paper_3uav.yaml")


@pytest.fixture(scope="module")
def outside_run(paper):
    """The paper mission with the scenario's previous online values (visible initial
    coordination error, fast ramp, faster pace law): outside (5) and (18)."""
    s = copy.deepcopy(paper)
    s.coordination.pace_law = "paper"  # Eq. 23 as printed: γ̇_d jumps at every sample
    for v, g in zip(s.vehicles, (0.25, -0.15, 0.0)):
        v.initial_gamma = g
    s.coordination.kp, s.coordination.ki = 0.3, 0.03
    s.target.sensor_smoothing = 0.9
    s.target.speed_changes[0].speed, s.target.speed_changes[0].ramp = 1.2, 10.0
    plan = offset_path_plan(s)
    log = simulate(s, plan)
    return s, plan, log, metrics.evaluate_mission(log, plan, s)


def test_verdict_names_every_assumption_that_failed(outside_run):
    s, plan, log, m = outside_run
    th = m.theorem1
    conds = th["conditions"]
    assert set(conds) == {"(4)", "(5)", "(9)", "(17)", "(18)", "(19)", "(20)", "(32)"}
    head, _, theorem = m.verdict.partition("; outside Theorem 1: ")
    assert theorem, m.verdict
    named = [part.split(" ")[0] for part in theorem.split("; ")]
    assert named == sorted((k for k, v in conds.items() if not v["holds"]),
                           key=lambda k: int(k.strip("()")))
    assert {"(5)", "(18)", "(20)", "(32)"} <= set(named)
    # Each with its worst value and when: |γ̈_1(0⁺)| = a|Σ_j(γ_1 − γ_j)| by Eq. 13 (uav1 a
    # follower, γ̇ = χ_I = 1 at t = 0) over the links of update 0 — from the law, not from
    # differences of the log (which read 1.06 at a 20 Hz log).
    from drake_mon.systems.network import GraphProcess
    A0 = GraphProcess(s.network, s.names, s.random_seed).adjacency_at(0)
    g0 = np.array([v.initial_gamma for v in s.vehicles])
    by_hand = s.coordination.a * abs(A0[0].sum() * g0[0] - A0[0] @ g0)
    assert conds["(5)"]["worst"] == pytest.approx(by_hand, rel=1e-9)
    assert conds["(5)"]["time"] == 0.0 and conds["(5)"]["vehicle"] == "uav1"
    assert f"(5) |γ̈| = {by_hand:.3g} > 0.1 at t = 0.0 s (uav1)" in m.verdict
    # The paper's pace law: γ̇_d jumps at every sensor sample, reported as such.
    assert conds["(18)"]["jump"]["count"] > 1000 and conds["(18)"]["jump"]["first_time"] == 0.1
    assert "(18) γ̇_d jumps" in m.verdict
    # After the transient (5) is exceeded again at the end of the speed-up ramp.
    assert m.bound_5_after_transient["violated"]
    assert 70.0 < m.bound_5_after_transient["time"] < 90.0
    # (32) and (20) fail whatever the run: the paper's gains and γ̈ bounds.
    assert "M₁₁" in conds["(32)"]["reason"]
    assert conds["(20)"]["necessary"].startswith("(20) fails for every gain")
    assert conds["(9)"]["holds"] and conds["(9)"]["worst"] > 0


def test_shipped_paper_scenario_is_inside_the_bounds(paper):
    """The shipped values keep (4), (5), (17), (18) (and (9), (19)); (20) and (32) cannot hold
    with the paper's own gains and bounds, and the verdict says so."""
    plan = offset_path_plan(paper)  # the coordination loop does not depend on the plan
    log = simulate(paper, plan)
    m = metrics.evaluate_mission(log, plan, paper)
    conds = m.theorem1["conditions"]
    for key in ("(4)", "(5)", "(9)", "(17)", "(18)", "(19)"):
        assert conds[key]["holds"], (key, conds[key])
    assert conds["(5)"]["worst"] < 0.1 and conds["(18)"]["worst"] < 0.1
    assert not conds["(20)"]["holds"] and not conds["(32)"]["holds"]
    assert m.verdict.endswith("outside Theorem 1: (20) fails for every gain; (32) infeasible "
                                 "for these gains")


def test_one_x_tc_norm_in_metrics_and_analysis(paper):
    """‖x_TC‖ = ‖[ξ; z; χ_I − γ̇_d]‖ (the vector of (35)) is the same in the metrics, in the
    analysis's initial error and in verify's comparison with the bound (21)."""
    from drake_mon.reports.verify import verify

    plan = offset_path_plan(paper)
    log = simulate(paper, plan, t_final=20.0)
    x = metrics.x_tc_norm(log)
    e0 = model_for(paper).initial_error(log.gamma[0], log.gamma_dot[0],
                                        log.chi_I[0, paper.followers], log.gamma_dot_d[0])
    assert x[0] == pytest.approx(np.linalg.norm(e0), rel=1e-12)
    assert len(e0) == 3 * paper.n - len(paper.leaders) - 1
    # Without the followers' χ_I the norm would be smaller whenever ζ' ≠ 0.
    xi = log.gamma - log.gamma.mean(axis=1, keepdims=True)
    z = log.gamma_dot - log.gamma_dot_d[:, None]
    two_blocks = np.sqrt((xi ** 2).sum(1) + (z ** 2).sum(1))
    assert np.all(x >= two_blocks) and np.any(x > two_blocks + 1e-6)
    report = verify(paper, plan, log=log, samples=2)
    np.testing.assert_array_equal(report.simulation.x_tc_norm, x)
    m = metrics.evaluate_mission(log, plan, paper)
    assert m.x_tc_initial == x[0] and m.x_tc_final == x[-1]
    import drake_mon.analysis.error_dynamics as ed
    assert not hasattr(ed, "error_norm_from_log")


def test_a_short_run_reports_intercepts_not_reached(paper):
    plan = offset_path_plan(paper)
    log = simulate(paper, plan, t_final=60.0)
    m = metrics.evaluate_mission(log, plan, paper)
    outcomes = [x["outcome"] for x in m.intercepts]
    assert outcomes[1:] == ["not reached", "not reached"]
    assert not m.requirements["met"] and not m.success
    assert ("uav2 not reached: γ_2 = 60.0 s < 100 s at the end, t = 60.0 s, uav3 not reached"
            in m.verdict)
    assert "(the run ends at t_final = 60 s, as given)" in m.verdict
    assert m.intercept_counts == {"intercepted": 1, "missed": 0, "not reached": 2}
    assert m.requirements["monitoring"]["outcomes"]["uav3"] == "not reached"
