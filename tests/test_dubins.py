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


# ---------------------------------------------------------------- free final heading
def _word_lengths(d, a, b):
    """Normalized lengths (len(b),) of the shortest of the six words for each final heading
    b (an array), the formulas of :func:`_words` vectorized for the brute force (∞ where no
    word exists)."""
    sa, ca, sb, cb = math.sin(a), math.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    m = lambda x: np.mod(x, TWO_PI)  # noqa: E731
    best = np.full(b.shape, np.inf)
    with np.errstate(invalid="ignore"):
        p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
        tmp = np.arctan2(cb - ca, d + sa - sb)
        best = np.fmin(best, np.where(p2 >= 0, m(-a + tmp) + np.sqrt(p2) + m(b - tmp), np.inf))
        p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
        tmp = np.arctan2(ca - cb, d - sa + sb)
        best = np.fmin(best, np.where(p2 >= 0, m(a - tmp) + np.sqrt(p2) + m(-b + tmp), np.inf))
        p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
        p = np.sqrt(p2)
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        best = np.fmin(best, np.where(p2 >= 0, m(-a + tmp) + p + m(-m(b) + tmp), np.inf))
        p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
        p = np.sqrt(p2)
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        best = np.fmin(best, np.where(p2 >= 0, m(a - tmp) + p + m(b - tmp), np.inf))
        c = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
        p = m(TWO_PI - np.arccos(c))
        t = m(a - np.arctan2(ca - cb, d - sa + sb) + p / 2.0)
        best = np.fmin(best, np.where(np.abs(c) <= 1, t + p + m(a - b - t + p), np.inf))
        c = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0
        p = m(TWO_PI - np.arccos(c))
        t = m(-a - np.arctan2(ca - cb, d + sa - sb) + p / 2.0)
        best = np.fmin(best, np.where(np.abs(c) <= 1, t + p + m(m(b) - a - t + p), np.inf))
    return best


def _brute_force_free(start, h0, end, radius, grid=7200):
    """min over the final heading of the fixed-heading shortest path: a grid of ``grid``
    headings, then each of the grid's five best local minima refined by a bounded scalar
    minimization of the exact fixed-heading solver's length within ±1 grid step."""
    from scipy.optimize import minimize_scalar

    delta = np.asarray(end) - np.asarray(start)
    D = float(np.hypot(*delta))
    theta = math.atan2(delta[1], delta[0])
    headings = np.arange(grid) * (TWO_PI / grid)
    lengths = _word_lengths(D / radius, (h0 - theta) % TWO_PI, (headings - theta) % TWO_PI)
    local = np.flatnonzero((lengths <= np.roll(lengths, 1)) & (lengths <= np.roll(lengths, -1)))
    best = float(lengths.min()) * radius
    step = TWO_PI / grid
    for k in local[np.argsort(lengths[local])][:5]:
        res = minimize_scalar(lambda h: dubins_path(start, h0, end, h, radius).length,
                              bounds=(headings[k] - step, headings[k] + step),
                              method="bounded", options={"xatol": 1e-11})
        best = min(best, float(res.fun))
    return best


def test_free_final_heading_is_the_shortest_over_all_final_headings():
    """500 seeded cases, half with the end point within 2 turning radii (where CC words win):
    the free-heading path is a valid CS or CC path to the end point and as short as the best
    final heading of the exact fixed-heading solver (grid over 7200 headings, refined)."""
    rng = np.random.default_rng(28)
    cc_wins = 0
    for case in range(500):
        radius = rng.uniform(0.5, 8.0)
        start, h0 = rng.uniform(-20, 20, 2), rng.uniform(-math.pi, math.pi)
        reach = 2.0 if case % 2 else 8.0
        r = radius * reach * math.sqrt(rng.uniform())
        phi = rng.uniform(-math.pi, math.pi)
        end = start + r * np.array([math.cos(phi), math.sin(phi)])
        got = dubins_path(start, h0, end, None, radius)
        want = _brute_force_free(start, h0, end, radius)
        assert got.length == pytest.approx(want, rel=1e-6, abs=1e-9), (case, got.pieces)
        assert np.linalg.norm(got.end_pose()[0] - end) < 1e-6 * max(1.0, r) + 1e-6
        assert len(got.pieces) <= 2
        assert all(abs(abs(k) - 1.0 / radius) < 1e-12 or k == 0.0 for k, _ in got.pieces)
        # The path at its own final heading: the fixed-heading solver finds nothing shorter.
        fixed = dubins_path(start, h0, end, got.end_pose()[1], radius)
        assert fixed.length >= got.length * (1 - 1e-9)
        kinds = [k for k, ell in got.pieces if ell > 1e-9]
        cc_wins += len(kinds) == 2 and kinds[0] * kinds[1] < 0
    assert cc_wins > 100  # the CC words are exercised
    # An end point inside the left turning circle: no CS-left path exists and CS-right goes
    # round; the shortest is right-then-left (CC), and its mirror image left-then-right.
    left = dubins_path(np.zeros(2), 0.0, np.array([0.3, 1.0]), None, 1.0)
    right = dubins_path(np.zeros(2), 0.0, np.array([0.3, -1.0]), None, 1.0)
    assert [np.sign(k) for k, _ in left.pieces] == [-1.0, 1.0]
    assert [np.sign(k) for k, _ in right.pieces] == [1.0, -1.0]
    assert left.length == pytest.approx(right.length, rel=1e-12)
    assert left.length == pytest.approx(_brute_force_free(np.zeros(2), 0.0, np.array([0.3, 1.0]),
                                                          1.0), rel=1e-6)
