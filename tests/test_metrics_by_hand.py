"""evaluate_mission on a hand-made three-vehicle log whose every figure is known in closed form:
the coordination error 0.5e^{−t/4}, a pace bump of uav3 to 1.4 over [30, 31) s, uav2 swerving
to 1 m of uav1 at t = 20 s, one intercept made, one missed by 3 m, one not reached. Each metric
and each phrase of the verdict is checked against the value computed here."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from drake_mon import metrics
from drake_mon.mission.log import MissionLog
from drake_mon.scenario import load_scenario

LANES = [0.0, 3.0, 10.0]


def _log():
    t = np.arange(0.0, 60.0 + 1e-9, 0.05)
    K = len(t)
    E = np.exp(-t / 4)
    gamma = np.stack([t + 0.3 * E, t - 0.2 * E, t], axis=1)
    gamma_dot = np.stack([1 - 0.075 * E, 1 + 0.05 * E, np.ones(K)], axis=1)
    bump = (t >= 30.0 - 1e-9) & (t < 31.0 - 1e-9)
    gamma_dot[bump, 2] = 1.4
    chi = np.stack([1.2 + 0.1 * E, np.full(K, 1.2), np.full(K, np.nan)], axis=1)
    uav = np.zeros((K, 3, 3))
    uav[:, :, 0] = t[:, None]
    uav[:, 0, 1] = LANES[0]
    uav[:, 1, 1] = LANES[1] - 2.0 * np.exp(-((t - 20.0) / 2.0) ** 2)
    uav[:, 2, 1] = LANES[2]
    uav[:, 1, 2] = 0.7  # uav2 flies its lane crabbed 0.7 rad (the heading is not a position)
    log = MissionLog(t=t, gamma=gamma, gamma_dot=gamma_dot, chi_I=chi,
                     gamma_dot_d=np.full(K, 1.2), gamma_t=t.copy(), uav_state=uav,
                     uav_command=np.zeros((K, 3, 2)),
                     target_position=np.stack([t, np.zeros(K)], axis=1),
                     graph_times=np.zeros(1),
                     **MissionLog.graph_of_adjacency((np.ones((3, 3)) - np.eye(3))[None]),
                     leaders=np.array([2]), seed=0, scenario={},
                     coordination=True)
    return log, bump


def _virtual_target(i, gamma):
    gamma = np.asarray(gamma, float)
    return ((gamma, np.full_like(gamma, LANES[i])), (np.ones_like(gamma), 0 * gamma),
            (0 * gamma, 0 * gamma))


PLAN = SimpleNamespace(intercept_times=np.array([20.0, 40.0, 70.0]),
                       intercept_headings=np.array([0.0, 0.5, 0.0]), epsilon=0.5, t_f=150.0,
                       virtual_target=_virtual_target)


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture
def evaluated():
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    log, bump = _log()
    return scenario, log, bump, metrics.evaluate_mission(log, PLAN, scenario).to_dict()


def test_intercepts(evaluated):
    _, log, _, m = evaluated
    made, missed, late = m["intercepts"]
    # uav1: γ = t + 0.3e^{−t/4} reaches 20 just before t = 20, over the target (same lane).
    assert made["outcome"] == "intercepted" and made["vehicle"] == "uav1"
    assert made["time"] == pytest.approx(20.0 - 0.3 * math.exp(-5.0), abs=1e-4)
    assert made["miss_distance"] == pytest.approx(0.0, abs=1e-12)
    assert made["heading_error"] == pytest.approx(0.0, abs=1e-12)
    # uav2 passes 3 m beside the target, heading 0.7 where 0.5 rad was asked.
    assert missed["outcome"] == "missed" and missed["miss_distance"] == pytest.approx(3.0)
    assert missed["time"] == pytest.approx(40.0, abs=1e-4)
    assert missed["heading_error"] == pytest.approx(0.2)
    # Its closest approach within ±Δ/4 = 12.5 s: at the window's first sample, where the
    # swerve towards uav1 (around t = 20 s) has not quite died out.
    first = log.t[log.t >= missed["time"] - 12.5][0]
    assert missed["closest_approach"]["distance"] == pytest.approx(
        3.0 - 2.0 * math.exp(-((first - 20.0) / 2.0) ** 2), abs=1e-12)
    assert missed["closest_approach"]["time"] == pytest.approx(first)
    assert late["outcome"] == "not reached" and late["gamma_end"] == pytest.approx(60.0)
    assert m["intercept_counts"] == {"intercepted": 1, "missed": 1, "not reached": 1}
    assert m["worst_miss_distance"] == pytest.approx(3.0)
    assert not m["all_over_flown"]
    mon = m["requirements"]["monitoring"]
    assert mon["vehicle"] == "uav2" and mon["time"] == pytest.approx(40.0, abs=1e-4)
    assert mon["outcomes"] == {"uav1": "intercepted", "uav2": "missed", "uav3": "not reached"}


def test_separation(evaluated):
    _, _, _, m = evaluated
    assert m["min_separation"] == pytest.approx(1.0, abs=1e-12)
    assert m["min_separation_time"] == pytest.approx(20.0)
    assert m["min_separation_pair"] == ["uav1", "uav2"]
    assert not m["separation_ok"] and m["d_safe"] == 1.5
    s = m["requirements"]["safety"]
    assert s == {"met": False, "worst": s["worst"], "time": s["time"], "pair": ["uav1", "uav2"],
                 "limit": 1.5}


def test_coordination_and_tracking(evaluated):
    _, log, _, m = evaluated
    t = log.t
    assert m["coordination_error_initial"] == pytest.approx(0.5)
    assert m["coordination_error_final"] == pytest.approx(0.5 * math.exp(-15.0))
    # 0.5e^{−t/4} ≤ 0.05 from t = 4 ln 10 = 9.21 s: the next sample, 9.25 s.
    assert m["coordinated_at"] == pytest.approx(9.25) == m["stays_coordinated_from"]
    assert m["coordination_error_max_after_transient"] == pytest.approx(0.5 * math.exp(-2.5))
    # ‖x_TC‖ = ‖[γ − mean γ; γ̇ − γ̇_d; χ_I − γ̇_d (followers)]‖.
    xi = log.gamma - log.gamma.mean(axis=1, keepdims=True)
    z = log.gamma_dot - 1.2
    zeta = log.chi_I[:, :2] - 1.2
    norm = np.sqrt((xi ** 2).sum(1) + (z ** 2).sum(1) + (zeta ** 2).sum(1))
    np.testing.assert_allclose(metrics.x_tc_norm(log), norm, rtol=1e-12)
    assert m["x_tc_initial"] == pytest.approx(norm[0]) and m["x_tc_final"] == pytest.approx(norm[-1])
    assert m["x_tc_max"] == pytest.approx(norm.max())
    assert m["x_tc_max_after_transient"] == pytest.approx(norm[t >= 10.0].max())
    # Tracking: ‖(γ_i, lane_i) − (t, y_i)‖.
    assert m["tracking_error_initial"] == pytest.approx([0.3, 0.2, 0.0], abs=1e-12)
    assert m["tracking_error_final"] == pytest.approx([0.3 * math.exp(-15), 0.2 * math.exp(-15),
                                                       0.0], abs=1e-12)
    assert m["tracking_error_max_after_transient"] == pytest.approx(
        [0.3 * math.exp(-2.5), math.hypot(0.2 * math.exp(-5), 2.0), 0.0], rel=1e-9)
    # The target's virtual time is t (it speeds up only at 70 s): γ_1 is off by 0.3e^{−15}.
    assert m["gamma_t_error_final"] == pytest.approx(0.3 * math.exp(-15.0), abs=1e-9)
    # Pace after the last speed change: the run ends first, so only the last sample: 0.2.
    assert m["pace_error_max_after_speed_change"] == pytest.approx(0.2, abs=1e-6)
    assert m["pace_saturated_fraction"] is None and m["graph_changes"] == 1


def test_bounds(evaluated):
    _, log, bump, m = evaluated
    t = log.t
    b4 = m["bound_4"]
    k0 = int(np.flatnonzero(bump)[0])
    assert (b4["holds"], b4["violated"], b4["vehicle"]) == (False, True, "uav3")
    assert b4["worst"] == pytest.approx(0.4) and b4["limit"] == 0.3
    assert b4["worst_excess"] == pytest.approx(0.1)
    assert b4["time"] == t[k0] == b4["first_time"]
    assert b4["time_fraction"] == pytest.approx(bump.sum() * 0.05 / 60.0)
    # γ̈ by central differences: ±0.4/0.1 = 4 at the two samples at each edge of the bump.
    b5 = m["bound_5"]
    assert b5["worst"] == pytest.approx(4.0) and b5["vehicle"] == "uav3"
    # (Equal in exact arithmetic at k0 − 1 and k0; rounding of the sample times picks one.)
    assert b5["time"] in (t[k0 - 1], t[k0]) and b5["first_time"] == t[k0 - 1]
    assert b5["time_fraction"] == pytest.approx(4 * 0.05 / 60.0)
    assert m["bound_5_after_transient"]["worst"] == pytest.approx(4.0)
    b17, b18 = m["bound_17"], m["bound_18"]
    assert b17["holds"] and b17["worst"] == pytest.approx(0.2) and b17["limit"] == 0.25
    assert b17["first_time"] is None and b17["time_fraction"] == 0.0 and "vehicle" not in b17
    assert b18["holds"] and b18["worst"] == pytest.approx(0.0, abs=1e-12)
    assert b18["worst_excess"] == 0.0


def test_verdict(evaluated):
    _, log, bump, m = evaluated
    t = log.t
    k0 = int(np.flatnonzero(bump)[0])
    assert not m["success"] and not m["requirements"]["met"]
    monitoring = (f"failed — monitoring (Eq. 2, ε = 0.5 m): uav2 missed by 3 m at "
                  f"t = {m['intercepts'][1]['time']:.1f} s, uav3 not reached: γ_3 = 60.0 s "
                  f"< 70 s at the end, t = 60.0 s")
    safety = "safety (Eq. 1): uav1–uav2 came within 1.000 m < d_safe = 1.5 m at t = 20.0 s"
    assert m["verdict"].startswith(monitoring + "; " + safety + "; outside Theorem 1: ")
    outside = m["verdict"].split("outside Theorem 1: ")[1].split("; ")
    assert outside[0] == f"(4) |γ̇ − 1| = 0.4 > 0.3 at t = {t[k0]:.1f} s (uav3)"
    assert outside[1] == f"(5) |γ̈| = 4 > 0.1 at t = {m['bound_5']['time']:.1f} s (uav3)"
    # (17), (18) hold; (9) holds on the complete graph; the rest is Theorem 1's section.
    th = m["theorem1"]["conditions"]
    assert th["(17)"]["holds"] and th["(18)"]["holds"] and th["(9)"]["holds"]
    assert th["(9)"]["worst"] == pytest.approx(m["theorem1"]["mu"]) and m["theorem1"]["mu"] > 0
    assert th["(19)"] == {"holds": True, "worst": 0.25, "limit": 0.3, "time": None,
                          "what": "γ̇_d,max < γ̇_i,max"}
    assert not m["theorem1"]["inside"]
    keys = [k for k in ("(4)", "(5)", "(9)", "(17)", "(18)", "(19)", "(20)", "(32)")
            if not th[k]["holds"]]
    assert len(outside) == len(keys) and keys[:2] == ["(4)", "(5)"]


def test_closest_approach_of_a_crossing_and_beyond_a_segment():
    """The crossing of test_metrics.py: relative motion (50 − t, 2(t + offset − 50)), closest
    at t* = (50 + 4(50 − offset))/5 = 50 − 0.8·offset. And a polyline whose first segment,
    continued, would pass 1 m from the target but turns away at (−1, 1): √2."""
    from test_metrics import _crossing_log
    for offset in (0.8, -1.5):
        log, plan, scenario = _crossing_log(offset)
        (x,) = metrics.intercepts(log, plan, scenario)
        assert x["closest_approach"]["time"] == pytest.approx(50.0 - 0.8 * offset, abs=1e-9)
    t = np.array([0.0, 1.0, 2.0])
    rel = np.array([[-2.0, 1.0], [-1.0, 1.0], [-1.0, 3.0]])
    assert metrics._closest_approach(t, rel) == pytest.approx((1.0, math.sqrt(2.0)))
    rel = np.array([[-2.0, 1.0], [0.0, 1.0], [2.0, 1.0]])  # passes (0, 1) at t = 1
    assert metrics._closest_approach(t, rel) == pytest.approx((1.0, 1.0))
    rel = np.array([[-3.0, 1.0], [-1.0, 1.0], [3.0, 1.0]])  # (0, 1) at t = 1.25
    assert metrics._closest_approach(t, rel) == pytest.approx((1.25, 1.0))


def test_angles_wrap_to_minus_pi_pi_and_a_bound_at_its_limit_holds():
    np.testing.assert_allclose(metrics._wrap([4.0, -4.0, 0.5, 7.0]),
                               [4.0 - 2 * math.pi, 2 * math.pi - 4.0, 0.5, 7.0 - 2 * math.pi])
    t = np.array([0.0, 1.0, 2.0])
    at_limit = metrics._bound(np.array([0.3, 0.1, -0.3]), 0.3, t)
    assert at_limit["holds"] and at_limit["worst"] == 0.3 and at_limit["first_time"] is None
    over = metrics._bound(np.array([0.3, 0.30001, 0.1]), 0.3, t)
    assert over["violated"] and over["first_time"] == 1.0 and over["time"] == 1.0


# --- Added for the full mutation run of metrics (benchmarks/MUTATION.md) ---------------------


def _plain_log(gamma_offset=None, gamma_dot=None, adjacency=None, saturation=None,
               coordination=True, t_end=60.0, gamma_dot_d=1.2):
    """A log on t ∈ [0, t_end] (0.05 s): γ_i = t + gamma_offset(t)[:, i], γ̇ = gamma_dot(t)
    (default γ̇_d), χ_I = γ̇_d; uav1 dips from y = 4 onto the target (t, 0) at 20 s, uav2 from
    y = −4 at 40 s, uav3 closes in from 10 m behind it at 55 s, all with heading 0."""
    t = np.arange(0.0, t_end + 1e-9, 0.05)
    K = len(t)
    off = np.zeros((K, 3)) if gamma_offset is None else gamma_offset(t)
    gd = np.full((K, 3), gamma_dot_d) if gamma_dot is None else gamma_dot(t)
    dip = [np.exp(-((t - T) / 2.0) ** 2) for T in (20.0, 40.0, 55.0)]
    uav = np.zeros((K, 3, 3))
    uav[:, :, 0] = t[:, None]
    uav[:, 0, 1] = 4.0 * (1 - dip[0])
    uav[:, 1, 1] = -4.0 * (1 - dip[1])
    uav[:, 2, 0] = t - 10.0 * (1 - dip[2])
    uav[:, 0, 2] = 0.01 * (t - 20.0)  # uav1 turns slowly through heading 0 at its intercept
    adj = (np.ones((3, 3)) - np.eye(3)) if adjacency is None else adjacency
    log = MissionLog(t=t, gamma=t[:, None] + off, gamma_dot=gd,
                     chi_I=np.stack([np.full(K, gamma_dot_d), np.full(K, gamma_dot_d),
                                     np.full(K, np.nan)], 1),
                     gamma_dot_d=np.full(K, gamma_dot_d), gamma_t=t.copy(), uav_state=uav,
                     uav_command=np.zeros((K, 3, 2)),
                     target_position=np.stack([t, np.zeros(K)], axis=1),
                     graph_times=np.zeros(1),
                     **MissionLog.graph_of_adjacency(adj[None]),
                     leaders=np.array([2]), seed=0, scenario={}, coordination=coordination)
    log.saturation = saturation(K) if saturation is not None else None
    return log


PLAN_MADE = SimpleNamespace(intercept_times=np.array([20.0, 40.0, 55.0]),
                            intercept_headings=np.zeros(3), epsilon=0.5, t_f=150.0,
                            virtual_target=_virtual_target)


def test_a_run_that_meets_every_requirement_and_saturated_a_tenth_of_the_time():
    """Every intercept made (miss 0), the closest pair 4 m apart (> d_safe = 1.5 m: met), the
    fleet coordinated from the first sample, the pace PI saturated on 10 % of the samples."""
    scenario = load_scenario("diagrams/paper_3uav.yaml")

    def saturation(K):
        s = np.zeros((K, 1))
        s[: K // 10] = 1.0
        s[K // 10: K // 5: 7] = -1.0
        return s

    log = _plain_log(saturation=saturation)
    log.ending = SimpleNamespace(reason="t_end", explain=lambda: "the run ended at t_end")
    K = len(log.t)
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    mon = m["requirements"]["monitoring"]
    assert mon["met"] and mon["limit"] == 0.5 and mon["worst"] == pytest.approx(0.0, abs=1e-12)
    assert mon["counts"] == {"intercepted": 3, "missed": 0, "not reached": 0}
    # Δ/4 = 12.5 s of margin; the horizon section reports the log's end and the ending.
    hz = m["horizon"]
    assert {k: hz[k] for k in ("t_end", "t_f", "ended_by", "explained", "margin")} == {
        "t_end": 60.0, "t_f": 150.0, "ended_by": "t_end", "explained": "the run ended at t_end",
        "margin": 12.5}
    assert hz["longest"] > 150.0 and hz["beyond_t_f"]["gamma_max"] == pytest.approx(60.0)
    assert m["intercept_counts"] == {"intercepted": 3, "missed": 0, "not reached": 0}
    # uav1's heading 0.01(t − 20) is interpolated to the crossing γ_1 = 20 at t = 20 s: 0
    # (the sample before it, −0.0005 rad, and the one after are not).
    made = m["intercepts"][0]
    assert made["time"] == pytest.approx(20.0, abs=1e-9)
    assert made["heading_error"] == pytest.approx(0.0, abs=1e-9)
    assert [x["epsilon"] for x in m["intercepts"]] == [0.5, 0.5, 0.5]
    assert m["success"] is True and m["requirements"]["met"] is True
    assert m["verdict"].startswith("success — requirements met; ")
    safety = m["requirements"]["safety"]
    assert safety["met"] is True and safety["worst"] == pytest.approx(4.0, abs=1e-9)
    assert m["separation_ok"] is True
    # err ≡ 0: coordinated at the first sample and from it on (not the second, 0.05 s).
    assert m["coordinated_at"] == 0.0 and m["stays_coordinated_from"] == 0.0
    expected = (K // 10 + len(range(K // 10, K // 5, 7))) / K
    assert m["pace_saturated_fraction"] == pytest.approx(expected, rel=1e-12)


def test_a_fleet_never_coordinated_on_graphs_that_never_connect():
    """No link ever (μ = 0): (9) fails, (32) is not evaluated and (20) has no κ₁, κ₂; the
    coordination error 1 + e^{−t/4} never comes within 0.05 s."""
    from drake_mon.analysis.theorem1 import condition_20_for_no_gains, theorem1_of_run
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    c = scenario.coordination
    # γ̇ = γ̇_d = 1.25 and γ̇_max = γ̇_d,max = 0.2: (4) and (17) fail by 0.05, (19) at a tie.
    c.gamma_dot_max = c.gamma_dot_d_max = 0.2

    def offset(t):
        o = np.zeros((len(t), 3))
        o[:, 0] = 1.0 + np.exp(-t / 4)
        return o

    log = _plain_log(gamma_offset=offset, adjacency=np.zeros((3, 3)), gamma_dot_d=1.25)
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    assert m["coordinated_at"] is None and m["stays_coordinated_from"] is None
    assert m["coordination_error_initial"] == pytest.approx(2.0)
    # ‖x_TC(0)‖ by hand: ξ = γ − mean γ = (4/3, −2/3, −2/3) at t = 0, γ̇ − γ̇_d = 0, χ_I − γ̇_d = 0.
    x0 = math.sqrt((4 / 3) ** 2 + 2 * (2 / 3) ** 2)
    assert m["x_tc_initial"] == pytest.approx(x0, rel=1e-12)
    pe, _ = theorem1_of_run(log, scenario, x0)
    th = m["theorem1"]
    assert th["mu"] == 0.0 and th["T"] is None and not th["inside"]
    cond = th["conditions"]
    assert cond["(9)"] == {"holds": False, "worst": 0.0, "T": None, "time": None,
                           "what": "μ(T) > 0 on the recorded graphs",
                           "reason": pe["reason"] or ""}
    assert cond["(9)"]["reason"]  # the search says why there is no T
    assert cond["(32)"] == {"holds": False, "time": None, "what": "(32) feasible",
                            "evaluated": False, "reason": "(9) fails on the recorded graphs"}
    necessary = condition_20_for_no_gains(x0, c.gamma_dot_max, c.gamma_dot_d_max,
                                          c.gamma_ddot_d_max)
    assert cond["(20)"] == {
        "holds": False, "worst": pytest.approx(max(x0, c.gamma_ddot_d_max), rel=1e-12),
        "limit": None, "time": 0.0,
        "what": "max(‖x_TC(0)‖, γ̈_d,max) < min((γ̇_i,max − γ̇_d,max)/(κ₁ + κ₂), "
                "γ̈_i,max/(3bκ₁ + 3bκ₂ + 1))",
        "reason": "; ".join(filter(None, [necessary, "no κ₁, κ₂: (9) fails"])),
        "necessary": necessary}
    assert cond["(19)"] == {"holds": False, "worst": 0.2, "limit": 0.2, "time": None,
                            "what": "γ̇_d,max < γ̇_i,max"}
    assert cond["(4)"]["what"] == "|γ̇_i − 1| ≤ γ̇_i,max"
    assert [cond[k]["what"] for k in ("(5)", "(17)", "(18)")] == [
        "|γ̈_i| ≤ γ̈_i,max", "|γ̇_d − 1| ≤ γ̇_d,max", "|γ̈_d| ≤ γ̈_d,max"]
    phrase20 = ("(20) fails for every gain" if necessary.startswith("(20) fails for every gain")
                else "(20) fails for every a, k at this b" if necessary
                else "(20) has no κ₁, κ₂")
    assert m["verdict"].endswith(
        "outside Theorem 1: (4) |γ̇ − 1| = 0.25 > 0.2 at t = 0.0 s (uav1); "
        "(9) μ = 0 on the recorded graphs; (17) |γ̇_d − 1| = 0.25 > 0.2 at t = 0.0 s; "
        f"(19) γ̇_d,max = 0.2 ≥ γ̇_i,max = 0.2; {phrase20}; (32) not evaluated ((9) fails)")
    assert phrase20 == "(20) fails for every a, k at this b"  # (19) fails: "necessary" says so
    # With γ̇_max = 5 nothing but the missing gains fails (20): max(‖x_TC(0)‖, γ̈_d,max) =
    # 1.49 < 5 − 0.25.
    c.gamma_dot_max, c.gamma_dot_d_max = 5.0, 0.25
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    cond = m["theorem1"]["conditions"]
    assert cond["(20)"]["necessary"] == "" and cond["(20)"]["reason"] == "no κ₁, κ₂: (9) fails"
    assert m["verdict"].endswith("(20) has no κ₁, κ₂; (32) not evaluated ((9) fails)")


def test_pace_error_is_taken_20_s_after_the_last_speed_change_ends():
    """uav3's pace is off γ̇_d = 1.2 by 0.7 over [20, 20.5) s, 0.5 over [26, 27) s and 0.3
    over [35, 35.5) s: with a change at 10 s ramped over 5 s the pace error counts from
    35 s (0.3), with none from 20 s (0.7)."""
    import dataclasses

    def pace(t):
        g = np.full((len(t), 3), 1.2)
        for lo, hi, v in ((20.0, 20.5, 1.9), (26.0, 27.0, 1.7), (35.0, 35.5, 1.5)):
            g[(t >= lo - 1e-9) & (t < hi - 1e-9), 2] = v
        return g

    log = _plain_log(gamma_dot=pace)
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    change = scenario.target.speed_changes[0]
    scenario.target.speed_changes = [dataclasses.replace(change, time=10.0, ramp=5.0)]
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    assert m["pace_error_max_after_speed_change"] == pytest.approx(0.3, abs=1e-12)
    scenario.target.speed_changes = []
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    assert m["pace_error_max_after_speed_change"] == pytest.approx(0.7, abs=1e-12)
    # The paper's change (70 s, ramp 30 s) settles at 120 s, after the run: the last sample
    # alone counts (0), not the one before it (0.4).
    log.gamma_dot[-2, 2] = 1.6
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    m = metrics.evaluate_mission(log, PLAN_MADE, scenario).to_dict()
    assert m["pace_error_max_after_speed_change"] == pytest.approx(0.0, abs=1e-12)


def test_a_fleet_that_leaves_the_tolerance_at_the_last_sample_does_not_stay_coordinated():
    def offset(t):
        o = np.zeros((len(t), 3))
        o[-1, 0] = 0.1
        return o

    scenario = load_scenario("diagrams/paper_3uav.yaml")
    m = metrics.evaluate_mission(_plain_log(gamma_offset=offset), PLAN_MADE,
                                 scenario).to_dict()
    assert m["coordinated_at"] == 0.0 and m["stays_coordinated_from"] is None
    assert m["coordination_error_final"] == pytest.approx(0.1)


def test_a_diverged_run_and_a_run_without_coordination_skip_theorem_1():
    scenario = load_scenario("diagrams/paper_3uav.yaml")

    def offset(t):
        o = np.zeros((len(t), 3))
        o[-1, 1] = np.nan
        return o

    m = metrics.evaluate_mission(_plain_log(gamma_offset=offset), PLAN_MADE,
                                 scenario).to_dict()
    assert m["success"] is False and m["theorem1"] is None
    assert m["verdict"].startswith("failed — numerics: the simulation diverged")
    assert m["verdict"].endswith("Theorem 1 not evaluated (the simulation diverged)")
    m = metrics.evaluate_mission(_plain_log(coordination=False), PLAN_MADE,
                                 scenario).to_dict()
    assert m["success"] is True and m["theorem1"] is None
    assert m["verdict"].endswith("; Theorem 1 does not apply (no coordination)")


def test_the_theorem_1_section_reports_theorem1_of_run(evaluated):
    """(20) and (32) on the complete graph are theorem1_of_run's answer, field by field; the
    verdict's phrase for (20); (5) after the transient names its vehicle."""
    from drake_mon.analysis.theorem1 import theorem1_of_run
    scenario, log, _, m = evaluated
    assert m["bound_5_after_transient"]["vehicle"] == "uav3"
    pe, th = theorem1_of_run(log, scenario, m["x_tc_initial"])
    cond = m["theorem1"]["conditions"]
    assert m["theorem1"]["T"] == pe["T"] is not None
    assert cond["(9)"]["T"] == pe["T"] and cond["(9)"]["reason"] == (pe["reason"] or "")
    assert pe["reason"] is None or pe["reason"] == ""  # μ > 0 on the complete graph: no reason
    assert cond["(32)"] == {"holds": th.lmi.feasible, "time": None, "what": "(32) feasible",
                            "lambda_tc": th.lambda_tc, "delta": th.delta,
                            "reason": th.lmi.reason}
    what20 = ("max(‖x_TC(0)‖, γ̈_d,max) < min((γ̇_i,max − γ̇_d,max)/(κ₁ + κ₂), "
              "γ̈_i,max/(3bκ₁ + 3bκ₂ + 1))")
    assert cond["(20)"] == {"holds": th.condition_20, "worst": th.condition_20_lhs,
                            "limit": th.condition_20_rhs, "time": 0.0, "what": what20,
                            "kappa1": th.kappa1, "kappa2": th.kappa2,
                            "reason": th.condition_20_reason,
                            "necessary": th.condition_20_necessary}
    assert th.condition_20_necessary.startswith("(20) fails for every gain")
    assert m["verdict"].endswith("; (20) fails for every gain; (32) infeasible for these gains")


