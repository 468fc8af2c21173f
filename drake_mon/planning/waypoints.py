"""Plans an autopilot can fly: timed waypoints (CSV) and QGroundControl ``.plan`` missions.

**Timed waypoints.** Each vehicle's plan sampled every ``spacing`` seconds from 0 to t_f (and at
t_f): t [s], x, y [m], heading [rad] and speed [m/s] — the course and speed over the ground,
ψ = atan2(ẏ, ẋ), v = ‖ṗ‖, so that a vehicle that passes each waypoint at its time with that
course and speed flies the plan (in wind its heading and airspeed differ by the wind triangle;
the plan's air-relative limits are those of :mod:`drake_mon.planning.wind`).

**Local frame.** x east, y north, in metres from the geodetic ``origin`` (latitude, longitude
[deg], altitude [m above the home position]); headings counter-clockwise from east (x), the
scenario's frame. Geodetic coordinates are those of the local tangent plane at the origin on
the WGS-84 ellipsoid: latitude φ = φ₀ + y / M(φ₀), longitude λ = λ₀ + x / (N(φ₀) cos φ₀), with
M the meridian and N the prime-vertical radius of curvature (the flat-earth approximation:
below 1 cm over 1 km from the origin; the inverse is exact to round-off).

**CSV** (:func:`write_csv`, :func:`read_csv`): a header line ``vehicle,t,x,y,heading,speed``
and one line per vehicle and waypoint, numbers with 17 significant digits (they read back to the
same doubles).

**QGroundControl** (:func:`qgc_plan`): one ``.plan`` per vehicle in QGroundControl's JSON plan
format (https://docs.qgroundcontrol.com, "Plan File Format"): ``{"fileType": "Plan", "version":
1, "groundStation": "drake_mon", "mission": {...}, "geoFence": {"circles": [], "polygons": [],
"version": 2}, "rallyPoints": {"points": [], "version": 2}}``; the mission (``version`` 2) holds
``firmwareType`` 12 (PX4), ``vehicleType`` 1 (MAV_TYPE_FIXED_WING), ``cruiseSpeed``,
``hoverSpeed``, ``globalPlanAltitudeMode`` 1 (relative to home), ``plannedHomePosition``
[lat, lon, alt] = the origin, and ``items``: for each waypoint a ``SimpleItem``
MAV_CMD_DO_CHANGE_SPEED (178, params [1 = ground speed, v, −1 = throttle unchanged, 0, 0, 0, 0])
then a MAV_CMD_NAV_WAYPOINT (16, frame 3 = MAV_FRAME_GLOBAL_RELATIVE_ALT, params [hold 0 s,
acceptance radius, pass radius 0, yaw null, lat, lon, alt]), each with ``doJumpId`` 1, 2, …,
``autoContinue`` true, and for a waypoint ``Altitude``, ``AltitudeMode`` 1,
``AMSLAltAboveTerrain`` null. A mission file has no times: the speed items make an autopilot
that holds the commanded ground speed pass the waypoints near their times.

:func:`waypoint_plan` turns timed waypoints back into a :class:`~drake_mon.planning.plan.Plan`
(each interval the cubic Hermite curve of its end positions and velocities, as a Bézier of
degree 3), so that the tracker can fly them.
"""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np

from drake_mon.planning.plan import Plan

WGS84_A = 6378137.0
"""WGS-84 semi-major axis [m]."""
WGS84_E2 = 6.69437999014e-3
"""WGS-84 first eccentricity squared."""

COLUMNS = ("vehicle", "t", "x", "y", "heading", "speed")

NAV_WAYPOINT, DO_CHANGE_SPEED = 16, 178
"""MAVLink MAV_CMD ids."""
FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION = 3, 2
FIRMWARE_PX4, VEHICLE_FIXED_WING = 12, 1


@dataclasses.dataclass
class Waypoints:
    """Timed waypoints of a fleet: ``names`` (n,), and per vehicle and waypoint (n, W):
    ``t`` [s], ``x``, ``y`` [m], ``heading`` [rad], ``speed`` [m/s] (module docstring)."""

    names: list
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray


