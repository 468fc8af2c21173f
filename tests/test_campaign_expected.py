"""Campaign results against expectations computed independently of the campaign code.

A small campaign (3 UAVs, the network a two-graph schedule uav1–uav2 / uav2–uav3 of 1 s each,
packet loss 0 or 0.5, a random initial γ of uav1, t_final = 15 s) run by the campaign runner,
and then:

* every run re-simulated on its own — its scenario built here from the paper file with
  ``dataclasses.replace``, its seed computed here from ``numpy.random.SeedSequence`` as the
  campaign file's documentation says — must give the summary's figures exactly;
* μ(T) for T = 2 s, by hand: every 2 s window holds 1 s of each graph, so ∫L̄ dt = L̄(P₃) of
  the path uav1–uav2–uav3, whose reduced Laplacian has λ_min = 1 (the path's eigenvalues are
  0, 1, 3), and μ(2) = λ_min/(n T) = 1/6; the expected graph of a schedule with packet loss p
  is (1 − p) times it, so the setting's μ is (1 − p)/6; a run without losses had exactly the
  schedule's graphs, so its μ is 1/6 too.
"""

import csv
import dataclasses
import io
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_mon.campaign import run_campaign
from drake_mon.util.files import write_npz
from drake_mon.metrics import evaluate_mission
from drake_mon.mission import simulate
from drake_mon.planning.plan import Plan
from drake_mon.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
from reference_plan import offset_path_plan  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"
SCHEDULE = """schedule:
    - {duration: 1.0, edges: [[uav1, uav2]]}
    - {duration: 1.0, edges: [[uav2, uav3]]}
"""
CAMPAIGN = """
name: expected
base: base.yaml
plan: plan.npz
fixed: {t_final: 15.0}
parameters:
  - field: network.dropout_probability
    values: [0.0, 0.5]
  - field: "vehicles[uav1].initial_gamma"
    distribution: uniform
    low: -0.5
    high: 0.5
runs: 2
master_seed: 31
plot: {mu_window: 2.0}
"""
MASTER_SEED, T_FINAL, N_RUNS = 31, 15.0, 4


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("expected")
    text = PAPER.read_text()
    text, count = re.subn(r"^  schedule: \[\].*$", "  " + SCHEDULE.rstrip().replace(
        "\n", "\n  "), text, flags=re.M)
    assert count == 1
    (folder / "base.yaml").write_text(text)
    base = load_scenario(folder / "base.yaml")
    plan = offset_path_plan(base)
    write_npz(folder / "plan.npz", plan.arrays())
    (folder / "campaign.yaml").write_text(CAMPAIGN)
    run_campaign(folder / "campaign.yaml", folder / "out", workers=0, progress=False)
    rows = list(csv.DictReader(io.StringIO((folder / "out" / "summary.csv").read_text())))
    return base, Plan.from_arrays(plan.arrays()), rows


def test_the_runs_are_the_settings_and_seeds_of_the_file(campaign):
    _, _, rows = campaign
    assert [int(r["run"]) for r in rows] == list(range(N_RUNS))
    children = np.random.SeedSequence(MASTER_SEED).spawn(N_RUNS)
    for i, row in enumerate(rows):
        assert int(row["seed"]) == int(children[i].generate_state(1)[0])
        assert float(row["network.dropout_probability"]) == [0.0, 0.5][i // 2]
        assert -0.5 <= float(row["vehicles[0].initial_gamma"]) <= 0.5
    # Random per run: the two runs of a setting differ.
    assert rows[0]["vehicles[0].initial_gamma"] != rows[1]["vehicles[0].initial_gamma"]


def test_every_run_re_simulated_on_its_own_gives_the_summary(campaign):
    base, plan, rows = campaign
    for row in rows:
        network = dataclasses.replace(
            base.network, dropout_probability=float(row["network.dropout_probability"]))
        vehicles = list(base.vehicles)
        vehicles[0] = dataclasses.replace(vehicles[0],
                                          initial_gamma=float(row["vehicles[0].initial_gamma"]))
        scenario = dataclasses.replace(base, network=network, vehicles=vehicles,
                                       t_final=T_FINAL)
        log = simulate(scenario, plan, seed=int(row["seed"]))
        m = evaluate_mission(log, plan, scenario).to_dict()
        assert row["status"] == "ok"
        assert float(row["t_end"]) == pytest.approx(T_FINAL) == float(log.t[-1])
        assert float(row["min_separation"]) == m["min_separation"]
        assert float(row["coordination_error_final"]) == m["coordination_error_final"]
        assert float(row["x_tc_max_after_transient"]) == m["x_tc_max_after_transient"]
        assert row["verdict"] == m["verdict"]
        # No intercept falls in 15 s (the first is at 50 s).
        assert int(row["not_reached"]) == 3 and row["worst_miss_distance"] == ""
        # And the coordination error it reports is the spread of the γ_i at the end.
        spread = float(log.gamma[-1].max() - log.gamma[-1].min())
        assert float(row["coordination_error_final"]) == pytest.approx(spread, rel=1e-9)


def test_mu_of_the_settings_and_of_a_run_without_losses_by_hand(campaign):
    _, _, rows = campaign
    for row in rows:
        p = float(row["network.dropout_probability"])
        assert float(row["mu_setting"]) == pytest.approx((1 - p) / 6, rel=1e-9)
        if p == 0.0:
            assert float(row["mu_run"]) == pytest.approx(1 / 6, rel=1e-9)
        else:
            # Losing links only lowers μ of the run.
            assert float(row["mu_run"]) < 1 / 6
