"""The whole mission diagram: the paper's claims, reproducibility, failures that are results."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_mon import cli
from drake_mon.viz.diagram_picture import dot_digest, graphviz_source, stamped_digest
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import build_mission_diagram, simulate
from drake_mon.mission.log import ARRAYS, MissionLog
from drake_mon.planning import plan
from drake_mon.planning.plan import Plan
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
    assert m.success and m.verdict.startswith("success — requirements met"), m.verdict
    # Every scheduled intercept within ε at the instant γ_i = iΔ, in the order of the schedule.
    for x in m.intercepts:
        assert x["outcome"] == "intercepted"
        assert x["miss_distance"] <= paper_plan.epsilon
        assert x["closest_approach"]["distance"] <= x["miss_distance"]
    times = [x["time"] for x in m.intercepts]
    assert times == sorted(times)
    # The target sped up, so the later intercepts come early — and the UAVs still make them.
    assert m.intercepts[-1]["time"] < paper_plan.intercept_times[-1] - 5.0
    assert m.min_separation >= paper.d_safe


def test_paper_mission_coordinates_quickly_and_tracks_the_pace(coordinated, paper):
    log, m = coordinated
    # The initial coordination error is small (0.03 s, so that |γ̈_i(0)| ≤ γ̈_i,max, bound (5))
    # and shrinks within seconds.
    assert m.coordination_error_initial == pytest.approx(0.03)
    assert m.coordinated_at is not None and m.coordinated_at <= 5.0
    err = log.gamma.max(axis=1) - log.gamma.min(axis=1)
    assert np.max(err[(log.t >= 5.0) & (log.t < 70.0)]) < 0.5 * err[0]
    # After the speed-up every γ̇_i converges to γ̇_d, and γ̇_d to the target's pace.
    late = log.t >= 120.0
    pace = paper.target.speed_changes[-1].speed / paper.target.nominal_speed
    assert np.max(np.abs(log.gamma_dot[late] - log.gamma_dot_d[late, None])) < 0.02
    assert abs(np.mean(log.gamma_dot_d[late]) - pace) < 0.02
    assert m.gamma_t_error_final < 0.2
    # The tracking error converges.
    assert max(m.tracking_error_initial) > 0.5
    assert max(m.tracking_error_final) < 0.05
    assert not m.bound_4["violated"]


def test_without_coordination_the_later_intercepts_miss(uncoordinated, coordinated, paper_plan):
    _, m = uncoordinated
    assert not m.success
    # The target is ahead of its nominal profile after 70 s: flying the nominal timing, the
    # UAVs arrive late, and the later the intercept the larger the miss.
    later = m.intercepts[1:]
    assert all(x["miss_distance"] > 3 * paper_plan.epsilon for x in later)
    assert later[-1]["miss_distance"] > 10 * paper_plan.epsilon
    for without, with_ in zip(later, coordinated[1].intercepts[1:]):
        assert without["time"] > with_["time"] + 1.0
        # The timing error: at the instant γ_i = iΔ the target is well ahead; the closest
        # approach (the UAV passing near the target later) would hide most of it.
        assert without["outcome"] == "missed"
        assert without["miss_distance"] > without["closest_approach"]["distance"] + 0.5


def test_without_coordination_the_miss_is_how_far_the_target_ran_ahead(uncoordinated, paper):
    """Flying the nominal timing γ_i = t, UAV i is over the target's nominal position
    p_t(iΔ) at t = iΔ (within its tracking error and aim), while the target, sped up by 15 %
    with a smoothstep ramp over [70, 100] s (which covers half the ramp's extra distance), has
    run ahead along the road to s(t) = t + 0.15·15 + 0.15·(t − 100) for t ≥ 100 s: 2.25 m at
    100 s and 9.75 m at 150 s, the chord along the road's bends computed from the path."""
    from drake_mon.path import TargetPath

    _, m = uncoordinated
    road = TargetPath(paper.target.path)
    for x, t in zip(m.intercepts, (50.0, 100.0, 150.0)):
        ahead = 0.0 if t <= 70.0 else 0.15 * 15.0 + 0.15 * (t - 100.0)
        expected = float(np.linalg.norm(np.asarray(road.position(t + ahead))
                                        - np.asarray(road.position(t))))
        assert x["time"] == pytest.approx(t, abs=0.06)
        assert x["miss_distance"] == pytest.approx(expected, abs=0.1), (t, expected)


def test_same_seed_same_log_bit_for_bit(paper, paper_plan, coordinated):
    again = simulate(paper, paper_plan)
    first = coordinated[0]
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    other = simulate(paper, paper_plan, seed=paper.random_seed + 1, t_final=20.0)
    assert not np.array_equal(other.graph_adjacency, first.graph_adjacency[:len(
        other.graph_adjacency)])


def test_log_stores_the_scenario_flown(coordinated, paper, tmp_path):
    """The log keeps the scenario (every gain, not five copied fields), in the npz as JSON."""
    from drake_mon.util.files import write_npz
    from drake_mon.scenario import scenario_from_dict, scenario_to_dict
    log, _ = coordinated
    assert log.scenario == scenario_to_dict(paper)
    write_npz(tmp_path / "mission.npz", log.arrays())
    with np.load(tmp_path / "mission.npz") as f:
        stored = json.loads(str(f["scenario"]))
    assert stored["coordination"] == dataclasses.asdict(paper.coordination)
    back = MissionLog.load(tmp_path / "mission.npz")
    assert scenario_from_dict(back.scenario).coordination == paper.coordination
    assert back.scenario["tracker"] == dataclasses.asdict(paper.tracker)


def test_log_has_the_documented_arrays(coordinated, paper):
    log, _ = coordinated
    a = log.arrays()
    assert tuple(a) == ARRAYS + ("pace_state",)
    # I and, rate-limited (the shipped paper scenario), γ̇_d per leader.
    assert a["pace_state"].shape == (len(log.t), 2 * len(paper.leaders))
    np.testing.assert_allclose(a["pace_state"][:, 1], log.gamma_dot_d, rtol=0, atol=1e-12)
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
    pairs, links = a["graph_pairs"], a["graph_links"]
    assert a["graph_times"][0] == 0.0 and links.shape == (M, len(pairs)) and links.dtype == bool
    assert pairs.dtype == np.int64 and np.all(pairs[:, 0] < pairs[:, 1])
    assert np.all(links.any(axis=0))  # only the pairs ever linked are listed
    assert np.all(np.any(links[1:] != links[:-1], axis=1))  # only changes are recorded
    A = log.graph_adjacency
    assert A.shape == (M, n, n) and np.all(A == np.transpose(A, (0, 2, 1)))
    assert set(np.unique(A)) <= {0.0, 1.0}
    np.testing.assert_array_equal(A[:, pairs[:, 0], pairs[:, 1]], links)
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
    assert not m.success
    assert "(9) μ = 0 on the recorded graphs" in m.verdict
    assert "disconnected" in m.theorem1["conditions"]["(9)"]["reason"]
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
        assert tuple(f.files) == ARRAYS + ("pace_state",)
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
    "unknown delivery": (lambda d: d["network"].update(delivery="instant"), "network.delivery"),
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
        "`drake-mon diagram diagrams/paper_3uav.yaml -o diagrams/paper_3uav.svg`")