def sample_times(t_f: float, spacing: float) -> np.ndarray:
    """0, spacing, 2 spacing, … < t_f, and t_f [s]."""
    k = int(math.floor(t_f / spacing + 1e-9))
    t = np.arange(k + 1) * float(spacing)
    return t if t_f - t[-1] <= 1e-9 * max(t_f, 1.0) else np.append(t, t_f)


def timed_waypoints(plan: Plan, names, spacing: float) -> Waypoints:
    """The plan's waypoints every ``spacing`` seconds [s] (module docstring)."""
    t = sample_times(plan.t_f, spacing)
    p, v = plan.evaluate(t, 0), plan.evaluate(t, 1)
    n = plan.n
    return Waypoints(names=list(names), t=np.tile(t, (n, 1)), x=p[..., 0], y=p[..., 1],
                     heading=np.arctan2(v[..., 1], v[..., 0]),
                     speed=np.linalg.norm(v, axis=-1))


def write_csv(waypoints: Waypoints, path) -> None:
    """Writes the waypoints as CSV (module docstring)."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for i, name in enumerate(waypoints.names):
            for k in range(waypoints.t.shape[1]):
                w.writerow([name] + [format(float(getattr(waypoints, c)[i, k]), ".17g")
                                     for c in COLUMNS[1:]])


def read_csv(path) -> Waypoints:
    """Reads waypoints written by :func:`write_csv`; raises ValueError naming the line at
    fault (a missing or other header, a number that does not parse, vehicles of different
    waypoint counts)."""
    rows = {}
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None or tuple(header) != COLUMNS:
            raise ValueError(f"line 1: the header must be {','.join(COLUMNS)}, got {header}")
        for line, row in enumerate(reader, start=2):
            if len(row) != len(COLUMNS):
                raise ValueError(f"line {line}: {len(COLUMNS)} columns, got {len(row)}")
            try:
                values = [float(x) for x in row[1:]]
            except ValueError:
                raise ValueError(f"line {line}: numbers expected, got {row[1:]}") from None
            if not all(math.isfinite(x) for x in values):
                raise ValueError(f"line {line}: finite numbers expected, got {row[1:]}")
            rows.setdefault(row[0], []).append(values)
    names = list(rows)
    if not names or len({len(r) for r in rows.values()}) != 1:
        raise ValueError("every vehicle must have the same number of waypoints (at least one)")
    a = np.array([rows[k] for k in names])  # (n, W, 5)
    return Waypoints(names, *(a[..., j] for j in range(5)))


def _radii(lat0_deg: float):
    s = math.sin(math.radians(lat0_deg))
    d = 1.0 - WGS84_E2 * s * s
    return WGS84_A * (1.0 - WGS84_E2) / d ** 1.5, WGS84_A / math.sqrt(d)  # M, N


def to_geodetic(x, y, origin):
    """(lat, lon) [deg] of local (x east, y north) [m] (module docstring)."""
    lat0, lon0 = float(origin[0]), float(origin[1])
    M, N = _radii(lat0)
    lat = lat0 + np.degrees(np.asarray(y, float) / M)
    lon = lon0 + np.degrees(np.asarray(x, float) / (N * math.cos(math.radians(lat0))))
    return lat, lon


def to_local(lat, lon, origin):
    """(x, y) [m] of (lat, lon) [deg]: the inverse of :func:`to_geodetic`."""
    lat0, lon0 = float(origin[0]), float(origin[1])
    M, N = _radii(lat0)
    y = np.radians(np.asarray(lat, float) - lat0) * M
    x = np.radians(np.asarray(lon, float) - lon0) * N * math.cos(math.radians(lat0))
    return x, y


def qgc_plan(waypoints: Waypoints, vehicle: int, origin, acceptance_radius: float) -> dict:
    """The QGroundControl plan (module docstring) of vehicle ``vehicle``: ``origin`` =
    (lat [deg], lon [deg], alt [m]), every waypoint at that altitude above home;
    ``acceptance_radius`` [m] (param 2 of each waypoint)."""
    lat, lon = to_geodetic(waypoints.x[vehicle], waypoints.y[vehicle], origin)
    alt = float(origin[2])
    items = []
    for k in range(len(lat)):
        items.append({"type": "SimpleItem", "command": DO_CHANGE_SPEED,
                      "doJumpId": len(items) + 1, "frame": FRAME_MISSION,
                      "params": [1, float(waypoints.speed[vehicle, k]), -1, 0, 0, 0, 0],
                      "autoContinue": True})
        items.append({"type": "SimpleItem", "command": NAV_WAYPOINT,
                      "doJumpId": len(items) + 1, "frame": FRAME_GLOBAL_RELATIVE_ALT,
                      "params": [0, float(acceptance_radius), 0, None, float(lat[k]),
                                 float(lon[k]), alt],
                      "autoContinue": True, "Altitude": alt, "AltitudeMode": 1,
                      "AMSLAltAboveTerrain": None})
    mission = {"version": 2, "firmwareType": FIRMWARE_PX4, "vehicleType": VEHICLE_FIXED_WING,
               "cruiseSpeed": float(np.mean(waypoints.speed[vehicle])),
               "hoverSpeed": float(np.mean(waypoints.speed[vehicle])),
               "globalPlanAltitudeMode": 1,
               "plannedHomePosition": [float(origin[0]), float(origin[1]), alt],
               "items": items}
    return {"fileType": "Plan", "version": 1, "groundStation": "drake_mon", "mission": mission,
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2}}


def read_qgc_waypoints(data: dict, origin):
    """(x, y, speed) [m, m, m/s] of the NAV_WAYPOINT items of a plan from :func:`qgc_plan`
    (the speed of the DO_CHANGE_SPEED item before each)."""
    x, y, speed, current = [], [], [], math.nan
    for item in data["mission"]["items"]:
        if item["command"] == DO_CHANGE_SPEED:
            current = item["params"][1]
        elif item["command"] == NAV_WAYPOINT:
            px, py = to_local(item["params"][4], item["params"][5], origin)
            x.append(float(px))
            y.append(float(py))
            speed.append(current)
    return np.array(x), np.array(y), np.array(speed)


def waypoint_plan(waypoints: Waypoints, template: Plan | None = None) -> Plan:
    """A Plan through the waypoints (module docstring): between waypoints k and k+1 (times
    t_k, t_{k+1}, h = t_{k+1} − t_k) the Bézier curve of control points p_k, p_k + v_k h/3,
    p_{k+1} − v_{k+1} h/3, p_{k+1}, v = speed (cos heading, sin heading). The intercepts and
    limits are the ``template``'s (a plan's) when given, else NaN and the waypoints' speed
    range."""
    t = waypoints.t[0]
    h = np.diff(t)
    p = np.stack([waypoints.x, waypoints.y], axis=-1)  # (n, W, 2)
    v = waypoints.speed[..., None] * np.stack([np.cos(waypoints.heading),
                                               np.sin(waypoints.heading)], axis=-1)
    hh = h[None, :, None]
    c = np.stack([p[:, :-1], p[:, :-1] + v[:, :-1] * hh / 3.0,
                  p[:, 1:] - v[:, 1:] * hh / 3.0, p[:, 1:]], axis=2)  # (n, W−1, 4, 2)
    n = p.shape[0]
    if template is not None:
        fields = {k: getattr(template, k) for k in (
            "intercept_times", "intercept_headings", "target_at_intercepts", "v_min", "v_max",
            "omega_max", "d_safe", "epsilon")}
    else:
        fields = dict(intercept_times=np.full(n, np.nan), intercept_headings=np.full(n, np.nan),
                      target_at_intercepts=np.full((n, 2), np.nan),
                      v_min=float(waypoints.speed.min()), v_max=float(waypoints.speed.max()),
                      omega_max=math.nan, d_safe=math.nan, epsilon=math.nan)
    return Plan(control_points=c, segment_breaks=t.copy(), t_f=float(t[-1]),
                solver="waypoints", **fields)
