"""``drake-mon export --format waypoints`` (drake_mon.planning.waypoints): timed waypoints
round-trip through CSV, the QGroundControl files have the plan format's documented keys, and
the tracker flying the exported waypoints meets the plan."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_mon import cli
from drake_mon.mission import simulate
from drake_mon.planning import waypoints as wpt
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "tests" / "fixtures" / "paper_plan.npz"
ORIGIN = (47.397742, 8.545594, 40.0)


@pytest.fixture(scope="module")
def paper():
    return (load_scenario(ROOT / "diagrams" / "paper_3uav.yaml"),
            Plan.from_arrays(dict(np.load(PLAN))))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    code = cli.main(["export", str(PLAN), "--format", "waypoints", "-o", str(out),
                     "--spacing", "0.5", "--origin", *map(str, ORIGIN)])
    assert code == 0
    return out


def test_exported_waypoints_round_trip(paper, exported):
    s, plan = paper
    wp = wpt.read_csv(exported / "waypoints.csv")
    assert wp.names == ["uav1", "uav2", "uav3"]  # (no sidecar: uav1 … uavn)
    ref = wpt.timed_waypoints(plan, wp.names, 0.5)
    for k in ("t", "x", "y", "heading", "speed"):
        assert np.array_equal(getattr(wp, k), getattr(ref, k)), k
    assert wp.t.shape == (3, 301) and wp.t[0, -1] == plan.t_f
    v = plan.evaluate(wp.t[0], 1)
    np.testing.assert_allclose(wp.speed, np.linalg.norm(v, axis=-1))
    np.testing.assert_allclose(wp.heading, np.arctan2(v[..., 1], v[..., 0]))


def test_the_qgc_files_have_the_documented_keys(paper, exported):
    s, plan = paper
    wp = wpt.read_csv(exported / "waypoints.csv")
    for i, name in enumerate(wp.names):
        data = json.loads((exported / f"{name}.plan").read_text())
        assert set(data) == {"fileType", "version", "groundStation", "mission", "geoFence",
                             "rallyPoints"}
        assert data["fileType"] == "Plan" and data["version"] == 1
        assert data["geoFence"] == {"circles": [], "polygons": [], "version": 2}
        assert data["rallyPoints"] == {"points": [], "version": 2}
        m = data["mission"]
        assert {"version", "firmwareType", "vehicleType", "cruiseSpeed", "hoverSpeed",
                "globalPlanAltitudeMode", "plannedHomePosition", "items"} <= set(m)
        assert m["version"] == 2 and m["plannedHomePosition"] == list(ORIGIN)
        items = m["items"]
        assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
        nav = [it for it in items if it["command"] == 16]
        assert len(nav) == wp.t.shape[1] and len(items) == 2 * len(nav)
        for it in items:
            assert it["type"] == "SimpleItem" and it["autoContinue"] is True
            assert len(it["params"]) == 7
        for it in nav:
            assert it["frame"] == 3 and it["params"][6] == ORIGIN[2] == it["Altitude"]
            assert it["AltitudeMode"] == 1 and it["AMSLAltAboveTerrain"] is None
        x, y, speed = wpt.read_qgc_waypoints(data, ORIGIN)
        np.testing.assert_allclose(x, wp.x[i], atol=1e-6)
        np.testing.assert_allclose(y, wp.y[i], atol=1e-6)
        np.testing.assert_array_equal(speed, wp.speed[i])


def test_the_local_frame_is_east_north_on_wgs84():
    lat, lon = wpt.to_geodetic(np.array([0.0, 1000.0]), np.array([1000.0, 0.0]), ORIGIN)
    # 1 km north ≈ 0.008993° of latitude, 1 km east ≈ 0.013311° of longitude at 47.4° N
    assert lat[0] - ORIGIN[0] == pytest.approx(1000.0 / 111_177.0, rel=2e-3)
    assert lon[1] - ORIGIN[1] == pytest.approx(1000.0 / (111_320.0 * math.cos(
        math.radians(ORIGIN[0]))), rel=3e-3)
    assert lon[0] == ORIGIN[1] and lat[1] == ORIGIN[0]


FLOWN_TOLERANCE = 1e-3
"""[m] the tracker flying the exported waypoints 0.5 s apart stays this close to the same
tracker flying the plan, at every logged instant (measured on the paper plan: 2e-5 m at
0.5 s, 2e-4 m at 1 s, 4e-3 m at 2 s, 0.1 m at 5 s — the cubic interpolation's error)."""


def test_flying_the_exported_waypoints_meets_the_plan(paper, exported):
    s, plan = paper
    wp = wpt.read_csv(exported / "waypoints.csv")
    flown = wpt.waypoint_plan(wp, template=plan)
    t = np.linspace(0.0, plan.t_f, 3001)
    assert np.abs(flown.evaluate(t, 0) - plan.evaluate(t, 0)).max() < 1e-3
    a = simulate(s, plan, coordination=False, t_final=plan.t_f, reuse=False)
    b = simulate(s, flown, coordination=False, t_final=plan.t_f, reuse=False)
    gap = np.linalg.norm(a.uav_state[..., :2] - b.uav_state[..., :2], axis=-1)
    assert gap.max() < FLOWN_TOLERANCE
    # and the vehicle is over the plan: its tracking error against the plan itself
    ref = plan.evaluate(b.t, 0).transpose(1, 0, 2)
    settled = b.t > 20.0  # after the initial pose offsets have been taken up
    assert np.linalg.norm(b.uav_state[settled, :, :2] - ref[settled], axis=-1).max() < 0.1


def test_bad_export_options_fail_with_one_line_and_no_files(tmp_path, capsys):
    out = tmp_path / "o"
    for argv in (["--origin", "91", "8", "0"], ["--origin", "40", "200", "0"],
                 ["--spacing", "500"]):
        assert cli.main(["export", str(PLAN), "--format", "waypoints", "-o", str(out),
                         *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("drake-mon: error: --")
        assert not out.exists()
    assert cli.main(["export", str(tmp_path / "none.npz"), "--format", "waypoints", "-o",
                     str(out)]) == 2
    assert not out.exists()