def test_diagram_names_every_system_and_port(paper):
    diagram, _ = build_mission_diagram(paper, offset_path_plan(paper))
    names = [s.get_name() for s in diagram.GetSystems()]
    assert len(set(names)) == len(names)
    blocks = {"target": ([], ["target_position", "target_heading", "target_speed"]),
              "target_timers": ([], ["gamma_t_sample"]),
              "pace": (["gamma", "gamma_t_sample"], ["gamma_dot_d", "saturated", "state"]),
              "network": (["gamma", "gamma_dot"], ["messages"]),
              "coordination": (["messages", "gamma_dot_d"], ["gamma", "gamma_dot", "chi_I"]),
              "tracker": (["pose", "gamma", "gamma_dot"], ["command", "reference"]),
              "uav": (["command"], ["pose"])}
    systems = {s.get_name(): s for s in diagram.GetSystems()}
    for name, (inputs, outputs) in blocks.items():
        system = systems[name]
        assert [system.get_input_port(i).get_name()
                for i in range(system.num_input_ports())] == inputs, name
        assert [system.get_output_port(i).get_name()
                for i in range(system.num_output_ports())] == outputs, name
    # The cost of a mission does not grow with n in systems: the same diagram for 3 or 30.
    assert len(names) == 18  # 17 + the log of the PacePI state (the assumption checks)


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
    assert "pace" in text and "gamma_dot_d" in text and "coordination" in text
    assert stamped_digest(out) == stamped_digest("diagrams/paper_3uav.svg")
    assert cli.main(["diagram", "diagrams/paper_3uav.yaml", "-o", str(tmp_path / "x.bmp"),
                     "--plan", str(tmp_path / "plan" / "plan.npz")]) == 2


