"""A mission where the planner's turn-rate and separation constraints bind
(tests/fixtures/binding_2uav.yaml), planned and checked: the plan flies at the plan's ω_max and
exactly d_safe from the other UAV, without exceeding either, by dense sampling of the Drake
trajectories (not the plan's own report); and with the constraint relaxed the plan goes past
where it stopped, so the rows are what shaped it. A wrong turn-rate or separation row in the
program fails here: too loose and the dense samples exceed the limit, too tight and the limit
is not reached."""

import dataclasses

import numpy as np
import pytest

from drake_mon.planning import plan
from drake_mon.planning.problem import planning_limits
from drake_mon.scenario import load_scenario

PATH = "tests/fixtures/binding_2uav.yaml"
SAMPLES = 40001


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture
def binding():
    scenario = load_scenario(PATH)
    return scenario, plan(scenario, progress=False)


def _dense(p):
    t = np.linspace(0.0, p.t_f, SAMPLES)
    v, _, omega = p.flat_outputs(t)
    pos = p.evaluate(t)
    return t, v, omega, np.linalg.norm(pos[0] - pos[1], axis=-1)


def test_turn_rate_binds_and_holds(binding):
    scenario, p = binding
    lim = planning_limits(scenario)
    assert p.omega_max == pytest.approx(0.6 / 1.3)
    assert lim.omega_max == pytest.approx(p.omega_max)
    t, v, omega, _ = _dense(p)
    peak = np.abs(omega).max(axis=1)
    # uav1 (the sharper turn: the road 10 s after the start) turns at the limit, within
    # 1e-3 rad/s of 0.46; neither UAV beyond it.
    assert np.all(peak <= p.omega_max + 1e-5), peak
    assert peak[0] >= p.omega_max - 1e-3 and peak[1] < p.omega_max - 0.05, peak
    assert p.report.margins["turn_rate"] == pytest.approx(0.0, abs=1e-3)
    assert p.report.margins["turn_rate"] >= -p.report.tolerance
    # The speed limits hold too (they bind as well: the UAVs slow down to turn).
    assert v.min() >= p.v_min - 1e-6 and v.max() <= p.v_max + 1e-6
    assert v.min() <= p.v_min + 1e-3 and v.max() >= p.v_max - 1e-3


def test_separation_binds_and_holds(binding):
    scenario, p = binding
    t, _, _, d = _dense(p)
    assert d.min() >= scenario.d_safe - 1e-6
    assert d.min() <= scenario.d_safe + 0.03
    # Not at the start (4 m apart there): where the paths cross.
    assert d[0] == pytest.approx(4.0) and 2.0 < t[np.argmin(d)] < 18.0
    assert p.report.min_separation == pytest.approx(d.min(), abs=1e-3)
    assert 0.0 <= p.report.margins["separation"] <= 0.03
    assert p.report.feasible and p.report.violated() == []


def test_relaxed_the_plan_goes_past_the_bounds(binding):
    scenario, p = binding
    _, _, omega, d = _dense(p)
    # A d_safe of 1 m: the UAVs come closer than 3.2 m.
    looser = dataclasses.replace(scenario, d_safe=1.0)
    q = plan(looser, progress=False)
    assert _dense(q)[3].min() < scenario.d_safe - 0.3
    # Twice the turn rate: the plan turns harder than the first plan's limit.
    limits = dataclasses.replace(scenario.limits, omega_max=1.2)
    q = plan(dataclasses.replace(scenario, limits=limits), progress=False)
    assert np.abs(_dense(q)[2]).max() > p.omega_max + 0.05
