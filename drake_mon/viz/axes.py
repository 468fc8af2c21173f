"""The axes every figure shares: log scales that read as numbers, a requirement's limit line,
the target's path, the tracking-error axes (Fig. 7's, reused by the monitoring figures).

The one place matplotlib is set up (the Agg backend unless one was chosen): the paper's figures
(:mod:`drake_mon.viz.figures`) and a monitoring run's (:mod:`drake_mon.viz.monitoring_figures`) both
draw with these, so neither imports the other for them.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402,F401  (the figure modules draw with this one)
import numpy as np  # noqa: E402

from drake_mon.viz.colors import LIMIT_STYLE, TARGET_COLOR, vehicle_color  # noqa: E402
from drake_mon.path import TargetModel  # noqa: E402


def log_axis(ax, axis: str = "y") -> None:
    """A log scale whose ticks read as numbers: 0.01, 0.1, 1 (not 10⁻²) at each decade, and,
    when the data span less than two decades, at 2× and 5× too (never a lone "6×10⁻¹")."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    getattr(ax, f"set_{axis}scale")("log")
    ax.relim()
    ax.autoscale_view()
    which = ax.yaxis if axis == "y" else ax.xaxis
    lo, hi = (ax.get_ylim() if axis == "y" else ax.get_xlim())
    subs = (1.0,) if hi / max(lo, 1e-300) > 100 else (1.0, 2.0, 5.0)
    which.set_major_locator(LogLocator(base=10, subs=subs))
    which.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.4g}"))
    which.set_minor_formatter(NullFormatter())


def limit_line(ax, value: float, label: str) -> None:
    """A requirement's limit (ε, d_safe) as a horizontal line, in the style of every figure
    (:data:`drake_mon.viz.colors.LIMIT_STYLE`)."""
    ax.axhline(value, label=label, **LIMIT_STYLE)



def path_line(ax, scenario, t_end):
    """The target's path (dashed, faint) out to where the target is at ``t_end`` [s]."""
    model = TargetModel(scenario.target)
    s = np.linspace(0.0, max(model.true.distance(t_end), model.nominal_abscissa(t_end)) * 1.05,
                    400)
    p = model.path.position(s)
    ax.plot(p[:, 0], p[:, 1], color=TARGET_COLOR, lw=1, alpha=0.35, ls="--", label="target path")


TRACKING_FLOOR = 1e-6
"""Least tracking error drawn [m] (1 µm): below it the log axis would show rounding."""


def tracking_error_axes(ax, t, err, names, title, **line):
    """‖x_PF,i(t)‖ per vehicle on ``ax`` on a log scale, clipped at :data:`TRACKING_FLOOR`
    (Fig. 7's axes, the paper run's and a monitoring run's; ``line``: plot keywords)."""
    for i, name in enumerate(names):
        ax.plot(t, np.maximum(err[:, i], TRACKING_FLOOR), color=vehicle_color(i), label=name,
                **line)
    log_axis(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\|x_{PF,i}\|$ [m] (from 1 µm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