@pytest.mark.skipif(__import__("shutil").which("dot") is None,
                    reason="Graphviz 'dot' is not installed (make test installs it with apt-get)")
def test_diagram_without_o_writes_into_out_and_leaves_git_status_clean(tmp_path, paper,
                                                                        paper_plan, monkeypatch):
    """`drake-mon diagram diagrams/paper_3uav.yaml` from the repository's root, as the README
    says it: the picture goes to out/paper_3uav.svg (ignored), never over the committed
    diagrams/paper_3uav.svg."""
    from drake_mon.planning import save_plan

    root = Path(__file__).resolve().parents[1]

    def status():
        return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"],
                              cwd=root, capture_output=True, text=True, check=True).stdout

    save_plan(paper_plan, paper, tmp_path / "plan")
    committed = (root / "diagrams" / "paper_3uav.svg").read_bytes()
    before = status()
    written = root / "out" / "paper_3uav.svg"
    monkeypatch.chdir(root)
    try:
        assert cli.main(["diagram", "diagrams/paper_3uav.yaml", "--plan",
                         str(tmp_path / "plan" / "plan.npz")]) == 0
        assert stamped_digest(written) == stamped_digest("diagrams/paper_3uav.svg")
        assert status() == before
        assert (root / "diagrams" / "paper_3uav.svg").read_bytes() == committed
    finally:
        written.unlink(missing_ok=True)


FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture(scope="module")
def stored():
    """The paper mission's log (sampled delivery), scenario and plan as they were before the
    fleet-level redesign (``source_commit`` in the log names the code that wrote it; the
    scenario is diagrams/paper_3uav.yaml of that commit, whose online values issue 11 has
    since changed). The log spans [0, t_f], as every run did before the horizon followed γ."""
    with np.load(FIXTURES / "paper_mission_sampled.npz") as f:
        log = {k: f[k] for k in f.files}
    scenario = load_scenario(FIXTURES / "paper_mission_sampled.yaml")
    scenario.t_final = scenario.t_f
    c = scenario.coordination
    assert [c.a, c.b, c.k, c.kp, c.ki] == [float(log[k]) for k in ("a", "b", "k", "kp", "ki")]
    return log, scenario, Plan.from_arrays(dict(np.load(FIXTURES / "paper_plan.npz")))


def _biased_first_sample(monkeypatch):
    """The sensor's first sample as the stored log's code had it: γ̂ = γ₀ stamped one period
    early at rate 1 (0.1 s ahead of the target at t = 0; issue 32 removed that bias)."""
    from drake_mon.systems.target_timer import TargetSensor

    def initial_sample(self, target_abscissa=0.0):
        gamma0 = target_abscissa / self._model.nominal.nominal_speed
        return [gamma0, 1.0, -self.period], [gamma0, target_abscissa, 0.0]

    monkeypatch.setattr(TargetSensor, "initial_sample", initial_sample)


def test_redesigned_diagram_flies_the_stored_paper_mission(stored, monkeypatch):
    log_before, paper, the_plan = stored
    _biased_first_sample(monkeypatch)
    log = simulate(paper, the_plan, reuse=False)
    np.testing.assert_array_equal(log.t, log_before["t"])
    np.testing.assert_array_equal(log.graph_adjacency, log_before["graph_adjacency"])
    np.testing.assert_allclose(log.uav_state[..., :2], log_before["uav_state"][..., :2],
                               rtol=0, atol=1e-4)
    # γ differs by up to ~1e-5 s, not 1e-6: the leaders' sensor now measures the target's
    # true trajectory, where before it measured the Target system as integrated by RK2
    # (2.5e-5 m off during the speed-up ramp). The next test removes that difference.
    np.testing.assert_allclose(log.gamma, log_before["gamma"], rtol=0, atol=2e-5)
    np.testing.assert_array_equal(log.target_position, log_before["target_position"])