def test_the_first_crossing_of_a_sampled_signal_and_a_short_bound():
    """_crossing interpolates between the last sample below the level and the first one at or
    above it; a signal that starts above it crosses at t[0]. _bound's time fraction is the
    time outside over the run's duration (t[−1] − t[0]), for a run of half a second too."""
    t = np.array([0.0, 1.0, 2.0])
    assert metrics._crossing(t, np.array([0.0, 1.0, 3.0]), 0.5) == (0.5, 0, 0.5)
    assert metrics._crossing(t, np.array([0.0, 1.0, 3.0]), 2.0) == (1.5, 1, 0.5)
    assert metrics._crossing(t, np.array([0.5, 1.0, 3.0]), 0.2) == (0.0, 0, 0.0)
    assert metrics._crossing(t, np.array([0.0, 1.0, 3.0]), 4.0) is None
    # Outside on the first of three samples 0.25 s apart: 0.25 s of 0.5 s.
    for start in (0.0, 1.0):
        b = metrics._bound(np.array([0.5, 0.1, 0.0]), 0.3, start + np.array([0.0, 0.25, 0.5]))
        assert b["time_fraction"] == pytest.approx(0.5, rel=1e-12)
        assert b["first_time"] == start and b["worst_excess"] == pytest.approx(0.2)


