"""The vectorized blocks (drake_mon.systems.vectorized) against the symbolic ones, and one
diagram flown many times (Mission.reset, simulate's reuse)."""

import copy
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_mon.mission import diagram as mission
from drake_mon.mission import run as mission_run  # the reuse cache lives with simulate
from drake_mon.analysis import sos
from drake_mon.mission import Mission, shape_key, simulate
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario
from drake_mon.systems import tracker, uav
from drake_mon.systems.tracker import Tracker
from drake_mon.systems.vectorized import VectorizedTracker, VectorizedUav

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_simulation import fleet_plan, fleet_scenario  # noqa: E402

LOGGED = ("t", "gamma", "gamma_dot", "uav_state", "uav_command", "gamma_dot_d", "gamma_t",
          "target_position", "graph_times", "graph_adjacency")


@pytest.fixture(scope="module")
def paper():
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    return s, Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))


def _same(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in LOGGED)


def test_vectorized_flies_the_paper_mission_as_the_symbolic_blocks(paper):
    s, plan = paper
    logs = {e: Mission(s, plan, engine=e).run() for e in ("symbolic", "vectorized")}
    a, b = logs["symbolic"], logs["vectorized"]
    assert a.t[-1] == b.t[-1] > s.t_f  # the same default horizon, past t_f
    assert np.max(np.abs(a.uav_state[..., :2] - b.uav_state[..., :2])) <= 1e-9
    assert np.max(np.abs(a.gamma - b.gamma)) <= 1e-9
    assert np.max(np.abs(a.uav_command - b.uav_command)) <= 1e-8


def test_vectorized_flies_a_thirty_vehicle_fleet_as_the_symbolic_blocks():
    s = fleet_scenario(30)
    s.t_final = 40.0
    plan = fleet_plan(s)
    a = Mission(s, plan, engine="symbolic").run()
    b = Mission(s, plan, engine="vectorized").run()
    assert a.uav_state.shape == b.uav_state.shape == (801, 30, 3)
    assert np.max(np.abs(a.uav_state[..., :2] - b.uav_state[..., :2])) <= 1e-9
    assert np.max(np.abs(a.gamma - b.gamma)) <= 1e-9


def test_auto_engine_is_symbolic_for_small_fleets_and_vectorized_for_large():
    assert mission.resolve_engine("auto", 3) == "symbolic"
    assert mission.resolve_engine("auto", mission.VECTORIZED_FROM) == "vectorized"
    with pytest.raises(ValueError, match="engine"):
        mission.resolve_engine("numba", 3)


def _other(s):
    """The paper scenario with other gains, limits, initial state, noise and dropouts."""
    o = copy.deepcopy(s)
    o.coordination.a, o.coordination.b, o.coordination.k = 2.0, 3.5, 0.4
    o.tracker.k_x, o.tracker.k_theta = 0.7, 0.5
    o.limits.v_max = 2.5
    o.vehicles[0].initial_gamma = -0.1
    o.vehicles[1].initial_pose_offset = [0.5, -0.3, -0.05]
    o.target.sensor_noise = 0.08
    o.network.dropout_probability = 0.5
    return o


@pytest.mark.parametrize("engine", ["symbolic", "vectorized"])
def test_rerun_of_a_built_diagram_is_a_fresh_build_bit_for_bit(paper, engine):
    s, plan = paper
    s = copy.deepcopy(s)
    s.t_final = 30.0
    m = Mission(s, plan, engine=engine)
    first = m.run()
    other = _other(s) if engine == "vectorized" else copy.deepcopy(s)
    if engine == "symbolic":  # gains are built into the expressions: seed and state only
        other.vehicles[0].initial_gamma = -0.1
        other.target.sensor_noise = 0.08
        other.network.dropout_probability = 0.5
        with pytest.raises(ValueError, match="another mission diagram"):
            m.reset(_other(s), plan, seed=5)
    m.reset(other, plan, seed=5)
    again = m.run()
    fresh = Mission(other, plan, seed=5, engine=engine).run()
    assert _same(again, fresh) and again.seed == fresh.seed == 5
    assert not np.array_equal(again.uav_state, first.uav_state)
    m.reset(s, plan)  # and back: the first run once more
    assert _same(m.run(), first)


