"""The mission as a moving picture: ``mission.gif`` (matplotlib) and ``mission.html`` (Meshcat).

Everything is drawn from the files of a run alone: ``DIR/mission.npz`` (the
:class:`~drake_mon.mission.log.MissionLog`), and, when they are there, ``DIR/mission.json`` (its
``"scenario"`` gives the vehicle names and the target's known path) and ``DIR/plan.npz`` or the
plan that mission.json's ``"plan"`` names (the nominal positions p_i(t)). Without the sidecars
the picture loses the names, the path and the nominal positions, nothing else.

The GIF (:func:`render_gif`) is a matplotlib ``FuncAnimation`` saved with the Pillow writer (no
ffmpeg). Each frame shows at clock time t:

- the target (red star) on its known path (grey), with its trail;
- each UAV as a triangle pointing along its heading ψ_i, with its flown trail and its sensor
  footprint, a circle of radius :data:`FOOTPRINT_RADIUS` on the ground, filled while the target
  is inside it;
- the nominal position p_i(t) of the plan at the same clock time, a shaded disc of the UAV's
  colour (the gap to the triangle is the coordination plus tracking error), and the planned
  paths as faint dotted lines;
- the network links that work at t (``graph_adjacency`` in force), as dashed dark lines;
- a clock: t, the leaders' estimate γ_t and the coordination error max|γ_i − γ_j|;
- with the plan and the scenario, each vehicle's intercept (``metrics.intercepts``): from the
  instant γ_i = iΔ on, a ring (intercepted) or a cross (missed) where the UAV was, and a line
  of outcomes above the scene — the miss distance once an intercept is reached, "not reached"
  on the last frame for one whose virtual time never got there (no miss distance).

A monitoring run (``monitoring`` section, :mod:`drake_mon.mission.replanning`) draws every scheduled
intercept (ring or cross, in the vehicle's colour), the shaded disc at the reference of the
plan in force, the fleet's positions at each plan switch (small dark diamonds, from the switch
on) and "replan k (trigger)" beside the intercept count for 5 s after each switch.

The HTML replay (:mod:`drake_mon.viz.replay`) is the same scene in 3-D in Drake's Meshcat.

Sensor footprint: the paper gives no sensor model. The footprint is drawn as a disc of radius
``FOOTPRINT_RADIUS`` = 3 m under each UAV (chosen: a downward-looking camera with a 90° field of
view at 3 m of altitude, in the scaled-down scene of ``diagrams/paper_3uav.yaml``); the
monitoring condition of Eq. 2, the plan's ε (0.5 m there), is the smaller circle the target must
enter at the vehicle's intercept time. Pass ``footprint_radius=`` to draw another.
"""

from __future__ import annotations

import dataclasses
import time as _time
from pathlib import Path

import numpy as np

from drake_mon.util import progress
from drake_mon.viz.colors import INTERCEPT_MARKERS, LINK_COLOR, TARGET_COLOR, vehicle_color
from drake_mon.util.files import atomic_file
from drake_mon.metrics import coordination_error
from drake_mon.mission.log import MissionLog
from drake_mon.viz.replay import REPLAY_FPS, render_html
from drake_mon.viz.scene import (FOOTPRINT_RADIUS, MissionFiles, as_mission, sample_indices,
                             scene_bounds)

MAX_FRAMES = 151
"""Default GIF frame count: one frame per second of mission time, at most this many."""

GIF_FPS = 10
"""Default GIF playback rate [frames/s]: 10 mission seconds per second of GIF by default."""

def frame_times(log: MissionLog, frames: int | None = None) -> np.ndarray:
    """Clock times of the GIF's frames: ``frames`` evenly spaced over the log (default: one per
    mission second, at most :data:`MAX_FRAMES`)."""
    t0, t1 = float(log.t[0]), float(log.t[-1])
    if frames is None:
        frames = int(np.clip(round(t1 - t0) + 1, 2, MAX_FRAMES))
    if frames < 1:
        raise ValueError("frames must be ≥ 1")
    return np.linspace(t0, t1, int(frames))


def _triangle(x, y, psi, length):
    """Vertices (3, 2) of a heading glyph centred at (x, y) pointing along ψ."""
    local = np.array([[0.6, 0.0], [-0.4, 0.35], [-0.4, -0.35]]) * length
    c, s = np.cos(psi), np.sin(psi)
    return local @ np.array([[c, s], [-s, c]]) + [x, y]


