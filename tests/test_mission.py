"""The whole mission diagram: the paper's claims, reproducibility, failures that are results."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from drake_mon import cli
from drake_mon.diagram_picture import dot_digest, graphviz_source, stamped_digest
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import build_mission_diagram, simulate
from drake_mon.mission_log import ARRAYS, MissionLog
from drake_mon.planning import plan
from drake_mon.scenario import GraphEpoch, load_scenario

from reference_plan import offset_path_plan


@pytest.fixture(scope="module")
def paper():
    return load_scenario("diagrams/paper_3uav.yaml")


@pytest.fixture(scope="module")
def paper_plan(paper):
    return plan(paper)


@pytest.fixture(scope="module")
def coordinated(paper, paper_plan):
    log = simulate(paper, paper_plan)
    return log, evaluate_mission(log, paper_plan, paper)


@pytest.fixture(scope="module")
def uncoordinated(paper, paper_plan):
    log = simulate(paper, paper_plan, coordination=False)
    return log, evaluate_mission(log, paper_plan, paper)


def test_paper_mission_succeeds(coordinated, paper, paper_plan):
    log, m = coordinated
    assert m["success"] and m["verdict"].startswith("success — requirements met"), m["verdict"]
    # Every scheduled intercept within ε at the instant γ_i = iΔ, in the order of the schedule.
    for x in m["intercepts"]:
        assert x["outcome"] == "intercepted"
        assert x["miss_distance"] <= paper_plan.epsilon
        assert x["closest_approach"]["distance"] <= x["miss_distance"]
    times = [x["time"] for x in m["intercepts"]]
    assert times == sorted(times)
    # The target sped up, so the later intercepts come early — and the UAVs still make them.
    assert m["intercepts"][-1]["time"] < paper_plan.intercept_times[-1] - 5.0
    assert m["min_separation"] >= paper.d_safe


def test_paper_mission_coordinates_quickly_and_tracks_the_pace(coordinated, paper):
    log, m = coordinated
    # The initial coordination error is small (0.03 s, so that |γ̈_i(0)| ≤ γ̈_i,max, bound (5))
    # and shrinks within seconds.
    assert m["coordination_error_initial"] == pytest.approx(0.03)
    assert m["coordinated_at"] is not None and m["coordinated_at"] <= 5.0
    err = log.gamma.max(axis=1) - log.gamma.min(axis=1)
    assert np.max(err[(log.t >= 5.0) & (log.t < 70.0)]) < 0.5 * err[0]
    # After the speed-up every γ̇_i converges to γ̇_d, and γ̇_d to the target's pace.
    late = log.t >= 120.0
    pace = paper.target.speed_changes[-1].speed / paper.target.nominal_speed
    assert np.max(np.abs(log.gamma_dot[late] - log.gamma_dot_d[late, None])) < 0.02
    assert abs(np.mean(log.gamma_dot_d[late]) - pace) < 0.02
    assert m["gamma_t_error_final"] < 0.2
    # The tracking error converges.
    assert max(m["tracking_error_initial"]) > 0.5
    assert max(m["tracking_error_final"]) < 0.05
    assert not m["bound_4"]["violated"]


def test_without_coordination_the_later_intercepts_miss(uncoordinated, coordinated, paper_plan):
    _, m = uncoordinated
    assert not m["success"]
    # The target is ahead of its nominal profile after 70 s: flying the nominal timing, the
    # UAVs arrive late, and the later the intercept the larger the miss.
    later = m["intercepts"][1:]
    assert all(x["miss_distance"] > 3 * paper_plan.epsilon for x in later)
    assert later[-1]["miss_distance"] > 10 * paper_plan.epsilon
    for without, with_ in zip(later, coordinated[1]["intercepts"][1:]):
        assert without["miss_distance"] > 4 * with_["miss_distance"]
        assert without["time"] > with_["time"] + 1.0
        # The timing error: at the instant γ_i = iΔ the target is well ahead; the closest
        # approach (the UAV passing near the target later) would hide most of it.
        assert without["outcome"] == "missed"
        assert without["miss_distance"] > without["closest_approach"]["distance"] + 0.5


def test_same_seed_same_log_bit_for_bit(paper, paper_plan, coordinated):
    again = simulate(paper, paper_plan)
    first = coordinated[0]
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    other = simulate(paper, paper_plan, seed=paper.random_seed + 1, t_final=20.0)
    assert not np.array_equal(other.graph_adjacency, first.graph_adjacency[:len(
        other.graph_adjacency)])


def test_log_has_the_documented_arrays(coordinated, paper):
    log, _ = coordinated
    a = log.arrays()
    assert tuple(a) == ARRAYS
    K, n = len(log.t), paper.n
    assert np.allclose(np.diff(log.t), 1.0 / paper.log_rate)
    shapes = {"gamma": (K, n), "gamma_dot": (K, n), "chi_I": (K, n), "gamma_dot_d": (K,),
              "gamma_t": (K,), "uav_state": (K, n, 3), "uav_command": (K, n, 2),
              "target_position": (K, 2)}
    for name, shape in shapes.items():
        assert a[name].shape == shape, name
    assert np.all(np.isnan(a["chi_I"][:, paper.leaders]))
    assert np.all(np.isfinite(a["chi_I"][:, paper.followers]))
    M = len(a["graph_times"])
    assert a["graph_times"][0] == 0.0 and a["graph_adjacency"].shape == (M, n, n)
    A = a["graph_adjacency"]
    assert np.all(A == np.transpose(A, (0, 2, 1))) and set(np.unique(A)) <= {0.0, 1.0}
    assert np.all(np.any(A[1:] != A[:-1], axis=(1, 2)))  # only changes are recorded
    assert a["leaders"].tolist() == paper.leaders and int(a["seed"]) == paper.random_seed
    # The commands as applied respect the vehicle limits.
    assert a["uav_command"][..., 0].min() >= paper.limits.v_min - 1e-12
    assert a["uav_command"][..., 0].max() <= paper.limits.v_max + 1e-12
    assert np.abs(a["uav_command"][..., 1]).max() <= paper.limits.omega_max + 1e-12


def test_a_schedule_that_never_connects_is_a_failed_mission(paper):
    s = load_scenario("diagrams/paper_3uav.yaml")
    s.network.schedule = [GraphEpoch(duration=1.0, edges=[["uav1", "uav3"]])]  # uav2 alone
    s.t_final = 60.0
    the_plan = offset_path_plan(s)
    log = simulate(s, the_plan)
    m = evaluate_mission(log, the_plan, s)
    assert not m["success"]
    assert "(9) μ = 0 on the recorded graphs" in m["verdict"]
    assert "disconnected" in m["theorem1"]["conditions"]["(9)"]["reason"]
    assert np.all(log.graph_adjacency[:, 1, :] == 0)


def test_run_command_writes_mission_files(tmp_path, paper_plan, paper):
    from drake_mon.planning import save_plan
    save_plan(paper_plan, paper, tmp_path / "plan")
    out = tmp_path / "run"
    status = cli.main(["run", "diagrams/paper_3uav.yaml", "-o", str(out), "--plan",
                       str(tmp_path / "plan" / "plan.npz")])
    assert status == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["mission.npz", "mission.json", "fig3_trajectories.png",
                            "fig4_speeds.png", "fig5_coordination.png", "fig6_snapshots.png",
                            "fig7_tracking.png", "fig8_separation.png"])
    with np.load(out / "mission.npz") as f:
        assert tuple(f.files) == ARRAYS
    report = json.loads((out / "mission.json").read_text())
    assert report["success"] and report["scenario"]["name"] == "paper_3uav"
    assert report["verdict"] == report["metrics"]["verdict"]
    assert report["metrics"]["requirements"]["met"] is True
    assert report["metrics"]["theorem1"]["conditions"]["(5)"]["holds"] is True
    log = MissionLog.load(out / "mission.npz")
    assert log.gamma.shape[1] == 3


def _edited(tmp_path, edit):
    data = yaml.safe_load(open("diagrams/paper_3uav.yaml"))
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


BAD_SCENARIOS = {
    "negative speed": (lambda d: d["limits"].update(v_min=-1.0), "limits.v_min"),
    "v_min >= v_max": (lambda d: d["limits"].update(v_min=3.0, v_max=2.0), "limits.v_max"),
    "unknown key": (lambda d: d.update(unknown_key=1), "unknown_key"),
    "intercept after t_f": (lambda d: d["vehicles"][0].update(intercept_time=200.0),
                            "vehicles[0].intercept_time"),
    "no follower": (lambda d: [v.update(leader=True) for v in d["vehicles"]], "n_l < n"),
    "bad edge": (lambda d: d["network"].update(schedule=[{"duration": 1.0,
                                                          "edges": [["uav1", "uav9"]]}]),
                 "network.schedule[0].edges[0]"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_run_bad_scenario_exits_2_with_one_line(tmp_path, case):
    edit, message = BAD_SCENARIOS[case]
    scenario = _edited(tmp_path, edit)
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "drake_mon.cli", "run", str(scenario), "-o",
                          str(out)], capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in run.stderr
    assert not out.exists()


def test_malformed_yaml_is_one_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("vehicles: [\n  - name: a\n")
    run = subprocess.run([sys.executable, "-m", "drake_mon.cli", "run", str(path), "-o",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1


def test_committed_diagram_picture_is_up_to_date(paper):
    diagram, _ = build_mission_diagram(paper, offset_path_plan(paper))
    assert stamped_digest("diagrams/paper_3uav.svg") == dot_digest(graphviz_source(diagram)), (
        "diagrams/paper_3uav.svg is out of date: run "
        "`drake-mon diagram diagrams/paper_3uav.yaml`")


def test_diagram_names_every_system_and_port(paper):
    diagram, _ = build_mission_diagram(paper, offset_path_plan(paper))
    names = [s.get_name() for s in diagram.GetSystems()]
    assert len(set(names)) == len(names)
    for expected in ["target", "network", "uav3/target_timer", "uav3/pace",
                     "uav1/coordination", "uav1/tracker", "uav1/uav"]:
        assert expected in names
    for system in diagram.GetSystems():
        for i in range(system.num_input_ports()):
            assert system.get_input_port(i).get_name()


@pytest.mark.skipif(__import__("shutil").which("dot") is None,
                    reason="Graphviz 'dot' is not installed (make test installs it with apt-get)")
def test_diagram_command_writes_a_stamped_svg(tmp_path, paper, paper_plan):
    from drake_mon.planning import save_plan
    save_plan(paper_plan, paper, tmp_path / "plan")
    out = tmp_path / "mission.svg"
    assert cli.main(["diagram", "diagrams/paper_3uav.yaml", "-o", str(out), "--plan",
                     str(tmp_path / "plan" / "plan.npz")]) == 0
    text = out.read_text()
    assert text.lstrip().startswith("<?xml") or "<svg" in text
    assert "uav3/pace" in text and "gamma_dot_d" in text
    assert stamped_digest(out) == stamped_digest("diagrams/paper_3uav.svg")
    assert cli.main(["diagram", "diagrams/paper_3uav.yaml", "-o", str(tmp_path / "x.bmp"),
                     "--plan", str(tmp_path / "plan" / "plan.npz")]) == 2
