"""Monte-Carlo campaigns (drake_mon.campaign): the file, the runner, resume, Dask, failures.

Short missions (t_final = 15 s) over the paper scenario with a plan made without IPOPT
(tests/reference_plan.py), so that the whole file runs in well under a minute and a half.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from drake_mon.campaign import (expand_runs, load_campaign, parse_campaign, planning_key,
                                run_campaign)
from drake_mon.campaign.runner import CampaignRunsFailed
from drake_mon.campaign.fields import base_scenario_dict
from drake_mon.cli import main
from drake_mon.util.errors import ScenarioError
from drake_mon.util.files import write_npz
from drake_mon.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).parent))
from reference_plan import offset_path_plan  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"

SMALL = f"""
name: small
base: {PAPER}
plan: plan.npz
fixed: {{t_final: 15.0}}
parameters:
  - field: network.dropout_probability
    values: [0.0, 0.6]
  - field: vehicles[*].initial_gamma
    distribution: uniform
    low: -1.0
    high: 1.0
runs: 2
master_seed: 11
"""


def _write(folder: Path, text: str, name="campaign.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    plan_file = folder / "plan.npz"
    if not plan_file.exists():
        write_npz(plan_file, offset_path_plan(load_scenario(PAPER)).arrays())
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small campaign and its summary computed in this process (the reference)."""
    folder = tmp_path_factory.mktemp("small")
    path = _write(folder, SMALL)
    result = run_campaign(path, folder / "ref", workers=0, progress=False)
    return path, (folder / "ref" / "summary.csv").read_bytes(), result


# ----------------------------------------------------------------------------------------
# The campaign file
# ----------------------------------------------------------------------------------------
def test_dropout_campaign_file_expands_to_200_paper_runs():
    c = load_campaign(ROOT / "diagrams" / "campaign_dropout.yaml")
    runs = expand_runs(c)
    assert len(runs) == 200
    levels = sorted({r.params["network.dropout_probability"] for r in runs})
    assert levels == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    # Only online parameters vary: one plan for all 200 runs.
    assert len({planning_key(r.scenario) for r in runs}) == 1
    # common_seeds: run r has the same seed at every level, seeds differ between runs.
    by_level = {}
    for r in runs:
        by_level.setdefault(r.params["network.dropout_probability"], []).append(r.seed)
    assert all(seeds == by_level[0.0] for seeds in by_level.values())
    assert len(set(by_level[0.0])) == 20


def test_seeds_come_from_seed_sequence_spawn(tmp_path):
    c = parse_campaign(SMALL.replace("plan: plan.npz\n", ""), base_dir=tmp_path)
    runs = expand_runs(c)
    children = np.random.SeedSequence(11).spawn(4)
    assert [r.seed for r in runs] == [int(ch.generate_state(1)[0]) for ch in children]
    assert [r.index for r in runs] == [0, 1, 2, 3]
    assert [r.setting for r in runs] == [0, 0, 1, 1]
    again = expand_runs(c)
    assert [r.params for r in runs] == [r.params for r in again]
    # [*]: one independent draw per vehicle; the scenario carries the values.
    g = [runs[0].params[f"vehicles[{i}].initial_gamma"] for i in range(3)]
    assert len(set(g)) == 3 and all(-1 <= x <= 1 for x in g)
    assert [v["initial_gamma"] for v in runs[0].scenario["vehicles"]] == g


@pytest.mark.parametrize("text, where", [
    ("bogus: 1\n", "bogus: unknown field"),
    ("parameters:\n  - {field: network.nope, values: [1]}\n", "parameters[0].field"),
    ("parameters:\n  - {field: network.dropout_probability, values: [0.5, 1.0]}\n",
     "network.dropout_probability"),
    ("parameters:\n  - {field: coordination.a, distribution: gamma}\n",
     "parameters[0].distribution"),
    ("parameters:\n  - {field: coordination.a, distribution: uniform, low: 2, high: 1}\n",
     "parameters[0]"),
    ("parameters:\n  - {field: 'vehicles[nobody].initial_gamma', values: [1]}\n",
     "parameters[0].field"),
    ("runs: 0\n", "runs"),
])
def test_bad_campaign_names_the_field(tmp_path, text, where):
    with pytest.raises(ScenarioError) as e:
        parse_campaign(f"base: {PAPER}\n" + text, base_dir=tmp_path)
    assert where in str(e.value)


def test_fixed_plan_with_varied_planning_field_is_an_error(tmp_path):
    path = _write(tmp_path, SMALL.replace("network.dropout_probability", "limits.v_max")
                  .replace("[0.0, 0.6]", "[3.0, 3.2]"))
    with pytest.raises(ScenarioError, match="plan depends on"):
        run_campaign(path, tmp_path / "out", workers=0, progress=False)


