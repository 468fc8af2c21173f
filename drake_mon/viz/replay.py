"""The offline 3-D replay of a mission: a Drake Meshcat recording exported as one HTML page.

:func:`render_html` builds the scene in a ``Meshcat`` bound to localhost only
(``MeshcatParams(host="localhost")``; nothing listens on another interface, and the server is
closed before the function returns), records the mission into a ``MeshcatAnimation`` and writes
``Meshcat.StaticHtml()``: a self-contained page (three.js, the meshcat viewer and the
recording inlined, about 2–3 MB) that opens offline by double-click and plays the mission in a
loop; the viewer's "Animations" controls give the clock (recording time = mission time [s]),
pause, scrubbing and the playback speed.

The scene (metres, z up; the mission is planar, so the altitude is for the picture only):

- ``/drake_mon/path``: the target's known path on the ground (grey line), and the planned paths
  p_i(t) (faint, at flight altitude) when the plan is known;
- ``/drake_mon/target``: the target, a red box on the ground pointing along its motion;
- ``/drake_mon/uavs/<name>``: each UAV, a coloured arrowhead at :data:`ALTITUDE` pointing
  along ψ_i, with its sensor cone and footprint (radius ``footprint_radius``, see
  :data:`drake_mon.viz.scene.FOOTPRINT_RADIUS`) on the ground below it;
- ``/drake_mon/nominal/<name>``: the nominal position p_i(t), a translucent sphere;
- ``/drake_mon/links/<name>-<name>``: a dark rod between two UAVs while their link works;
- ``/drake_mon/intercepts/<name>``: with the plan and the scenario, a flat disc on the ground
  where the UAV was at its intercept instant γ_i = iΔ, from that instant on — in the UAV's
  colour when it was within ε, red when it missed; an intercept not reached has none.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_mon.viz.scene import FOOTPRINT_RADIUS, as_mission, sample_indices, scene_bounds
from drake_mon.viz.colors import LINK_COLOR, TARGET_COLOR, vehicle_color
from drake_mon.util.files import atomic_file

ALTITUDE = FOOTPRINT_RADIUS
"""Flight altitude in the picture [m]: a 90° field of view then gives the footprint radius."""

REPLAY_FPS = 4.0
"""Default keyframes per mission second of the recording (the viewer interpolates between)."""


def _rgba(hex_color: str, alpha: float = 1.0):
    from pydrake.geometry import Rgba
    h = hex_color.lstrip("#")
    return Rgba(int(h[0:2], 16) / 255, int(h[2:4], 16) / 255, int(h[4:6], 16) / 255, alpha)


def _arrowhead(length: float):
    """A closed tetrahedral arrowhead pointing along +x: (3, 4) vertices, (3, 4) faces."""
    v = np.array([[0.6, 0.0, 0.0], [-0.4, 0.4, 0.0], [-0.4, -0.4, 0.0],
                  [-0.3, 0.0, 0.22]]).T * length
    faces = np.array([[0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 2, 1]], dtype=np.int32).T
    return np.asfortranarray(v), np.asfortranarray(faces)


def _cone(radius: float, height: float, sides: int = 24):
    """An open cone with its apex at the origin and its base circle at z = −height."""
    ang = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    v = np.vstack([[0.0, 0.0, 0.0],
                   np.stack([radius * np.cos(ang), radius * np.sin(ang),
                             np.full(sides, -height)], axis=1)]).T
    faces = np.array([[0, 1 + k, 1 + (k + 1) % sides] for k in range(sides)],
                     dtype=np.int32).T
    return np.asfortranarray(v), np.asfortranarray(faces)


def _ribbon(points_xy, width: float, z: float):
    """A flat strip of ``width`` along a polyline at height z: (3, 2P) vertices, faces."""
    p = np.asarray(points_xy, float)
    d = np.gradient(p, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) * (width / 2)
    left, right = p + normal, p - normal
    v = np.empty((2 * len(p), 3))
    v[0::2, :2], v[1::2, :2] = left, right
    v[:, 2] = z
    k = np.arange(len(p) - 1)
    faces = np.concatenate([np.stack([2 * k, 2 * k + 1, 2 * k + 2], axis=1),
                            np.stack([2 * k + 1, 2 * k + 3, 2 * k + 2], axis=1)])
    return np.asfortranarray(v.T), np.asfortranarray(faces[:, ::-1].T.astype(np.int32))


def _line(points_xy, z):
    p = np.asarray(points_xy, float)
    return np.asfortranarray(np.vstack([p[:, 0], p[:, 1], np.full(len(p), z)]))


def build_replay(mission, *, fps: float = REPLAY_FPS, footprint_radius: float = FOOTPRINT_RADIUS,
                 meshcat=None, scenario=None, plan=None):
    """Builds the scene and its recording in Meshcat; the recording is published (the viewer
    plays it).

    Args:
        mission: a MissionFiles, a MissionLog or the path of a mission log.
        fps: keyframes per mission second.
        footprint_radius: the drawn sensor footprint [m].
        meshcat: the Meshcat to draw in (default: a new localhost-only one).
        scenario, plan: when ``mission`` is a bare log (names, road, nominal positions).

    Returns:
        Meshcat: the Meshcat holding the scene.
    """
    data = as_mission(mission, scenario, plan)
    if meshcat is None:
        meshcat = quiet_meshcat()
    meshcat.Delete(ROOT)
    xmin, xmax, ymin, ymax = scene_bounds(data)
    width = max(xmax - xmin, ymax - ymin)
    center = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0])
    glyph = max(2.0, 0.025 * width)
    reached, pairs = _add_scene(meshcat, data, width, glyph, footprint_radius)
    _set_camera(meshcat, center, width)
    _record(meshcat, data, fps, glyph, reached, pairs)
    return meshcat


ROOT = "/drake_mon"
"""The Meshcat path of the scene."""


def quiet_meshcat():
    """A localhost-only Meshcat, made without Drake's "Meshcat listening for connections at
    http://localhost:7000" line: the replay is written as a file and the server is closed
    before :func:`render_html` returns, so there is nothing to open (the line reads as if
    there were). Drake logs it at INFO through the Python logger ``drake``; that logger is
    raised to WARNING while the Meshcat is made, so warnings still show."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams

    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(logging.WARNING, level))
    try:
        return Meshcat(MeshcatParams(host="localhost"))
    finally:
        logger.setLevel(level)


