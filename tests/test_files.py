"""Atomic writes (drake_mon.util.files): every one through atomic_path/publish, the file flushed
before the rename and its folder after it."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from drake_mon.util import files
from drake_mon.campaign import summary


@pytest.fixture
def syscalls(monkeypatch):
    """The fsyncs (of a file or a folder, by path) and renames, in order."""
    calls = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        calls.append(("fsync", Path(os.readlink(f"/proc/self/fd/{fd}"))))
        real_fsync(fd)

    def replace(a, b):
        calls.append(("replace", Path(a), Path(b)))
        real_replace(a, b)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    return calls


def _published(calls, final: Path):
    """The temporary file's fsync, its rename to ``final``, then the folder's fsync."""
    k = next(i for i, c in enumerate(calls) if c[0] == "replace" and c[2] == final)
    tmp = calls[k][1]
    assert tmp.parent == final.parent and tmp.name.startswith(".") and tmp.suffix == final.suffix
    assert ("fsync", tmp) in calls[:k]
    assert ("fsync", final.parent.resolve()) in calls[k + 1:]


def test_write_json_and_npz_fsync_the_folder_after_the_rename(tmp_path, syscalls):
    files.write_json(tmp_path / "a.json", {"x": 1.5})
    files.write_npz(tmp_path / "b.npz", {"y": np.arange(3)})
    _published(syscalls, tmp_path / "a.json")
    _published(syscalls, tmp_path / "b.npz")
    assert json.loads((tmp_path / "a.json").read_text())["x"] == 1.5
    assert np.load(tmp_path / "b.npz")["y"].tolist() == [0, 1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.npz"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    files.write_json(tmp_path / "a.json", {"x": 1})
    with pytest.raises(RuntimeError), files.atomic_file(tmp_path / "a.json") as tmp:
        tmp.write_text("partial")
        raise RuntimeError
    assert json.loads((tmp_path / "a.json").read_text())["x"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_output_dir_fsyncs_its_files_and_the_folder(tmp_path, syscalls):
    with files.OutputDir(tmp_path / "out") as stage:
        (stage / "fig.png").write_bytes(b"png")  # a figure saved into the stage directly
    k = next(i for i, c in enumerate(syscalls) if c[0] == "replace")
    assert syscalls[k][2] == tmp_path / "out" / "fig.png"
    assert ("fsync", syscalls[k][1].resolve()) in syscalls[:k]
    assert ("fsync", (tmp_path / "out").resolve()) in syscalls[k + 1:]


def test_campaign_summary_is_atomic(tmp_path, syscalls, monkeypatch):
    """summary.csv and (when pyarrow is installed) summary.parquet: fresh hidden temporary
    names beside each (the parquet's was a fixed name, never flushed), flushed, renamed, the
    folder flushed."""
    rows = [{"run": 0, "setting": 0, "seed": 1, **{c: 0.5 for c in summary.METRIC_COLUMNS}}]
    monkeypatch.setattr(summary, "plot_summary", lambda campaign, rows, path: None)
    summary.write_summary(None, rows, tmp_path)
    _published(syscalls, tmp_path / "summary.csv")
    assert summary.read_summary(tmp_path / "summary.csv")[0]["seed"] == "1"
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert not (tmp_path / "summary.parquet").exists()
    else:
        _published(syscalls, tmp_path / "summary.parquet")
        assert pq.read_table(tmp_path / "summary.parquet").column("seed").to_pylist() == [1]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
