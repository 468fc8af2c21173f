"""The linearized pace loop (drake_mon.analysis.pace_loop) against the laws the mission flies,
and the feedforward pace law in the mission: a step and a ramp of the target's rate followed
with a small error, with and without sensor noise."""

import dataclasses

import numpy as np
import pytest

from drake_mon.analysis import pace_loop
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import simulate
from drake_mon.path import TargetModel
from drake_mon.planning import plan
from drake_mon.scenario import CoordinationConfig, SpeedChange, load_scenario
from drake_mon.systems.coordination import coordination_law
from drake_mon.systems.pace import offset_rate, pace_law

GAINS = CoordinationConfig(kp=0.2, ki=0.05)


def _complete(n, p):
    return (np.ones((n, n)) - np.eye(n)) * p


@pytest.mark.parametrize("law", ["paper", "rate_limited", "feedforward"])
def test_the_linear_model_is_the_laws_the_mission_flies(law):
    """A x + B [γ_t, f] equals Eq. 13 (coordination_law) with the pace law (pace_law) and, for
    feedforward, the followers' offset and its filter (offset_rate), at random states inside
    the bounds."""
    gains = dataclasses.replace(GAINS, pace_law=law)
    rng = np.random.default_rng(1)
    n, leaders = 5, [1, 3]
    followers = [0, 2, 4]
    Abar = rng.uniform(0.2, 0.9, (n, n))
    Abar = np.triu(Abar, 1) + np.triu(Abar, 1).T
    A, B, c, names = pace_loop.loop_matrices(gains, Abar, leaders, law)
    for _ in range(5):
        gamma = 10.0 + 0.05 * rng.standard_normal(n)
        gamma_dot = 1.0 + 0.02 * rng.standard_normal(n)
        chi = 1.0 + 0.02 * rng.standard_normal(3)
        integral = 0.3 * rng.standard_normal(2)
        gamma_t, f = 10.02, 1.03 if law == "feedforward" else 1.0
        # inside the rate limit (18): the filtered pace within 0.04 of u
        u = f + gains.kp * (gamma_t - gamma[leaders]) + gains.ki * integral
        flown = u + 0.02 * rng.standard_normal(2)
        offset = f - 1.0 + 0.02 * rng.standard_normal(1)  # inside the rate limit (18)
        x = np.concatenate([gamma, gamma_dot, chi, integral]
                           + ([flown] if law != "paper" else [])
                           + ([offset] if law == "feedforward" else []))
        xdot = A @ x + B @ [gamma_t, f] + c
        v, I_dot, _, p_dot = pace_law(gamma[leaders], gamma_t, integral, gains,
                                      flown if law != "paper" else None, f)
        pace = np.empty(n)
        pace[leaders] = v
        pace[followers] = chi
        if law == "feedforward":  # every follower flies χ_i + o
            pace[followers] += offset
        dis = Abar.sum(axis=1) * gamma - Abar @ gamma
        g2, c1 = coordination_law(gamma, gamma_dot, pace, dis, gains)
        want = np.concatenate([gamma_dot, g2, c1[followers], I_dot]
                              + ([p_dot] if law != "paper" else [])
                              + ([[offset_rate(offset[0], np.array([f, f]), gains)]]
                                 if law == "feedforward" else []))
        np.testing.assert_allclose(xdot, want, rtol=1e-12, atol=1e-12)


def test_feedforward_has_the_rate_limited_loops_poles():
    Abar = _complete(4, 0.6)
    a = pace_loop.analyse(dataclasses.replace(GAINS, pace_law="rate_limited"), Abar, [0])
    b = pace_loop.analyse(dataclasses.replace(GAINS, pace_law="feedforward"), Abar, [0],
                          "feedforward")
    np.testing.assert_allclose(np.sort_complex(a.poles), np.sort_complex(b.poles))
    assert a.gain_margin == b.gain_margin and a.phase_margin == b.phase_margin


def test_the_ringing_of_a_large_fleet_with_one_leader():
    """The paper mission's pace gains (k_p = 0.2, k_i = 0.05) on 6 UAVs with one leader and a
    mean link weight 0.51: a mode at ≈ 0.21 rad/s (a 29-s period) is unstable — the ringing
    of the generated missions; on 3 UAVs it is stable but barely damped (ζ ≈ 0.15). Halving
    k_i twice damps it (ζ ≥ 0.25)."""
    six = pace_loop.analyse(GAINS, _complete(6, 0.51), [0])
    assert not six.stable and 0.19 < abs(six.slowest.imag) < 0.23 and six.slowest.real > 0
    three = pace_loop.analyse(GAINS, _complete(3, 0.8), [0])
    assert three.stable and 0.1 < three.damping < 0.2
    assert 0.0 < three.phase_margin < 30.0
    ki = pace_loop.damped_integral_gain(GAINS, _complete(6, 0.51), [0])
    assert ki == pytest.approx(0.05 / 4)
    damped = pace_loop.analyse(dataclasses.replace(GAINS, ki=ki), _complete(6, 0.51), [0])
    assert damped.stable and damped.damping >= 0.25


