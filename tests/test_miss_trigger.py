"""The triggers in metres (``monitoring.miss_share``): the predicted miss at each vehicle's
next intercept against a share of ε, and a stop planned as a hold (issue 32)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drake_mon.replanning.prediction import predicted_miss
from drake_mon.scenario import SpeedChange

from test_replanning import _with, first_plan, scenario  # noqa: F401 (long_watch, its plan)


def test_predicted_miss_law_values():
    """e_i = (T̂ − τ_i) + excess(r̂ − r_w) Δ_i, miss = (|e_i| + k √P_γγ) v + tracking."""
    tau = np.array([20.0, 21.0])
    nxt = np.array([30.0, 41.0])  # Δ = 10 s and 20 s at r_w = 1
    cov = (0.02 ** 2, 0.0, 0.065 ** 2)
    # rate matched: the current error only, plus 3σ_γ = 0.06 s, at 1 m/s, plus tracking
    got = predicted_miss(20.1, 1.0, cov, tau, nxt, 1.0, 1.0, 3.0, 0.05, [0.01, 0.0])
    np.testing.assert_allclose(got, [0.1 + 0.06 + 0.01, 0.9 + 0.06])
    # a mismatch within the authority is taken up by the pace law
    got = predicted_miss(20.0, 1.04, cov, tau, nxt, 1.0, 2.0, 0.0, 0.05)
    np.testing.assert_allclose(got, [0.0, 2.0])
    # beyond it, the rest drifts over the time to go: 0.05 × 10 s, 0.05 × 20 s − 1 s
    got = predicted_miss(20.0, 0.9, cov, tau, nxt, 1.0, 2.0, 0.0, 0.05)
    np.testing.assert_allclose(got, [2.0 * 0.5, 2.0 * abs(-1.0 - 1.0)])
    # ... less what the rate's noise explains (3 × 0.01), and beyond the horizon: −∞
    got = predicted_miss(20.0, 0.9, (0.0, 0.0, 0.01 ** 2), tau, nxt, 1.0, 2.0, 3.0, 0.05,
                         horizon=15.0)
    np.testing.assert_allclose(got, [2.0 * 0.2, -np.inf])


def _stream(scenario, plan, offset, t_end, tracking=0.0):
    """A Replanner alone under the identity warp, the fleet at γ_i = 20 + t, the target
    measured at 20 + offset + t (one leader, [γ̂_k, r̂_k = 1, t_k] every 0.1 s), each
    vehicle ``tracking`` m off its reference; returns (records, the system, its context)."""
    from pydrake.systems.analysis import Simulator
    from drake_mon.systems.replanner import Replanner
    system = Replanner(scenario, plan)
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    n = scenario.n
    system.GetInputPort("gamma_dot").FixValue(ctx, np.ones(n))
    system.GetInputPort("saturated").FixValue(ctx, np.zeros(1))
    system.GetInputPort("pose").FixValue(ctx, np.tile([tracking, 0.0, 0.0], n))
    system.GetInputPort("reference").FixValue(ctx, np.zeros(6 * n))
    for k in range(int(round(t_end / 0.1)) + 1):
        t_k = 0.1 * k
        system.GetInputPort("gamma").FixValue(ctx, np.full(n, 20.0 + t_k))
        system.GetInputPort("gamma_t_sample").FixValue(
            ctx, np.array([20.0 + offset + t_k, 1.0, t_k]))
        sim.AdvanceTo(t_k + 0.05)
    return system.records, system, ctx


def _stopping(scenario, restart: float):
    """long_watch with its target stopped over 20–24 s and restarted at ``restart`` [s], flown
    with the Kalman estimator and the feedforward law."""
    return dataclasses.replace(
        scenario,
        target=dataclasses.replace(scenario.target, estimator="kalman", speed_changes=[
            SpeedChange(time=20.0, speed=1e-6, ramp=4.0),
            SpeedChange(time=restart, speed=1.0, ramp=4.0)]),
        coordination=dataclasses.replace(scenario.coordination, pace_law="feedforward"))


def test_predicted_miss_fires_beyond_its_share_of_epsilon_only(scenario, first_plan):
    """long_watch's sensor (σ = 0.05 m, v = 1 m/s: σ_γ = 0.05 s, 3σ_γ = 0.15 s), ε = 0.5 m,
    miss_share 0.5: the budget is 0.25 m. A target 0.05 s ahead of the fleet with 0.02 m of
    tracking error predicts 0.05 + 0.15 + 0.02 = 0.22 m: no replan; 0.12 s ahead, 0.29 m:
    a ``predicted_miss`` replan once the rate fit has its 2 s of samples (``lead`` 40 s: uav1's
    next intercept, 30 s ahead, is within the trigger's horizon; with the default 20 s it is
    not, and nothing fires)."""
    c = _with(scenario, triggers=["coordination"], holdoff=0.0, drift=None,
              gamma_error=100.0, miss_share=0.5, lead=40.0)
    assert c.planner.epsilon == 0.5 and c.target.nominal_speed == 1.0
    records, system, ctx = _stream(c, first_plan, 0.05, 3.0, tracking=0.02)
    assert records == []
    t = ctx.get_time()
    miss = system.predicted_miss(ctx, t, np.full(c.n, 20.0 + t),
                                 system.plans[0][1], np.zeros(c.n))
    np.testing.assert_allclose(miss, 0.22, atol=2e-3)
    records, system, ctx = _stream(c, first_plan, 0.12, 3.0, tracking=0.02)
    assert [r["trigger"] for r in records][:1] == ["predicted_miss"]
    assert records[0]["time"] == pytest.approx(2.0)
    records, _, _ = _stream(_with(c, lead=20.0), first_plan, 0.12, 3.0, tracking=0.02)
    assert records == []


def test_a_stop_is_a_hold_without_a_replan_storm(scenario, first_plan):
    """long_watch's fleet and sensor noise, its target stopped from 20 s (ramp 4 s) to 50 s,
    flown to 60 s with the Kalman estimator and the feedforward law. With the triggers in
    metres the stop is one ``stop`` replan (and the restart one ``moved``): at most one replan
    per 10 s of stop. With the seconds' triggers the same stop replans (``saturation``: the
    leaders' γ̇_d at its bound, the window planned at min_rate) three times."""
    from drake_mon.mission import Mission
    stop = _stopping(scenario, restart=50.0)

    def during(log):
        return [r["trigger"] for r in log.replans if 24.0 <= r["time"] < 50.0]

    held = Mission(_with(stop, miss_share=0.5), first_plan, t_final=60.0).run()
    inside = during(held)
    assert len(inside) <= 26.0 / 10.0, inside
    assert "stop" in [r["trigger"] for r in held.replans]
    assert "gamma_error" not in inside
    assert [r["trigger"] for r in held.replans if r["time"] >= 24.0] == ["stop", "moved"]
    # the hold flies the fallback: the plan in force cut at the break after γ_a, then a
    # loiter, switched without a solve
    hold = next(r for r in held.replans if r["trigger"] == "stop")
    assert hold["outcome"] == "switched" and hold["fallback"]["reason"] == "hold"
    assert hold["hold"]["cut"] and hold["intercepts"] == [] and not hold.get("solves")
    assert hold["window"][1] - hold["window"][0] < 120.0  # cut: not the plan in force's end
    # the hold's warp slides on the target's estimate: τ_i stays on the stopped target's
    # true virtual time (within 0.2 s, the Kalman estimate's lag out of the 4-s ramp and
    # the fleet's spread; ε / v = 0.5 s) from the hold's switch to the restart, while γ
    # runs on by more than 10 s (a warp that did not slide would carry τ_i r × as far)
    from drake_mon.path import TargetModel
    true = TargetModel(stop.target).true
    sel = (held.t >= hold["switch_time"] + 0.2) & (held.t <= 50.0)
    T_true = np.array([float(true.distance(np.float64(t))) for t in held.t[sel]])
    assert np.max(np.abs(held.target_time[sel] - T_true[:, None])) < 0.2
    assert np.ptp(T_true) < 0.05  # the target is stopped there
    assert np.ptp(held.gamma[sel].mean(axis=1)) > 10.0
    # the restart: one ``moved`` replan, a window anchored on the estimate
    moved = next(r for r in held.replans if r["trigger"] == "moved")
    assert moved["outcome"] == "switched" and moved["rate"] >= stop.monitoring.min_rate
    storm = during(Mission(stop, first_plan, t_final=60.0).run())
    assert len(storm) >= 3 and len(inside) < len(storm), (inside, storm)


