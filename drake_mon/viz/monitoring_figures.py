"""The figures of a monitoring run (repeated intercepts, online replanning), from its log.

:func:`drake_mon.viz.figures.save_all` draws these instead of the paper's figures when the log is
a monitoring run's (its plans switch, so the figures that draw one plan do not apply). Every
replan is marked: a light grey vertical line at its switch (or, for a failed replan, a dotted
one at its trigger), its line style (and, in the plane, its marker) telling the trigger
(:data:`drake_mon.viz.colors.TRIGGER_STYLES`), in the legend.

* ``monitoring_overview`` — the whole mission in the plane: the target's path and trail, each
  UAV's flown path, every scheduled intercept (hollow ring: within ε, filled cross: missed)
  and the fleet's positions at each plan switch (a marker per trigger); a vehicle lost
  (scenario ``faults``) is drawn up to its loss and marked there (a black cross), its
  unwatched trail after it faint;
* ``monitoring_timeline`` — (a) each intercept's miss distance against ε; (b) the timing
  error to the target: the leaders' measured virtual time γ̂_t and each vehicle's target
  virtual time τ_i (the plan in force) minus the target's true virtual time T_true (the
  simulation knows the true profile: arc length over the nominal speed), against ±ε / v_nom
  (at the nominal speed, the error that would miss a target the vehicle tracks exactly);
  (c) pace γ̇_i and γ̇_d; (d) the least pairwise distance against d_safe;
* ``fig7_tracking`` — ‖x_PF,i‖ against the reference of the plan in force (log scale, as the
  paper run's Fig. 7).
"""

from __future__ import annotations

import numpy as np

from drake_mon import metrics
from drake_mon.metrics import monitoring
from drake_mon.path import TargetModel
from drake_mon.viz.colors import (FLEET_COLOR, INTERCEPT_MARKERS, REPLAN_COLOR,
                                  TARGET_COLOR as TARGET, TRIGGER_STYLES,
                                  vehicle_color as _color)
from drake_mon.viz.axes import limit_line, log_axis, path_line, plt, tracking_error_axes


def _trigger_style(r: dict) -> tuple[str, dict]:
    """(legend name, style) of replan record ``r``: by its trigger when it switched."""
    if r["outcome"] == "switched":
        return f"plan switch ({r['trigger']})", TRIGGER_STYLES.get(r["trigger"],
                                                                    TRIGGER_STYLES["window"])
    return f"{r['outcome']} replan", TRIGGER_STYLES["failed"]


def _intercept_marker(x: dict) -> dict:
    """Plot keywords of intercept record ``x``'s mark (INTERCEPT_MARKERS by its outcome)."""
    return INTERCEPT_MARKERS["intercepted" if x["outcome"] == "intercepted" else "missed"]


def mark_replans(ax, log, label: bool = True) -> None:
    """Vertical lines at the replans of ``log``: at the switch, in the line style of its
    trigger; a replan that did not switch (failed, skipped) dotted at its trigger time.
    ``label``: name each kind once in the legend."""
    seen = set()
    for r in log.replans or []:
        name, style = _trigger_style(r)
        t = r["switch_time"] if r["outcome"] == "switched" else r["time"]
        ax.axvline(t, color=REPLAN_COLOR, lw=0.9, ls=style["ls"], alpha=0.8, zorder=0,
                   label=name if label and name not in seen else None)
        seen.add(name)


def monitoring_overview(log, plan, scenario):
    fig, ax = plt.subplots(figsize=(11, 6), layout="constrained")
    path_line(ax, scenario, log.t[-1])
    ax.plot(log.target_position[:, 0], log.target_position[:, 1], color=TARGET, lw=2,
            label="target")
    from drake_mon.metrics.faults import lost_times, mark_lost
    lost = lost_times(scenario)
    for i in range(log.n):
        here = log.t < lost.get(i, np.inf)
        ax.plot(log.uav_state[here, i, 0], log.uav_state[here, i, 1], color=_color(i), lw=0.8,
                label=scenario.names[i])
        if i in lost:
            k = int(np.argmax(~here)) if (~here).any() else len(log.t) - 1
            ax.plot(log.uav_state[~here, i, 0], log.uav_state[~here, i, 1], color=_color(i),
                    lw=0.5, alpha=0.25, ls=":")
            ax.plot(*log.uav_state[k, i, :2], "x", color="black", ms=12, mew=2.5, ls="none",
                    label=f"{scenario.names[i]} lost at {lost[i]:g} s")
    seen = set()
    for x in mark_lost(monitoring.intercepts(log, scenario), scenario):
        if x["time"] is None or x["outcome"] == "lost":  # lost with its vehicle: no miss
            continue
        i = scenario.names.index(x.get("assigned") or x["vehicle"])  # who flew it
        k = int(np.argmin(np.abs(log.t - x["time"])))
        hit = x["outcome"] == "intercepted"
        name = ("○ intercept within ε (vehicle's colour)" if hit
                else "✕ intercept missed (vehicle's colour)")
        ax.plot(*log.uav_state[k, i, :2], color=_color(i), ms=10, ls="none",
                label=None if name in seen else name, **_intercept_marker(x))
        seen.add(name)
    for r in log.replans or []:
        if r["outcome"] == "switched":
            name, style = _trigger_style(r)
            k = int(np.argmin(np.abs(log.t - r["switch_time"])))
            on = [i for i in range(log.n) if log.t[k] < lost.get(i, np.inf)]  # not the lost
            ax.plot(log.uav_state[k, on, 0], log.uav_state[k, on, 1], style["marker"], ms=4,
                    mfc="white", mec=FLEET_COLOR, mew=0.8, ls="none",
                    label=None if name in seen else f"fleet at a {name}")
            seen.add(name)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the map
    ax.set_title("monitoring: flown paths, every scheduled intercept, the fleet at each plan "
                 "switch", fontsize=9)
    return fig


