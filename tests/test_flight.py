"""Wind, gusts, the wind estimator, the fixed-wing model and the tracking law in the air mass
(drake_mon.systems.wind, drake_mon.systems.fixed_wing, drake_mon.mission.flight)."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_mon.mission import simulate
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario, parse_scenario, scenario_to_dict
from drake_mon.scenario.flight import FixedWingConfig, WindConfig
from drake_mon.systems import fixed_wing, tracker, wind
from drake_mon.systems.uav import UavInWind
from drake_mon.util.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
PAPER_TEXT = (ROOT / "diagrams" / "paper_3uav.yaml").read_text()


@pytest.fixture(scope="module")
def paper():
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    return s, Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))


@pytest.mark.parametrize("engine", ["symbolic", "vectorized"])
def test_still_air_and_a_calm_wind_give_mains_log_bit_for_bit(paper, engine):
    """tests/fixtures/paper_still_air_30s.npz was written by main's code without the flight
    sections (main at 394d7b1): for engine in symbolic, vectorized, ``simulate(paper, fixture
    plan, t_final=30, engine=engine)``, its t, uav_state, uav_command, gamma, gamma_dot saved
    as "ENGINE/NAME". Rewrite it from main when main changes the paper's log on purpose."""
    s, plan = paper
    calm = dataclasses.replace(s, wind=WindConfig(velocity=[0.0, 0.0]))
    with np.load(ROOT / "tests" / "fixtures" / "paper_still_air_30s.npz") as f:
        for scenario in (s, calm):
            log = simulate(scenario, plan, t_final=30.0, engine=engine, reuse=False)
            for k in ("t", "uav_state", "uav_command", "gamma", "gamma_dot"):
                assert np.array_equal(getattr(log, k), f[f"{engine}/{k}"]), k
            assert log.wind is None and log.air_state is None
    assert "wind" not in scenario_to_dict(s) and "vehicle_model" not in scenario_to_dict(s)


