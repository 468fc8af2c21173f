"""The initial guess keeps its Dubins legs for a replan's retries (issue 33): the same guess,
bit for bit, without computing a leg twice."""

from pathlib import Path

import numpy as np
import pytest

from drake_mon import replanning
from drake_mon.planning import guess
from drake_mon.planning.guess import initial_guess
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def window():
    """A replan window of the long watch (a target 5 % faster) and its retry on twice the
    segments: the same required poses."""
    from drake_mon.planning import plan

    scenario = load_scenario(ROOT / "diagrams" / "long_watch.yaml")
    first = plan(scenario, progress=False)
    anchor = replanning.anchor_on(first, 20.0)
    warp = replanning.Warp(20.0, 20.0, 1.05)
    hard, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0])
    refined, _ = replanning.window_problem(scenario, anchor, warp, [0, 0, 0], refine=2)
    return hard, refined


def test_a_kept_leg_gives_the_same_guess_bit_for_bit(window):
    hard, _ = window
    guess._legs.clear()
    fresh = initial_guess(hard)
    kept = len(guess._legs)
    assert kept >= hard.n  # a leg to each intercept at least
    again = initial_guess(hard)
    assert len(guess._legs) == kept  # nothing computed again
    np.testing.assert_array_equal(fresh, again)


def test_the_retry_on_finer_segments_reuses_the_legs(window, monkeypatch):
    hard, refined = window
    guess._legs.clear()
    initial_guess(hard)
    calls = []
    real = guess._fresh_leg
    monkeypatch.setattr(guess, "_fresh_leg", lambda *a: calls.append(a) or real(*a))
    kept = initial_guess(refined)
    assert calls == []  # the retry's legs are the hard window's
    monkeypatch.undo()
    guess._legs.clear()
    np.testing.assert_array_equal(kept, initial_guess(refined))


def test_the_kept_legs_are_bounded(window, monkeypatch):
    hard, _ = window
    monkeypatch.setattr(guess, "LEG_CACHE_SIZE", 2)
    guess._legs.clear()
    initial_guess(hard)
    assert len(guess._legs) <= 2
