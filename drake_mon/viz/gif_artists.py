"""The artists of the GIF (:func:`drake_mon.viz.animate.render_gif`): its two panels (the whole
scene and the close-up that follows the target), each panel's layer of artists (road, plans,
links, target, each UAV's trail, footprint, nominal position and body, intercept marks, plan
switches), the legend below them, the background rendered once, and each frame's moves.
Positions in metres, headings in radians."""

from __future__ import annotations

import numpy as np

from drake_mon.viz.colors import INTERCEPT_MARKERS, LINK_COLOR, TARGET_COLOR, vehicle_color
from drake_mon.viz.scene import sample_indices


def triangle(x, y, psi, length):
    """Vertices (3, 2) of a heading glyph centred at (x, y) pointing along ψ."""
    local = np.array([[0.6, 0.0], [-0.4, 0.35], [-0.4, -0.35]]) * length
    c, s = np.cos(psi), np.sin(psi)
    return local @ np.array([[c, s], [-s, c]]) + [x, y]


def background_artist(rgba):
    """An artist that copies a pre-rendered RGBA image (the figure's size) onto the canvas."""
    from matplotlib.artist import Artist

    class Background(Artist):
        def draw(self, renderer):
            gc = renderer.new_gc()
            renderer.draw_image(gc, 0, 0, rgba)
            gc.restore()

    art = Background()
    art.set_zorder(-100)
    return art


def marked_spots(log, records, owner, switch_at):
    """Where each intercept is marked (the owner's position at its time, None when never
    reached) and where the fleet was at each plan switch ((n·switches, 2))."""
    xy = log.uav_state[:, :, :2]
    spots = ([xy[sample_indices(log, [x["time"]])[0], owner[r]] if x["time"] is not None
              else None for r, x in enumerate(records)] if records is not None else [])
    switch_xy = (xy[sample_indices(log, switch_at)].reshape(-1, 2) if len(switch_at)
                 else np.zeros((0, 2)))
    return spots, switch_xy


def move_vehicles(layer, log, k: int, nominal, footprint_radius: float) -> None:
    """One panel's vehicles at log sample k: trails, bodies, footprints (brighter while the
    target is inside) and the nominal positions' shades (``nominal`` (n, 2) or None)."""
    xy = log.uav_state[:, :, :2]
    psi = log.uav_state[:, :, 2]
    target = log.target_position
    g = layer["glyph"]
    for i in range(xy.shape[1]):
        layer["trails"][i].set_data(xy[:k + 1, i, 0], xy[:k + 1, i, 1])
        layer["bodies"][i].set_xy(triangle(xy[k, i, 0], xy[k, i, 1], psi[k, i], g))
        fp = layer["footprints"][i]
        fp.center = (xy[k, i, 0], xy[k, i, 1])
        inside = np.hypot(*(target[k] - xy[k, i])) <= footprint_radius
        fp.set_alpha(0.55 if inside else 0.18)
        if nominal is not None:
            layer["shades"][i].center = (nominal[i, 0], nominal[i, 1])


def gif_axes(fig, data, bounds, half: float):
    """The overview (the whole scene, axes in m) and the close-up (2·half m wide, with a
    scale bar) of the GIF, and its title; returns (overview, close)."""
    xmin, xmax, ymin, ymax = bounds
    overview = fig.add_axes([0.065, 0.2, 0.56, 0.69])  # the legend goes below
    close = fig.add_axes([0.645, 0.2, 0.345, 0.69])
    overview.set_xlim(xmin, xmax)
    overview.set_ylim(ymin, ymax)
    overview.set_aspect("equal", adjustable="box")
    overview.set_xlabel("x [m]", fontsize=9, labelpad=1)
    overview.set_ylabel("y [m]", fontsize=9, labelpad=1)
    overview.tick_params(labelsize=8, pad=1)
    overview.grid(True, color="0.9", lw=0.6)
    close.set_aspect("equal", adjustable="box")
    close.set_xticks([])
    close.set_yticks([])
    close.set_title(f"close-up on the target, {2 * half:.0f} m wide",
                    fontsize=8.5, pad=2)
    bar = 10.0 ** np.floor(np.log10(half))
    close.plot([0.05, 0.05 + bar / (2 * half)], [0.04, 0.04], color="k", lw=2,
               transform=close.transAxes)
    close.text(0.05, 0.06, f"{bar:g} m", fontsize=8, transform=close.transAxes)
    title = data.scenario.name if data.scenario is not None else "mission"
    fig.text(0.065, 0.96, title, fontsize=10, weight="bold", va="center")
    return overview, close