def _add_scene(meshcat, data, width: float, glyph: float, footprint_radius: float):
    """The static scene: the road, the plans and intercept discs, the target, the UAVs (body,
    sensor cone, footprint, nominal position), the intercept marks and one link per pair.
    Returns (the intercepts reached as (vehicle, record), the vehicle pairs)."""
    from pydrake.geometry import Box, Cylinder, Sphere
    from pydrake.math import RigidTransform

    log, n, root = data.log, data.n, ROOT
    path_pts = data.path_points()
    ground = path_pts if path_pts is not None else log.target_position
    road_v, road_f = _ribbon(ground, max(1.0, 0.012 * width), 0.03)
    meshcat.SetTriangleMesh(f"{root}/path/target", road_v, road_f, _rgba("#9a9a9a"))
    if data.plan is not None:
        dense = data.plan.evaluate(np.linspace(0.0, data.plan.t_f, 400))
        for i in range(n):
            meshcat.SetLine(f"{root}/path/plan_{data.name(i)}", _line(dense[i], ALTITUDE),
                            1.5, _rgba(vehicle_color(i), 0.45))
        for i, p in enumerate(data.plan.target_at_intercepts):
            meshcat.SetObject(f"{root}/path/intercept_{data.name(i)}",
                              Cylinder(max(0.5, data.plan.epsilon), 0.1),
                              _rgba("#404040", 0.6))
            meshcat.SetTransform(f"{root}/path/intercept_{data.name(i)}",
                                 RigidTransform([p[0], p[1], 0.05]))
    meshcat.SetObject(f"{root}/target", Box(0.5 * glyph, 0.3 * glyph, 0.25 * glyph),
                      _rgba(TARGET_COLOR))
    body_v, body_f = _arrowhead(glyph)
    cone_v, cone_f = _cone(footprint_radius, ALTITUDE)
    for i in range(n):
        c = vehicle_color(i)
        name = data.name(i)
        meshcat.SetTriangleMesh(f"{root}/uavs/{name}/body", body_v, body_f, _rgba(c))
        meshcat.SetTriangleMesh(f"{root}/uavs/{name}/cone", cone_v, cone_f, _rgba(c, 0.12))
        meshcat.SetObject(f"{root}/uavs/{name}/footprint", Cylinder(footprint_radius, 0.06),
                          _rgba(c, 0.35))
        meshcat.SetTransform(f"{root}/uavs/{name}/footprint",
                             RigidTransform([0.0, 0.0, -ALTITUDE + 0.08]))
        if data.plan is not None:
            meshcat.SetObject(f"{root}/nominal/{name}", Sphere(0.3 * glyph), _rgba(c, 0.3))
    records = data.intercepts() or []
    names = [data.name(i) for i in range(n)]
    reached = []  # (meshcat label, record)
    for r, x in enumerate(records):
        if x["time"] is None:
            continue
        # A monitoring run has several intercepts per vehicle ("index"), the paper one.
        # A reassigned one is drawn on the vehicle that flew it, named by its scheduled one.
        who = x.get("assigned") or x["vehicle"]
        i = names.index(who) if who in names else r
        own = names.index(x["vehicle"]) if x["vehicle"] in names else i
        label = data.name(own) + (f"_{x['index'] + 1}" if "index" in x else "")
        color = vehicle_color(i) if x["outcome"] == "intercepted" else TARGET_COLOR
        k = sample_indices(log, [x["time"]])[0]
        reached.append((label, x))
        meshcat.SetObject(f"{root}/intercepts/{label}",
                          Cylinder(0.6 * footprint_radius, 0.08), _rgba(color, 0.8))
        meshcat.SetTransform(f"{root}/intercepts/{label}",
                             RigidTransform([*log.uav_state[k, i, :2], 0.06]))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    for i, j in pairs:
        meshcat.SetObject(f"{root}/links/{data.name(i)}-{data.name(j)}",
                          Cylinder(0.06 * glyph, 1.0), _rgba(LINK_COLOR, 0.8))
    return reached, pairs


