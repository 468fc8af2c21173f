"""Progress on stderr: shown on a terminal (a pseudo-terminal here), quiet in a pipe unless
``--progress`` asks for it, and without effect on the result (the same log bit for bit)."""

from __future__ import annotations

import fcntl
import io
import os
import pty
import select
import struct
import subprocess
import sys
import termios
from pathlib import Path

import numpy as np
import pytest

from drake_mon.util import progress
from drake_mon.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "diagrams" / "paper_3uav.yaml"
DRAKE_MON = [sys.executable, "-c", "import sys; from drake_mon.cli import main; sys.exit(main())"]


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    from drake_mon.planning import plan, save_plan

    scenario = load_scenario(PAPER)
    out = tmp_path_factory.mktemp("plan")
    save_plan(plan(scenario, progress=False), scenario, out)
    return out / "plan.npz"


def _run_on_a_terminal(args) -> tuple[int, str]:
    """Runs drake-mon with stderr on a pseudo-terminal; returns (status, what it showed)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen(DRAKE_MON + args, stdout=subprocess.PIPE, stderr=slave,
                            stdin=subprocess.DEVNULL, cwd=ROOT)
    os.close(slave)
    seen = b""
    while True:
        ready, _, _ = select.select([master], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
        elif proc.poll() is not None:
            break
    proc.communicate()
    os.close(master)
    return proc.returncode, seen.decode(errors="replace")


def test_a_run_shows_progress_on_a_terminal(plan_file, tmp_path):
    status, shown = _run_on_a_terminal(["run", str(PAPER), "-o", str(tmp_path / "tty"),
                                        "--plan", str(plan_file), "--no-figures"])
    assert status == 0, shown
    assert "paper_3uav: simulating" in shown and "%|" in shown
    assert "of ≤ 232.1 s" in shown  # the longest the default run can last


def test_a_run_is_quiet_in_a_pipe_unless_asked(plan_file, tmp_path):
    args = ["run", str(PAPER), "--plan", str(plan_file), "--no-figures", "-o"]
    quiet = subprocess.run(DRAKE_MON + args + [str(tmp_path / "pipe")], capture_output=True,
                           text=True, cwd=ROOT)
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stderr == ""
    asked = subprocess.run(DRAKE_MON + args + [str(tmp_path / "asked"), "--progress"],
                           capture_output=True, text=True, cwd=ROOT)
    assert asked.returncode == 0, asked.stderr
    assert "paper_3uav: simulating" in asked.stderr and "%|" in asked.stderr
    # The bar does not change the run.
    with np.load(tmp_path / "pipe" / "mission.npz") as a, \
            np.load(tmp_path / "asked" / "mission.npz") as b:
        assert a.files == b.files
        for k in a.files:
            assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_a_sweep_shows_runs_and_failures_on_a_terminal(plan_file, tmp_path):
    (tmp_path / "c.yaml").write_text(
        f"name: bar\nbase: {PAPER}\nplan: {plan_file}\nfixed: {{t_final: 8.0}}\n"
        "parameters:\n  - field: network.dropout_probability\n    values: [0.0, 0.5]\n"
        "runs: 1\nmaster_seed: 2\n")
    status, shown = _run_on_a_terminal(["sweep", str(tmp_path / "c.yaml"), "-o",
                                        str(tmp_path / "out"), "--workers", "0"])
    assert status == 0, shown
    assert "2/2" in shown and "failed=" in shown and "errors=0" in shown and "run/s" in shown


def test_configure_follows_the_terminal():
    assert progress.configure(None, stream=io.StringIO()) is False
    master, slave = pty.openpty()
    try:
        with os.fdopen(slave, "w", closefd=False) as tty:
            assert progress.configure(None, stream=tty) is True
    finally:
        os.close(master)
        os.close(slave)
    assert progress.configure(True, stream=io.StringIO()) is True
    assert progress.configure(False) is False  # leave the library default: off
    assert not progress.Bar(10, "x").active


def test_the_simulation_bar_counts_simulated_time_and_replans(capsys):
    class Context:
        def __init__(self, t):
            self.t = t

        def get_time(self):
            return self.t

    class Replanner:
        records = [{}, {}]

    bar = progress.SimulationBar(100.0, "m: simulating", Replanner(), enabled=True)
    bar.monitor(Context(42.0))
    bar.monitor(Context(45.0))  # within MIN_INTERVAL of the last: not even read
    assert bar.bar.n == pytest.approx(42.0)
    bar.next = 0.0
    bar.monitor(Context(50.0))
    assert bar.bar.n == pytest.approx(50.0)
    bar.bar.refresh()
    bar.close()
    err = capsys.readouterr().err
    assert "t = 50.0 of ≤ 100.0 s" in err and "replans=2" in err


def test_the_campaign_bar_counts_runs_failures_and_errors(capsys):
    from drake_mon.campaign.scheduler import Progress

    bar = Progress(3, 0, "campaign", enabled=True)
    bar.update({"status": "ok", "metrics": {"success": True}})
    bar.update({"status": "ok", "metrics": {"success": False}})
    bar.update({"status": "error"})
    bar.close()
    err = capsys.readouterr().err
    assert "3/3" in err and "failed=1" in err and "errors=1" in err and "run/s" in err