def test_hold_thresholds_follow_miss_sigmas(scenario, first_plan):
    """The stop test |r̂| ≤ k and the moved test r̂ > 2k, k = ``miss_sigmas`` √P_rr (σ_r =
    0.065 here), as the Replanner applies them (its book's hold slot set and cleared)."""
    from drake_mon.replanning.hold import hold_state
    from drake_mon.systems.replanner import HOLD, Replanner
    var = 0.065 ** 2
    assert hold_state(0.195 - 1e-9, var, 3.0, 0.4, False) == "stop"
    assert hold_state(0.195 + 1e-6, var, 3.0, 0.4, False) is None
    assert hold_state(-0.19, var, 3.0, 0.4, False) == "stop"
    assert hold_state(0.13 + 1e-6, var, 2.0, 0.4, False) is None
    assert hold_state(0.13 - 1e-6, var, 2.0, 0.4, False) == "stop"
    assert hold_state(0.1, var, 3.0, 0.05, False) is None  # above min_rate: not a stop
    assert hold_state(0.39 + 1e-6, var, 3.0, 0.4, True) == "moved"
    assert hold_state(0.39 - 1e-6, var, 3.0, 0.4, True) == ""
    assert hold_state(0.26 + 1e-6, var, 2.0, 0.4, True) == "moved"
    for sigmas, stopped, moving in ((3.0, 0.19, 0.40), (1.0, 0.06, 0.14)):
        system = Replanner(_with(scenario, miss_share=0.5, miss_sigmas=sigmas), first_plan)
        book = np.full(12, -1.0)
        for rate, want in ((stopped + 0.02, None), (stopped, "stop"), (moving - 0.02, ""),
                           (moving, "moved")):
            system.timing_estimate = lambda context, t, r=rate: (0.0, r, (0.0, 0.0, var))
            assert system._hold(None, 5.0, book) == want, (sigmas, rate)
            assert (book[HOLD] >= 0) == (want in ("stop", "")), (sigmas, rate)


