"""The paper's figures (Section VI), each drawn from a mission log — never inside a system.

One function per figure; each returns a matplotlib ``Figure``. ``save_all`` writes them as PNGs.

* Fig. 3 — target and planned trajectories at the three intercept instants;
* Fig. 4 — speed of the target and the leader(s), and of the followers (nominal dotted,
  actual solid);
* Fig. 5 — pace γ̇ (with γ̇_d), virtual time against the target's (γ_i − γ_t, γ̂_t − γ_t)
  and coordination error;
* Fig. 6 — mission snapshots with the nominal positions shaded, with and without coordination;
* Fig. 7 — tracking error ‖x_PF,i‖;
* Fig. 8 — pairwise distances against d_safe.

A monitoring run (repeated intercepts, plans that switch) gets the figures of
:mod:`drake_mon.viz.monitoring_figures` instead.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_mon import metrics
from drake_mon.viz import monitoring_figures
from drake_mon.viz.axes import limit_line, log_axis, path_line, plt, tracking_error_axes
from drake_mon.viz.colors import FLEET_COLOR, TARGET_COLOR, pair_style, vehicle_color
from drake_mon.path import TargetModel
from drake_mon.util.files import writing


def fig3_trajectories(log, plan, scenario):
    """Fig. 3: planned trajectories and the target at each intercept instant."""
    times = list(plan.intercept_times)
    fig, axes = plt.subplots(1, len(times), figsize=(4.2 * len(times), 4), squeeze=False)
    model = TargetModel(scenario.target)
    for ax, T in zip(axes[0], times):
        tt = np.linspace(0.0, T, 600)
        p = plan.evaluate(tt)
        path_line(ax, scenario, plan.t_f)
        pt = model.nominal_position(tt)
        ax.plot(pt[:, 0], pt[:, 1], color=TARGET_COLOR, lw=2, label="target (nominal)")
        ax.plot(*pt[-1], "o", color=TARGET_COLOR, ms=8, label="target at t")
        for i in range(plan.n):
            ax.plot(p[i, :, 0], p[i, :, 1], color=vehicle_color(i), lw=1.5,
                    label=f"{scenario.names[i]} (planned)")
            ax.plot(*p[i, -1], "o", color=vehicle_color(i), ms=5)
        ax.set_title(f"t = {T:.0f} s")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="best")
    fig.suptitle("Fig. 3 — nominal trajectories at the intercept instants")
    fig.tight_layout()
    return fig


def fig4_speeds(log, plan, scenario):
    """Fig. 4: speed of target and leader(s) (left) and followers (right): the vehicles'
    applied (air)speed and the plan's, in a steady wind the planned airspeed ‖ṗ − w‖."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    t = log.t
    v_nom, _, _ = plan.flat_outputs(t)
    wind = getattr(scenario, "wind", None)
    if wind is not None and wind.steady() != (0.0, 0.0):  # the planned airspeed ‖ṗ − w‖
        v_nom = np.linalg.norm(plan.evaluate(t, 1) - np.asarray(wind.steady()), axis=-1)
    target_speed = np.linalg.norm(np.gradient(log.target_position, t, axis=0), axis=1)
    left.plot(t, target_speed, color=TARGET_COLOR, label="target")
    left.plot(t, np.full_like(t, scenario.target.nominal_speed), ":", color=TARGET_COLOR,
              label="target (nominal)")
    for i in range(log.n):
        ax = left if i in set(log.leaders.tolist()) else right
        ax.plot(t, log.uav_command[:, i, 0], color=vehicle_color(i), label=scenario.names[i])
        ax.plot(t, v_nom[i], ":", color=vehicle_color(i), label=f"{scenario.names[i]} (nominal)")
    left.set_title("target and leader(s)")
    right.set_title("followers")
    for ax in (left, right):
        ax.set_xlabel("t [s]")
        ax.set_ylabel("speed [m/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle("Fig. 4 — speed profiles")
    fig.tight_layout()
    return fig


def fig5_coordination(log, plan, scenario):
    """Fig. 5: pace γ̇_i and γ̇_d; the timing error to the target, γ_i − γ_t and the leaders'
    γ̂_t − γ_t against the target's true virtual time γ_t(t) = s(t)/v_nom [s] (the virtual
    times themselves lie on one line, 0.01 s apart on a 150-s axis); the coordination error
    max|γ_i − γ_j| [s] and ‖x_TC‖ (35), whose entries are ξ [s] and z [s/s]."""
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.4))
    t = log.t
    model = TargetModel(scenario.target)
    true = model.true.distance(t) / model.nominal.nominal_speed
    b.axhline(0.0, color=TARGET_COLOR, lw=0.8, alpha=0.6)
    for i in range(log.n):
        a.plot(t, log.gamma_dot[:, i], color=vehicle_color(i), label=scenario.names[i])
        b.plot(t, log.gamma[:, i] - true, color=vehicle_color(i),
               label=rf"$\gamma_{i + 1} - \gamma_t$ ({scenario.names[i]})")
    a.plot(t, log.gamma_dot_d, "--", color=FLEET_COLOR, lw=1,
           label=r"$\dot\gamma_d$ (leaders' desired pace)")
    b.plot(t, log.gamma_t - true, "--", color=TARGET_COLOR, lw=0.6, alpha=0.5, zorder=1,
           label=r"$\hat\gamma_t - \gamma_t$ (leaders' measurement)")
    a.set_ylabel(r"pace $\dot\gamma$ [s/s]")
    b.set_ylabel(r"timing error to the target $\gamma - \gamma_t$ [s]")
    err = metrics.coordination_error(log)
    c.plot(t, np.maximum(err, 1e-6), color=FLEET_COLOR,
           label=r"max$_{ij}|\gamma_i-\gamma_j|$ [s]")
    c.plot(t, np.maximum(metrics.x_tc_norm(log), 1e-6), color=FLEET_COLOR, alpha=0.5, ls="--",
           label=r"$\|x_{TC}\|$ (35): entries in s and s/s")
    log_axis(c)
    c.set_ylabel(r"coordination error [s; $\|x_{TC}\|$: s and s/s]")
    for ax, title in zip((a, b, c), ("pace", "virtual time against the target's",
                                     "coordination error")):
        ax.set_title(title)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 5 — time coordination")
    fig.tight_layout()
    return fig