def gif_layer(ax, data, is_overview: bool, glyph: float, path_pts, dense, nominal, records,
               footprint_radius: float, dynamic: list, owner=()) -> dict:
    """One panel's artists: road, plans and intercept points (fixed in the overview, moving
    with the close-up), links, the target and its trail, each UAV's trail, footprint,
    nominal position and body, the intercept marks. Appends what moves to ``dynamic``;
    returns the artists by name."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle, Polygon

    n = data.n
    layer = {"glyph": glyph}
    # The overview's fixed lines go into the background; the close-up moves.
    fixed = []
    if path_pts is not None:
        fixed += ax.plot(path_pts[:, 0], path_pts[:, 1], color="0.6", lw=2.5, alpha=0.5,
                         solid_capstyle="round", zorder=1)
    if dense is not None:
        for i in range(n):
            fixed += ax.plot(dense[i, :, 0], dense[i, :, 1], ls=":", lw=0.8,
                             color=vehicle_color(i), alpha=0.7, zorder=1)
        fixed.append(ax.scatter(data.plan.target_at_intercepts[:, 0],
                                data.plan.target_at_intercepts[:, 1], s=22, zorder=2,
                                **ROAD_MARK))
    if not is_overview:
        dynamic += fixed
    links = LineCollection([], colors=LINK_COLOR, linestyles="--", linewidths=1.0,
                           alpha=0.9, zorder=3)
    ax.add_collection(links)
    layer["links"] = links
    layer["target_trail"], = ax.plot([], [], color=TARGET_COLOR, lw=1.0, alpha=0.6,
                                     zorder=4)
    layer["target"], = ax.plot([], [], marker="*", ms=11 if is_overview else 13,
                               color=TARGET_COLOR, mec="k", mew=0.5, ls="none", zorder=8,
                               label="target")  # the same marks as the overview's legend
    layer["trails"], layer["bodies"], layer["footprints"], layer["shades"] = [], [], [], []
    for i in range(n):
        c = vehicle_color(i)
        layer["trails"].append(ax.plot([], [], color=c, lw=1.0, zorder=4)[0])
        fp = Circle((0.0, 0.0), footprint_radius, facecolor=c, edgecolor=c, alpha=0.25,
                    lw=0.8, zorder=5)
        ax.add_patch(fp)
        layer["footprints"].append(fp)
        if nominal is not None:
            sh = Circle((0.0, 0.0), 0.4 * glyph, facecolor=c, edgecolor="none",
                        alpha=0.35, zorder=5)
            ax.add_patch(sh)
            layer["shades"].append(sh)
        body = Polygon(np.zeros((3, 2)), closed=True, facecolor=c, edgecolor="k",
                       lw=0.6, zorder=7)
        ax.add_patch(body)
        layer["bodies"].append(body)
    layer["intercepts"] = []
    for r in range(len(records) if records is not None else 0):  # owner[r]: its vehicle
        style = INTERCEPT_MARKERS["intercepted" if records[r]["outcome"] == "intercepted"
                                  else "missed"]
        layer["intercepts"].append(ax.plot(
            [], [], ls="none", ms=9 if is_overview else 12, color=vehicle_color(owner[r]),
            zorder=9, **style)[0])
    # Plan switches (monitoring): the fleet's positions at each switch, from then on.
    layer["switches"], = ax.plot([], [], ls="none", ms=3, color="0.25", zorder=6,
                                 **SWITCH_MARK)
    dynamic += [links, layer["target_trail"], layer["target"]] + layer["trails"] + \
        layer["footprints"] + layer["shades"] + layer["bodies"] + layer["intercepts"] + \
        [layer["switches"]]
    return layer


ROAD_MARK = {"marker": "x", "color": "0.35", "lw": 1.0}
"""Where the plan puts the target at each intercept instant (on the road)."""
SWITCH_MARK = {"marker": "D"}
"""The fleet's positions at a plan switch (a monitoring run)."""


