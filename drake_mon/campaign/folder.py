"""A campaign's folder: ``DIR/campaign.json``, ``DIR/plans/``, ``DIR/runs/``, held under an
exclusive lock while a sweep writes it; :func:`load_done` reads the finished runs back (a
re-run resumes from them).
"""

from __future__ import annotations

import fcntl
import shutil
from pathlib import Path

from drake_mon.util.errors import DrakeMonError, FileFormatError
from drake_mon.util.files import read_json, write_json


class Folder:
    """DIR: campaign.json, plans/, runs/; an exclusive lock while a sweep writes it."""

    def __init__(self, out_dir, fp: str, header: dict):
        self.root = Path(out_dir)
        self.runs = self.root / "runs"
        self.plans = self.root / "plans"
        self.runs.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.root / ".sweep.lock", "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise DrakeMonError(str(self.root), "another sweep is writing this folder") \
                from None
        meta = self.root / "campaign.json"
        if meta.is_file():
            old = read_json(meta)
            if old.get("fingerprint") != fp:
                self.close()
                raise DrakeMonError(str(self.root), "holds the runs of a different campaign "
                                    f"(fingerprint {old.get('fingerprint')} ≠ {fp}); "
                                    "use a new output folder")
        else:
            write_json(meta, header)
        # Temporary files of a sweep that was killed while writing (atomic writes:
        # files.atomic_path's ".run_<index>.<random>.json", and the ".run_*.tmp" of before).
        for tmp in self.runs.glob(".run_*"):
            tmp.unlink(missing_ok=True)
        # and the staging folders of a plan being cached (files.OutputDir): a plan in one is
        # no cached plan (nor a warm start: the next call plans its key afresh)
        for stage in self.plans.glob(".drake_mon_stage_*"):
            shutil.rmtree(stage, ignore_errors=True)

    def run_json(self, index: int) -> Path:
        return self.runs / f"run_{index:06d}.json"

    def close(self):
        if not self._lock.closed:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()


def load_done(folder: Folder, n_runs: int, fp: str) -> dict:
    """The finished runs in DIR/runs/.

    Args:
        folder: the Folder.
        n_runs: the campaign's number of runs.
        fp: its fingerprint.

    Returns:
        dict: run index -> its record.

    Raises:
        FileFormatError: for a file that is not a run of this campaign.
    """
    done = {}
    for path in sorted(folder.runs.glob("run_*.json")):
        record = read_json(path)
        index = record.get("run")
        if record.get("fingerprint") != fp or not isinstance(index, int) \
                or not 0 <= index < n_runs or path != folder.run_json(index):
            raise FileFormatError(str(path), "is not a run of this campaign")
        done[index] = record
    return done
