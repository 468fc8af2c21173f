"""Faults (issue 37): a vehicle, a sensor or a radio lost, as events of the simulation; the
fleet's response (the rotation of n − 1, the hand-over) and what Theorem 1 still covers."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from drake_mon.analysis import graphs
from drake_mon.analysis.faults import fault_analysis, fleet_after
from drake_mon.metrics import monitoring
from drake_mon.mission.run import Mission
from drake_mon.replanning.rotation import GONE, Rotation
from drake_mon.metrics import coordination_error, evaluate_mission
from drake_mon.path import TargetModel
from drake_mon.scenario import (FaultConfig, GraphEpoch, load_scenario, validate_scenario)
from drake_mon.systems.network import GraphProcess
from drake_mon.systems.target_timer import TargetSensor
from drake_mon.util.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
LONG = ROOT / "diagrams" / "long_watch.yaml"
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"
SWITCHING = ROOT / "diagrams" / "verify_4uav_switching.yaml"


def _with_faults(scenario, *faults, **monitoring):
    s = dataclasses.replace(scenario, faults=list(faults))
    if monitoring:
        s = dataclasses.replace(s, monitoring=dataclasses.replace(s.monitoring, **monitoring))
    validate_scenario(s)
    return s


@pytest.fixture(scope="module")
def watch():
    """long_watch up to T = 300 s (the stop included), uav2 (a follower) lost at 120 s."""
    s = _with_faults(load_scenario(LONG), FaultConfig(vehicle="uav2", at=120.0, kind="lost"),
                     until=300.0)
    from drake_mon.planning import plan
    p = plan(s, progress=False)
    return s, p, Mission(s, p).run()


# ----- the scenario section -------------------------------------------------------------------
@pytest.mark.parametrize("fault, field", [
    (FaultConfig(vehicle="uav9", at=60.0), "faults[0].vehicle"),
    (FaultConfig(vehicle="uav2", at=1e5), "faults[0].at"),
    (FaultConfig(vehicle="uav2", at=60.0, kind="nope"), "faults[0].kind"),
    (FaultConfig(vehicle="uav2", at=60.0, duration=5.0), "faults[0].duration"),
    (FaultConfig(vehicle="uav1", at=60.0, kind="sensor_lost"), "faults[0].kind"),
])
def test_fault_rules_name_the_field(fault, field):
    with pytest.raises(ScenarioError) as e:
        _with_faults(load_scenario(PAPER), fault)
    assert e.value.where == field


def test_faults_that_leave_no_vehicle_are_refused():
    s = load_scenario(PAPER)
    with pytest.raises(ScenarioError) as e:
        _with_faults(s, *[FaultConfig(vehicle=v, at=60.0) for v in s.names])
    assert e.value.where == "faults[2].vehicle" and "no vehicle" in e.value.message


# ----- the events in the replayed sequences ---------------------------------------------------
def test_a_cut_removes_the_vehicles_links_from_the_fault_on_and_nothing_else():
    s = load_scenario(PAPER)
    plain = GraphProcess(s.network, s.names, 3)
    cut = GraphProcess(s.network, s.names, 3, cuts=[(1, 12.0, 20.0)])
    a, b = plain.link_sequence(400), cut.link_sequence(400)
    t = np.arange(400) * plain.period
    touches = (plain.pairs[0] == 1) | (plain.pairs[1] == 1)
    during = (t >= 12.0 - 1e-9) & (t < 20.0 - 1e-9)
    assert not b[np.ix_(during, touches)].any()
    assert a[np.ix_(during, touches)].any()  # there were links to cut
    assert np.array_equal(a[~during], b[~during])
    assert np.array_equal(a[:, ~touches], b[:, ~touches])


def test_a_lost_sensor_predicts_only():
    """NaN measurements over [5, 8) s: the α-β filter flies on γ⁻ = γ̂ + T r̂ with r̂ held,
    and the samples outside the gap draw the same noise as without it."""
    s = load_scenario(PAPER)
    model = TargetModel(s.target)
    seen = TargetSensor(model, 10.0, 0.05, 7, 10, 0.8).sample_sequence(12.0)
    blind = TargetSensor(model, 10.0, 0.05, 7, 10, 0.8, blind=[(5.0, 8.0)]).sample_sequence(12.0)
    k0, k1 = 50, 80
    assert np.array_equal(seen[:k0], blind[:k0])
    for k in range(k0, k1):
        T = blind[k, 2] - blind[k - 1, 2]
        assert blind[k, 0] == blind[k - 1, 0] + T * blind[k - 1, 1]
        assert blind[k, 1] == blind[k - 1, 1]
    assert np.isfinite(blind).all() and not np.array_equal(seen[k1:], blind[k1:])


# ----- the rotation of n − 1 -----------------------------------------------------------------
def test_a_loss_sends_the_instants_round_the_vehicles_left():
    rot = Rotation([50.0, 100.0, 150.0], 150.0)  # instants 50, 100, 150, 200 …: 0, 1, 2, 0 …
    out = rot.without(4, 1)  # vehicle 1 lost from its instant 4 (T = 250 s) on
    assert [out.owner(m) for m in range(10)] == [0, 1, 2, 0, 2, 0, 2, 0, 2, 0]
    assert out.next_owned(1, 4) == GONE and out.next_owned(1, 0) == 1
    moved = out.reassign(6, 0)  # a reassignment after the loss stays among the two left
    assert [moved.owner(m) for m in range(6, 10)] == [0, 2, 0, 2]
    records = [{"outcome": "switched", "lost": [{"vehicle": "b", "instant": 4}],
                "reassigned": [{"instant": 6, "to": "a"}]}]
    scen = type("S", (), {"names": ["a", "b", "c"], "intercept_times": lambda self: [50.0, 100.0, 150.0],
                          "monitoring_period": lambda self: 150.0})()
    again = Rotation.replay(scen, records)
    assert [again.owner(m) for m in range(12)] == [moved.owner(m) for m in range(12)]


# ----- a vehicle lost ------------------------------------------------------------------------
def test_a_watch_that_loses_a_follower_meets_every_later_instant_with_two(watch):
    s, p, log = watch
    lost = [r for r in log.replans if r.get("lost")]
    assert len(lost) == 1 and lost[0]["trigger"] == "fault"
    assert lost[0]["time"] == pytest.approx(120.0, abs=0.11)  # learned at the next check
    assert lost[0]["outcome"] == "switched"
    assert not [r for r in log.replans if r["outcome"] == "failed"]
    inter = monitoring.intercepts(log, s)
    m = evaluate_mission(log, p, s)
    later = [x for x in m.intercepts if x["scheduled_time"] > 120.0]
    assert later and all(x["outcome"] == "intercepted" for x in later)
    assert {x["assigned"] for x in later} <= {"uav1", "uav3"}
    assert all(x["assigned"] != "uav2" for x in inter if x["scheduled_time"] > 200.0)
    assert m.success and m.separation_ok
    f = m.faults[0]
    assert f["vehicle"] == "uav2" and f["vehicles_left"] == ["uav1", "uav3"]
    assert f["learned"] == pytest.approx(120.0, abs=0.11) and f["mu"] > 0
    assert "after uav2 is lost at 120 s the network's μ is" in m.verdict


def test_a_lost_vehicle_is_out_of_the_separation_and_coordination_checks(watch):
    s, p, log = watch
    after = log.t >= 120.0
    A = np.asarray(log.graph_adjacency)[np.asarray(log.graph_times) >= 120.0]
    assert not A[:, 1, :].any() and not A[:, :, 1].any()  # uav2 unheard and deaf
    m = evaluate_mission(log, p, s)
    full = coordination_error(log)
    # uav2 drifts alone; the fleet left is judged without it
    assert full[after].max() > m.coordination_error_max_after_transient


def test_same_seed_same_log_with_a_fault(watch):
    s, p, log = watch
    again = Mission(s, p).run()
    for name, a in log.arrays().items():
        assert np.array_equal(a, again.arrays()[name], equal_nan=a.dtype.kind == "f"), name
    assert [r["outcome"] for r in again.replans] == [r["outcome"] for r in log.replans]


# ----- what the theory still covers ----------------------------------------------------------
def test_the_network_after_a_loss_matches_a_hand_computed_mu():
    """A star uav1–{uav2, uav3, uav4}: after uav4 is lost the path uav2–uav1–uav3 is left,
    L = [[2, −1, −1], [−1, 1, 0], [−1, 0, 1]] with eigenvalues 0, 1, 3, so
    μ = λ_min(L̄)/n = 1/3 for every T; the switching {(1,2),(3,4)} / {(2,3)} every 1 s
    leaves {(1,2)} / {(2,3)}: over one period (T = 2 s) ∫L̄ = L̄_path, μ(2) = 1/(3·2)."""
    s = load_scenario(SWITCHING)
    star = dataclasses.replace(s, network=dataclasses.replace(s.network, schedule=[GraphEpoch(
        duration=1.0, edges=[["uav1", "uav2"], ["uav1", "uav3"], ["uav1", "uav4"]])]))
    star = _with_faults(star, FaultConfig(vehicle="uav4", at=60.0))
    (entry,) = fault_analysis(star)
    assert entry["mu"] == pytest.approx(1.0 / 3.0, abs=1e-12)
    assert entry["certified_rate"] > 0 and entry["stable"]
    assert "after uav4 is lost at 60 s the network's μ is 0.3333" in entry["phrase"]
    sub = fleet_after(_with_faults(s, FaultConfig(vehicle="uav4", at=60.0)), ["uav4"])
    assert graphs.mu(graphs.schedule_signal(sub.network, sub.names), 2.0) == pytest.approx(
        1.0 / 6.0, abs=1e-12)
    centre = _with_faults(star, FaultConfig(vehicle="uav1", at=60.0))
    (entry,) = fault_analysis(dataclasses.replace(centre, vehicles=[
        dataclasses.replace(v, leader=v.name == "uav2") for v in centre.vehicles]))
    assert entry["mu"] == 0.0 and "μ is 0" in entry["phrase"]


# ----- a radio lost --------------------------------------------------------------------------
def test_a_radio_lost_for_ten_seconds_leaves_coordination_bounded_and_recovering():
    """The paper mission on the complete graph without dropouts; uav2's radio is lost over
    [70, 80) s, while the target speeds up: uav2 dead-reckons (a follower flies its pace χ_I)
    while the leader's pace law speeds the others up. Against the same run without the
    fault: the outage shows, stays within what (17) allows over 10 s (γ̇_d,max · 10 s), and
    decays once uav2 is heard again."""
    s = load_scenario(PAPER)
    s = dataclasses.replace(s, network=dataclasses.replace(s.network, dropout_probability=0.0))
    from drake_mon.planning import plan
    p = plan(s, progress=False)
    base = Mission(s, p).run()
    faulty = _with_faults(s, FaultConfig(vehicle="uav2", at=70.0, kind="radio_lost",
                                         duration=10.0))
    log = Mission(faulty, p).run()
    t = log.t
    extra = np.abs(coordination_error(log) - coordination_error(base))
    drift = np.abs(log.gamma - base.gamma).max(axis=1)
    assert np.array_equal(log.gamma[t < 70.0], base.gamma[t < 70.0])
    peak = extra[(t >= 70) & (t < 85)].max()
    assert peak > 0.005  # the outage shows
    assert drift.max() < s.coordination.gamma_dot_d_max * 10.0  # bounded
    assert extra[(t >= 90) & (t < 120)].max() < 0.05 * peak  # and recovering
    A = np.asarray(log.graph_adjacency)
    gt = np.asarray(log.graph_times)
    assert not A[(gt >= 70) & (gt < 80)][:, 1].any() and A[gt >= 80][:, 1].any()
    m = evaluate_mission(log, p, faulty)
    assert "while uav2's radio is lost (70–80 s)" in m.verdict


# ----- a leader lost, a sensor handed over --------------------------------------------------
def _leader_lost(sensor: bool):
    s = load_scenario(LONG)
    vehicles = [dataclasses.replace(v, sensor=sensor and v.name == "uav1") for v in s.vehicles]
    s = _with_faults(dataclasses.replace(s, vehicles=vehicles),
                     FaultConfig(vehicle="uav3", at=120.0, kind="lost"), until=300.0)
    from drake_mon.planning import plan
    p = plan(s, progress=False)
    log = Mission(s, p).run()
    return s, p, log, evaluate_mission(log, p, s)


def test_a_lost_leader_hands_over_to_a_follower_with_a_sensor():
    """long_watch's only leader uav3 is lost at 120 s, before the target stops (203–243 s):
    uav1 (sensor: true) takes the leader's role at the next check and the fleet left meets
    every instant through the stop; without a sensor on board the fleet flies on the
    prediction through the stop and misses the instants after it by the 40 m it stood."""
    s, p, log, m = _leader_lost(sensor=True)
    (h,) = [f for f in log.faults if f["kind"] == "handover"]
    assert h["vehicle"] == "uav3" and h["to"] == "uav1" and h["at"] == pytest.approx(120.0)
    assert m.success and all(x["outcome"] == "intercepted" for x in m.intercepts)
    assert "uav1 (sensor: true) took the leader's role" in m.verdict
    # from the hand-over on the pace law's γ is uav1's (the role input of the block)
    t = log.t
    k = (t > 125.0) & (t < 200.0)
    pace_error = np.abs(log.gamma_t[k] - log.gamma[k, 0])
    assert pace_error.max() < 1.0
    f = m.faults[0]
    assert f["vehicles_left"] == ["uav1", "uav2"] and f["mu"] > 0 and f["certified_rate"]
    s, p, log, m = _leader_lost(sensor=False)
    assert not [f for f in log.faults if f["kind"] == "handover"]
    late = [x for x in m.intercepts if x["scheduled_time"] > 243.0]
    assert late and all(x["outcome"] == "missed" and x["miss_distance"] > 30.0 for x in late)
    assert "the target was unobserved from 120 s to the end" in m.verdict


# ----- when the loss is learned, and the campaign over it --------------------------------------
def test_a_detection_delay_postpones_the_response_to_the_first_check_after_it(watch):
    """Lost at 120 s, learned 4.96 s later: the fault replan comes at the first check at or
    after 124.96 s (the check grid of 0.1 s: 125.0 s), and the instants are still given to
    the vehicles left (the first plan's instants of uav2 were passed before the loss)."""
    s0, p, _ = watch
    s = _with_faults(s0, FaultConfig(vehicle="uav2", at=120.0, kind="lost",
                                     detection_delay=4.96))
    log = Mission(s, p).run()
    (r,) = [r for r in log.replans if r.get("lost")]
    assert r["trigger"] == "fault" and r["time"] == pytest.approx(125.0, abs=1e-9)
    assert log.faults[0]["learned"] == pytest.approx(125.0, abs=1e-9)
    m = evaluate_mission(log, p, s)
    assert all(x["outcome"] == "intercepted" for x in m.intercepts
               if x["scheduled_time"] > 125.0)


def test_a_campaign_grid_of_text_choices_sets_the_lost_vehicle(tmp_path):
    from drake_mon.campaign import expand_runs, load_campaign
    c = load_campaign(ROOT / "diagrams" / "campaign_faults.yaml")
    runs = expand_runs(c)
    assert len(runs) == 24
    settings = {(r.params["faults[0].vehicle"], r.params["faults[0].at"]) for r in runs}
    assert {v for v, _ in settings} == {"uav1", "uav2", "uav3"}
    times = sorted({a for _, a in settings})
    assert len(settings) == 24 and len(times) == 8 and times[0] == 60.0 and times[-1] == 250.0
    for r in runs:
        assert r.scenario["faults"][0]["vehicle"] == r.params["faults[0].vehicle"]


def test_a_radio_lost_for_good_leaves_the_vehicle_unheard_and_the_network_left_judged():
    s = load_scenario(PAPER)
    s = _with_faults(s, FaultConfig(vehicle="uav1", at=100.0, kind="radio_lost"))
    from drake_mon.planning import plan
    p = plan(s, progress=False)
    log = Mission(s, p).run()
    A, gt = np.asarray(log.graph_adjacency), np.asarray(log.graph_times)
    assert A[gt < 100.0][:, 0].any() and not A[gt >= 100.0][:, 0].any()
    chi = log.chi_I[:, 0]  # a deaf follower holds its pace χ_I
    assert np.ptp(chi[log.t >= 100.1]) == 0.0
    m = evaluate_mission(log, p, s)
    (f,) = m.faults
    assert f["vehicles_left"] == ["uav2", "uav3"] and f["mu"] > 0
    assert "after uav1 loses its radio for good at 100 s the network's μ is" in m.verdict


def test_a_fault_whose_window_cannot_be_solved_flies_the_fallback_once(watch, monkeypatch):
    """Every window solve fails (a constructed unsolvable window): the fault replan at the
    loss flies the fallback, and the loss is answered there all the same — the rotation of
    n − 1 takes effect at its switch, so the ``fault`` trigger does not fire again; the
    replans after it (the window trigger, backing off) plan with uav2 out."""
    import drake_mon.systems.replan_solve as module
    from drake_mon.util.errors import PlanningError

    real = module.solve_window

    def unsolvable(scenario, anchor, warp, *args, **kwargs):  # the windows from the loss on
        if warp.T0 < 119.0:
            return real(scenario, anchor, warp, *args, **kwargs)
        raise PlanningError("planner", "a constructed window that cannot be planned")

    monkeypatch.setattr(module, "solve_window", unsolvable)
    s, p, _ = watch
    mission = Mission(s, p, t_final=200.0)
    log = mission.run()
    faults = [r for r in log.replans if r["trigger"] == "fault"]
    assert len(faults) == 1
    (r,) = faults
    assert r["time"] == pytest.approx(120.0, abs=0.11) and r["outcome"] == "switched"
    assert r["fallback"] is not None and "constructed" in r["message"]
    assert [g["vehicle"] for g in r["lost"]] == ["uav2"]
    later = [x for x in log.replans if x["time"] > r["time"]]
    assert later and all(x["trigger"] != "fault" and x["fallback"] is not None for x in later)
    assert not [x for x in log.replans if x["outcome"] == "failed"]
    # the rotation flown from the switch on is the rotation of n − 1, and the run's replay
    # of its records finds it
    rep = mission.handles.replanner
    rot = Rotation.replay(s, log.replans)
    m = int(r["lost"][0]["instant"])
    assert all(rot.owner(k) != 1 for k in range(m, m + 12))
    flown = rep._rotations[-1]
    assert [flown.owner(k) for k in range(m, m + 12)] == [rot.owner(k)
                                                           for k in range(m, m + 12)]
    sub = rep.GetMyContextFromRoot(mission.context)
    assert list(sub.get_discrete_state(rep._lost).value()) == [0.0, 2.0, 0.0]


def test_two_hand_overs_in_a_row_pass_the_role_to_a_third_sensor():
    """long_watch's only leader uav3 loses its sensor for good at 100 s: uav1 (sensor: true)
    takes the role; uav1 loses its own at 160 s: uav2 (sensor: true) takes it on, and its
    measurements carry the fleet through the stop (203–243 s) — every instant met, as with
    a seeing leader; the replay, the pace law's γ and the verdict follow the chain."""
    from drake_mon.planning import plan
    from drake_mon.scenario.faults import handover_plan
    s = load_scenario(LONG)
    vehicles = [dataclasses.replace(v, sensor=v.name in ("uav1", "uav2")) for v in s.vehicles]
    s = _with_faults(dataclasses.replace(s, vehicles=vehicles),
                     FaultConfig(vehicle="uav3", at=100.0, kind="sensor_lost"),
                     FaultConfig(vehicle="uav1", at=160.0, kind="sensor_lost"), until=300.0)
    chain = handover_plan(s)
    assert [(h["channel"], h["from"], h["to"]) for h in chain] == [(0, 2, 0), (0, 0, 1)]
    assert [h["at"] for h in chain] == pytest.approx([100.0, 160.0])
    p = plan(s, progress=False)
    log = Mission(s, p).run()
    handed = [f for f in log.faults if f["kind"] == "handover"]
    assert [(f["vehicle"], f["to"]) for f in handed] == [("uav3", "uav1"), ("uav1", "uav2")]
    t = log.t
    for (a, b), i in (((105.0, 159.0), 0), ((165.0, 200.0), 1)):  # before the stop
        k = (t > a) & (t < b)
        assert np.abs(log.gamma_t[k] - log.gamma[k, i]).max() < 1.0, (a, b)
    m = evaluate_mission(log, p, s)
    assert m.success and all(x["outcome"] == "intercepted" for x in m.intercepts)
    assert "until 160 s, when uav2 (sensor: true) took the leader's role" in m.verdict \
        or "uav2 (sensor: true) took the leader's role at once" in m.verdict
    assert "to the end" not in m.verdict
    # a third loss with no sensor left: unobserved from then to the end
    s3 = _with_faults(s, *s.faults, FaultConfig(vehicle="uav2", at=250.0, kind="sensor_lost"))
    assert len(handover_plan(s3)) == 2
    from drake_mon.metrics.faults import unobserved
    assert unobserved(s3)[-1] == (250.0, None, None)


def test_a_radio_lost_for_good_holds_the_vehicles_plan_then_its_loiter():
    """long_watch, uav2's radio lost for good at 120 s: it cannot be told a new plan, so
    from the fault replan on it flies the plan it had (the reference of the plan in force
    at the loss, to the end of that plan) and then the fallback's loiter — it stays near
    where that plan ended instead of flying straight on from the join; the vehicles left
    take its instants."""
    from drake_mon.planning import plan
    s = _with_faults(load_scenario(LONG), FaultConfig(vehicle="uav2", at=120.0,
                                                      kind="radio_lost"), until=300.0)
    p = plan(s, progress=False)
    mission = Mission(s, p)
    log = mission.run()
    (r,) = [x for x in log.replans if x.get("lost")]
    assert r["trigger"] == "fault" and r["outcome"] == "switched"
    flown = mission.handles.replanner.plans  # (plan, warp, switch time)
    before = [x for x in flown if x[2] <= r["time"] + 1e-9][-1][0]
    end = float(before.segment_breaks[-1])
    ref = log.reference.reshape(len(log.t), log.n, 6)
    k = (log.t > r["switch_time"] + 0.5) & (log.gamma[:, 1] < end)
    assert k.sum() > 100
    (x, y), _, _ = before.virtual_target(1, log.gamma[k, 1])
    # (each window carries it as its own Bézier segments, fitted to the held curve with
    # its ends held C²: measured ≤ 0.1 m)
    assert np.max(np.hypot(ref[k, 1, 0] - x, ref[k, 1, 1] - y)) < 0.15
    # then it loiters: it stays within a few loiter radii of where that plan ended
    (xe, ye), _, _ = before.virtual_target(1, np.array([end]))
    after = log.gamma[:, 1] >= end
    assert after.sum() > 100
    far = np.hypot(log.uav_state[after, 1, 0] - xe[0], log.uav_state[after, 1, 1] - ye[0])
    gone = log.t[after][-1] - log.t[after][0]
    assert far.max() < 0.25 * s.limits.v_max * gone
    assert far.max() < 60.0
    later = [x for x in monitoring.intercepts(log, s) if x["scheduled_time"] > 200.0]
    assert later and all(x["assigned"] != "uav2" for x in later)