# ----------------------------------------------------------------------------------------
# Reproducibility
# ----------------------------------------------------------------------------------------
def test_run_twice_gives_identical_summaries(small, tmp_path):
    path, reference, result = small
    assert result.n_runs == 4 and result.computed == 4 and result.errors == 0
    run_campaign(path, tmp_path / "again", workers=0, progress=False)
    assert (tmp_path / "again" / "summary.csv").read_bytes() == reference
    header = reference.decode().splitlines()[0].split(",")
    for column in ("run", "seed", "network.dropout_probability", "vehicles[2].initial_gamma",
                   "verdict", "worst_miss_distance", "min_separation",
                   "x_tc_max_after_transient", "bound_4_violated", "bound_5_violated",
                   "mu_setting", "mu_run"):
        assert column in header
    assert (tmp_path / "again" / "summary.png").stat().st_size > 0


def test_runs_are_identical_with_and_without_diagram_reuse(small, tmp_path, monkeypatch):
    """A worker re-arms its mission diagram for every run of the same shape (here all four:
    they differ in seed, dropout probability and initial virtual times); building each run's
    diagram afresh gives the same summary byte for byte."""
    from drake_mon.mission import run as mission  # the reuse cache lives with simulate
    from drake_mon.campaign import worker
    path, reference, _ = small
    monkeypatch.setattr(mission, "_REUSABLE", {})
    run_campaign(path, tmp_path / "reused", workers=0, progress=False)
    assert [m.runs for m in mission._REUSABLE.values()] == [4]  # one diagram, four runs
    assert (tmp_path / "reused" / "summary.csv").read_bytes() == reference
    monkeypatch.setattr(mission, "_REUSABLE", {})
    monkeypatch.setattr(worker, "REUSE", False)
    run_campaign(path, tmp_path / "fresh", workers=0, progress=False)
    assert mission._REUSABLE == {}
    assert (tmp_path / "fresh" / "summary.csv").read_bytes() == reference


def test_one_worker_and_two_workers_give_identical_summaries(small, tmp_path):
    path, reference, _ = small
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        # One worker replaced after every 2 runs (memory bound): still the same summary.
        run_campaign(path, out, workers=workers, progress=False,
                     runs_per_worker=2 if workers == 1 else None)
        assert (out / "summary.csv").read_bytes() == reference, f"{workers} workers"
    pids = {json.loads(p.read_text())["worker"]["pid"]
            for p in (tmp_path / "w1" / "runs").glob("*.json")}
    assert len(pids) == 2
    # Each worker pinned BLAS and OpenMP to one thread, and it was another process.
    record = json.loads((tmp_path / "w2" / "runs" / "run_000001.json").read_text())
    assert record["worker"]["blas_threads"] == 1
    assert record["worker"]["pid"] != os.getpid()
    assert record["status"] == "ok" and "intercepts" in record["metrics"]


def test_plan_computed_once_per_planning_key(tmp_path, monkeypatch):
    """Runs that vary only online parameters share a plan; a planning field gives one plan
    per value; a resumed campaign reuses the cached plans."""
    import drake_mon.campaign.plans as plans
    calls = []

    def fake_plan_task(task):
        from drake_mon.scenario import scenario_from_dict
        calls.append(task["scenario"]["limits"]["v_max"])
        p = offset_path_plan(scenario_from_dict(task["scenario"]))
        return {"status": "ok", "arrays": p.arrays(), "solver": "reference",
                "solver_status": "ok", "report": p.report.to_dict()}

    monkeypatch.setattr(plans, "plan_task", fake_plan_task)
    text = (SMALL.replace("plan: plan.npz\n", "")
            .replace("  - field: vehicles[*].initial_gamma\n    distribution: uniform\n"
                     "    low: -1.0\n    high: 1.0\n",
                     "  - field: limits.v_max\n    values: [3.0, 3.2]\n")
            .replace("runs: 2", "runs: 1"))
    path = _write(tmp_path, text)
    result = run_campaign(path, tmp_path / "out", workers=0, progress=False)
    assert result.n_runs == 4 and result.errors == 0
    assert sorted(calls) == [3.0, 3.2]
    keys = {row["plan_key"] for row in result.rows}
    assert len(keys) == 2
    assert all((tmp_path / "out" / "plans" / k / "plan.npz").is_file() for k in keys)
    # Resume after losing two runs: no planning, only the missing runs.
    for name in ("run_000001.json", "run_000002.json"):
        (tmp_path / "out" / "runs" / name).unlink()
    again = run_campaign(path, tmp_path / "out", workers=0, progress=False)
    assert again.computed == 2 and again.resumed == 2 and sorted(calls) == [3.0, 3.2]


