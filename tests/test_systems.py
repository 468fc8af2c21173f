"""Each block of the mission diagram, against its equation written out by hand."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_mon.path import TargetModel
from drake_mon.scenario import (CoordinationConfig, GraphEpoch, NetworkConfig, PathConfig,
                                PathSegment, SpeedChange, TargetConfig, TrackerConfig,
                                VehicleLimits, load_scenario)
from drake_mon.systems.coordination import (NominalTiming, TimeCoordination,
                                            continuous_coupling)
from drake_mon.systems.delivery import NetworkDelivery
from drake_mon.systems.network import Network
from drake_mon.systems.sequence import Sequence
from drake_mon.systems.pace import PacePI
from drake_mon.systems.target import Target
from drake_mon.systems.target_timer import TargetTimer
from drake_mon.systems.block import SymbolicBlock
from drake_mon.systems.tracker import Tracker, control_law, kanayama_law
from drake_mon.systems.uav import Uav

from reference_plan import offset_path_plan


def test_uav_is_a_dubins_car():
    uav = Uav("uav")
    ctx = uav.CreateDefaultContext()
    uav.set_state(ctx, [1.0, -2.0, 0.7])
    uav.GetInputPort("command").FixValue(ctx, [2.5, -0.3])
    xdot = uav.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xdot, [2.5 * math.cos(0.7), 2.5 * math.sin(0.7), -0.3])
    np.testing.assert_allclose(uav.GetOutputPort("pose").Eval(ctx), [1.0, -2.0, 0.7])


def _kanayama_by_hand(pose, ref, gd, g, lim):
    x, y, psi = pose
    xr, yr, dx, dy, ddx, ddy = ref
    theta_r = math.atan2(dy, dx)
    v_r = math.hypot(dx, dy) * gd
    omega_r = gd * (dx * ddy - dy * ddx) / (dx * dx + dy * dy)
    ex = math.cos(psi) * (xr - x) + math.sin(psi) * (yr - y)
    ey = -math.sin(psi) * (xr - x) + math.cos(psi) * (yr - y)
    eth = theta_r - psi
    v = v_r * math.cos(eth) + g.k_x * ex
    w = omega_r + v_r * (g.k_y * ey + g.k_theta * math.sin(eth))
    return (min(max(v, lim.v_min), lim.v_max), min(max(w, -lim.omega_max), lim.omega_max))


@pytest.mark.parametrize("pose,ref,gd", [
    ([0.0, 0.0, 0.1], [1.0, 0.5, 1.5, 0.2, 0.01, -0.03], 1.1),
    ([3.0, -1.0, 2.0], [2.5, -0.5, -1.0, 1.2, 0.1, 0.05], 0.8),
    ([0.0, 0.0, -3.0], [0.2, 0.1, 2.0, 0.0, 0.0, 0.4], 1.0),
])
def test_tracking_control_is_kanayama(pose, ref, gd):
    gains = TrackerConfig(k_x=0.5, k_y=0.05, k_theta=0.6)
    lim = VehicleLimits(v_min=0.8, v_max=3.0, omega_max=0.6)
    ctrl = SymbolicBlock("ctrl", law=control_law("ctrl", gains, lim))
    ctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("pose").FixValue(ctx, pose)
    ctrl.GetInputPort("reference").FixValue(ctx, ref)
    ctrl.GetInputPort("gamma_dot").FixValue(ctx, [gd])
    np.testing.assert_allclose(ctrl.GetOutputPort("command").Eval(ctx),
                               _kanayama_by_hand(pose, ref, gd, gains, lim), rtol=1e-12)


def test_tracking_law_saturates():
    gains = TrackerConfig()
    lim = VehicleLimits(v_min=0.8, v_max=3.0, omega_max=0.6)
    v, w = kanayama_law([0.0, 0.0, 0.0], [100.0, 100.0, 1.0, 0.0, 0.0, 1.0], 1.0, gains, lim)
    assert float(v) == 3.0 and float(w) == 0.6  # floats in, floats out
    v, w = kanayama_law(np.zeros((3, 2)), np.array([[100.0, 0.0]] * 2 + [[1.0, 1.0]]
                                                   + [[0.0, 0.0]] * 2 + [[1.0, 0.0]]),
                        np.ones(2), gains, lim)  # numpy: one entry per vehicle
    np.testing.assert_array_equal(v, [3.0, 1.0])
    assert w[0] == 0.6 and abs(w[1]) < 0.6


@pytest.fixture(scope="module")
def paper():
    return load_scenario("diagrams/paper_3uav.yaml")


def test_virtual_target_matches_plan_and_extends_straight(paper):
    plan = offset_path_plan(paper)
    g = np.linspace(-5.0, paper.t_f + 5.0, 301)
    (x, y), (dx, dy), (ddx, ddy) = plan.virtual_target(1, g)
    inside = (g >= 0) & (g <= paper.t_f)
    p = plan.evaluate(g[inside], 0, vehicles=[1])[0]
    d = plan.evaluate(g[inside], 1, vehicles=[1])[0]
    dd = plan.evaluate(g[inside], 2, vehicles=[1])[0]
    np.testing.assert_allclose(np.c_[x, y][inside], p, atol=1e-9)
    np.testing.assert_allclose(np.c_[dx, dy][inside], d, atol=1e-9)
    np.testing.assert_allclose(np.c_[ddx, ddy][inside], dd, atol=1e-7)
    end = plan.evaluate([paper.t_f], 0, vehicles=[1])[0, 0]
    v_end = plan.evaluate([paper.t_f], 1, vehicles=[1])[0, 0]
    np.testing.assert_allclose(np.c_[x, y][-1], end + 5.0 * v_end, atol=1e-9)
    assert np.all(ddx[g > paper.t_f] == 0.0)


@pytest.mark.parametrize("gammas", [[42.0, 42.0, 42.0], [-3.0, 75.0, 149.0],
                                    [0.0, 25.0, 157.0], [100.0, 50.0, 200.0]])
def test_tracker_block_matches_plan_reference(paper, gammas):
    plan = offset_path_plan(paper)
    tracker = Tracker("tr", plan, paper.tracker, paper.limits)
    ctx = tracker.CreateDefaultContext()
    gammas = np.array(gammas)
    tracker.GetInputPort("gamma").FixValue(ctx, gammas)
    tracker.GetInputPort("gamma_dot").FixValue(ctx, [1.1, 0.9, 1.0])
    poses = np.array([[1.0, -2.0, 0.4], [30.0, 40.0, -1.0], [-5.0, 2.0, 3.0]])
    tracker.GetInputPort("pose").FixValue(ctx, poses.ravel())
    reference = tracker.GetOutputPort("reference").Eval(ctx).reshape(3, 6)
    command = tracker.GetOutputPort("command").Eval(ctx).reshape(3, 2)
    for i in range(3):
        (x, y), (dx, dy), (ddx, ddy) = plan.virtual_target(i, gammas[i:i + 1])
        expected_ref = np.r_[x, y, dx, dy, ddx, ddy]
        np.testing.assert_allclose(reference[i], expected_ref, atol=1e-9)
        if 0.0 <= gammas[i] <= paper.t_f:
            np.testing.assert_allclose(reference[i, :2],
                                       plan.evaluate(gammas[i:i + 1], 0, vehicles=[i])[0, 0],
                                       atol=1e-9)
        expected = _kanayama_by_hand(poses[i], expected_ref, [1.1, 0.9, 1.0][i],
                                     paper.tracker, paper.limits)
        np.testing.assert_allclose(command[i], expected, rtol=1e-9, atol=1e-12)


def test_tracker_converges_from_an_offset(paper):
    plan = offset_path_plan(paper)
    builder = DiagramBuilder()
    timing = NominalTiming("timing", 1).add_to(builder)
    tracker = Tracker("tr", plan, paper.tracker, paper.limits, vehicles=[1]).add_to(builder)
    uav = Uav("uav").add_to(builder)
    builder.Connect(timing.GetOutputPort("gamma"), tracker.GetInputPort("gamma"))
    builder.Connect(timing.GetOutputPort("gamma_dot"), tracker.GetInputPort("gamma_dot"))
    builder.Connect(tracker.GetOutputPort("command"), uav.GetInputPort("command"))
    builder.Connect(uav.GetOutputPort("pose"), tracker.GetInputPort("pose"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    p0 = plan.evaluate([0.0], 0, vehicles=[1])[0, 0]
    uav.set_state(diagram.GetMutableSubsystemContext(uav.system, ctx),
                  [p0[0] - 2.0, p0[1] + 3.0, 0.5])
    errors = []
    for t in (0.0, 20.0, 60.0):
        sim.AdvanceTo(t)
        pose = uav.GetOutputPort("pose").Eval(diagram.GetSubsystemContext(uav.system, ctx))
        target = plan.evaluate([t], 0, vehicles=[1])[0, 0]
        errors.append(np.hypot(*(target - pose[:2])))
    assert errors[0] > 3.5
    assert errors[1] < 0.5 * errors[0]
    assert errors[2] < 0.05


def _messages(A, gamma, gamma_dot, t_k):
    return Network.messages(np.asarray(A, float), np.asarray(gamma, float),
                            np.asarray(gamma_dot, float), t_k)


def test_time_coordination_follows_eq13():
    a, b, k = 1.75, 4.25, 0.6
    A = np.array([[0, 1, 1], [1, 0, 0], [1, 0, 0]], float)
    gamma = np.array([10.0, 10.4, 9.7])
    gamma_dot = np.array([1.05, 0.97, 1.1])
    chi = np.array([0.9, 1.02])  # followers 1 and 2
    block = TimeCoordination("tc", 3, [0], CoordinationConfig(a=a, b=b, k=k, pace_law="paper"))
    ctx = block.CreateDefaultContext()
    ctx.SetTime(10.0)
    block.set_state(ctx, np.r_[gamma, gamma_dot, chi])
    block.GetInputPort("messages").FixValue(ctx, _messages(A, gamma, gamma_dot, 10.0))
    block.GetInputPort("gamma_dot_d").FixValue(ctx, [1.2])
    e = A.sum(1) * gamma - A @ gamma  # Σ_j a_ij (γ_i − γ_j)
    expected = np.r_[gamma_dot,
                     -b * (gamma_dot - np.r_[1.2, chi]) - a * e,
                     -k * e[1:]]
    np.testing.assert_allclose(block.EvalTimeDerivatives(ctx).CopyToVector(), expected)
    np.testing.assert_allclose(block.GetOutputPort("chi_I").Eval(ctx), chi)
    # Between updates each neighbour is dead-reckoned at the pace it sent.
    ctx.SetTime(10.08)
    e = A.sum(1) * gamma - A @ (gamma + 0.08 * gamma_dot)
    expected = np.r_[-b * (gamma_dot - np.r_[1.2, chi]) - a * e, -k * e[1:]]
    np.testing.assert_allclose(block.EvalTimeDerivatives(ctx).CopyToVector()[3:], expected,
                               rtol=1e-12)


def test_continuous_coupling_gives_eq14_for_a_fixed_graph():
    a, b, k = 1.0, 2.0, 0.5
    block = TimeCoordination("tc", 3, [0], CoordinationConfig(a=a, b=b, k=k, pace_law="paper"))
    A = np.array([[0, 0, 1], [0, 0, 1], [1, 1, 0]], float)
    sub = continuous_coupling(block, A)
    dyn = [d.Substitute(sub) for d in block.dynamics]
    x = np.array([2.0, 3.5, 3.0, 1.0, 1.2, 1.1, 0.95, 1.05])
    env = dict(zip(block.state_variables, x))
    env.update({block.input_variables["gamma_dot_d"][0]: 1.3, block.time_variable: 7.0})
    L = np.diag(A.sum(1)) - A
    gamma, gamma_dot, chi = x[:3], x[3:6], x[6:]
    expected = np.r_[gamma_dot, -b * (gamma_dot - np.r_[1.3, chi]) - a * L @ gamma,
                     -k * (L @ gamma)[1:]]
    np.testing.assert_allclose([d.Evaluate(env) for d in dyn], expected)


def _network_diagram(network_system, gamma, gamma_dot, t_end):
    """A diagram feeding γ(t) = gamma + gamma_dot t to a network block; returns its
    simulator, the network and a log of the messages at the network rate."""
    from pydrake.systems.primitives import TrajectorySource, VectorLogSink
    from pydrake.trajectories import PiecewisePolynomial
    builder = DiagramBuilder()
    net = builder.AddSystem(network_system)
    T = t_end + 1.0
    g = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, T], np.c_[gamma, np.asarray(gamma) + T * np.asarray(gamma_dot)])))
    gd = builder.AddSystem(ConstantVectorSource(gamma_dot))
    builder.Connect(g.get_output_port(), net.GetInputPort("gamma"))
    builder.Connect(gd.get_output_port(), net.GetInputPort("gamma_dot"))
    sink = builder.AddSystem(VectorLogSink(net.GetOutputPort("messages").size(), 0.05))
    builder.Connect(net.GetOutputPort("messages"), sink.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(t_end)
    log = sink.FindLog(sim.get_context())
    return log.sample_times(), log.data().T


def test_network_delivery_replays_the_network_exactly():
    cfg = NetworkConfig(rate=10.0, dropout_probability=0.3, schedule=[
        GraphEpoch(duration=1.0, edges=[["a", "b"], ["c", "d"], ["a", "c"]]),
        GraphEpoch(duration=0.5, edges=[["b", "c"], ["a", "d"]])])
    gamma, gamma_dot = np.array([1.0, 2.0, 3.0, 4.0]), np.array([1.0, 1.1, 1.2, 1.3])
    t_end = 12.0
    t, python = _network_diagram(Network(cfg, NAMES, seed=5), gamma, gamma_dot, t_end)
    block = NetworkDelivery("net", Network(cfg, NAMES, seed=5), t_end, "sampled")
    t2, replayed = _network_diagram(block.system, gamma, gamma_dot, t_end)
    np.testing.assert_array_equal(t, t2)
    # The same messages as the Python LeafSystem, sample for sample (after the first update).
    np.testing.assert_array_equal(replayed[1:], python[1:])
    # And what they should be: at t_k the sums over the links of update k, held.
    net = Network(cfg, NAMES, seed=5)
    for row in range(2, len(t), 7):
        k = int(np.floor(t[row] * 10.0 - 1e-9))  # the update in force (published before t_k's)
        A = net.adjacency_at(k)
        g_k = gamma + gamma_dot * (k * 0.1)
        np.testing.assert_allclose(replayed[row], _messages(A, g_k, gamma_dot, k * 0.1),
                                   rtol=0, atol=1e-12)


def test_continuous_delivery_hands_over_current_virtual_times():
    cfg = NetworkConfig(rate=10.0, dropout_probability=0.4)
    gamma, gamma_dot = np.array([1.0, 2.0, 3.0, 4.0]), np.array([1.0, 1.1, 1.2, 1.3])
    block = NetworkDelivery("net", Network(cfg, NAMES, seed=2), 6.0, "continuous")
    t, messages = _network_diagram(block.system, gamma, gamma_dot, 6.0)
    net = Network(cfg, NAMES, seed=2)
    for row in range(3, len(t), 5):
        k = int(np.floor(t[row] * 10.0 - 1e-9))
        A = net.adjacency_at(k)
        # S = A_k γ(t) now, R = 0 (no dead reckoning), d and t_k of update k.
        np.testing.assert_allclose(messages[row], np.r_[A @ (gamma + gamma_dot * t[row]),
                                                        np.zeros(4), A.sum(1), k * 0.1],
                                   atol=1e-12)


def test_sequence_holds_each_row_from_its_update():
    values = np.random.default_rng(1).random((400, 3))
    seq = Sequence("seq", 0.1, values, "value")
    builder = DiagramBuilder()
    builder.AddSystem(seq.system)
    from pydrake.systems.primitives import VectorLogSink
    sink = builder.AddSystem(VectorLogSink(3, 0.1, ))
    builder.Connect(seq.GetOutputPort("value"), sink.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    seq.set_initial(diagram.GetMutableSubsystemContext(seq.system, sim.get_mutable_context()),
                    [-1.0, -1.0, -1.0])
    sim.AdvanceTo(39.95)
    logged = sink.FindLog(sim.get_context()).data().T
    np.testing.assert_array_equal(logged[0], [-1.0, -1.0, -1.0])
    # Published at t_k before the update at t_k: row k − 1, bit for bit.
    np.testing.assert_array_equal(logged[1:], values[:len(logged) - 1])


def test_pace_pi_uses_the_stabilizing_sign_and_saturates():
    kp, ki, m = 0.5, 0.05, 0.25
    pace = PacePI("pace", CoordinationConfig(kp=kp, ki=ki, gamma_dot_d_max=m, pace_law="paper"))
    ctx = pace.CreateDefaultContext()
    ctx.SetTime(12.0)
    pace.set_state(ctx, [0.4])
    # γ_t sample taken at t = 11.9 with rate 1.1: γ̂_t(12) = 20.0 + 0.11.
    pace.GetInputPort("gamma_t_sample").FixValue(ctx, [20.0, 1.1, 11.9])
    pace.GetInputPort("gamma").FixValue(ctx, [19.9])
    e = 20.11 - 19.9
    u = 1 + kp * e + ki * 0.4
    np.testing.assert_allclose(pace.GetOutputPort("gamma_dot_d").Eval(ctx), [u])
    assert pace.GetOutputPort("gamma_dot_d").Eval(ctx)[0] > 1.0  # behind the target: speed up
    np.testing.assert_allclose(pace.EvalTimeDerivatives(ctx).CopyToVector(), [e])
    assert pace.GetOutputPort("saturated").Eval(ctx)[0] == 0.0
    # Far behind: saturated at 1 + γ̇_d,max, and the integral stops winding up.
    pace.GetInputPort("gamma").FixValue(ctx, [15.0])
    np.testing.assert_allclose(pace.GetOutputPort("gamma_dot_d").Eval(ctx), [1 + m])
    assert pace.GetOutputPort("saturated").Eval(ctx)[0] == 1.0
    np.testing.assert_allclose(pace.EvalTimeDerivatives(ctx).CopyToVector(), [0.0])
    # Far ahead: saturated low.
    pace.GetInputPort("gamma").FixValue(ctx, [25.0])
    np.testing.assert_allclose(pace.GetOutputPort("gamma_dot_d").Eval(ctx), [1 - m])
    assert pace.GetOutputPort("saturated").Eval(ctx)[0] == -1.0


NAMES = ["a", "b", "c", "d"]


def test_network_dropout_statistics_for_a_seed():
    cfg = NetworkConfig(rate=10.0, dropout_probability=0.3)
    net = Network(cfg, NAMES, seed=3)
    A = net.adjacency_sequence(4000)
    assert np.all(A == np.transpose(A, (0, 2, 1)))
    assert np.all(A[:, range(4), range(4)] == 0)
    iu = np.triu_indices(4, 1)
    kept = A[:, iu[0], iu[1]].mean()
    # 6 links × 4000 updates: the kept fraction is within 4σ of 0.7.
    sigma = math.sqrt(0.3 * 0.7 / (6 * 4000))
    assert abs(kept - 0.7) < 4 * sigma
    # Links drop independently: the correlation between two links is ~0.
    l0, l1 = A[:, 0, 1], A[:, 2, 3]
    assert abs(np.corrcoef(l0, l1)[0, 1]) < 0.06
    # A pure function of (seed, k): same seed same sequence, another seed another one.
    np.testing.assert_array_equal(A[1234], Network(cfg, NAMES, seed=3).adjacency_at(1234))
    assert np.any(A != Network(cfg, NAMES, seed=4).adjacency_sequence(4000))


def test_network_schedule_switches_and_delivers_messages():
    cfg = NetworkConfig(rate=10.0, schedule=[
        GraphEpoch(duration=1.0, edges=[["a", "b"], ["c", "d"]]),
        GraphEpoch(duration=0.5, edges=[["b", "c"]])])
    net = Network(cfg, NAMES, seed=0)
    A0, A12 = net.adjacency_at(0), net.adjacency_at(12)
    assert A0[0, 1] == 1 and A0[2, 3] == 1 and A0.sum() == 4
    assert A12[1, 2] == 1 and A12.sum() == 2
    np.testing.assert_array_equal(net.adjacency_at(15), A0)  # period 1.5 s
    builder = DiagramBuilder()
    network = builder.AddSystem(net)
    g = builder.AddSystem(ConstantVectorSource([1.0, 2.0, 3.0, 4.0]))
    gd = builder.AddSystem(ConstantVectorSource([1.0, 1.1, 1.2, 1.3]))
    builder.Connect(g.get_output_port(), network.GetInputPort("gamma"))
    builder.Connect(gd.get_output_port(), network.GetInputPort("gamma_dot"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.25)  # updates 0 … 12; the last at t = 1.2
    ctx = diagram.GetSubsystemContext(network, sim.get_context())
    m = network.GetOutputPort("messages").Eval(ctx)
    msgs = np.array([m[0:4], m[4:8], m[8:12], [m[12]] * 4])  # rows S, R, d, t_k
    np.testing.assert_allclose(msgs[:, 0], [0.0, 0.0, 0.0, 1.2])  # a: no link at update 12
    np.testing.assert_allclose(msgs[:, 1], [3.0, 1.2, 1.0, 1.2])  # [S, R, d, t_k] of b


def _model(speed_changes=()):
    return TargetModel(TargetConfig(
        path=PathConfig(segments=[PathSegment(30.0, 0.0), PathSegment(40.0, 0.02),
                                  PathSegment(50.0, 0.0)]),
        nominal_speed=1.0, speed_changes=list(speed_changes)))


def test_target_moves_along_path_with_true_profile():
    model = _model([SpeedChange(time=10.0, speed=1.5, ramp=4.0)])
    target = Target("target", model)
    sim = Simulator(target.system)
    sim.AdvanceTo(30.0)
    ctx = sim.get_context()
    s = model.true.distance(30.0)
    np.testing.assert_allclose(ctx.get_continuous_state_vector().CopyToVector(), [s],
                               rtol=1e-6)
    np.testing.assert_allclose(target.GetOutputPort("target_position").Eval(ctx),
                               model.path.position(s), atol=1e-5)
    np.testing.assert_allclose(target.GetOutputPort("target_speed").Eval(ctx), [1.5])


def test_target_timer_recovers_gamma_t():
    model = _model([SpeedChange(time=5.0, speed=1.2, ramp=4.0)])
    builder = DiagramBuilder()
    target = Target("target", model).add_to(builder)
    timer = builder.AddSystem(TargetTimer(model, rate=10.0, noise=0.0, seed=1, stream=0))
    builder.Connect(target.GetOutputPort("target_position"),
                    timer.GetInputPort("target_position"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    timer.set_initial(diagram.GetMutableSubsystemContext(timer, sim.get_mutable_context()), 0.0)
    sim.AdvanceTo(40.05)
    ctx = diagram.GetSubsystemContext(timer, sim.get_context())
    gamma_hat, rate, t_k = timer.GetOutputPort("gamma_t_sample").Eval(ctx)
    s_true = model.true.distance(t_k)
    # γ_t = η_t(ℓ'_t) = s / v_nom; the α-β tracker settles on it and on its rate 1.2.
    np.testing.assert_allclose(timer.GetOutputPort("gamma_t_measured").Eval(ctx), [s_true],
                               atol=1e-6)
    assert t_k == pytest.approx(40.0)
    assert gamma_hat == pytest.approx(s_true, abs=1e-3)
    assert rate == pytest.approx(1.2, abs=1e-3)


def test_target_timer_noise_is_seeded():
    model = _model()

    def run(seed):
        timer = TargetTimer(model, rate=10.0, noise=0.5, seed=seed, stream=3, smoothing=0.0)
        return np.array([timer._noise_of(k) for k in range(0, 2000, 7)])

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.allclose(run(5), run(6))
    draws = run(5)
    assert abs(draws.std() - 1.0) < 0.1 and abs(draws.mean()) < 0.1


def test_target_timer_sequence_is_what_the_sensor_measures():
    """The replayed sample sequence is the TargetTimer's own α-β update applied to the
    target's true trajectory: the LeafSystem measuring a Target simulated accurately gives
    the same samples."""
    from pydrake.systems.analysis import ApplySimulatorConfig, SimulatorConfig
    model = _model([SpeedChange(time=5.0, speed=1.3, ramp=4.0)])
    timer_args = dict(rate=10.0, noise=0.2, seed=4, stream=11, smoothing=0.7)
    builder = DiagramBuilder()
    target = Target("target", model).add_to(builder)
    timer = builder.AddSystem(TargetTimer(model, **timer_args))
    builder.Connect(target.GetOutputPort("target_position"),
                    timer.GetInputPort("target_position"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-12,
                                         max_step_size=0.01), sim)
    timer.set_initial(diagram.GetMutableSubsystemContext(timer, sim.get_mutable_context()), 0.0)
    expected = TargetTimer(model, **timer_args).sample_sequence(20.0)
    for k in (0, 1, 57, 120, 200):
        sim.AdvanceTo(k * 0.1 + 0.05)
        sample = timer.GetOutputPort("gamma_t_sample").Eval(
            diagram.GetSubsystemContext(timer, sim.get_context()))
        np.testing.assert_allclose(sample, expected[k], rtol=0, atol=1e-7)
