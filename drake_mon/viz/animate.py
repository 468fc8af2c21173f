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

A monitoring run (``monitoring`` section, :mod:`drake_mon.replanning`) draws every scheduled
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
from types import SimpleNamespace

import numpy as np

from drake_mon.util import progress
from drake_mon.util.files import atomic_file
from drake_mon.metrics import coordination_error
from drake_mon.mission.log import MissionLog
from drake_mon.viz.replay import REPLAY_FPS, render_html
from drake_mon.viz.gif_artists import (freeze_background, gif_axes, gif_layer, gif_legend,
                                       marked_spots, move_vehicles)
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


def zoom_window(data: MissionFiles, times, footprint_radius: float = FOOTPRINT_RADIUS):
    """Centres (len(times), 2) and the half-width [m] of the GIF's close-up, which follows the
    target: 8 % of the scene's size each side (at least 4 footprint radii), so that each
    fly-over is seen at a scale where the footprints, d_safe and the heading show."""
    idx = sample_indices(data.log, times)
    centers = data.log.target_position[idx]
    xmin, xmax, ymin, ymax = scene_bounds(data)
    half = max(4.0 * footprint_radius, 0.08 * max(xmax - xmin, ymax - ymin))
    return centers, float(half)


def render_gif(mission, path, *, frames: int | None = None, fps: int = GIF_FPS,
               dpi: int = 100, size=(8.8, 4.6), footprint_radius: float = FOOTPRINT_RADIUS,
               scenario=None, plan=None, on_frame=None) -> Path:
    """Writes the animation of a mission to ``path`` (a GIF, atomically); returns the path.

    ``mission``: DIR, DIR/mission.npz, a :class:`~drake_mon.viz.scene.MissionFiles` or a
    MissionLog (then pass ``scenario`` and ``plan`` for names, path and nominal positions).
    ``frames`` frames (default :func:`frame_times`) at ``fps`` frames per second, ``size``
    inches at ``dpi`` (880 × 460 px by default). Left: the whole scene; right: a close-up
    that follows the target; below both, the legend of every mark. What changes from frame
    to frame is drawn over a background rendered once. ``on_frame(i, n)`` is called after
    frame i of n is drawn (progress).
    """
    from matplotlib.animation import FuncAnimation

    scene = _gif_scene(as_mission(mission, scenario, plan), frames, footprint_radius)
    fig, art = _gif_figure(scene, size, dpi, footprint_radius)
    anim = FuncAnimation(fig, lambda f: _draw_frame(scene, art, f, footprint_radius),
                         frames=len(scene.times), blit=False, repeat=False,
                         cache_frame_data=False)
    final = Path(path)
    with atomic_file(final) as tmp:
        anim.save(str(tmp), writer=_canvas_pillow_writer(fps), dpi=dpi,
                  progress_callback=on_frame)
    return final


def _gif_scene(data, frames, footprint_radius: float) -> SimpleNamespace:
    """What the frames show, read from the mission once: the frame times and log samples, the
    nominal positions and working links at them, the coordination error, the scene's bounds
    and the close-up's centres and half-width [m], the path, the dense plan (single pass),
    the intercept records with the vehicle that flew each, the plan switches."""
    log = data.log
    times = frame_times(log, frames)
    records = data.intercepts()
    owner = ([data.names.index(x.get("assigned") or x["vehicle"])  # who flew it
              if (x.get("assigned") or x["vehicle"]) in data.names else 0
              for x in records] if records is not None else [])
    switches = [r for r in (data.replans or []) if r.get("outcome") == "switched"]
    centers, half = zoom_window(data, times, footprint_radius)
    return SimpleNamespace(
        data=data, log=log, n=data.n, times=times, idx=sample_indices(log, times),
        nominal=data.nominal_positions(times), adjacency=data.adjacency_at(times),
        err=coordination_error(data.log), bounds=scene_bounds(data), centers=centers,
        half=half, path_pts=data.path_points(),
        dense=(data.plan.evaluate(np.linspace(0.0, data.plan.t_f, 400))
               if data.plan is not None and not data.monitoring else None),
        records=records, owner=owner, switches=switches,
        switch_at=np.array([r["switch_time"] for r in switches], float))