def test_vectorized_rerun_with_another_plan_of_the_same_shape(paper):
    s, plan = paper
    s = copy.deepcopy(s)
    s.t_final = 20.0
    shifted = Plan.from_arrays({**plan.arrays(),
                                "control_points": plan.control_points + [0.3, -0.2]})
    assert shape_key(s, plan, engine="vectorized") == shape_key(s, shifted, engine="vectorized")
    assert shape_key(s, plan, engine="symbolic") != shape_key(s, shifted, engine="symbolic")
    m = Mission(s, plan, engine="vectorized")
    m.run()
    m.reset(s, shifted)
    assert _same(m.run(), Mission(s, shifted, engine="vectorized").run())


def test_simulate_reuses_one_diagram_per_shape(paper, monkeypatch):
    s, plan = paper
    s = copy.deepcopy(s)
    s.t_final = 5.0
    monkeypatch.setattr(mission_run, "_REUSABLE", {})
    logs = [simulate(s, plan, seed=seed) for seed in (1, 2, 1)]
    assert [m.runs for m in mission_run._REUSABLE.values()] == [3]
    assert _same(logs[0], logs[2]) and not _same(logs[0], logs[1])
    assert _same(logs[1], simulate(s, plan, seed=2, reuse=False))
    simulate(s, plan, t_final=6.0)  # another horizon: another diagram
    assert len(mission_run._REUSABLE) == 2


