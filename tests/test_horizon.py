"""A slow target: the horizon follows the virtual time (drake_mon.mission.horizon), every intercept is
flown to, and "not reached" is never a miss — in the verdict, mission.json, Fig. 6, the
animation and a campaign's summary.csv.

The shipped ``diagrams/slow_target.yaml`` (4 UAVs, 2 leaders, the target 15 % slow from 50 s,
the last intercept at γ_4 = t_f = 140 s) is planned once here with its own planner (SNOPT,
~3 s)."""

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from drake_mon.viz import animate, figures, scene
from drake_mon.metrics.horizon import beyond_t_f, beyond_t_f_phrase
from drake_mon.mission import horizon
from drake_mon.campaign import run_campaign
from drake_mon.campaign.summary import read_summary
from drake_mon.cli import main
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import simulate
from drake_mon.planning import plan, save_plan
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SLOW = ROOT / "diagrams" / "slow_target.yaml"


@pytest.fixture(scope="module")
def slow():
    return load_scenario(SLOW)


@pytest.fixture(scope="module")
def slow_plan(slow):
    return plan(slow)


@pytest.fixture(scope="module")
def plan_file(slow, slow_plan, tmp_path_factory):
    folder = tmp_path_factory.mktemp("slow_plan")
    save_plan(slow_plan, slow, folder)
    return folder / "plan.npz"


@pytest.fixture(scope="module")
def default_run(slow, slow_plan):
    log = simulate(slow, slow_plan)
    return log, evaluate_mission(log, slow_plan, slow)


def _short(tmp_path, t_final=140.0):
    data = yaml.safe_load(open(SLOW))
    data["t_final"] = t_final
    path = tmp_path / "slow_short.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True))
    return path


def test_shipped_slow_target_has_its_last_intercept_after_t_f(slow):
    """The scenario is what it says: the target slows, within what the pace law can follow,
    and the last intercept is scheduled at t_f."""
    (change,) = slow.target.speed_changes
    assert change.speed < slow.target.nominal_speed
    assert 1 - change.speed / slow.target.nominal_speed < slow.coordination.gamma_dot_d_max
    assert max(slow.intercept_times()) == slow.t_f and slow.t_final is None
    assert len(slow.leaders) == 2 and slow.n == 4


def test_default_run_flies_past_t_f_until_every_intercept_is_reached(slow, slow_plan,
                                                                     default_run):
    log, m = default_run
    assert m.success and m.verdict.startswith("success — requirements met"), m.verdict
    eps = slow_plan.epsilon
    for x in m.intercepts:
        assert x["outcome"] == "intercepted", x
        assert x["miss_distance"] <= eps and x["closest_approach"]["distance"] <= eps
    assert m.intercept_counts == {"intercepted": 4, "missed": 0, "not reached": 0}
    # The target is late, so is every intercept after the first; the last one comes after
    # t_f in clock time — a run ending at t_f would not have reached it.
    times = [x["time"] for x in m.intercepts]
    assert all(t > T + 1.0 for t, T in zip(times[1:], slow_plan.intercept_times[1:]))
    assert times[-1] > slow.t_f + 5.0
    assert np.interp(slow.t_f, log.t, log.gamma[:, 3]) < slow_plan.intercept_times[3] - 5.0
    # The monitor ended the run at the first step at which every γ_i had passed T_i by Δ/4.
    goal = slow_plan.intercept_times + horizon.margin(slow)
    assert log.ending == horizon.Ending(float(log.t[-1]), "intercepts passed")
    assert np.all(log.gamma[-1] >= goal) and not np.all(log.gamma[-2] >= goal)
    assert log.t[-1] < horizon.longest(slow)
    h = m.horizon
    assert h["t_end"] == log.t[-1] and h["ended_by"] == "intercepts passed"
    assert "went on past t_f" in h["explained"]
    # The vehicles flew the plans' straight continuation beyond t_f: within their limits and
    # apart, as far as the run took them.
    beyond = h["beyond_t_f"]
    assert beyond["flown"] and beyond["holds"]
    assert beyond["gamma_max"] == pytest.approx(log.gamma[-1].max())
    s = beyond["speed"]
    assert slow.limits.v_min <= s["min"] <= s["max"] <= slow.limits.v_max
    assert beyond["separation"]["worst"] >= slow.d_safe
    assert m.min_separation >= slow.d_safe
    # And inside the bounds Theorem 1 speaks of, slow-down and all.
    for key in ("(4)", "(5)", "(9)", "(17)", "(18)"):
        assert m.theorem1["conditions"][key]["holds"], key


