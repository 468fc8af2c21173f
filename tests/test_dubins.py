"""The shortest Dubins path (drake_mon.planning.dubins.dubins_path) against all six words."""

import math

import numpy as np
import pytest

from drake_mon.planning.dubins import TWO_PI, PieceChain, _words, dubins_path


def _brute_force(start, h0, end, h1, radius):
    """Every word's chain built and checked; the shortest that reaches the end pose."""
    delta = np.asarray(end) - np.asarray(start)
    D = float(np.hypot(*delta))
    theta = math.atan2(delta[1], delta[0])
    a = (h0 - theta) % TWO_PI
    b = (h1 - theta) % TWO_PI
    kinds = {"L": 1.0 / radius, "S": 0.0, "R": -1.0 / radius}
    best = None
    for word, tpq in _words(D / radius, a, b).items():
        chain = PieceChain(start, h0, [(kinds[c], x * radius) for c, x in zip(word, tpq)])
        pe, he = chain.end_pose()
        if (np.linalg.norm(pe - end) < 1e-6 * max(1.0, D) + 1e-6
                and abs(math.remainder(he - h1, TWO_PI)) < 1e-6):
            if best is None or chain.length < best.length:
                best = chain
    return best


def test_shortest_word_first_gives_the_brute_force_path():
    rng = np.random.default_rng(3)
    for _ in range(400):
        start, end = rng.uniform(-20, 20, 2), rng.uniform(-20, 20, 2)
        h0, h1, radius = rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi), \
            rng.uniform(0.5, 8.0)
        got, want = dubins_path(start, h0, end, h1, radius), _brute_force(start, h0, end, h1,
                                                                           radius)
        assert want is not None
        assert got.length == pytest.approx(want.length, rel=1e-12, abs=1e-12)
        pe, he = got.end_pose()
        assert np.linalg.norm(pe - end) < 1e-5
        assert abs(math.remainder(he - h1, TWO_PI)) < 1e-6
        # The shortest path is never shorter than the chord.
        assert got.length >= np.linalg.norm(end - start) - 1e-9
