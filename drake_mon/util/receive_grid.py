"""The receive grid of a delayed network [s]: the fine sample period of its deliveries.

A delayed message is received on a grid δ = h/q finer than the network's period h, so that a
delay of τ arrives within δ of its time; the scenario's size rules count the ticks of this grid
before a run is built, and the delivery blocks sample on it.
"""

from __future__ import annotations

from drake_mon.util.tolerance import ceil_count

FINE_PERIOD = 0.01
"""Longest sample period δ [s] of a delayed network's receive grid (module docstring)."""


def receive_grid(period: float) -> int:
    """q ≥ 1 such that δ = period/q ≤ :data:`FINE_PERIOD`: the receive grid of a random delay
    and the sample grid of continuous delivery with a delay."""
    return max(1, ceil_count(period, FINE_PERIOD))