def test_with_the_same_target_measurements_the_mission_is_unchanged(stored, monkeypatch):
    """Fed the target positions the old sensor saw (the logged RK2 target), the redesigned
    diagram reproduces the stored log: γ within 1e-6 s (in fact bit for bit), positions within
    1e-4 m (in fact ~1e-10 m, the reference's polynomials being re-expanded)."""
    from drake_mon.path import TargetModel
    log_before, paper, the_plan = stored

    def logged_target(self, t):
        return log_before["target_position"][np.rint(np.asarray(t) * paper.log_rate).astype(int)]

    monkeypatch.setattr(TargetModel, "true_position", logged_target)
    _biased_first_sample(monkeypatch)
    log = simulate(paper, the_plan, reuse=False)
    for name in ("gamma", "gamma_dot", "gamma_dot_d", "gamma_t"):
        np.testing.assert_allclose(getattr(log, name), log_before[name], rtol=0, atol=1e-6,
                                   err_msg=name)
    np.testing.assert_allclose(log.chi_I[:, paper.followers],
                               log_before["chi_I"][:, paper.followers], rtol=0, atol=1e-6)
    np.testing.assert_allclose(log.uav_state, log_before["uav_state"], rtol=0, atol=1e-4)
    np.testing.assert_allclose(log.uav_command, log_before["uav_command"], rtol=0, atol=1e-4)
    assert np.max(np.abs(log.gamma - log_before["gamma"])) < 1e-9


def _eq14_by_hand(scenario, log, samples, t_end):
    """Eq. 14 with L(t) from the log's graph sequence and Eq. 23 on the leaders (the pace
    law with the stabilizing sign, anti-windup), integrated by scipy at tight tolerances,
    restarted at every network/sensor update. Returns γ at the log's times."""
    from scipy.integrate import solve_ivp
    c = scenario.coordination
    n, leaders = scenario.n, scenario.leaders
    followers = scenario.followers
    T = 1.0 / scenario.network.rate
    hi, lo = 1.0 + c.gamma_dot_d_max, 1.0 - c.gamma_dot_d_max

    filtered = c.pace_law == "rate_limited"
    n_l = len(leaders)

    def rhs(t, x, L, sample):
        g, gd, chi = x[:n], x[n:2 * n], x[2 * n:2 * n + len(followers)]
        integral = x[2 * n + len(followers):2 * n + len(followers) + n_l]
        e = sample[:, 0] + sample[:, 1] * (t - sample[:, 2]) - g[leaders]
        u = 1.0 + c.kp * e + c.ki * integral
        pace = np.empty(n)
        v = np.clip(u, lo, hi)
        if filtered:  # γ̇_d follows v at a rate clipped to γ̈_d,max
            y = x[-n_l:]
            pace[leaders] = y
            y_dot = np.clip(c.pace_bandwidth * (v - y), -c.gamma_ddot_d_max,
                            c.gamma_ddot_d_max)
        else:
            pace[leaders] = v
            y_dot = np.zeros(0)
        pace[followers] = chi
        coupling = L @ g
        wind = ((u > hi) & (e > 0)) | ((u < lo) & (e < 0))
        return np.concatenate([gd, -c.b * (gd - pace) - c.a * coupling,
                               -c.k * coupling[followers], np.where(wind, 0.0, e), y_dot])

    x = np.concatenate([[v.initial_gamma for v in scenario.vehicles], np.ones(n),
                        np.ones(len(followers)), np.zeros(n_l),
                        np.ones(n_l if filtered else 0)])
    K = int(round(t_end / T))
    out = np.empty((len(log.t), n))
    for k in range(K):
        m = np.searchsorted(log.graph_times, k * T + 1e-9) - 1
        A = log.graph_adjacency[m]
        L = np.diag(A.sum(1)) - A
        sample = np.array([seq[k] for seq in samples])
        inside = (log.t >= k * T - 1e-9) & (log.t < (k + 1) * T - 1e-9)
        sol = solve_ivp(rhs, (k * T, (k + 1) * T), x, method="DOP853", rtol=1e-12,
                        atol=1e-12, t_eval=np.append(log.t[inside], (k + 1) * T),
                        args=(L, sample))
        out[inside] = sol.y[:n, :-1].T
        x = sol.y[:, -1]
    out[-1] = x[:n]
    return out