def _snapshot(ax, log, plan, scenario, t_snap, title):
    t = log.t
    k = int(np.argmin(np.abs(t - t_snap)))
    path_line(ax, scenario, t[-1])
    ax.plot(log.target_position[: k + 1, 0], log.target_position[: k + 1, 1],
            color=TARGET_COLOR, lw=2)
    ax.plot(*log.target_position[k], "o", color=TARGET_COLOR, ms=8)
    nominal = plan.evaluate([t[k]])[:, 0]
    for i in range(log.n):
        ax.plot(log.uav_state[: k + 1, i, 0], log.uav_state[: k + 1, i, 1],
                color=vehicle_color(i), lw=1)
        ax.plot(*nominal[i], "o", color=vehicle_color(i), ms=14, alpha=0.25)
        ax.plot(*log.uav_state[k, i, :2], marker=(3, 0, np.degrees(log.uav_state[k, i, 2]) - 90),
                color=vehicle_color(i), ms=9, ls="none")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)


def _snapshot_legend(fig, scenario) -> None:
    """Fig. 6's legend (below the panels): each UAV's colour, what the marks mean."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=vehicle_color(i), marker=(3, 0, -90), ms=8, lw=1,
                      label=f"{name} (triangle: its heading; line: flown)")
               for i, name in enumerate(scenario.names)]
    handles += [Line2D([], [], color="0.5", marker="o", ms=12, alpha=0.3, ls="none",
                       label="nominal position $p_i(t)$ (shaded, vehicle's colour)"),
                Line2D([], [], color=TARGET_COLOR, marker="o", ms=7, lw=2,
                       label="target now and its trail"),
                Line2D([], [], color=TARGET_COLOR, lw=1, alpha=0.35, ls="--",
                       label="target path ahead")]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=8,
               frameon=False)


def fig6_snapshots(log, plan, scenario, log_nominal=None, times=None):
    """Fig. 6: snapshots with nominal positions shaded; second row without coordination.

    Each row is drawn at its own intercept instants (the clock times at which γ_i = iΔ, from
    ``metrics.intercepts``), one column per vehicle, titled with the intercept's outcome: the
    miss distance when it was reached, "not reached" with γ_i at the end of the log when it
    was not (that snapshot is the log's last instant). ``times`` draws both rows at the given
    clock times instead.
    """
    rows = [(log, "with coordination")]
    if log_nominal is not None:
        rows.append((log_nominal, "without coordination"))
    count = len(plan.intercept_times) if times is None else len(times)
    fig, axes = plt.subplots(len(rows), count, figsize=(4.2 * count, 4 * len(rows)),
                             squeeze=False)
    for r, (lg, label) in enumerate(rows):
        if times is None:
            cells = [_intercept_cell(x, i, lg) for i, x in
                     enumerate(metrics.intercepts(lg, plan, scenario))]
        else:
            cells = [(min(T, lg.t[-1]), f"t = {min(T, lg.t[-1]):.1f} s") for T in times]
        for c, (T, what) in enumerate(cells):
            _snapshot(axes[r][c], lg, plan, scenario, T, f"{label}\n{what}")
    fig.suptitle("Fig. 6 — mission snapshots at the intercepts (shaded: nominal positions)")
    rows_of_legend = -(-(scenario.n + 3) // 4)
    fig.tight_layout(rect=(0, 0.035 * rows_of_legend / len(rows), 1, 1))
    _snapshot_legend(fig, scenario)
    return fig


def _intercept_cell(x, i, log):
    """(clock time, title) of the snapshot of intercept record ``x`` of vehicle i."""
    if x["outcome"] == "not reached":
        return float(log.t[-1]), (f"{x['vehicle']} not reached: γ_{i + 1} = "
                                  f"{x['gamma_end']:.1f} s < {x['scheduled_time']:g} s at "
                                  f"t = {log.t[-1]:.1f} s")
    return x["time"], (f"{x['vehicle']} {x['outcome']} at t = {x['time']:.1f} s, "
                       f"{x['miss_distance']:.2f} m")


def fig7_tracking(log, plan, scenario):
    """Fig. 7: ‖x_PF,i(t)‖."""
    fig, ax = plt.subplots(figsize=(6, 4))
    tracking_error_axes(ax, log.t, metrics.tracking_error(log, plan), scenario.names,
                        "Fig. 7 — virtual target tracking error")
    fig.tight_layout()
    return fig


def fig8_separation(log, plan, scenario):
    """Fig. 8: pairwise distances against d_safe."""
    fig, ax = plt.subplots(figsize=(6, 4))
    d, pairs = metrics.pairwise_distances(log)
    for c, (i, j) in enumerate(pairs):
        ax.plot(log.t, d[:, c], lw=1.5, label=f"{scenario.names[i]}–{scenario.names[j]}",
                **pair_style(i, j))
    limit_line(ax, scenario.d_safe, rf"$d_{{safe}}$ = {scenario.d_safe:g} m")
    log_axis(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title("Fig. 8 — inter-vehicle distances")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def titles(fig) -> str:
    """The figure's title and its panels' titles, one per line: the text a PNG keeps as its
    ``Description`` (what a figure says — e.g. each intercept's miss in Fig. 6 — readable
    without the picture, so that a committed figure can be checked against a fresh one)."""
    head = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return "\n".join([head] + [ax.get_title() for ax in fig.axes if ax.get_title()]).strip()


FIGURES = {
    "fig3_trajectories": fig3_trajectories,
    "fig4_speeds": fig4_speeds,
    "fig5_coordination": fig5_coordination,
    "fig7_tracking": fig7_tracking,
    "fig8_separation": fig8_separation,
}


def save_all(directory, log, plan, scenario, log_nominal=None, dpi=110) -> list:
    """Writes every figure as ``directory/<name>.png``; returns the paths."""
    directory = Path(directory)
    paths = []
    items = list(FIGURES.items()) + [("fig6_snapshots", None)]
    if getattr(log, "target_time", None) is not None and scenario.monitoring is not None:
        # plans that switch (drake_mon.replanning): the monitoring figures instead
        items = list(monitoring_figures.FIGURES.items())
    for name, fn in items:
        if fn is None:
            fig = fig6_snapshots(log, plan, scenario, log_nominal)
        else:
            fig = fn(log, plan, scenario)
        path = directory / f"{name}.png"
        with writing(path):
            fig.savefig(path, dpi=dpi, metadata={"Description": titles(fig)})
        plt.close(fig)
        paths.append(path)
    return paths
