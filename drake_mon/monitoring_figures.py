"""The figures of a monitoring run (repeated intercepts, online replanning), from its log.

:func:`drake_mon.figures.save_all` draws these instead of the paper's figures when the log is
a monitoring run's (its plans switch, so the figures that draw one plan do not apply). Every
replan is marked: a vertical line at its switch (or, for a failed replan, a dotted grey line
at its trigger), coloured by its trigger.

* ``monitoring_overview`` — the whole mission in the plane: the target's path and trail, each
  UAV's flown path, every scheduled intercept (ring: within ε, cross: missed) and the fleet's
  positions at each plan switch (diamonds);
* ``monitoring_timeline`` — (a) each intercept's miss distance against ε; (b) the target's
  virtual time as the leaders measure it and each vehicle's target virtual time τ_i (the plan
  in force); (c) pace γ̇_i and γ̇_d; (d) the least pairwise distance against d_safe;
* ``fig7_tracking`` — ‖x_PF,i‖ against the reference of the plan in force.
"""

from __future__ import annotations

import numpy as np

from drake_mon import metrics, replanning
from drake_mon.colors import TARGET_COLOR as TARGET, vehicle_color as _color
from drake_mon.figures import _path_line, plt, tracking_error_axes

TRIGGER_COLORS = {"window": "tab:gray", "saturation": "tab:orange", "gamma_error": "tab:red"}


def mark_replans(ax, log, label: bool = False) -> None:
    """Vertical lines at the replans of ``log`` (switch: solid, failed: dotted)."""
    seen = set()
    for r in log.replans or []:
        c = TRIGGER_COLORS.get(r["trigger"], "k")
        switched = r["outcome"] == "switched"
        t = r["switch_time"] if switched else r["time"]
        name = f"replan ({r['trigger']})" if switched else "failed replan"
        ax.axvline(t, color=c if switched else "0.6", lw=0.8, ls="-" if switched else ":",
                   alpha=0.7, label=name if label and name not in seen else None)
        seen.add(name)


def monitoring_overview(log, plan, scenario):
    fig, ax = plt.subplots(figsize=(9, 6))
    _path_line(ax, scenario, log.t[-1])
    ax.plot(log.target_position[:, 0], log.target_position[:, 1], color=TARGET, lw=2,
            label="target")
    for i in range(log.n):
        ax.plot(log.uav_state[:, i, 0], log.uav_state[:, i, 1], color=_color(i), lw=0.8,
                label=scenario.names[i])
    for x in replanning.intercepts(log, scenario):
        if x["time"] is None:
            continue
        i = scenario.names.index(x["vehicle"])
        k = int(np.argmin(np.abs(log.t - x["time"])))
        ax.plot(*log.uav_state[k, i, :2], "o" if x["outcome"] == "intercepted" else "X",
                mfc="none", mec=_color(i), ms=10, mew=1.5)
    for r in log.replans or []:
        if r["outcome"] == "switched":
            k = int(np.argmin(np.abs(log.t - r["switch_time"])))
            ax.plot(log.uav_state[k, :, 0], log.uav_state[k, :, 1], "D", ms=3,
                    color=TRIGGER_COLORS.get(r["trigger"], "k"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("monitoring: flown paths, intercepts (○ within ε, ✕ missed), "
                 "fleet at each plan switch (◆)", fontsize=9)
    fig.tight_layout()
    return fig


def monitoring_timeline(log, plan, scenario):
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    a, b, c, d = axes
    eps = float(scenario.planner.epsilon)
    for x in replanning.intercepts(log, scenario):
        if x["time"] is None:
            continue
        i = scenario.names.index(x["vehicle"])
        a.semilogy(x["time"], max(x["miss_distance"], 1e-4), "o" if x["outcome"] ==
                   "intercepted" else "X", color=_color(i))
    a.axhline(eps, color=TARGET, lw=1.5, label="ε")
    a.set_ylabel("miss [m]")
    a.set_title("intercept miss distances (each vehicle's colour)")
    b.plot(log.t, log.gamma_t, "--", color=TARGET, lw=1, label=r"$\hat\gamma_t$ (leaders)")
    for i in range(log.n):
        b.plot(log.t, log.target_time[:, i], color=_color(i), lw=0.8,
               label=rf"$\tau_{i + 1}$ ({scenario.names[i]})")
    b.set_ylabel("target virtual time [s]")
    for i in range(log.n):
        c.plot(log.t, log.gamma_dot[:, i], color=_color(i), lw=0.8)
    c.plot(log.t, log.gamma_dot_d, "k--", lw=0.8, label=r"$\dot\gamma_d$")
    c.set_ylabel(r"$\dot\gamma$")
    dist, _ = metrics.pairwise_distances(log)
    d.semilogy(log.t, dist.min(axis=1), "k", lw=0.8, label="least pairwise distance")
    d.axhline(scenario.d_safe, color=TARGET, lw=1.5, label=r"$d_{safe}$")
    d.set_ylabel("distance [m]")
    d.set_xlabel("t [s]")
    for k, ax in enumerate(axes):
        mark_replans(ax, log, label=(k == 0))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"{scenario.name}: {len([r for r in log.replans or [] if r['outcome'] == 'switched'])} "
                 "plan switches (vertical lines, by trigger)")
    fig.tight_layout()
    return fig


def fig7_tracking(log, plan, scenario):
    fig, ax = plt.subplots(figsize=(8, 4))
    tracking_error_axes(ax, log.t, replanning.tracking_error(log), scenario.names,
                        "tracking error against the plan in force (lines: plan switches)",
                        lw=0.8)
    mark_replans(ax, log)
    ax.set_yscale("log")
    fig.tight_layout()
    return fig


FIGURES = {"monitoring_overview": monitoring_overview,
           "monitoring_timeline": monitoring_timeline,
           "fig7_tracking": fig7_tracking}