def test_replayed_sequences_cover_the_whole_default_run(slow, slow_plan, default_run):
    """The mission replays the sensor and network sequences computed before the run; for a
    default run they cover the longest it can last, so the run past t_f is the same as a run
    told to end at that time from the start (whose sequences end there), bit for bit."""
    log, _ = default_run
    t_end = float(log.t[-1])
    assert t_end > slow.t_f + 5.0
    explicit = simulate(slow, slow_plan, t_final=t_end)
    assert explicit.ending == horizon.Ending(t_end, "t_final")
    for name in ("t", "gamma", "gamma_dot", "gamma_dot_d", "gamma_t", "uav_state",
                 "graph_times", "graph_adjacency"):
        np.testing.assert_array_equal(getattr(log, name), getattr(explicit, name), name)
    # Past t_f the leaders' estimate still moves with each new sample, and the graph keeps
    # switching (20 % dropouts): neither sequence ran out at t_f.
    late = log.t > slow.t_f + 1.0
    assert np.unique(log.gamma_t[late]).size > 5 * (t_end - slow.t_f - 1.0)
    assert np.count_nonzero(log.graph_times > slow.t_f + 1.0) > 5


def test_short_t_final_reports_not_reached_not_a_miss(slow, plan_file, tmp_path):
    """The same mission cut at t_final = t_f: the last intercept is "not reached" with no
    distance of any kind, the run exits 0 with a failed verdict, and the figures and the
    animation say "not reached" too."""
    out = tmp_path / "run"
    assert main(["run", str(_short(tmp_path)), "-o", str(out), "--plan",
                 str(plan_file)]) == 0
    report = json.loads((out / "mission.json").read_text())
    m = report["metrics"]
    assert not report["success"] and report["verdict"].startswith("failed — monitoring")
    *reached, last = m["intercepts"]
    assert [x["outcome"] for x in reached] == ["intercepted"] * 3
    assert last["outcome"] == "not reached"
    for field in ("time", "miss_distance", "heading_error", "closest_approach"):
        assert last[field] is None, field
    assert last["gamma_end"] < last["scheduled_time"]
    assert m["intercept_counts"] == {"intercepted": 3, "missed": 0, "not reached": 1}
    assert m["worst_miss_distance"] == max(x["miss_distance"] for x in reached)
    assert m["requirements"]["monitoring"]["vehicle"] != "uav4"
    assert m["horizon"]["ended_by"] == "t_final" and m["horizon"]["t_end"] == 140.0
    verdict = report["verdict"]
    assert (f"uav4 not reached: γ_4 = {last['gamma_end']:.1f} s < 140 s at the end, "
            "t = 140.0 s (the run ends at t_final = 140 s, as given)") in verdict
    assert "missed" not in verdict
    assert (out / "fig6_snapshots.png").stat().st_size > 0

    # Fig. 6: each column at its row's own intercept instant; the one not reached at the end.
    from drake_mon.mission.log import MissionLog
    log = MissionLog.load(out / "mission.npz")
    s = load_scenario(_short(tmp_path))
    p = scene.load_mission(out).plan
    fig = figures.fig6_snapshots(log, p, s)
    titles = [ax.get_title() for ax in fig.axes]
    assert "uav2 intercepted at t = " in titles[1]
    assert titles[3].endswith(f"uav4 not reached: γ_4 = {last['gamma_end']:.1f} s < 140 s at "
                              "t = 140.0 s")
    figures.plt.close(fig)
    # The animation's line of outcomes: nothing but "…" for uav4 until the log ends.
    data = scene.load_mission(out)
    records = data.intercepts()
    assert animate.intercept_status(records, 139.0, 140.0).endswith("uav4 …")
    final = animate.intercept_status(records, 140.0, 140.0)
    assert final.endswith("uav4 not reached") and final.count(" m") == 3
    # The replay marks the three intercepts reached, and none for uav4.
    from drake_mon.viz.replay import build_replay
    meshcat = build_replay(data, fps=0.2)
    assert [meshcat.HasPath(f"/drake_mon/intercepts/uav{i}") for i in range(1, 5)] == [
        True, True, True, False]
    del meshcat