def monitoring_timeline(log, plan, scenario):
    fig, axes = plt.subplots(4, 1, figsize=(12, 10), sharex=True, layout="constrained")
    a, b, c, d = axes
    from drake_mon.metrics.faults import present
    _miss_panel(a, log, scenario)
    _timing_panel(b, log, scenario)
    for i in range(log.n):
        c.plot(log.t, log.gamma_dot[:, i], color=_color(i), lw=0.8,
               label=rf"$\dot\gamma_{i + 1}$ ({scenario.names[i]})")
    c.plot(log.t, log.gamma_dot_d, "--", color=FLEET_COLOR, lw=0.8, label=r"$\dot\gamma_d$")
    c.set_ylabel(r"pace $\dot\gamma$ [s/s]")
    dist, pairs = metrics.pairwise_distances(log)
    if scenario.faults:  # a lost vehicle is out of the separation check
        here = present(log, scenario)
        dist = np.where(np.stack([here[:, i] & here[:, j] for i, j in pairs], axis=1), dist,
                        np.inf)
    d.plot(log.t, dist.min(axis=1), color=FLEET_COLOR, lw=0.8, label="least pairwise distance")
    limit_line(d, scenario.d_safe, rf"$d_{{safe}}$ = {scenario.d_safe:g} m")
    log_axis(d)
    d.set_ylabel("distance [m]")
    d.set_xlabel("t [s]")
    for k, ax in enumerate(axes):
        mark_replans(ax, log, label=(k == 0))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0),
                  handlelength=3.5)  # beside the panel, never over a mark
    switches = sum(r["outcome"] == "switched" for r in log.replans or [])
    fig.suptitle(f"{scenario.name}: {switches} plan switches (grey vertical lines, line "
                 "style by trigger)" if log.replans else
                 f"{scenario.name}: no replan (the first plan flown throughout)")
    return fig


def _miss_panel(ax, log, scenario) -> None:
    """(a): each intercept's miss distance (○ within ε, ✕ missed, in the colour of the
    vehicle that flew it) against ε."""
    eps = float(scenario.planner.epsilon)
    flown = set()
    from drake_mon.metrics.faults import mark_lost
    for x in mark_lost(monitoring.intercepts(log, scenario), scenario):
        if x["time"] is None or x["outcome"] == "lost":  # lost with its vehicle: no miss
            continue
        i = scenario.names.index(x.get("assigned") or x["vehicle"])  # who flew it
        flown.add(i)
        ax.plot(x["time"], max(x["miss_distance"], 1e-4), color=_color(i), ls="none",
                ms=7, **_intercept_marker(x))
    for i in sorted(flown):  # one entry per vehicle for its colour
        ax.plot([], [], color=_color(i), lw=3, label=f"{scenario.names[i]}'s intercepts")
    for outcome, name in (("intercepted", "within ε"), ("missed", "missed")):
        ax.plot([], [], color="0.35", ls="none", ms=7, label=name,
                **INTERCEPT_MARKERS[outcome])
    limit_line(ax, eps, f"ε = {eps:g} m (above: missed)")
    log_axis(ax)
    ax.set_ylabel("miss distance [m]")
    ax.set_title("intercept miss distances (○ within ε, ✕ missed)")


def _timing_panel(ax, log, scenario) -> None:
    """(b): the timing error to the target: each vehicle's target virtual time τ_i (the plan
    in force) and the leaders' measured γ̂_t, minus the target's true virtual time
    γ_t(t) = s(t)/v_nom [s] (an error of δ s misses the target by about δ × its speed)."""
    model = TargetModel(scenario.target)
    true = model.true.distance(log.t) / model.nominal.nominal_speed
    ax.axhline(0.0, color=TARGET, lw=0.8, alpha=0.6)
    ax.plot(log.t, log.gamma_t - true, "--", color=TARGET, lw=0.6, alpha=0.5, zorder=1,
            label=r"$\hat\gamma_t - \gamma_t$ (leaders' measurement)")
    for i in range(log.n):
        ax.plot(log.t, log.target_time[:, i] - true, color=_color(i), lw=0.8,
                label=rf"$\tau_{i + 1} - \gamma_t$ ({scenario.names[i]})")
    eps, v_nom = float(scenario.planner.epsilon), float(scenario.target.nominal_speed)
    limit_line(ax, eps / v_nom, rf"$\pm\varepsilon / v_{{nom}}$ = {eps / v_nom:g} s")
    limit_line(ax, -eps / v_nom, None)
    ax.set_ylabel("timing error to the\ntarget's virtual time [s]")


def fig7_tracking(log, plan, scenario):
    fig, ax = plt.subplots(figsize=(8, 4))
    switches = bool(log.replans)
    tracking_error_axes(ax, log.t, monitoring.tracking_error(log), scenario.names,
                        "Fig. 7 — tracking error against the plan in force"
                        + (" (grey lines: plan switches)" if switches else ""), lw=0.8)
    mark_replans(ax, log)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    fig.tight_layout()
    return fig


FIGURES = {"monitoring_overview": monitoring_overview,
           "monitoring_timeline": monitoring_timeline,
           "fig7_tracking": fig7_tracking}