def test_to_dict_keeps_the_wall_time_only_when_it_was_measured(evaluated):
    scenario, log, _, m = evaluated
    assert "sim_wall_seconds" not in m and "replanning" not in m
    mm = metrics.evaluate_mission(log, PLAN, scenario)
    mm.sim_wall_seconds = 1.5
    d = mm.to_dict()
    assert d["sim_wall_seconds"] == 1.5 and "replanning" not in d


def test_an_intercept_between_the_last_two_samples_and_a_two_sample_window():
    """judge_intercept interpolates position and heading between the samples around the
    crossing, the last two included; a ±half window with two samples has a closest approach."""
    t = np.array([0.0, 1.0, 2.0])
    state = np.zeros((3, 1, 3))
    state[:, 0, 0] = [0.0, 1.0, 2.0]
    state[:, 0, 2] = [0.0, 0.2, 0.4]
    log = SimpleNamespace(t=t, uav_state=state, target_position=np.array([[1.5, 0.0]] * 3))
    rec = metrics.judge_intercept(log, 0, t.copy(), 1.5, 0.0, 0.1, 12.5)
    assert rec["time"] == 1.5 and rec["outcome"] == "intercepted"
    assert rec["miss_distance"] == pytest.approx(0.0, abs=1e-15)
    assert rec["heading_error"] == pytest.approx(0.3, abs=1e-15)
    # Samples at 0, 1, 20 s and a window of ±1 s around 0.5 s: two samples, closest at 1 s
    # where the vehicle is over the target's (1, 0) ... the relative motion passes 0 at t = 1.
    t = np.array([0.0, 1.0, 20.0])
    state = np.zeros((3, 1, 3))
    state[:, 0, 0] = [0.0, 1.0, 20.0]
    log = SimpleNamespace(t=t, uav_state=state, target_position=np.array([[1.0, 0.5]] * 3))
    rec = metrics.judge_intercept(log, 0, t.copy(), 0.5, 0.0, 1.0, 1.0)
    assert rec["closest_approach"] == {"time": pytest.approx(1.0), "distance": pytest.approx(0.5)}