def gif_legend(fig, data, nominal: bool, footprint_radius: float, planned: bool,
                records, switches: bool) -> None:
    """The legend below both panels: target, each vehicle (leaders marked), link, nominal
    position, planned path and the target at the planned intercepts (with a plan), the
    intercept marks (ring: within ε, filled cross: missed), the fleet at a plan switch
    (monitoring), footprint — every mark the panels draw."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon

    n = data.n
    legend = [Line2D([], [], marker="*", ms=9, color=TARGET_COLOR, mec="k", mew=0.5, ls="none",
                     label="target")]
    for i in range(n):
        legend.append(Polygon(np.zeros((3, 2)), facecolor=vehicle_color(i), edgecolor="k",
                              lw=0.6, label=data.name(i)
                              + (" (leader)" if data.is_leader(i) else "")))
    legend.append(Line2D([], [], color=LINK_COLOR, ls="--", lw=1.0, label="working link"))
    if nominal:
        legend.append(Circle((0, 0), 1, facecolor="0.5", alpha=0.35, edgecolor="none",
                             label="nominal $p_i(t)$"))
    if planned:
        legend.append(Line2D([], [], color="0.4", ls=":", lw=0.8, label="planned path"))
        legend.append(Line2D([], [], ls="none", ms=6, label="target at a planned intercept",
                             **ROAD_MARK))
    outcomes = {x["outcome"] for x in records or []}
    for outcome, label in (("intercepted", "intercept within ε"), ("missed", "missed")):
        if outcome in outcomes:
            legend.append(Line2D([], [], ls="none", ms=8, color="0.35", label=label,
                                 **INTERCEPT_MARKERS[outcome]))
    if switches:
        legend.append(Line2D([], [], ls="none", ms=4, color="0.25", label="fleet at a plan "
                             "switch", **SWITCH_MARK))
    legend.append(Circle((0, 0), 1, facecolor="0.5", alpha=0.25, edgecolor="0.5",
                         label=f"footprint r = {footprint_radius:g} m"))
    fig.legend(handles=legend, loc="lower center", bbox_to_anchor=(0.5, 0.0),
               ncol=min(len(legend), 6), fontsize=8, frameon=False, handlelength=1.6,
               borderpad=0.3, labelspacing=0.3, columnspacing=1.2)


def freeze_background(fig, canvas, dynamic: list, keep) -> None:
    """Renders everything but ``dynamic`` once, hides it and puts the picture behind the
    figure: each frame then draws only what moves (``keep``: texts that change)."""
    for a in dynamic:
        a.set_visible(False)
    canvas.draw()
    background = np.asarray(canvas.buffer_rgba()).copy()
    for a in list(fig.texts) + list(fig.axes):
        if a not in keep:
            for child in (a.get_children() if hasattr(a, "get_children") else []):
                if child not in dynamic:
                    child.set_visible(False)
    for t_ in fig.texts:
        if t_ not in keep:
            t_.set_visible(False)
    fig.patch.set_visible(False)
    fig.add_artist(background_artist(background[::-1].copy()))
    for a in dynamic:
        a.set_visible(True)