def _fly_open_loop(w, t_final=7.3, command=(1.3, 0.21)):
    builder = DiagramBuilder()
    uav = UavInWind("uav", 1).add_to(builder)
    u = builder.AddSystem(ConstantVectorSource(np.array(command, float)))
    wsrc = builder.AddSystem(ConstantVectorSource(np.asarray(w, float)))
    builder.Connect(u.get_output_port(), uav.GetInputPort("command"))
    builder.Connect(wsrc.get_output_port(), uav.GetInputPort("wind"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    uav.set_poses(diagram.GetMutableSubsystemContext(uav.system, ctx), [[2.0, -1.0, 0.4]])
    sim.AdvanceTo(t_final)
    sub = diagram.GetSubsystemContext(uav.system, ctx)
    return uav.GetOutputPort("pose").Eval(sub), uav.GetOutputPort("ground_velocity").Eval(sub)


def test_a_constant_wind_displaces_an_open_loop_vehicle_by_w_t():
    w, t = np.array([0.37, -0.52]), 7.3
    still, v_still = _fly_open_loop([0.0, 0.0], t)
    windy, v_windy = _fly_open_loop(w, t)
    np.testing.assert_allclose(windy[:2] - still[:2], w * t, rtol=0, atol=1e-12)
    assert windy[2] == still[2]  # the heading does not feel the wind
    np.testing.assert_allclose(v_windy - v_still, w, rtol=0, atol=1e-15)


def test_gusts_are_a_seeded_first_order_gauss_markov_process():
    s = parse_scenario(PAPER_TEXT)
    cfg = WindConfig(velocity=[0.3, 0.1], gust_intensity=0.2, gust_length_scale=19.0,
                     gust_rate=10.0)
    g = wind.gust_sequence(cfg, s.limits, 2, seed=5, t_end=5000.0)
    assert g.shape == (50002, 4)
    assert np.array_equal(g, wind.gust_sequence(cfg, s.limits, 2, seed=5, t_end=5000.0))
    assert not np.array_equal(g, wind.gust_sequence(cfg, s.limits, 2, seed=6, t_end=5000.0))
    Tc = wind.correlation_time(cfg, s.limits)
    assert Tc == pytest.approx(19.0 / 1.9)
    a = math.exp(-0.1 / Tc)
    for col in range(4):
        x = g[:, col]
        assert np.std(x) == pytest.approx(0.2, rel=0.08)
        rho = np.corrcoef(x[:-1], x[1:])[0, 1]
        assert rho == pytest.approx(a, abs=0.01)
    assert abs(np.corrcoef(g[:, 0], g[:, 2])[0, 1]) < 0.05  # vehicles independent
    full = wind.wind_sequence(dataclasses.replace(s, wind=cfg), 5, 10.0)
    np.testing.assert_allclose(full - wind.gust_sequence(cfg, s.limits, 3, 5, 10.0),
                               np.broadcast_to(np.tile([0.3, 0.1], 3), full.shape), atol=1e-15)
    calm = dataclasses.replace(cfg, gust_intensity=0.0)
    assert not wind.gust_sequence(calm, s.limits, 2, 5, 10.0).any()


def test_the_estimator_is_a_first_order_filter_of_ground_minus_air_velocity():
    est = wind.WindEstimator("e", 2, time_constant=2.0)
    ctx = est.CreateDefaultContext()
    ground, air = np.array([1.0, 2.0, -0.5, 0.3]), np.array([0.6, 2.1, -0.9, 0.0])
    est.GetInputPort("ground_velocity").FixValue(ctx, ground)
    est.GetInputPort("air_velocity").FixValue(ctx, air)
    est.set_state(ctx, [0.1, 0.0, 0.0, 0.2])
    d = est.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(d, (ground - air - [0.1, 0.0, 0.0, 0.2]) / 2.0, atol=1e-15)
    np.testing.assert_array_equal(est.GetOutputPort("wind_estimate").Eval(ctx),
                                  [0.1, 0.0, 0.0, 0.2])


def test_the_air_mass_law_is_the_still_air_law_without_wind_and_a_shift_with_it():
    gains = types_ns(k_x=0.5, k_y=0.05, k_theta=0.6)
    limits = types_ns(v_min=0.8, v_max=3.0, omega_max=0.6)
    rng = np.random.default_rng(1)
    for _ in range(20):
        pose = rng.normal(size=3)
        ref = list(rng.normal(size=6))
        gd = 1.0 + 0.2 * rng.normal()
        a = tracker.kanayama_law(pose, ref, gd, gains, limits, saturate=False)
        b = wind.kanayama_in_wind(pose, ref, gd, (0.0, 0.0), gains, limits, saturate=False)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
        # In wind w the law is the still-air law of the reference velocity γ̇p' − w (with
        # γ̈ = 0): v_r cos e_θ, ω_r, v_r K_y e_y, K_θ v_r sin e_θ written out by hand.
        w = 0.3 * rng.normal(size=2)
        v, omega = wind.kanayama_in_wind(pose, ref, gd, w, gains, limits, saturate=False)
        vel = gd * np.array(ref[2:4]) - w
        acc = gd * gd * np.array(ref[4:6])
        theta_r, v_r = math.atan2(vel[1], vel[0]), float(np.linalg.norm(vel))
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = ref[0] - pose[0], ref[1] - pose[1]
        ex, ey, e_th = c * dx + s * dy, -s * dx + c * dy, theta_r - pose[2]
        omega_r = (vel[0] * acc[1] - vel[1] * acc[0]) / v_r ** 2
        assert v == pytest.approx(v_r * math.cos(e_th) + gains.k_x * ex, abs=1e-12)
        assert omega == pytest.approx(omega_r + v_r * (gains.k_y * ey
                                                      + gains.k_theta * math.sin(e_th)),
                                      abs=1e-12)


def types_ns(**kw):
    import types
    return types.SimpleNamespace(**kw)


def test_the_fixed_wing_turn_rate_is_g_tan_phi_over_v():
    params = FixedWingConfig()
    uav = fixed_wing.FixedWingUav("fw", 2, params)
    ctx = uav.CreateDefaultContext()
    states = np.array([[1.0, 2.0, 0.3, 0.25, 2.2], [-4.0, 0.5, -1.0, -0.5, 0.9]])
    uav.set_states(ctx, states)
    cmd = np.array([2.5, 0.1, 1.0, -0.6])
    w = np.array([0.2, -0.1, 0.0, 0.4])
    uav.GetInputPort("autopilot_command").FixValue(ctx, cmd)
    uav.GetInputPort("wind").FixValue(ctx, w)
    law = uav.dynamics_law.system
    d = law.EvalTimeDerivatives(uav.system.GetSubsystemContext(law, ctx))
    d = d.CopyToVector().reshape(2, 5)
    for i, (x, y, psi, phi, v) in enumerate(states):
        np.testing.assert_allclose(d[i], [v * math.cos(psi) + w[2 * i],
                                          v * math.sin(psi) + w[2 * i + 1],
                                          9.81 * math.tan(phi) / v,
                                          (cmd[2 * i + 1] - phi) / 0.4,
                                          (cmd[2 * i] - v) / 1.5], rtol=1e-14, atol=1e-15)
        assert d[i, 2] == pytest.approx(fixed_wing.turn_rate(phi, v, params), rel=1e-15)
    sub = ctx
    np.testing.assert_allclose(uav.GetOutputPort("pose").Eval(sub), states[:, :3].ravel())
    np.testing.assert_allclose(uav.GetOutputPort("air_state").Eval(sub), states[:, 3:].ravel())
    np.testing.assert_allclose(uav.GetOutputPort("ground_velocity").Eval(sub)
                               - uav.GetOutputPort("air_velocity").Eval(sub), w, atol=1e-15)


def test_the_bank_mapping_gives_the_commanded_turn_rate_within_the_bank_limit():
    params, limits = FixedWingConfig(), types_ns(v_min=0.8, v_max=3.0, omega_max=0.6)
    for omega, v_a in ((0.3, 2.0), (-0.45, 1.1), (0.0, 2.9)):
        v_c, phi_c = fixed_wing.bank_command((1.7, omega), v_a, params, limits)
        assert v_c == 1.7
        assert fixed_wing.turn_rate(phi_c, v_a, params) == pytest.approx(omega, rel=1e-12)
    _, phi_c = fixed_wing.bank_command((1.7, 5.0), 3.0, params, limits)
    assert phi_c == params.bank_max  # saturated
    v_c, _ = fixed_wing.bank_command((3.5, 0.1), 3.0, params, limits)
    assert v_c == 3.0


def test_flight_missions_log_their_wind_and_stay_within_the_models_limits(paper):
    s, plan = paper
    w = WindConfig(velocity=[0.4, 0.0], gust_intensity=0.1)
    for model in ("dubins", "fixed_wing"):
        sc = dataclasses.replace(s, wind=w, vehicle_model=model)
        log = simulate(sc, plan, t_final=40.0, reuse=False)
        K = len(log.t)
        assert log.wind.shape == (K, 6) and log.wind_estimate.shape == (K, 6)
        seq = wind.wind_sequence(sc, sc.random_seed, sc.longest_duration())
        # sample k is in force on (k/f_g, (k+1)/f_g]: the log publishes before the update at t
        k = np.maximum(np.ceil(log.t * w.gust_rate - 1e-9).astype(int) - 1, 0)
        np.testing.assert_array_equal(log.wind, seq[k])
        # the estimate starts at the steady wind and stays near the wind
        np.testing.assert_allclose(log.wind_estimate[0], np.tile([0.4, 0.0], 3))
        assert np.abs(log.wind_estimate - log.wind).max() < 0.5
        v = log.uav_command[..., 0]
        assert v.min() >= s.limits.v_min and v.max() <= s.limits.v_max
        if model == "fixed_wing":
            phi, va = log.air_state[:, 0::2], log.air_state[:, 1::2]
            assert np.abs(phi).max() <= sc.fixed_wing.bank_max
            assert va.min() >= s.limits.v_min - 1e-9 and va.max() <= s.limits.v_max + 1e-9
        again = simulate(sc, plan, t_final=40.0, reuse=False)
        assert np.array_equal(again.uav_state, log.uav_state)  # same seed, same run


@pytest.mark.parametrize("field,value,where", [
    ("wind", {"velocity": [0.1, 0.2], "speed": 0.3}, "wind.speed"),
    ("wind", {"velocity": [0.1]}, "wind.velocity"),
    ("wind", {"planning": "maybe"}, "wind.planning"),
    ("wind", {"gust_intensity": -1.0}, "wind.gust_intensity"),
    ("wind", {"estimator_time_constant": 0.0}, "wind.estimator_time_constant"),
    ("vehicle_model", "quadrotor", "vehicle_model"),
    ("fixed_wing", {"bank_max": 0.05}, None),
])
def test_bad_flight_fields_name_the_field(field, value, where):
    import yaml
    data = yaml.safe_load(PAPER_TEXT)
    data[field] = value
    if field == "fixed_wing":
        data["vehicle_model"] = "fixed_wing"
        where = "fixed_wing.bank_max"
    with pytest.raises(ScenarioError) as e:
        parse_scenario(yaml.safe_dump(data))
    assert e.value.where == where
    assert "\n" not in e.value.message


def test_a_reused_flight_mission_replays_another_seeds_gusts_bit_for_bit(paper):
    s, plan = paper
    sc = dataclasses.replace(s, wind=WindConfig(velocity=[0.3, 0.1], gust_intensity=0.1),
                             vehicle_model="fixed_wing")
    symbolic = simulate(sc, plan, engine="symbolic", t_final=30.0, reuse=False)
    first = simulate(sc, plan, engine="vectorized", t_final=30.0)
    assert np.abs(first.uav_state - symbolic.uav_state).max() < 1e-8  # the same laws
    other = dataclasses.replace(sc, random_seed=8)
    reused = simulate(other, plan, engine="vectorized", t_final=30.0)  # Mission.reset
    fresh = simulate(other, plan, engine="vectorized", t_final=30.0, reuse=False)
    for k in ("uav_state", "wind", "wind_estimate", "air_state"):
        assert np.array_equal(getattr(reused, k), getattr(fresh, k)), k
    assert not np.array_equal(reused.wind, first.wind)