def test_simulation_and_analysis_evaluate_the_same_law(paper, monkeypatch):
    """Perturbing the Kanayama law and the Dubins dynamics where they are defined changes the
    symbolic tracker, the vectorized tracker and the SOS analysis's closed loop alike."""
    s, plan = paper
    n = plan.n
    gamma, gamma_dot = np.array([5.0, 40.0, 90.0]), np.array([1.0, 1.1, 0.9])
    p = np.array([plan.evaluate([g], 0)[i, 0] for i, g in enumerate(gamma)])
    d = np.array([plan.evaluate([g], 1)[i, 0] for i, g in enumerate(gamma)])
    pose = np.column_stack([p + [[0.3, -0.2], [-0.1, 0.2], [0.2, 0.1]],
                            np.arctan2(d[:, 1], d[:, 0]) + [0.05, -0.1, 0.02]])

    def commands():
        out = []
        for block in (Tracker("t", plan, s.tracker, s.limits),
                      VectorizedTracker("t", plan, s.tracker, s.limits)):
            ctx = block.CreateDefaultContext()
            block.GetInputPort("pose").FixValue(ctx, pose.reshape(-1))
            block.GetInputPort("gamma").FixValue(ctx, gamma)
            block.GetInputPort("gamma_dot").FixValue(ctx, gamma_dot)
            out.append(block.GetOutputPort("command").Eval(ctx).reshape(n, 2))
        return out

    def closed_loop_at(point):
        variables, f, w, _ = sos.tracker_closed_loop(s.tracker, 1.0)
        env = dict(zip(variables, point))
        env[w] = 0.0
        return np.array([e.Evaluate(env) for e in f])

    symbolic, vectorized = commands()
    np.testing.assert_allclose(vectorized, symbolic, rtol=0, atol=1e-9)
    loop = closed_loop_at([0.3, -0.2, 0.05, 0.1])

    law, dynamics = tracker.kanayama_law, uav.dubins_dynamics

    def slower(*args, **kwargs):
        v, omega = law(*args, **kwargs)
        return v - 0.01, omega

    def drifting(pose, command):
        xdot, ydot, psidot = dynamics(pose, command)
        return xdot, ydot + 0.02, psidot

    monkeypatch.setattr(tracker, "kanayama_law", slower)
    symbolic2, vectorized2 = commands()
    for before, after in ((symbolic, symbolic2), (vectorized, vectorized2)):
        v_free = (before[:, 0] > s.limits.v_min) & (before[:, 0] < s.limits.v_max)
        assert v_free.all()
        np.testing.assert_allclose(after[:, 0], before[:, 0] - 0.01, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(after[:, 1], before[:, 1])
    monkeypatch.setattr(uav, "dubins_dynamics", drifting)
    loop2 = closed_loop_at([0.3, -0.2, 0.05, 0.1])
    # At u = 1 − cos ψ = 0.05, s = sin ψ = 0.1: ẋ = v cos ψ loses 0.01·0.95, ẏ = v sin ψ
    # loses 0.01·0.1 and drifts by 0.02.
    assert abs(loop2[0] - loop[0] + 0.01 * 0.95) < 1e-12
    assert abs(loop2[1] - loop[1] - (0.02 - 0.01 * 0.1)) < 1e-12

    # The vectorized UAVs read the same perturbed dynamics.
    fleet = VectorizedUav("u", n)
    ctx = fleet.CreateDefaultContext()
    fleet.set_poses(ctx, pose)
    fleet.GetInputPort("command").FixValue(ctx, np.tile([1.0, 0.1], n))
    xdot = fleet.EvalTimeDerivatives(ctx).CopyToVector().reshape(n, 3)
    np.testing.assert_allclose(xdot[:, 1], np.sin(pose[:, 2]) + 0.02, rtol=0, atol=1e-12)


def test_vectorized_switchable_tracker_is_the_symbolic_one(paper):
    """With the plan as an input (the Replanner's window), the vectorized tracker's outputs
    are the symbolic switchable tracker's, before, on and after the plan."""
    from drake_mon.planning.regions import plan_regions
    s, plan = paper
    regions = plan_regions(plan)
    blocks = [Tracker("t", plan, s.tracker, s.limits, switchable=True),
              VectorizedTracker("t", plan, s.tracker, s.limits, switchable=True)]
    contexts = [b.CreateDefaultContext() for b in blocks]
    worst = 0.0
    for g in np.linspace(-20.0, 180.0, 41):
        gamma = np.array([g, g + 0.07, g - 0.05])
        p = np.array([plan.virtual_target(i, np.array([gamma[i]]))[0] for i in range(3)])
        pose = np.column_stack([p[:, 0, 0] + 0.2, p[:, 1, 0] - 0.1, [0.3, 0.5, 0.7]])
        outs = []
        for block, ctx in zip(blocks, contexts):
            block.GetInputPort("pose").FixValue(ctx, pose.reshape(-1))
            block.GetInputPort("gamma").FixValue(ctx, gamma)
            block.GetInputPort("gamma_dot").FixValue(ctx, [1.0, 1.05, 0.95])
            block.GetInputPort("plan_scale").FixValue(ctx, regions.scale)
            block.GetInputPort("plan").FixValue(ctx, regions.window(regions.window_start(g)))
            outs.append(np.concatenate([block.GetOutputPort("command").Eval(ctx),
                                        block.GetOutputPort("reference").Eval(ctx)]))
        worst = max(worst, float(np.abs(outs[0] - outs[1]).max()))
    assert worst < 1e-9


def test_vectorized_flies_the_feedforward_law_as_the_symbolic_blocks(paper):
    """The feedforward pace law on the Kalman estimate (the followers' ``rate_offset`` input
    in both engines), the paper mission with a 20 % change over 2 s."""
    import dataclasses

    from drake_mon.scenario import SpeedChange

    s, plan = paper
    s = dataclasses.replace(
        s, coordination=dataclasses.replace(s.coordination, pace_law="feedforward"),
        target=dataclasses.replace(s.target, estimator="kalman",
                                   speed_changes=[SpeedChange(38.0, 1.2, 2.0)]))
    a, b = (Mission(s, plan, engine=e).run() for e in ("symbolic", "vectorized"))
    assert np.max(np.abs(a.gamma - b.gamma)) <= 1e-9
    assert np.max(np.abs(a.uav_state[..., :2] - b.uav_state[..., :2])) <= 1e-9
    # the followers' pace took the rate: χ_I stays near 1, γ̇ follows the target's 1.2
    assert np.nanmax(np.abs(a.chi_I[-1] - 1.0)) < 0.05  # (NaN: the leader has none)
    assert np.all(np.abs(a.gamma_dot[-200:].mean(axis=0) - 1.2) < 0.02)