def test_cut_at_ends_the_plan_at_the_break_after_gamma(first_plan):
    from drake_mon.replanning.hold import cut_at
    b = np.asarray(first_plan.segment_breaks)
    g = 0.5 * (b[2] + b[3])
    cut = cut_at(first_plan, g)
    np.testing.assert_array_equal(cut.segment_breaks, b[:4])
    assert cut.t_f == b[3] and cut.segments == 3
    np.testing.assert_array_equal(cut.control_points, first_plan.control_points[:, :3])
    assert cut_at(first_plan, b[3]).segments == 4  # on a break: that segment is kept
    assert cut_at(first_plan, 0.5 * (b[-2] + b[-1])) is first_plan
    assert cut_at(first_plan, b[-1] + 10.0) is first_plan


@pytest.mark.parametrize("extra, field", [
    ("  miss_share: 0.0\n", "monitoring.miss_share"),
    ("  miss_share: 1.5\n", "monitoring.miss_share"),
    ("  miss_share: fast\n", "monitoring.miss_share"),
    ("  miss_sigmas: -1.0\n", "monitoring.miss_sigmas"),
])
def test_miss_fields_are_validated(extra, field):
    from drake_mon.scenario import parse_scenario
    from drake_mon.util.errors import ScenarioError
    from test_replanning import _with_monitoring
    with pytest.raises(ScenarioError) as e:
        parse_scenario(_with_monitoring(extra))
    assert e.value.where == field, str(e.value)
    assert parse_scenario(_with_monitoring("  miss_share: 0.5\n")).monitoring.miss_share == 0.5


def test_a_long_stop_renews_the_hold_at_most_once_per_10_s(scenario, first_plan):
    """A stop of 70 s (from 20 s, ramp 4 s), longer than the two loops of a loiter: the hold
    is renewed from where the fleet loiters (more ``stop`` records, each a fallback of the
    hold), at most one replan per 10 s of stop, and τ_i stays on the stopped target."""
    from drake_mon.mission import Mission
    from drake_mon.path import TargetModel
    stop = _stopping(scenario, restart=94.0)
    held = Mission(_with(stop, miss_share=0.5), first_plan, t_final=95.0).run()
    inside = [r for r in held.replans if 24.0 <= r["time"] < 94.0]
    assert len(inside) <= 70.0 / 10.0, [r["trigger"] for r in inside]
    assert {r["trigger"] for r in inside} == {"stop"}
    assert len(inside) >= 2 and all(r["fallback"]["reason"] == "hold" for r in inside)
    assert all(r["outcome"] == "switched" for r in inside)
    true = TargetModel(stop.target).true
    sel = (held.t >= inside[0]["switch_time"] + 0.2) & (held.t <= 94.0)
    T_true = np.array([float(true.distance(np.float64(t))) for t in held.t[sel]])
    assert np.max(np.abs(held.target_time[sel] - T_true[:, None])) < 0.2
    from drake_mon.metrics import pairwise_distances
    d, _ = pairwise_distances(held)
    assert d.min() >= stop.d_safe  # the loiters keep the fleet apart