def test_feedforward_to_the_whole_fleet_cuts_the_error_of_a_rate_step():
    """Linear model, a 20 % step of the target's rate seen by the estimator within 0.5 s: the
    fleet's worst timing error with feedforward is under half of that without."""
    Abar = _complete(3, 0.8)
    _, without = pace_loop.rate_step_error(GAINS, Abar, [0], "rate_limited", 0.2)
    _, with_ff = pace_loop.rate_step_error(GAINS, Abar, [0], "feedforward", 0.2,
                                           rate_lag=0.5)
    assert with_ff.max() < 0.5 * without.max()
    assert with_ff[-1] < 0.01 and without[-1] < 0.05


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("diagrams/paper_3uav.yaml")
    return sc, plan(sc, progress=False)


def _fly(sc, p, law, estimator, change, noise):
    s = dataclasses.replace(
        sc, coordination=dataclasses.replace(sc.coordination, pace_law=law),
        target=dataclasses.replace(sc.target, speed_changes=[change], estimator=estimator,
                                   sensor_noise=noise))
    log = simulate(s, p)
    m = evaluate_mission(log, p, s)
    model = TargetModel(s.target)
    err = np.abs(log.gamma - model.true.distance(log.t)[:, None] / s.target.nominal_speed)
    return m, float(err[log.t > change.time].max())


@pytest.mark.parametrize("noise", [0.0, 0.05])
@pytest.mark.parametrize("change", [SpeedChange(38.0, 1.2, 2.0), SpeedChange(85.0, 0.8, 2.0)],
                         ids=["step_up_before_50s", "step_down_before_100s"])
def test_a_ramp_just_before_an_intercept_is_met_with_feedforward(paper, change, noise):
    """The paper mission whose target changes speed by 20 % over 2 s, 10–13 s before an
    intercept: the shipped law (rate-limited Eq. 23, α-β sensor) misses that intercept or
    comes within 0.02 m of missing it; the feedforward law on the Kalman estimate meets every
    intercept with margin, and the fleet's timing error after the change stays small (the
    linear model's bound for a 20 % step is 0.19 s without noise)."""
    sc, p = paper
    shipped, shipped_err = _fly(sc, p, "rate_limited", "alpha_beta", change, noise)
    ff, ff_err = _fly(sc, p, "feedforward", "kalman", change, noise)
    eps = sc.planner.epsilon
    assert max(r["miss_distance"] for r in shipped.intercepts) > eps - 0.02
    assert all(r["outcome"] == "intercepted" for r in ff.intercepts)
    assert max(r["miss_distance"] for r in ff.intercepts) < 0.5 * eps
    assert ff_err < 0.5 * shipped_err
    assert ff_err < (0.2 if noise == 0.0 else 0.45)
    assert ff.theorem1["conditions"]["(17)"]["holds"]
    assert ff.theorem1["conditions"]["(18)"]["holds"]


def test_the_defaults_on_the_paper_mission_keep_the_fleets_acceleration_near_5(paper):
    """The paper mission flown with the defaults (feedforward on the Kalman estimate): the
    followers take the estimated rate through the rate-limited offset, so the estimate's
    sample-to-sample noise does not reach their γ̈ (fed raw, it gave |γ̈| = 0.50 at
    t = 23.3 s against γ̈_max = 0.1); every intercept is met and (17), (18) hold."""
    sc, p = paper
    s = dataclasses.replace(
        sc, coordination=dataclasses.replace(sc.coordination, pace_law="feedforward"),
        target=dataclasses.replace(sc.target, estimator="kalman"))
    log = simulate(s, p)
    m = evaluate_mission(log, p, s)
    assert all(r["outcome"] == "intercepted" for r in m.intercepts)
    assert m.theorem1["conditions"]["(17)"]["holds"]
    assert m.theorem1["conditions"]["(18)"]["holds"]
    offset = log.pace_state[:, -1]  # the followers' offset o, PacePI's last state
    limit = s.coordination.gamma_ddot_d_max
    assert np.max(np.abs(np.diff(offset) / np.diff(log.t))) <= limit + 1e-9
    gamma_ddot = np.diff(log.gamma_dot, axis=0) / np.diff(log.t)[:, None]
    assert np.max(np.abs(gamma_ddot)) < 1.2 * s.coordination.gamma_ddot_max