def _canvas_pillow_writer(fps, palette_frames: int = 8):
    """matplotlib's PillowWriter, with two changes that make it several times faster and its
    GIFs smaller: each frame is taken from the canvas that FuncAnimation has just drawn (the
    stock writer draws the whole figure a second time through savefig), and all frames share
    one palette (the fast-octree quantization of a few frames spread over the animation) in
    place of a median-cut quantization of every frame."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class CanvasPillowWriter(PillowWriter):
        def grab_frame(self, **savefig_kwargs):
            buf = np.asarray(self.fig.canvas.buffer_rgba())
            if tuple(buf.shape[1::-1]) != tuple(self.frame_size):
                return super().grab_frame(**savefig_kwargs)
            self._frames.append(Image.fromarray(np.ascontiguousarray(buf[..., :3])))

        def finish(self):
            frames = [f.convert("RGB") for f in self._frames]
            pick = np.unique(np.linspace(0, len(frames) - 1,
                                         min(palette_frames, len(frames))).astype(int))
            w, h = frames[0].size
            mosaic = Image.new("RGB", (w, h * len(pick)))
            for row, i in enumerate(pick):
                mosaic.paste(frames[i], (0, h * row))
            palette = mosaic.quantize(255, method=Image.Quantize.FASTOCTREE)
            self._frames = [f.quantize(palette=palette, dither=Image.Dither.NONE)
                            for f in frames]
            super().finish()

    return CanvasPillowWriter(fps=fps)


def _background_artist(rgba):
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


def zoom_window(data: MissionFiles, times, footprint_radius: float = FOOTPRINT_RADIUS):
    """Centres (len(times), 2) and the half-width [m] of the GIF's close-up, which follows the
    target: 8 % of the scene's size each side (at least 4 footprint radii), so that each
    fly-over is seen at a scale where the footprints, d_safe and the heading show."""
    idx = sample_indices(data.log, times)
    centers = data.log.target_position[idx]
    xmin, xmax, ymin, ymax = scene_bounds(data)
    half = max(4.0 * footprint_radius, 0.08 * max(xmax - xmin, ymax - ymin))
    return centers, float(half)


def _marked_spots(log, records, owner, switch_at):
    """Where each intercept is marked (the owner's position at its time, None when never
    reached) and where the fleet was at each plan switch ((n·switches, 2))."""
    xy = log.uav_state[:, :, :2]
    spots = ([xy[sample_indices(log, [x["time"]])[0], owner[r]] if x["time"] is not None
              else None for r, x in enumerate(records)] if records is not None else [])
    switch_xy = (xy[sample_indices(log, switch_at)].reshape(-1, 2) if len(switch_at)
                 else np.zeros((0, 2)))
    return spots, switch_xy


def _move_vehicles(layer, log, k: int, nominal, footprint_radius: float) -> None:
    """One panel's vehicles at log sample k: trails, bodies, footprints (brighter while the
    target is inside) and the nominal positions' shades (``nominal`` (n, 2) or None)."""
    xy = log.uav_state[:, :, :2]
    psi = log.uav_state[:, :, 2]
    target = log.target_position
    g = layer["glyph"]
    for i in range(xy.shape[1]):
        layer["trails"][i].set_data(xy[:k + 1, i, 0], xy[:k + 1, i, 1])
        layer["bodies"][i].set_xy(_triangle(xy[k, i, 0], xy[k, i, 1], psi[k, i], g))
        fp = layer["footprints"][i]
        fp.center = (xy[k, i, 0], xy[k, i, 1])
        inside = np.hypot(*(target[k] - xy[k, i])) <= footprint_radius
        fp.set_alpha(0.55 if inside else 0.18)
        if nominal is not None:
            layer["shades"][i].center = (nominal[i, 0], nominal[i, 1])