def test_run_that_hits_the_longest_default_run_says_so(slow, slow_plan, monkeypatch):
    """A default run whose virtual times do not get there by the longest default run ends
    there, and the verdict says why the intercept was not reached."""
    monkeypatch.setattr(horizon, "longest", lambda scenario: scenario.t_f + 5.0)
    log = simulate(slow, slow_plan)
    assert log.ending == horizon.Ending(slow.t_f + 5.0, "longest")
    m = evaluate_mission(log, slow_plan, slow)
    assert m.intercepts[-1]["outcome"] == "not reached"
    assert "to the longest default run, t = 145.00 s" in m.verdict


def test_campaign_over_the_slowdown_keeps_reached_missed_and_not_reached_apart(
        slow, plan_file, tmp_path):
    """Within γ̇_d,max (15 %) every intercept is reached and made; beyond it (40 %) the pace
    law saturates, the fleet runs ahead and the later intercepts are reached and missed; cut
    at t_final = t_f, the last one is not reached — counted apart, with no miss distance."""
    (tmp_path / "plan.npz").write_bytes(plan_file.read_bytes())
    text = f"""
name: slowdown
base: {SLOW}
plan: plan.npz
parameters:
  - field: target.speed_changes[0].speed
    values: [0.85, 0.6]
runs: 1
master_seed: 3
"""
    rows = {}
    for name, fixed in (("default", ""), ("cut", "fixed: {t_final: 140.0}\n")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(text + fixed)
        run_campaign(path, tmp_path / name, workers=0, progress=False)
        summary = read_summary(tmp_path / name / "summary.csv")
        rows[name] = {float(r["target.speed_changes[0].speed"]): r for r in summary}
    header = list(next(iter(rows["default"].values())))
    for column in ("worst_miss_distance", "intercepted", "missed", "not_reached", "t_end"):
        assert column in header
    eps = slow.planner.epsilon

    def counts(row):
        return tuple(int(row[c]) for c in ("intercepted", "missed", "not_reached"))

    made = rows["default"][0.85]
    assert counts(made) == (4, 0, 0) and made["success"] == "True"
    assert float(made["worst_miss_distance"]) <= eps and float(made["t_end"]) > slow.t_f
    ahead = rows["default"][0.6]
    reached, missed, not_reached = counts(ahead)
    assert missed >= 2 and not_reached == 0 and reached + missed == 4
    assert float(ahead["worst_miss_distance"]) > eps and ahead["success"] == "False"
    cut = rows["cut"][0.85]
    assert counts(cut) == (3, 0, 1) and cut["success"] == "False"
    assert float(cut["worst_miss_distance"]) <= eps  # the not-reached one has no distance
    assert float(cut["t_end"]) == 140.0 and "not reached" in cut["verdict"]
    cut_ahead = rows["cut"][0.6]
    assert int(cut_ahead["missed"]) >= 1 and int(cut_ahead["not_reached"]) >= 1


# ----------------------------------------------------------------------------------------
# The continuation beyond t_f, checked on a hand-made plan
# ----------------------------------------------------------------------------------------
def _two_line_plan(t_f=100.0):
    """Vehicle 1 flies (0, 0) → (100, 0), vehicle 2 (0, 20) → (100, 10), both straight at
    constant velocity (degree-3 Bézier, one segment): 10 m apart at t_f and closing at
    0.1 m per virtual second, so their continuations meet at γ = 2 t_f."""
    ends = np.array([[[0.0, 0.0], [100.0, 0.0]], [[0.0, 20.0], [100.0, 10.0]]])
    cps = np.stack([np.linspace(e[0], e[1], 4) for e in ends])[:, None]  # (2, 1, 4, 2)
    return Plan(control_points=cps, segment_breaks=np.array([0.0, t_f]), t_f=t_f,
                intercept_times=np.array([50.0, 100.0]),
                intercept_headings=np.zeros(2), target_at_intercepts=np.zeros((2, 2)),
                v_min=0.5, v_max=2.0, omega_max=0.5, d_safe=1.5, epsilon=0.5)


def _log_to(gamma_end, pace, t_f=100.0):
    t = np.linspace(0.0, gamma_end / pace, 400)
    gamma = np.stack([pace * t] * 2, axis=1)
    return SimpleNamespace(t=t, gamma=gamma, gamma_dot=np.full_like(gamma, pace))


def _scenario(v_max=2.0):
    return SimpleNamespace(names=["a", "b"], d_safe=1.5,
                           limits=SimpleNamespace(v_min=0.5, v_max=v_max))


def test_beyond_t_f_finds_where_the_continuations_meet():
    p = _two_line_plan()
    check = beyond_t_f(_log_to(150.0, 1.0), p, _scenario())
    assert check["flown"] and check["speed"]["holds"]
    # At γ = 150 the continuations are 5 m apart: the separation holds.
    assert check["separation"]["worst"] == pytest.approx(5.0, rel=1e-9)
    assert check["holds"] and beyond_t_f_phrase(check) == ""
    # Flown on to γ = 200 they meet there.
    check = beyond_t_f(_log_to(200.0, 1.0), p, _scenario())
    assert not check["holds"] and check["separation"]["worst"] == pytest.approx(0.0, abs=1e-9)
    assert check["separation"]["gamma"] == pytest.approx(200.0)
    phrase = beyond_t_f_phrase(check)
    assert phrase.startswith("beyond t_f = 100 s (to γ = 200.0 s) the plans cannot be flown")
    assert "a–b planned 0.000 m apart < d_safe = 1.5 m at γ = 200.0 s" in phrase


def test_beyond_t_f_checks_the_speed_the_pace_demands():
    p = _two_line_plan()  # end speeds 1 m/s and √1.01 m/s
    check = beyond_t_f(_log_to(120.0, 1.25), p, _scenario(v_max=1.2))
    assert not check["speed"]["holds"] and check["separation"]["holds"]
    assert check["speed"]["max"] == pytest.approx(1.25 * math.sqrt(1.01))
    assert check["speed"]["max_vehicle"] == "b"
    assert "b would fly at 1.26 m/s > v_max = 1.2 m/s" in beyond_t_f_phrase(check)
    # Before t_f nothing is checked.
    early = beyond_t_f(_log_to(90.0, 1.0), p, _scenario(v_max=0.1))
    assert not early["flown"] and early["holds"] and early["speed"] is None


def test_a_default_run_that_could_last_for_ever_needs_t_final():
    """γ̇ bounds close to 1 allow a pace close to 0: the longest default run is then no
    duration, and the scenario must say when to stop."""
    from drake_mon.util.errors import ScenarioError
    from drake_mon.scenario import parse_scenario

    text = SLOW.read_text()
    slow_bounds = (text.replace("gamma_dot_max: 0.3 ", "gamma_dot_max: 0.99999 ")
                   .replace("gamma_dot_d_max: 0.25 ", "gamma_dot_d_max: 0.99999 "))
    with pytest.raises(ScenarioError, match=r"t_final: must be given: the longest default run"
                                            r".* \(1e-05\), would be 1\.\d+e\+07 s"):
        parse_scenario(slow_bounds)
    assert parse_scenario(slow_bounds + "t_final: 200.0\n").longest_duration() == 200.0
    assert load_scenario(SLOW).longest_duration() == pytest.approx(
        (140.0 + 35.0 / 4) / (1 - 0.3))
