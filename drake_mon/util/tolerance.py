"""The tolerance of every comparison of times (and tick counts) computed from user numbers.

A time the program computes from the user's numbers carries their rounding: six vehicles with
``delta: 26.6`` intercept last at 6 × 26.6 = 159.60000000000002 s, not the ``t_f: 159.6`` the
user wrote, and a speed change at 0.1 s with a 0.2 s ramp ends at 0.30000000000000004 s. Such
comparisons hold within :data:`REL_TOL` of the numbers compared (:func:`le`, :func:`ge`,
:func:`same`), and a count of periods in a span is ⌊span/period + REL_TOL⌋ (:func:`floor_count`;
:func:`ceil_count`), so that a span of exactly k periods, as the user means it, counts k.
Values that are the user's own (``until ≥ t_f``, both written) compare exactly.
"""

from __future__ import annotations

import math

REL_TOL = 1e-9
"""Relative tolerance of a comparison of computed times, and of a count of periods (a
fraction of one period). Float rounding of the few operations behind a time is ~10⁻¹⁶
relative; 10⁻⁹ is far above it and far below any difference a mission can feel (a
microsecond in 1000 s)."""


def _scale(a: float, b: float) -> float:
    return REL_TOL * max(abs(a), abs(b))


def le(a: float, b: float) -> bool:
    """a ≤ b within :data:`REL_TOL` of the larger magnitude."""
    return a <= b + _scale(a, b)


def ge(a: float, b: float) -> bool:
    """a ≥ b within :data:`REL_TOL` of the larger magnitude."""
    return a >= b - _scale(a, b)


def same(a: float, b: float) -> bool:
    """a = b within :data:`REL_TOL` of the larger magnitude."""
    return abs(a - b) <= _scale(a, b)


def snap(a: float, b: float) -> float:
    """``b`` when a = b within the tolerance (:func:`same`), else ``a``: a computed time that
    the user means to be ``b``."""
    return b if same(a, b) else a


def floor_count(span: float, period: float) -> int:
    """⌊span/period⌋, a span within REL_TOL·period of k periods counting k."""
    return int(math.floor(span / period + REL_TOL))


def ceil_count(span: float, period: float) -> int:
    """⌈span/period⌉, a span within REL_TOL·period of k periods counting k."""
    return int(math.ceil(span / period - REL_TOL))