def test_the_phrases_of_a_failed_condition_20_and_a_run_inside_theorem_1(monkeypatch):
    assert metrics._outside("(20)", {"necessary": "", "limit": 0.05, "worst": 0.524}) == \
        "(20) max(‖x_TC(0)‖, γ̈_d,max) = 0.524 ≥ 0.05"
    assert metrics._outside("(20)", {"necessary": "", "limit": None}) == "(20) has no κ₁, κ₂"
    # Every condition holding (the section stubbed): the verdict says so.
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    inside = {"inside": True, "mu": 0.5, "T": 1.0,
              "conditions": {k: {"holds": True} for k in ("(4)", "(9)", "(20)")}}
    from drake_mon.metrics import theorem1

    monkeypatch.setattr(theorem1, "_theorem1_section", lambda *a: inside)
    m = metrics.evaluate_mission(_plain_log(), PLAN_MADE, scenario).to_dict()
    assert m["verdict"] == ("success — requirements met; "
                            "inside Theorem 1's assumptions and conditions")


def test_a_run_shorter_than_the_transient_is_evaluated():
    """A log that ends before 10 s (e.g. ``t_final: 5``): the after-transient bound is taken
    on its last sample alone (it raised ValueError in np.gradient before; found by mutation
    testing, evaluate_mission__mutmut_55)."""
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    log = _plain_log(t_end=5.0)
    result = metrics.evaluate_mission(log, PLAN_MADE, scenario)
    after = result.bound_5_after_transient
    assert after["time"] == pytest.approx(5.0) and after["time_fraction"] in (0.0, 1.0)
    assert all(x["outcome"] == "not reached" for x in result.intercepts)
    one = metrics._bound(np.array([0.5]), 0.3, np.array([5.0]))
    assert one["time_fraction"] == 1.0 and one["violated"] and one["first_time"] == 5.0