def _set_camera(meshcat, center, width: float) -> None:
    """The whole scene from the south-west, above; the grid under the scene."""
    from pydrake.geometry import Meshcat
    from pydrake.math import RigidTransform

    meshcat.SetCamera(Meshcat.PerspectiveCamera(fov=50.0, near=0.5, far=20.0 * width))
    eye = center + np.array([-0.1 * width, -0.6 * width, 0.5 * width])
    meshcat.SetCameraPose(eye, center)
    meshcat.SetTransform("/Grid", RigidTransform(center))
    meshcat.SetProperty("/Grid", "scale", [width / 20.0 * 1.2] * 3)
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetProperty("/Background", "visible", False)  # plain white, no backdrop box


def _record(meshcat, data, fps: float, glyph: float, reached, pairs) -> None:
    """The recording: one keyframe every 1/fps mission seconds, looping; published."""
    from pydrake.geometry import MeshcatAnimation
    from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

    log, n, root = data.log, data.n, ROOT
    times = np.arange(log.t[0], log.t[-1] + 1e-9, 1.0 / fps)
    idx = sample_indices(log, times)
    xy = log.uav_state[:, :, :2]
    psi = log.uav_state[:, :, 2]
    target = log.target_position
    heading = np.unwrap(np.arctan2(*np.gradient(target, log.t, axis=0).T[::-1]))
    nominal = data.nominal_positions(times)
    adjacency = data.adjacency_at(times)

    def frame(f, record):
        k = idx[f]
        t = times[f] - times[0] if record else None
        kw = {"time_in_recording": t} if record else {}
        set_tf = meshcat.SetTransform
        set_prop = meshcat.SetProperty
        set_tf(f"{root}/target", RigidTransform(RotationMatrix.MakeZRotation(heading[k]),
                                                 [target[k, 0], target[k, 1], 0.15 * glyph]),
               **kw)
        for i in range(n):
            name = data.name(i)
            set_tf(f"{root}/uavs/{name}",
                   RigidTransform(RotationMatrix.MakeZRotation(psi[k, i]),
                                  [xy[k, i, 0], xy[k, i, 1], ALTITUDE]), **kw)
            if nominal is not None:
                set_tf(f"{root}/nominal/{name}",
                       RigidTransform([nominal[i, f, 0], nominal[i, f, 1], ALTITUDE]), **kw)
        for label, x in reached:
            set_prop(f"{root}/intercepts/{label}", "visible",
                     bool(times[f] >= x["time"]), **kw)
        A = adjacency[f]
        for i, j in pairs:
            p = f"{root}/links/{data.name(i)}-{data.name(j)}"
            d = xy[k, j] - xy[k, i]
            length = float(np.hypot(*d))
            on = bool(A[i, j]) and length > 1e-6
            set_prop(p, "visible", on, **kw)
            if on:
                mid = (xy[k, i] + xy[k, j]) / 2
                R = RotationMatrix(RollPitchYaw(0.0, np.pi / 2, np.arctan2(d[1], d[0])))
                set_tf(p, RigidTransform(R, [mid[0], mid[1], ALTITUDE]), **kw)
                set_prop(p, "scale", [1.0, 1.0, length], **kw)

    frame(0, record=False)  # the scene as it stands before the animation plays
    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
    for f in range(len(times)):
        frame(f, record=True)
    recording = meshcat.get_mutable_recording()
    recording.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat)
    recording.set_repetitions(10000)
    recording.set_autoplay(True)
    meshcat.StopRecording()
    meshcat.PublishRecording()


def render_html(mission, path, *, fps: float = REPLAY_FPS,
                footprint_radius: float = FOOTPRINT_RADIUS, scenario=None, plan=None) -> Path:
    """Writes the self-contained Meshcat replay of a mission to ``path`` (atomically)."""
    meshcat = build_replay(mission, fps=fps, footprint_radius=footprint_radius,
                           scenario=scenario, plan=plan)
    try:
        html = meshcat.StaticHtml()
    finally:
        del meshcat  # closes the localhost server
    final = Path(path)
    with atomic_file(final) as tmp:
        tmp.write_text(html, encoding="utf-8")
    return final
