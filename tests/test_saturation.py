"""A mission that saturates its commands: the paper mission flown from far off the plan (UAVs
8–10 m away, headings off by up to 1.2 rad), so the tracking law asks for more than the
vehicles can do. Every logged command must be the Kanayama law written out by hand from the
logged pose, γ_i, γ̇_i and the plan's virtual target, clipped to the vehicle limits; the clip
must bind (v at v_max and at v_min, ω at both ±ω_max, where the unclipped law asks for more);
and the vehicles still reach their virtual targets."""

import dataclasses
import math

import numpy as np
import pytest

from drake_mon.mission import simulate
from drake_mon.metrics import evaluate_mission
from drake_mon.planning import plan
from drake_mon.scenario import load_scenario

T_FINAL = 40.0
OFFSETS = [[-8.0, 6.0, 1.2], [6.0, -8.0, -1.0], [-10.0, 0.0, 0.0]]


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture
def saturating():
    scenario = load_scenario("diagrams/paper_3uav.yaml")
    p = plan(scenario, progress=False)
    vehicles = [dataclasses.replace(v, initial_pose_offset=o)
                for v, o in zip(scenario.vehicles, OFFSETS)]
    scenario = dataclasses.replace(scenario, vehicles=vehicles)
    log = simulate(scenario, p, t_final=T_FINAL)
    return scenario, p, log


def _law_by_hand(pose, ref, gd, gains):
    """(v, ω) of the tracking law, unclipped (tracker.py's docstring, written with atan2)."""
    x, y, psi = pose
    xr, yr, dx, dy, ddx, ddy = ref
    v_r = math.hypot(dx, dy) * gd
    omega_r = gd * (dx * ddy - dy * ddx) / (dx * dx + dy * dy)
    ex = math.cos(psi) * (xr - x) + math.sin(psi) * (yr - y)
    ey = -math.sin(psi) * (xr - x) + math.cos(psi) * (yr - y)
    eth = math.atan2(dy, dx) - psi
    return (v_r * math.cos(eth) + gains.k_x * ex,
            omega_r + v_r * (gains.k_y * ey + gains.k_theta * math.sin(eth)))


def _unclipped(scenario, p, log):
    K, n = log.gamma.shape
    out = np.zeros((K, n, 2))
    for i in range(n):
        (x, y), (dx, dy), (ddx, ddy) = p.virtual_target(i, log.gamma[:, i])
        for k in range(K):
            out[k, i] = _law_by_hand(log.uav_state[k, i], (x[k], y[k], dx[k], dy[k], ddx[k],
                                                           ddy[k]), log.gamma_dot[k, i],
                                     scenario.tracker)
    return out


def test_every_command_is_the_clipped_law(saturating):
    scenario, p, log = saturating
    lim = scenario.limits
    raw = _unclipped(scenario, p, log)
    clipped = np.stack([np.clip(raw[..., 0], lim.v_min, lim.v_max),
                        np.clip(raw[..., 1], -lim.omega_max, lim.omega_max)], axis=-1)
    np.testing.assert_allclose(log.uav_command, clipped, rtol=0, atol=1e-9)


def test_the_limits_bind(saturating):
    scenario, p, log = saturating
    lim = scenario.limits
    raw = _unclipped(scenario, p, log)
    v, w = log.uav_command[..., 0], log.uav_command[..., 1]
    rate = scenario.log_rate
    # Time spent at each limit (vehicle 1 turns left, vehicle 2 right, vehicle 3 chases):
    # at least a second at v_max, at ω_max and at −ω_max, with the law asking for more.
    for at_limit, asked in [(v == lim.v_max, raw[..., 0] > lim.v_max + 0.1),
                            (w == lim.omega_max, raw[..., 1] > lim.omega_max + 0.1),
                            (w == -lim.omega_max, raw[..., 1] < -lim.omega_max - 0.1)]:
        assert at_limit.sum() / rate >= 1.0
        assert np.any(at_limit & asked)
    assert np.all(v[v == lim.v_max] == 3.0) and np.all(np.abs(w) <= lim.omega_max)
    # Vehicle 1 starts 8 m behind-left heading away (1.2 rad): it turns right at −ω_max first.
    assert w[0, 0] == -lim.omega_max and v[0, 2] == lim.v_max
    # And v_min: vehicle 2 starts 8 m ahead of its virtual target, so it slows to v_min.
    assert np.any(v[:, 1] == lim.v_min) and raw[:, 1, 0].min() < lim.v_min - 0.1


def test_after_saturating_the_vehicles_reach_their_targets(saturating):
    scenario, p, log = saturating
    m = evaluate_mission(log, p, scenario).to_dict()
    assert max(m["tracking_error_initial"]) > 8.0
    assert max(m["tracking_error_final"]) < 0.1
    # No command saturated over the last 10 s.
    late = log.t >= T_FINAL - 10.0
    lim = scenario.limits
    assert np.all(log.uav_command[late, :, 0] < lim.v_max)
    assert np.all(np.abs(log.uav_command[late, :, 1]) < lim.omega_max)
