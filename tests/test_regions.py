"""The plan as polynomials in scaled virtual time with its region tree
(drake_mon.planning.regions)."""
from pathlib import Path

import numpy as np
import pytest
from pydrake.symbolic import Variable, if_then_else

from drake_mon.planning import Plan
from drake_mon.planning import regions as rg

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def plan():
    return Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))


def test_region_tree_picks_the_region_of_every_point_with_numpy_and_drake():
    bounds = [-1.0, 0.5, 2.0, 3.0]  # five regions
    regions = [[[float(r), 10.0 * r]] for r in range(5)]
    x = np.array([-5.0, -1.0, 0.0, 0.5, 1.9, 2.0, 2.5, 3.0, 9.0])
    (got, got10), = rg.region_tree(regions, bounds, x, np.where)
    expected = np.searchsorted(bounds, x, side="right")
    assert np.array_equal(got, expected) and np.array_equal(got10, 10.0 * expected)
    v = Variable("x")
    (e, _), = rg.region_tree(regions, bounds, v, if_then_else)
    assert [e.Evaluate({v: xi}) for xi in x] == list(expected.astype(float))


def test_horner_is_the_power_sum_and_broadcasts():
    c = np.array([1.5, -2.0, 0.25, 3.0])
    x = np.linspace(-2.0, 2.0, 9)
    assert np.allclose(rg.horner(c, x), sum(cj * x ** j for j, cj in enumerate(c)), atol=1e-12)
    assert rg.horner([4.0], x).shape == x.shape and np.all(rg.horner([4.0], x) == 4.0)


def test_tau_to_u_reexpands_a_segment_polynomial(plan):
    t_mid, h = rg.plan_time_scale(plan)
    breaks = plan.segment_breaks
    for k in range(plan.segments):
        gamma = np.linspace(breaks[k], breaks[k + 1], 11)
        tau, u = (gamma - breaks[k]) / (breaks[k + 1] - breaks[k]), (gamma - t_mid) / h
        for c in rg.segment_power(plan, 1, k, 0):
            in_u = rg.tau_to_u(breaks, k, t_mid, h, plan.degree) @ np.pad(
                c, (0, plan.degree + 1 - len(c)))
            assert np.max(np.abs(rg.horner(in_u, u) - rg.horner(c, tau))) <= 1e-8


def test_plan_regions_are_the_plan_and_its_straight_continuation(plan):
    regions = rg.plan_regions(plan)
    t_mid, inv_h = regions.scale
    assert regions.regions == plan.segments + 2
    assert np.allclose(regions.bounds, (plan.segment_breaks - t_mid) * inv_h)
    gamma = np.linspace(-30.0, plan.t_f + 30.0, 301)
    u = (gamma - t_mid) * inv_h
    index = [regions.region_of(g) for g in gamma]
    assert index[0] == 0 and index[-1] == plan.segments + 1
    for i in range(plan.n):
        x, y = [np.array([rg.horner(regions.coefficients[i, r, d], uj)
                          for r, uj in zip(index, u)]) for d in range(2)]
        (px, py), _, _ = plan.virtual_target(i, gamma)
        assert np.max(np.hypot(x - px, y - py)) <= 1e-9
    r0 = regions.window_start(plan.t_f + 30.0)
    assert r0 == regions.regions - rg.WINDOW
    window = regions.window(r0)
    assert window[0] == inv_h and np.array_equal(window[1:rg.WINDOW],
                                                 regions.bounds[r0:r0 + rg.WINDOW - 1])
    assert np.array_equal(window[rg.WINDOW:],
                          regions.coefficients[:, r0:r0 + rg.WINDOW].reshape(-1))


def test_a_one_segment_plan_is_one_window(plan):
    one = Plan.from_arrays({**plan.arrays(), "control_points": plan.control_points[:, :1],
                            "segment_breaks": plan.segment_breaks[:2]})
    regions = rg.plan_regions(one)
    assert regions.regions == rg.WINDOW and regions.window_start(1e6) == 0
    assert np.array_equal(regions.window(0)[1:rg.WINDOW], regions.bounds)
