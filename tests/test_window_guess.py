"""A replan window's initial guess: the plan in force re-timed for the vehicles that keep
their instant, and the guess's kept Dubins legs (issue 33)."""

from pathlib import Path

import numpy as np
import pytest

from drake_mon import replanning
from drake_mon.planning import guess, linear
from drake_mon.planning.guess import initial_guess
from drake_mon.planning.planner import solve_problem
from drake_mon.replanning import solve
from drake_mon.replanning.solve import in_force_paths, retiming
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
LONG = ROOT / "diagrams" / "long_watch.yaml"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(LONG)


@pytest.fixture(scope="module")
def first_plan(scenario):
    from drake_mon.planning import plan
    return plan(scenario, progress=False)


@pytest.mark.parametrize("t_new, t_old", [(10.0, 5.0), (10.0, 10.0), (8.0, 16.0), (30.0, 21.0)])
def test_retiming_holds_both_ends_and_is_monotone(t_new, t_old):
    s, ds = retiming(t_new, t_old)
    assert s(0.0) == pytest.approx(0.0, abs=1e-12)
    assert s(t_new) == pytest.approx(t_old, rel=1e-12)
    assert ds(0.0) == pytest.approx(1.0) and ds(t_new) == pytest.approx(1.0)
    t = np.linspace(0.0, 2.0 * t_new, 2001)
    assert np.all(np.diff(s(t)) > 0.0)  # monotone: the re-timed path never flies backwards
    # the derivative is the map's own (central differences, away from the kink of s'' at
    # t_new)
    mid = t[1:-1]
    fd = (s(t[2:]) - s(t[:-2])) / (t[2] - t[0])
    away = np.abs(mid - t_new) > 2.0 * (t[1] - t[0])
    assert np.max(np.abs(fd - ds(mid))[away]) < 1e-4
    # beyond the intercept, the plan in force's own clock (slope 1)
    assert s(t_new + 3.0) == pytest.approx(t_old + 3.0)


def _window(scenario, first_plan, gamma_a, rate):
    anchor = replanning.anchor_on(first_plan, gamma_a)
    warp = replanning.Warp(gamma_a, gamma_a, rate)
    problem, rows = replanning.window_problem(scenario, anchor, warp, [0, 0, 0])
    return anchor, warp, problem, rows


def test_the_plan_in_force_starts_the_vehicles_that_keep_their_instant(scenario, first_plan):
    """A target 5 % faster moves every instant earlier: each vehicle keeps its instant (the
    same place and heading), so each starts on its plan in force, re-timed: at the join it
    is where the anchor is, at the same velocity, and at its new intercept time it is over
    the instant's target point."""
    anchor, _, problem, _ = _window(scenario, first_plan, 20.0, 1.05)
    paths = in_force_paths(problem, anchor, first_plan, scenario.names)
    assert sorted(paths) == list(range(problem.n))
    for a, task in enumerate(problem.tasks):
        pos, vel = paths[a](np.array([0.0, task.intercept.time]))
        np.testing.assert_allclose(pos[0], anchor.position[a], atol=1e-9)
        np.testing.assert_allclose(vel[0], anchor.velocity[a], atol=1e-9)
        np.testing.assert_allclose(pos[1], first_plan.target_at_intercepts[a],
                                   atol=scenario.planner.epsilon)
        speed = np.hypot(*paths[a](np.linspace(0.0, problem.t_f, 300))[1].T)
        margin = solve.GUESS_SPEED_MARGIN
        assert (1 - margin) * problem.limits.v_min <= speed.min()
        assert speed.max() <= (1 + margin) * problem.limits.v_max


def test_a_path_that_would_fly_below_v_min_is_not_the_guess(scenario, first_plan):
    """The first plan loiters at v_min before its intercepts; a target 10 % slower would
    have it fly its curve slower still: it must lose the time by a longer way, which the
    Dubins legs' loops find, so every vehicle gets the Dubins guess."""
    anchor, _, problem, _ = _window(scenario, first_plan, 20.0, 0.9)
    assert in_force_paths(problem, anchor, first_plan, scenario.names) == {}


def test_a_vehicle_with_another_instant_gets_the_dubins_guess(scenario, first_plan):
    anchor, _, problem, _ = _window(scenario, first_plan, 20.0, 1.05)
    moved = first_plan.target_at_intercepts.copy()
    moved[1] += [5.0, 0.0]  # uav2's plan in force aims elsewhere
    other = first_plan.__class__(**{**first_plan.__dict__, "target_at_intercepts": moved})
    paths = in_force_paths(problem, anchor, other, scenario.names)
    assert 1 not in paths and {0, 2} <= set(paths)
    start = initial_guess(problem, paths=paths)
    np.testing.assert_array_equal(start[1], initial_guess(problem)[1])


def test_a_window_solved_from_the_plan_in_force_holds_the_join_and_intercepts(
        scenario, first_plan):
    anchor, warp, problem, rows = _window(scenario, first_plan, 20.0, 1.05)
    assert len(in_force_paths(problem, anchor, first_plan, scenario.names)) == problem.n
    plan, rows, _, _ = replanning.solve_window(scenario, anchor, warp, [0, 0, 0],
                                               in_force=first_plan)
    assert plan.report.feasible
    for i, r in enumerate(rows):
        np.testing.assert_allclose(plan.evaluate([anchor.gamma])[i, 0], anchor.position[i],
                                   atol=1e-6)
        p = plan.evaluate([r["gamma"]])[i, 0]
        assert np.linalg.norm(p - problem.tasks[i].intercept.target) <= \
            scenario.planner.intercept_aim * scenario.planner.epsilon + 1e-6
    # the same window from the Dubins guess: a plan as cheap, to 1 % (∫‖p̈‖² dt)
    cold = solve_problem(problem, scenario)
    Q = linear.acceleration_cost(problem)

    def energy(cps):
        return sum(float(z @ Q @ z) for z in cps.reshape(len(cps), -1))

    assert energy(plan.control_points) == pytest.approx(energy(cold.control_points), rel=1e-2)


def test_the_guess_keeps_its_legs_bit_for_bit(scenario, first_plan):
    _, _, problem, _ = _window(scenario, first_plan, 20.0, 0.95)
    guess._legs.clear()
    first = initial_guess(problem)
    kept = len(guess._legs)
    assert kept >= problem.n  # one leg to each intercept at least
    again = initial_guess(problem)
    assert len(guess._legs) == kept  # nothing computed again
    np.testing.assert_array_equal(first, again)
    guess._legs.clear()
    np.testing.assert_array_equal(first, initial_guess(problem))


def test_a_plan_in_force_that_no_longer_passes_its_instant_is_not_the_guess(scenario,
                                                                            first_plan):
    """A hold's plan is the plan in force cut at a segment break (then its loiter): it
    keeps the instants' fields but its curve is not over them any more."""
    from drake_mon.replanning.hold import cut_at

    anchor, _, problem, _ = _window(scenario, first_plan, 20.0, 1.05)
    held = cut_at(first_plan, 21.0)
    assert held.t_f < min(first_plan.intercept_times)
    np.testing.assert_array_equal(held.target_at_intercepts, first_plan.target_at_intercepts)
    assert in_force_paths(problem, anchor, held, scenario.names) == {}
