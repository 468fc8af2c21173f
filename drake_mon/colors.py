"""The colours of every picture: the figures (Figs. 3–8), the GIF and the 3-D replay.

Vehicle i has the same colour everywhere (matplotlib's tab:blue, tab:green, goldenrod,
tab:purple, … written in hex, so that Meshcat's Rgba takes them too); the target is tab:red.
"""

from __future__ import annotations

COLORS = ("#1f77b4", "#2ca02c", "#daa520", "#9467bd", "#ff7f0e", "#17becf", "#8c564b",
          "#e377c2", "#bcbd22", "#7f7f7f")
"""Vehicle colours (tab:blue, tab:green, goldenrod, tab:purple, tab:orange, tab:cyan,
tab:brown, tab:pink, tab:olive, tab:gray), repeated past ten vehicles."""

TARGET_COLOR = "#d62728"
"""The target (tab:red); also the d_safe line and missed intercepts."""

LINK_COLOR = "#404040"
"""A working network link."""


def vehicle_color(i: int) -> str:
    """The colour of vehicle i.

    Args:
        i: the vehicle's 0-based index.

    Returns:
        str: a hex colour, the same in the figures, the GIF and the replay.
    """
    return COLORS[i % len(COLORS)]
