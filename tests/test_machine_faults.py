"""Issue 36: the machine's own faults — a full disk, two writers, a kill mid-write.

* **Disk full.** A file-size limit (``RLIMIT_FSIZE``, as ``ulimit -f``: writes beyond it fail
  with EFBIG; Python ignores SIGXFSZ) set in this process around ``cli.main``: ``run``,
  ``plan`` and ``verify`` end with one ``drake-mon: error:`` line naming the file at ``-o``
  (not a staged copy, not "drake-mon" twice), exit status 2, nothing at ``-o``. A ``sweep``
  whose writes fail part-way (one run's log beyond the limit) ends the same way, and resumed
  once the space is back it loses no finished run and duplicates none.
* **Two writers.** A ``run`` (or ``sweep``) in a subprocess holds its output; a second one on
  the same output is refused at once naming it, and the first one's files are whole and its
  own.
* **Killed mid-write** (slow set): a sweep SIGKILLed 20 times at random moments and resumed
  each time ends with the uninterrupted sweep's summary, every run recorded once.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import os
import random
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_mon import cli
from cli_inputs import PAPER, ROOT, paper, snapshot

PYTHON = sys.executable


@contextlib.contextmanager
def file_size_limit(nbytes: int):
    """This process's soft RLIMIT_FSIZE at ``nbytes`` (restored after)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def _main_under_limit(argv, nbytes, capsys):
    capsys.readouterr()
    with file_size_limit(nbytes):
        status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err.strip().splitlines()


@pytest.mark.parametrize("command, limit, names", [
    (["plan"], 3_000, ("plan.npz", "plan.json")),
    (["run", "--no-figures"], 100_000, ("mission.npz",)),
    (["verify"], 30_000, ("verify_bound.png", "verify_delay.png", "verify.json")),
])
def test_disk_full_one_line_naming_the_file_nothing_at_o(command, limit, names, tmp_path,
                                                        capsys):
    out = tmp_path / "deep" / "out"
    argv = [command[0], str(PAPER), "-o", str(out), *command[1:]]
    status, stdout, lines = _main_under_limit(argv, limit, capsys)
    assert status == 2
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith("drake-mon: error: ") and line.count("drake-mon") == 1, line
    assert "File too large" in line
    named = line[len("drake-mon: error: "):].split(": ")[0]
    assert Path(named).parent == out and Path(named).name in names, line
    assert not (tmp_path / "deep").exists()  # nothing at -o, not even its folders
    assert stdout == ""


def test_an_os_error_without_a_file_says_it_once(capsys):
    import errno

    status = cli._report(OSError(errno.ENOSPC, "No space left on device"))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and err == ["drake-mon: error: No space left on device"]


def _campaign_files(d: Path, t_finals, save_logs=True, runs=1, name="faults"):
    (d / "s.yaml").write_text(yaml.safe_dump(paper()))
    c = {"name": name, "base": "s.yaml", "runs": runs, "master_seed": 5,
         "save_logs": save_logs,
         "parameters": [{"field": "t_final", "values": list(t_finals)}]}
    (d / "c.yaml").write_text(yaml.safe_dump(c))
    return d / "c.yaml"


