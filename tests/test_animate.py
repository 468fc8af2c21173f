"""The animation: mission.gif (matplotlib + Pillow) and mission.html (Meshcat), from the files.

A 30 s mission of the paper scenario with the optimizer-free reference plan keeps these fast.
"""

import os
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from drake_mon.viz import animate, replay, scene
from drake_mon.cli import main
from drake_mon.util.files import write_json, write_npz
from drake_mon.mission import simulate
from drake_mon.scenario import load_scenario, scenario_to_dict

from reference_plan import offset_path_plan

ROOT = Path(__file__).resolve().parents[1]
T_FINAL = 30.0


def write_mission(directory, t_final=T_FINAL, with_sidecars=True):
    """DIR/mission.npz (+ mission.json, plan.npz) of a short paper mission; returns DIR."""
    scenario = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    scenario.t_final = t_final
    plan = offset_path_plan(scenario)
    log = simulate(scenario, plan)
    directory = Path(directory)
    write_npz(directory / "mission.npz", log.arrays())
    if with_sidecars:
        write_json(directory / "mission.json", {"scenario": scenario_to_dict(scenario)})
        write_npz(directory / "plan.npz", plan.arrays())
    return directory


@pytest.fixture(scope="session")
def mission_dir(tmp_path_factory):
    return write_mission(tmp_path_factory.mktemp("mission"))


def test_load_mission_reads_the_sidecars(mission_dir):
    data = scene.load_mission(mission_dir / "mission.npz")
    assert data.names == ["uav1", "uav2", "uav3"]
    assert data.is_leader(2) and not data.is_leader(0)
    assert data.plan is not None and data.scenario is not None
    assert data.notes == []
    nominal = data.nominal_positions([0.0, 10.0])
    assert nominal.shape == (3, 2, 2)
    path = data.path_points()
    assert path.shape[1] == 2 and np.all(np.isfinite(path))


def test_adjacency_at_is_the_graph_in_force(mission_dir):
    data = scene.load_mission(mission_dir)
    log = data.log
    t = log.graph_times
    A = data.adjacency_at(t)
    np.testing.assert_array_equal(A, log.graph_adjacency)
    if len(t) > 1:
        mid = 0.5 * (t[0] + t[1])
        np.testing.assert_array_equal(data.adjacency_at([mid])[0], log.graph_adjacency[0])


def test_frame_times_default_one_per_second_capped():
    class _Log:
        t = np.linspace(0.0, 30.0, 601)

    assert len(animate.frame_times(_Log())) == 31
    _Log.t = np.linspace(0.0, 150.0, 3001)
    assert len(animate.frame_times(_Log())) == animate.MAX_FRAMES
    assert len(animate.frame_times(_Log(), 7)) == 7


def test_gif_has_the_frames_and_size_asked_for(mission_dir, tmp_path):
    out = animate.render_gif(mission_dir, tmp_path / "mission.gif", frames=12, fps=5)
    assert out == tmp_path / "mission.gif"
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
        assert im.size == (880, 460)
        assert im.info["duration"] == 200  # ms per frame at 5 frames/s
        im.seek(6)
        frame = np.asarray(im.convert("RGB"))
    # The frame drew something coloured (vehicles, footprints), not only the axes.
    rgb = frame.astype(int)
    colourful = (rgb.max(axis=2) - rgb.min(axis=2)) > 60
    assert colourful.sum() > 200
    # Only the final file: the temporary one was renamed into place.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.gif"]


def test_gif_without_sidecars_still_draws(tmp_path):
    d = write_mission(tmp_path, t_final=8.0, with_sidecars=False)
    data = scene.load_mission(d)
    assert data.plan is None and data.scenario is None
    assert any("plan.npz" in note for note in data.notes)
    out = animate.render_gif(data, tmp_path / "bare.gif", frames=4)
    with Image.open(out) as im:
        assert im.n_frames == 4


def test_html_replay_is_self_contained(mission_dir, tmp_path):
    out = replay.render_html(mission_dir, tmp_path / "mission.html", fps=2.0)
    html = out.read_text(encoding="utf-8")
    assert len(html) > 500_000  # three.js and the viewer are inlined
    # Nothing is loaded from elsewhere: no external script, stylesheet or fetch.
    assert not re.search(r"<script[^>]+src=", html)
    assert not re.search(r"<link[^>]+href=[\"']https?:", html)
    assert not re.search(r"fetch\([\"']https?:", html)
    assert "fetch(\"data:application/octet-binary;base64," in html
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.html"]


def test_meshcat_binds_only_to_localhost(mission_dir):
    meshcat = replay.build_replay(mission_dir, fps=1.0)
    try:
        assert meshcat.web_url().startswith("http://localhost:")
    finally:
        del meshcat


def test_cli_animate_writes_both_files(mission_dir, tmp_path, capsys):
    status = main(["animate", str(mission_dir / "mission.npz"), "-o", str(tmp_path)])
    assert status == 0
    printed = capsys.readouterr().out
    assert "mission.gif" in printed and "mission.html" in printed
    with Image.open(tmp_path / "mission.gif") as im:
        assert im.n_frames == int(T_FINAL) + 1  # one frame per mission second
    assert (tmp_path / "mission.html").stat().st_size > 500_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.gif", "mission.html"]


def test_cli_animate_missing_log_is_one_line_and_exit_2(tmp_path, capsys):
    status = main(["animate", str(tmp_path / "nothing" / "mission.npz")])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("drake-mon: error:")
    assert not (tmp_path / "nothing").exists()


def test_not_a_mission_log_is_a_format_error(tmp_path, capsys):
    bad = tmp_path / "mission.npz"
    np.savez(bad, t=np.zeros(3))
    assert main(["animate", str(bad)]) == 2
    assert "missing arrays" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.npz"]


def test_output_directory_defaults_to_the_logs(tmp_path):
    d = write_mission(tmp_path, t_final=5.0)
    result = animate.animate(d / "mission.npz", frames=3, replay_fps=1.0)
    assert result.gif == d / "mission.gif" and result.html == d / "mission.html"
    assert result.frames == 3
    assert os.path.getsize(result.gif) > 0
