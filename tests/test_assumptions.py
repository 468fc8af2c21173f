"""Theorem 1's assumptions (4), (5), (17), (18) judged from the laws (drake_mon/metrics/assumptions.py):
t = 0⁺ against a hand computation of Eq. 13 and Eq. 23, verdicts and worst values that do not
depend on log_rate, a γ̇_d jump reported as a violation of (18), and the rate-limited pace law
that meets (17) and (18) by construction."""

import dataclasses

import numpy as np
import pytest

from drake_mon.metrics import assumptions
from drake_mon.metrics import assumption_bounds
from drake_mon.mission import leader_sensors, simulate
from drake_mon.path import TargetModel
from drake_mon.planning.reference import offset_path_plan
from drake_mon.scenario import load_scenario
from drake_mon.systems.network import GraphProcess

T_FINAL = 40.0


def _paper(law="paper", log_rate=20.0):
    sc = load_scenario("diagrams/paper_3uav.yaml")
    return dataclasses.replace(sc, log_rate=log_rate, t_final=T_FINAL, coordination=dataclasses.replace(
        sc.coordination, pace_law=law))


def _run(sc):
    return simulate(sc, offset_path_plan(sc), t_final=T_FINAL)


def test_bound_5_at_zero_plus_from_the_law_by_hand():
    sc = _paper()
    log = _run(sc)
    c = sc.coordination
    v = assumptions.law_values(log, sc)
    # By hand: the leader (uav3, index 2) at t = 0⁺ — its first sensor sample, Eq. 23 with
    # I = 0, and Eq. 13 with the messages of update 0 (S = A₀γ(0), d = A₀1).
    sensor = leader_sensors(sc, TargetModel(sc.target), sc.random_seed)[0]
    g_hat, r_hat, t0 = sensor.sample_sequence(0.0)[0]
    assert t0 == 0.0
    gamma0 = np.array([x.initial_gamma for x in sc.vehicles])
    u = 1 + c.kp * (g_hat - gamma0[2])
    gamma_dot_d = min(max(u, 1 - c.gamma_dot_d_max), 1 + c.gamma_dot_d_max)
    A0 = GraphProcess(sc.network, sc.names, sc.random_seed).adjacency_at(0)
    dis = A0.sum(axis=1) * gamma0 - A0 @ gamma0
    by_hand = np.empty(3)
    by_hand[2] = -c.b * (1.0 - gamma_dot_d) - c.a * dis[2]
    by_hand[:2] = -c.b * (1.0 - 1.0) - c.a * dis[:2]  # followers: χ_I(0) = 1
    first = np.nonzero((v["t"] == 0.0) & (v["side"] == 1))[0][0]
    np.testing.assert_allclose(v["gamma_ddot"][first], by_hand, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(v["gamma_dot_d"][first], [gamma_dot_d], rtol=1e-12)
    # (5)'s worst value is that one here (the paper's gains, the chosen offsets).
    b5 = assumption_bounds(log, sc)["bound_5"]
    assert b5["worst"] == pytest.approx(np.abs(by_hand).max()) and b5["time"] == 0.0
    assert b5["vehicle"] == sc.names[int(np.argmax(np.abs(by_hand)))]


def test_gamma_dot_d_jump_is_a_violation_of_18():
    sc = _paper()
    log = _run(sc)
    c = sc.coordination
    b18 = assumption_bounds(log, sc)["bound_18"]
    assert not b18["holds"] and b18["jump"] is not None
    # The first jump, at the second sensor sample (t = 0.1 s), by hand: k_p times the new
    # estimate minus the extrapolated old one (inside the saturation).
    s = leader_sensors(sc, TargetModel(sc.target), sc.random_seed)[0].sample_sequence(0.1)
    expected = c.kp * (s[1, 0] - (s[0, 0] + s[0, 1] * (s[1, 2] - s[0, 2])))
    assert b18["jump"]["first_time"] == pytest.approx(0.1)
    assert b18["jump"]["first_size"] == pytest.approx(abs(expected), rel=1e-9)
    assert b18["jump"]["count"] >= int(T_FINAL * sc.target.sensor_rate) - 5
    from drake_mon.metrics import _outside
    assert _outside("(18)", b18).startswith("(18) γ̇_d jumps")


@pytest.mark.parametrize("law", ["paper", "rate_limited"])
def test_verdicts_do_not_depend_on_log_rate(law):
    results = {}
    for rate in (10.0, 20.0, 200.0):
        sc = _paper(law, rate)
        results[rate] = assumption_bounds(_run(sc), sc)
    for key in ("bound_4", "bound_5", "bound_17", "bound_18"):
        holds = {r: results[r][key]["holds"] for r in results}
        assert len(set(holds.values())) == 1, (key, holds)
        worst = [results[r][key]["worst"] for r in results]
        # The simulation itself changes a little with the log rate (the sinks' publish events
        # cut integration steps); the evaluation adds nothing.
        assert max(worst) - min(worst) <= 2e-3 * max(worst) + 1e-9, (key, worst)
        assert len({results[r][key]["time"] for r in results}) == 1, key
    if law == "rate_limited":  # (17) and (18) by construction
        for r in results.values():
            assert r["bound_17"]["holds"] and r["bound_18"]["holds"]
            assert r["bound_18"]["jump"] is None
            assert r["bound_18"]["worst"] <= 0.1 + 1e-12
    else:
        assert all(r["bound_18"]["jump"] is not None for r in results.values())


def test_rate_limited_law_holds_17_18_and_flies_inside_4_5_on_the_paper_mission():
    sc = load_scenario("diagrams/paper_3uav.yaml")
    sc = dataclasses.replace(sc, coordination=dataclasses.replace(sc.coordination,
                                                                  pace_law="rate_limited"))
    b = assumption_bounds(simulate(sc, offset_path_plan(sc)), sc)
    assert all(b[k]["holds"] for k in ("bound_4", "bound_5", "bound_17", "bound_18"))
    assert b["bound_18"]["worst"] <= sc.coordination.gamma_ddot_d_max