@pytest.mark.parametrize("initial_gamma", [None, (0.25, -0.15, 0.0)],
                         ids=["paper", "large_initial_error"])
def test_continuous_delivery_is_eq14_exactly(paper_plan, initial_gamma):
    """With ``network.delivery: continuous`` the log is Eq. 14 over its own graph sequence.

    The shipped integrator (fixed-step RK2 at the 0.05 s log step) is itself off Eq. 14 by its
    own integration error in a transient; at a tight error-controlled RK3 the diagram and the
    independent integration agree to ≤ 1e-4 s (measured 1.4e-10 s over 60 s on the paper
    mission, 2.4e-10 s with the large initial error). Sampled delivery (dead reckoning) is off
    Eq. 14 by ~d_i max|γ̈| Δt²/2 per update: 7.2e-5 s on the paper mission, whose |γ̈| stays
    below 0.1 (bound (5)), too little to tell the two apart at 1e-4 s; with the initial errors
    of the earlier paper scenario (0.25/−0.15/0 s, |γ̈| = 1.06 at t = 0) 3.6e-4 s, so there the
    test also shows that it would catch sampled delivery."""
    from pydrake.systems.analysis import SimulatorConfig
    from drake_mon.mission import leader_sensors
    from drake_mon.path import TargetModel
    s = load_scenario("diagrams/paper_3uav.yaml")
    if initial_gamma is not None:
        for vehicle, gamma0 in zip(s.vehicles, initial_gamma):
            vehicle.initial_gamma = gamma0
    s.network.delivery = "continuous"
    s.t_final = 60.0
    s.simulator = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-9,
                                  max_step_size=0.05)
    log = simulate(s, paper_plan)
    samples = [sensor.sample_sequence(60.0)
               for sensor in leader_sensors(s, TargetModel(s.target), s.random_seed)]
    by_hand = _eq14_by_hand(s, log, samples, 60.0)
    assert np.max(np.abs(log.gamma - by_hand)) <= 1e-4
    if initial_gamma is not None:
        # Sampled delivery (dead reckoning) is not Eq. 14: it differs by more than that.
        s.network.delivery = "sampled"
        sampled = simulate(s, paper_plan)
        assert np.max(np.abs(sampled.gamma - by_hand)) > 2e-4


_MEMORY_PROBE = """
import gc, os, sys
import numpy as np
from drake_mon.mission import simulate
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario

def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

s = load_scenario("diagrams/paper_3uav.yaml")
s.t_final = 1.0
plan = Plan.from_arrays(dict(np.load(sys.argv[1])))
reuse, collect = sys.argv[2] == "reuse", sys.argv[3] == "collect"
# A built mission's pydrake objects (builder, ports, diagram) form reference cycles, freed by
# the cyclic garbage collector: without reuse, collect every 20 missions so that RSS shows
# what stays behind, not when the collector last ran (flat after the first ~20 missions,
# measured). With reuse (simulate's default) the caller need not collect at all.
for seed in range(40):
    simulate(s, plan, seed=seed, reuse=reuse)
if collect:
    gc.collect()
before = rss_mb()
for seed in range(40, 240):
    log = simulate(s, plan, seed=seed, reuse=reuse)
    if collect and seed % 20 == 0:
        gc.collect()
if collect:
    gc.collect()
assert log.t[-1] == 1.0
print(rss_mb() - before)
"""


@pytest.mark.parametrize("mode", [("reuse", "never collect"), ("build", "collect")])
def test_two_hundred_missions_in_one_process_do_not_grow_memory(mode):
    """Nothing of a mission stays behind. Re-armed (``simulate``'s reuse) the caller never
    needs to collect; built afresh, no Python-subclassed system (pydrake never frees them) is
    built per paper mission and the cyclic collector frees the rest. Before the redesign each
    mission kept ~3.5 MB (700 MB for these 200). A fresh process, so that the measure is the
    missions' alone."""
    run = subprocess.run([sys.executable, "-c", _MEMORY_PROBE,
                          str(FIXTURES / "paper_plan.npz"), *mode],
                         capture_output=True, text=True, check=True)
    grown = float(run.stdout.strip().splitlines()[-1])
    assert grown < 8.0, f"RSS grew by {grown:.1f} MB over 200 missions"