def _gif_figure(s: SimpleNamespace, size, dpi: int, footprint_radius: float):
    """(figure, artists): the overview on the left, the close-up on the right, the title, the
    legend, the clock and the status line, with everything that does not move rendered once
    into the background (with the close-up's limits of the first frame, so that its box has
    its final shape)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    data, half = s.data, s.half
    xmin, xmax, ymin, ymax = s.bounds
    fig = Figure(figsize=size, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    overview, close = gif_axes(fig, data, s.bounds, half)
    dynamic, layers = [], []  # what moves is collected in ``dynamic``
    for ax, is_overview in ((overview, True), (close, False)):
        glyph = (0.03 * max(xmax - xmin, ymax - ymin)) if is_overview else 0.08 * half
        layers.append(gif_layer(ax, data, is_overview, glyph, s.path_pts, s.dense, s.nominal,
                                s.records, footprint_radius, dynamic, s.owner))
    gif_legend(fig, data, s.nominal is not None, footprint_radius, s.dense is not None,
               s.records, bool(s.switches))
    clock = fig.text(0.99, 0.96, "", fontsize=9.5, ha="right", va="center",
                     family="monospace")
    dynamic.append(clock)
    status = fig.text(0.065, 0.915, "", fontsize=8, va="center")
    dynamic.append(status)
    spots, switch_xy = marked_spots(s.log, s.records, s.owner, s.switch_at)
    close.set_xlim(s.centers[0, 0] - half, s.centers[0, 0] + half)
    close.set_ylim(s.centers[0, 1] - half, s.centers[0, 1] + half)
    freeze_background(fig, canvas, dynamic, keep=(clock, status))
    return fig, SimpleNamespace(layers=layers, close=close, clock=clock, status=status,
                                spots=spots, switch_xy=switch_xy)


def _draw_frame(s: SimpleNamespace, art: SimpleNamespace, f: int,
                footprint_radius: float) -> list:
    """Moves the artists to frame ``f``: vehicles, links, the target and its trail, the
    intercepts reached and the switches passed by then, the close-up, the clock and the
    status line."""
    log, xy, target = s.log, s.log.uav_state[:, :, :2], s.log.target_position
    k, t = s.idx[f], s.times[f]
    ii, jj = np.nonzero(np.triu(s.adjacency[f], 1))
    m = int(np.searchsorted(s.switch_at, t, side="right")) * s.n
    for layer in art.layers:
        move_vehicles(layer, log, k, s.nominal[:, f] if s.nominal is not None else None,
                      footprint_radius)
        layer["links"].set_segments([[xy[k, a], xy[k, b]] for a, b in zip(ii, jj)])
        layer["target_trail"].set_data(target[:k + 1, 0], target[:k + 1, 1])
        layer["target"].set_data([target[k, 0]], [target[k, 1]])
        for r, spot in enumerate(art.spots):
            shown = spot is not None and t >= s.records[r]["time"]
            layer["intercepts"][r].set_data(*(([spot[0]], [spot[1]]) if shown
                                              else ([], [])))
        layer["switches"].set_data(art.switch_xy[:m, 0], art.switch_xy[:m, 1])
    art.close.set_xlim(s.centers[f, 0] - s.half, s.centers[f, 0] + s.half)
    art.close.set_ylim(s.centers[f, 1] - s.half, s.centers[f, 1] + s.half)
    art.clock.set_text(f"t = {log.t[k]:6.1f} s   γ_t = {log.gamma_t[k]:6.1f} s   "
                       f"max|γi − γj| = {s.err[k]:5.2f} s")
    if s.records is not None:
        art.status.set_text(intercept_status(s.records, t, float(log.t[-1]))
                            + replan_status(s.switches, t))
    return []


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