def render_gif(mission, path, *, frames: int | None = None, fps: int = GIF_FPS,
               dpi: int = 100, size=(8.8, 4.6), footprint_radius: float = FOOTPRINT_RADIUS,
               scenario=None, plan=None, on_frame=None) -> Path:
    """Writes the animation of a mission to ``path`` (a GIF, atomically); returns the path.

    ``mission``: DIR, DIR/mission.npz, a :class:`~drake_mon.viz.scene.MissionFiles` or a MissionLog (then pass
    ``scenario`` and ``plan`` for names, path and nominal positions). ``frames`` frames
    (default :func:`frame_times`) at ``fps`` frames per second, ``size`` inches at ``dpi``
    (880 × 460 px by default). Left: the whole scene; right: a close-up that follows the
    target; below both, the legend of every mark. What changes from frame to frame is drawn over a background rendered once.
    ``on_frame(i, n)`` is called after frame i of n is drawn (progress).
    """
    from matplotlib.animation import FuncAnimation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    data = as_mission(mission, scenario, plan)
    log = data.log
    n = data.n
    times = frame_times(log, frames)
    idx = sample_indices(log, times)
    nominal = data.nominal_positions(times)
    adjacency = data.adjacency_at(times)
    err = coordination_error(data.log)
    xy = log.uav_state[:, :, :2]
    target = log.target_position
    xmin, xmax, ymin, ymax = scene_bounds(data)
    centers, half = zoom_window(data, times, footprint_radius)
    path_pts = data.path_points()
    dense = (data.plan.evaluate(np.linspace(0.0, data.plan.t_f, 400))
             if data.plan is not None and not data.monitoring else None)
    records = data.intercepts()
    owner = ([data.names.index(x.get("assigned") or x["vehicle"])  # who flew it
              if (x.get("assigned") or x["vehicle"]) in data.names else 0
              for x in records] if records is not None else [])
    switches = [r for r in (data.replans or []) if r.get("outcome") == "switched"]
    switch_at = np.array([r["switch_time"] for r in switches], float)

    # Add the figure: the overview on the left, the close-up on the right, the title.
    fig = Figure(figsize=size, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    overview, close = _gif_axes(fig, data, (xmin, xmax, ymin, ymax), half)

    # Add the artists of each panel (what moves is collected in ``dynamic``).
    dynamic, layers = [], []
    for ax, is_overview in ((overview, True), (close, False)):
        glyph = (0.03 * max(xmax - xmin, ymax - ymin)) if is_overview else 0.08 * half
        layers.append(_gif_layer(ax, data, is_overview, glyph, path_pts, dense, nominal,
                                 records, footprint_radius, dynamic, owner))

    # Add the legend, the clock and the status line.
    _gif_legend(fig, data, nominal is not None, footprint_radius, dense is not None,
                records, bool(switches))
    clock = fig.text(0.99, 0.96, "", fontsize=9.5, ha="right", va="center",
                     family="monospace")
    dynamic.append(clock)
    status = fig.text(0.065, 0.915, "", fontsize=8, va="center")
    dynamic.append(status)
    spots, switch_xy = _marked_spots(log, records, owner, switch_at)

    # Render the background once: everything that does not change (with the close-up's
    # limits of a frame, so that its box has its final shape).
    close.set_xlim(centers[0, 0] - half, centers[0, 0] + half)
    close.set_ylim(centers[0, 1] - half, centers[0, 1] + half)
    _freeze_background(fig, canvas, dynamic, keep=(clock, status))

    # Draw each frame over it.
    def update(f):
        k = idx[f]
        A = np.triu(adjacency[f], 1)
        ii, jj = np.nonzero(A)
        m = int(np.searchsorted(switch_at, times[f], side="right")) * n
        for layer in layers:
            _move_vehicles(layer, log, k, nominal[:, f] if nominal is not None else None,
                           footprint_radius)
            layer["links"].set_segments([[xy[k, a], xy[k, b]] for a, b in zip(ii, jj)])
            layer["target_trail"].set_data(target[:k + 1, 0], target[:k + 1, 1])
            layer["target"].set_data([target[k, 0]], [target[k, 1]])
            for r, spot in enumerate(spots):
                shown = spot is not None and times[f] >= records[r]["time"]
                layer["intercepts"][r].set_data(*(([spot[0]], [spot[1]]) if shown
                                                  else ([], [])))
            layer["switches"].set_data(switch_xy[:m, 0], switch_xy[:m, 1])
        close.set_xlim(centers[f, 0] - half, centers[f, 0] + half)
        close.set_ylim(centers[f, 1] - half, centers[f, 1] + half)
        clock.set_text(f"t = {log.t[k]:6.1f} s   γ_t = {log.gamma_t[k]:6.1f} s   "
                       f"max|γi − γj| = {err[k]:5.2f} s")
        if records is not None:
            status.set_text(intercept_status(records, times[f], float(log.t[-1]))
                            + replan_status(switches, times[f]))
        return []

    anim = FuncAnimation(fig, update, frames=len(times), blit=False, repeat=False,
                         cache_frame_data=False)
    final = Path(path)
    with atomic_file(final) as tmp:
        anim.save(str(tmp), writer=_canvas_pillow_writer(fps), dpi=dpi,
                  progress_callback=on_frame)
    return final


def _gif_axes(fig, data, bounds, half: float):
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


def _gif_layer(ax, data, is_overview: bool, glyph: float, path_pts, dense, nominal, records,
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


def _gif_legend(fig, data, nominal: bool, footprint_radius: float, planned: bool,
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


def _freeze_background(fig, canvas, dynamic: list, keep) -> None:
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
    fig.add_artist(_background_artist(background[::-1].copy()))
    for a in dynamic:
        a.set_visible(True)


def replan_status(switches, t: float, shown: float = 5.0) -> str:
    """'  ·  replan 4 (gamma_error) at t = 206.9 s' for ``shown`` seconds after each plan
    switch of a monitoring run, else ''."""
    recent = [r for r in switches if r["switch_time"] <= t < r["switch_time"] + shown]
    if not recent:
        return ""
    r = recent[-1]
    return (f"   |   replan {switches.index(r) + 1} ({r['trigger']}) at "
            f"t = {r['switch_time']:.1f} s")


def intercept_status(records, t: float, t_end: float) -> str:
    """The line of intercept outcomes at clock time t: the miss distance of each intercept
    reached by then ("missed" when beyond ε), "not reached" from the end of the log on for
    one that never was, "…" for one still to come. A monitoring run's many intercepts are
    counted instead, with the latest one reached."""
    if records and "index" in records[0]:
        reached = sorted((x for x in records if x["time"] is not None and t >= x["time"]),
                         key=lambda x: x["time"])
        within = sum(x["outcome"] == "intercepted" for x in reached)
        line = f"intercepts: {within}/{len(reached)} within ε of {len(records)}"
        if reached:
            x = reached[-1]
            line += f", last {x['vehicle']} #{x['index'] + 1} {x['miss_distance']:.2f} m"
        return line
    parts = []
    for x in records:
        name = x["vehicle"]
        if x["outcome"] == "not reached":
            parts.append(f"{name} not reached" if t >= t_end else f"{name} …")
        elif t >= x["time"]:
            missed = "missed " if x["outcome"] == "missed" else ""
            parts.append(f"{name} {missed}{x['miss_distance']:.2f} m")
        else:
            parts.append(f"{name} …")
    return "intercepts: " + " · ".join(parts)


@dataclasses.dataclass
class AnimationResult:
    gif: Path | None
    html: Path | None
    gif_seconds: float
    html_seconds: float
    frames: int
    notes: list


def animate(mission, out_dir=None, *, gif: bool = True, html: bool = True,
            frames: int | None = None, fps: int = GIF_FPS, replay_fps: float | None = None,
            footprint_radius: float = FOOTPRINT_RADIUS) -> AnimationResult:
    """Writes ``mission.gif`` and ``mission.html`` for a mission into ``out_dir`` (default: the
    log's folder) and returns their paths and render times."""
    data = as_mission(mission)
    out = Path(out_dir) if out_dir is not None else data.directory
    if out is None:
        raise ValueError("out_dir is required for a mission that was not read from a file")
    gif_path = html_path = None
    t_gif = t_html = 0.0
    count = len(frame_times(data.log, frames))
    # The bar counts the GIF's frames, then the replay as one more step.
    with progress.Bar(count * gif + html, "animate: mission.gif", unit="frame",
                      leave=False) as bar:
        if gif:
            start = _time.perf_counter()
            gif_path = render_gif(data, out / "mission.gif", frames=frames, fps=fps,
                                  footprint_radius=footprint_radius,
                                  on_frame=lambda i, n: bar.update(1))
            t_gif = _time.perf_counter() - start
        if html:
            bar.describe("animate: mission.html")
            start = _time.perf_counter()
            html_path = render_html(data, out / "mission.html",
                                    fps=REPLAY_FPS if replay_fps is None else replay_fps,
                                    footprint_radius=footprint_radius)
            t_html = _time.perf_counter() - start
            bar.update(1)
    return AnimationResult(gif_path, html_path, t_gif, t_html, count, list(data.notes))
