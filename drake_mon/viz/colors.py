"""The colours and line styles of every picture: the figures (Figs. 3–8, the monitoring
figures), the GIF and the 3-D replay.

One meaning, one look, in every figure:

* vehicle i: :func:`vehicle_color` (matplotlib's tab:blue, tab:green, goldenrod, tab:purple,
  … written in hex, so that Meshcat's Rgba takes them too) — its paths, speeds, virtual time,
  intercept marks;
* a pair of vehicles (i, j): :func:`pair_style`, a dashed line in the colours of both;
* the target and what is measured of it (its path, trail, γ_t): :data:`TARGET_COLOR`;
* a signal of the whole fleet (γ̇_d, the coordination error, the least distance):
  :data:`FLEET_COLOR`;
* a requirement's limit (ε, d_safe): :data:`LIMIT_STYLE`, a thick black dashed line;
* a plan switch of a monitoring run: :data:`REPLAN_COLOR`, one line style (and one marker
  in the plane) per trigger, :data:`TRIGGER_STYLES`;
* an intercept: :data:`INTERCEPT_MARKERS`, hollow within ε, filled when missed.
"""

from __future__ import annotations

COLORS = ("#1f77b4", "#2ca02c", "#daa520", "#9467bd", "#ff7f0e", "#17becf", "#8c564b",
          "#e377c2", "#bcbd22", "#7f7f7f")
"""Vehicle colours (tab:blue, tab:green, goldenrod, tab:purple, tab:orange, tab:cyan,
tab:brown, tab:pink, tab:olive, tab:gray), repeated past ten vehicles."""

TARGET_COLOR = "#d62728"
"""The target (tab:red): its position, path and trail, and the leaders' estimate γ_t."""

FLEET_COLOR = "#000000"
"""A signal of the whole fleet: γ̇_d, the coordination error, the least pairwise distance."""

LIMIT_STYLE = {"color": "#000000", "lw": 1.6, "ls": (0, (6, 3)), "alpha": 0.55}
"""A requirement's limit (ε, d_safe): a thick dashed line, lighter than a fleet signal."""

REPLAN_COLOR = "#8c8c8c"
"""The vertical line of a plan switch (light grey: behind the signals)."""

TRIGGER_STYLES = {"window": {"ls": "-", "marker": "D"},
                  "saturation": {"ls": "--", "marker": "s"},
                  "gamma_error": {"ls": "-.", "marker": "^"},
                  "drift": {"ls": (0, (12, 4)), "marker": "v"},
                  "fault": {"ls": (0, (3, 1, 1, 1, 1, 1)), "marker": "P"},
                  "predicted_miss": {"ls": (0, (6, 2, 1, 2)), "marker": "*"},
                  "stop": {"ls": (0, (1, 3)), "marker": "h"},
                  "moved": {"ls": (0, (8, 2, 2, 2, 2, 2)), "marker": ">"},
                  "failed": {"ls": ":", "marker": "x"}}
"""How a plan switch is drawn by its trigger (every trigger of
:mod:`drake_mon.systems.replanner` its own): the line style of its vertical line in the
timelines, the marker of the fleet's positions at it in the plane; "failed" marks a replan
that failed (at its trigger time)."""

INTERCEPT_MARKERS = {"intercepted": {"marker": "o", "mfc": "none", "mew": 1.5},
                     "missed": {"marker": "X", "mew": 0.5}}
"""How an intercept is marked by its outcome, in the vehicle's colour: a hollow ring when
within ε, a filled cross when missed."""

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


def pair_style(i: int, j: int) -> dict:
    """Plot keywords of the line of the vehicle pair (i, j): dashes in vehicle i's colour,
    the gaps in vehicle j's (matplotlib's ``gapcolor``), so that no pair takes one vehicle's
    line style.

    Args:
        i, j: the vehicles' 0-based indices.

    Returns:
        dict: ``color``, ``gapcolor`` and ``ls`` for ``Axes.plot``.
    """
    return {"color": vehicle_color(i), "gapcolor": vehicle_color(j), "ls": (0, (4, 3))}