def _rows(folder: Path):
    with open(folder / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def _timeless(rows):
    """The summary without its timing columns (wall and CPU seconds, worker pids)."""
    drop = ("seconds", "pid", "rss", "host", "wall")
    return [{k: v for k, v in r.items() if not any(w in k for w in drop)} for r in rows]


def test_sweep_whose_writes_fail_part_way_resumes_losing_and_duplicating_nothing(
        tmp_path, capsys, monkeypatch):
    # Logs of 2-3 s runs are ~30 kB, the 20 s run's ~120 kB: beyond a 60 kB limit its log
    # fails to write after runs 0 and 1 are recorded.
    monkeypatch.chdir(tmp_path)
    _campaign_files(tmp_path, [2.0, 2.5, 20.0, 3.0])
    out = tmp_path / "out"
    status, _, lines = _main_under_limit(["sweep", "c.yaml", "-o", "out", "--workers", "0"],
                                         60_000, capsys)
    assert status == 2
    line = lines[-1]
    assert line == "drake-mon: error: out/runs/run_000002.npz: File too large"
    assert all(not x.startswith("drake-mon: error") for x in lines[:-1])
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert runs == ["run_000000.json", "run_000000.npz", "run_000001.json",
                    "run_000001.npz"], runs  # no partial file, nothing of run 2
    kept = {p: p.read_bytes() for p in (out / "runs").iterdir()}
    capsys.readouterr()
    assert cli.main(["sweep", "c.yaml", "-o", "out", "--workers", "0"]) == 0
    assert "(2 run now, 2 resumed)" in capsys.readouterr().out
    assert all(p.read_bytes() == b for p, b in kept.items())  # finished runs kept as they were
    rows = _rows(out)
    assert [int(r["run"]) for r in rows] == [0, 1, 2, 3]
    assert sorted(p.name for p in (out / "runs").glob("run_*.json")) == [
        f"run_{i:06d}.json" for i in range(4)]


def _lock_held(lock: Path) -> bool:
    """Whether another process holds the flock of ``lock``."""
    if not lock.exists():
        return False
    with open(lock) as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
        return False


def _start(argv, cwd):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    return subprocess.Popen([PYTHON, "-m", "drake_mon.cli", *argv], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_for(predicate, proc, what):
    while not predicate():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the first writer ended before {what}: {err.decode()[-2000:]}")
        time.sleep(0.01)


def test_two_runs_on_one_output_the_second_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    first = _start(["run", str(PAPER), "-o", str(out), "--no-figures"], tmp_path)
    lock = tmp_path / ".out.lock"
    _wait_for(lambda: _lock_held(lock), first, "taking its lock")
    capsys.readouterr()
    status = cli.main(["run", str(PAPER), "-o", str(out), "--no-figures"])
    err = capsys.readouterr().err.strip().splitlines()
    stdout, stderr = first.communicate()
    assert status == 2
    assert err == [f"drake-mon: error: {out}: another drake-mon command is writing it "
                   "(locked by .out.lock); wait for it or choose another output"]
    assert first.returncode == 0, stderr.decode()[-2000:]
    assert stderr == b""  # Drake's lines are kept off stderr too
    assert sorted(p.name for p in out.iterdir()) == ["mission.json", "mission.npz",
                                                    "plan.json", "plan.npz"]
    assert not lock.exists()  # the lock file goes with its command
    # and a third run, now that the output is free, writes it
    before = snapshot(out)
    assert cli.main(["run", str(PAPER), "-o", str(out), "--no-figures"]) == 0
    assert set(snapshot(out)) == set(before)


def test_two_sweeps_on_one_folder_the_second_is_refused_every_run_once(tmp_path, capsys,
                                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)
    _campaign_files(tmp_path, [2.0, 2.5, 3.0], save_logs=False)
    first = _start(["sweep", "c.yaml", "-o", "out", "--workers", "0"], tmp_path)
    lock = tmp_path / "out" / ".sweep.lock"
    _wait_for(lambda: _lock_held(lock), first, "taking its lock")
    capsys.readouterr()
    status = cli.main(["sweep", "c.yaml", "-o", "out", "--workers", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    stdout, stderr = first.communicate()
    assert status == 2
    assert err == [f"drake-mon: error: out: another sweep is writing this folder"]
    assert first.returncode == 0, stderr.decode()[-2000:]
    assert [int(r["run"]) for r in _rows(tmp_path / "out")] == [0, 1, 2]
    assert sorted(p.name for p in (tmp_path / "out" / "runs").iterdir()) == [
        f"run_{i:06d}.json" for i in range(3)]


def test_the_output_lock_is_taken_over_from_a_dead_command(tmp_path):
    from drake_mon.util.files import OutputBusy, output_lock

    lock = tmp_path / ".out.lock"
    lock.write_text("")  # left by a command killed with SIGKILL: there, but not locked
    with output_lock(tmp_path / "out"):
        assert _lock_held(lock)  # taken over (flock is per open file: held against us too)
        with pytest.raises(OutputBusy, match="another drake-mon command is writing it"):
            with output_lock(tmp_path / "out"):
                pass
    assert not lock.exists()


def _recorded(folder: Path) -> int:
    runs = folder / "out" / "runs"
    return len(list(runs.glob("run_*.json"))) if runs.is_dir() else 0


@pytest.mark.slow
def test_sweep_killed_twenty_times_at_random_resumes_to_the_uninterrupted_summary(tmp_path):
    """20 SIGKILLs at random moments, each followed by a resume; then the summary equals the
    uninterrupted one (timing columns aside) and every run is recorded once. A kill comes
    either at a random moment of the sweep's start (import, planning, the folder's set-up,
    up to its first record as timed on the uninterrupted sweep; one in four) or a random fraction of a run's time (measured on the uninterrupted sweep)
    after the sweep has recorded a run (inside the next run or its writes), so every life
    is cut mid-campaign whatever the machine's speed."""
    n_runs = 48  # 20 lives of one to two records each (a loaded machine) leave work to resume
    t_finals = [1.0 + 0.1 * k for k in range(n_runs)]
    whole = tmp_path / "whole"
    whole.mkdir()
    _campaign_files(whole, t_finals, save_logs=True, name="killed")
    argv = ["sweep", "c.yaml", "-o", "out", "--workers", "0"]
    started = time.monotonic()
    proc = _start(argv, whole)
    recorded_at = []  # when each run was recorded: a run's time on this machine, now
    while proc.poll() is None:
        if _recorded(whole) > len(recorded_at):
            recorded_at.append(time.monotonic())
        time.sleep(0.005)
    out, err = proc.communicate()
    assert proc.returncode == 0, err.decode()[-2000:]
    expected = _timeless(_rows(whole / "out"))
    gap = float(np.median(np.diff(recorded_at))) if len(recorded_at) > 2 else 0.1
    start_up = recorded_at[0] - started if recorded_at else 1.0  # to the first record

    killed = tmp_path / "killed"
    killed.mkdir()
    _campaign_files(killed, t_finals, save_logs=True, name="killed")
    rng = random.Random(36)
    cut = 0  # kills of a sweep with runs still to do
    for _ in range(20):
        before = _recorded(killed)
        proc = _start(argv, killed)
        if rng.random() < 0.25:
            time.sleep(rng.uniform(0.0, start_up))
        else:
            while proc.poll() is None and _recorded(killed) == before:
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, gap))  # inside the next run or its writes
        if proc.poll() is None:
            cut += _recorded(killed) < n_runs
            proc.send_signal(signal.SIGKILL)
        proc.communicate()
    assert cut >= 10, cut
    assert _recorded(killed) < n_runs  # the 20 kills left work for the resume below
    proc = _start(argv, killed)
    out, err = proc.communicate()
    assert proc.returncode == 0, err.decode()[-2000:]
    assert _timeless(_rows(killed / "out")) == expected
    names = sorted(p.name for p in (killed / "out" / "runs").iterdir())
    assert names == sorted([f"run_{i:06d}.json" for i in range(n_runs)]
                           + [f"run_{i:06d}.npz" for i in range(n_runs)])