# ----------------------------------------------------------------------------------------
# Nothing lost
# ----------------------------------------------------------------------------------------
def test_interrupted_campaign_resumes_with_every_run_exactly_once(tmp_path):
    text = SMALL.replace("runs: 2", "runs: 6")  # 12 runs
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    runs_dir = out / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_mon.cli", "sweep", str(path), "-o", str(out),
         "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if runs_dir.is_dir() and len(list(runs_dir.glob("run_*.json"))) >= 3:
                break
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool (its own session)
        proc.wait()
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns)
              for p in runs_dir.glob("run_*.json")}
    assert 3 <= len(before) < 12, "the sweep was not interrupted part way"
    assert not (out / "summary.csv").exists()

    assert main(["sweep", str(path), "-o", str(out), "--workers", "2"]) == 0
    names = sorted(p.name for p in runs_dir.iterdir())
    assert names == [f"run_{i:06d}.json" for i in range(12)]  # each once, no temp files
    for name, stat in before.items():  # the finished runs were not redone
        p = runs_dir / name
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == stat
    full = tmp_path / "full"
    run_campaign(path, full, workers=0, progress=False)
    assert (out / "summary.csv").read_bytes() == (full / "summary.csv").read_bytes()

    # Once more: nothing to do.
    result = run_campaign(path, out, workers=2, progress=False)
    assert result.computed == 0 and result.resumed == 12


def test_other_campaign_in_the_same_folder_is_refused(small, tmp_path):
    path, _, _ = small
    run_campaign(path, tmp_path / "out", workers=0, progress=False)
    other = _write(tmp_path / "other", SMALL.replace("master_seed: 11", "master_seed: 12"))
    with pytest.raises(Exception, match="different campaign"):
        run_campaign(other, tmp_path / "out", workers=0, progress=False)


def test_a_run_that_raises_is_recorded_and_reported(tmp_path, capsys):
    # kp ~ U(−1, 1): the runs that draw kp ≤ 0 fail the scenario's validation in the worker.
    text = SMALL.replace("vehicles[*].initial_gamma", "coordination.kp")
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("drake-mon: error:") and "raised" in err and "coordination.kp" in err
    rows = (out / "summary.csv").read_text().splitlines()
    header = rows[0].split(",")
    status = header.index("status")
    bad = [r for r in rows[1:] if r.split(",")[status] == "error"]
    good = [r for r in rows[1:] if r.split(",")[status] == "ok"]
    assert bad and good and len(bad) + len(good) == 4
    assert all("coordination.kp" in r for r in bad)
    record = json.loads((out / "runs" / "run_000000.json").read_text())
    if record["status"] == "error":
        assert "ScenarioError" in record["error"] and "Traceback" in record["traceback"]
    # Resuming keeps the recorded failures (they are not missing runs) and reports again.
    with pytest.raises(CampaignRunsFailed):
        run_campaign(path, out, workers=0, progress=False)


def test_runs_on_a_dask_local_cluster_through_scheduler(small, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, reference, _ = small
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        assert main(["sweep", str(path), "-o", str(out), "--scheduler",
                     cluster.scheduler_address]) == 0
    assert (out / "summary.csv").read_bytes() == reference
    pids = {json.loads(p.read_text())["worker"]["pid"] for p in (out / "runs").glob("*.json")}
    assert os.getpid() not in pids


def test_any_executor_and_saved_logs(small, tmp_path):
    from concurrent.futures import ThreadPoolExecutor
    from drake_mon.campaign.schema import Campaign  # noqa: F401 - the API's type
    path, reference, _ = small
    text = path.read_text() + "save_logs: true\n"
    path2 = _write(path.parent, text, "with_logs.yaml")
    with ThreadPoolExecutor(2) as ex:
        run_campaign(path2, tmp_path / "out", executor=ex, progress=False)
    assert (tmp_path / "out" / "summary.csv").read_bytes() == reference
    with np.load(tmp_path / "out" / "runs" / "run_000003.npz") as log:
        assert log["gamma"].shape[1] == 3 and float(log["t"][-1]) == pytest.approx(15.0)
    assert base_scenario_dict(load_campaign(path2))["t_final"] == 15.0


def test_speed_change_campaign_file_draws_its_random_parameters():
    c = load_campaign(ROOT / "diagrams" / "campaign_speed_change.yaml")
    runs = expand_runs(c)
    assert len(runs) == 150
    assert len({planning_key(r.scenario) for r in runs}) == 1
    times = [r.params["target.speed_changes[0].time"] for r in runs]
    assert min(times) >= 50 and max(times) <= 90 and len(set(times)) == 150
    gains = [r.scenario["coordination"]["a"] for r in runs]
    assert min(gains) >= 0.9 and max(gains) <= 3.5
    assert {r.params["target.speed_changes[0].speed"] for r in runs} == {0.8, 0.9, 1.1, 1.2,
                                                                         1.3}
