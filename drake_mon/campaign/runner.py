"""Running a campaign: ``run_campaign(campaign, out_dir, ...)`` (``drake-mon sweep``:
:mod:`drake_mon.commands.sweep`).

The parent process expands the campaign into runs (:func:`.runs.expand_runs`), finds the
runs already in ``DIR/runs/`` (a re-run resumes), obtains one plan per distinct planning key
(``plan:`` of the campaign, ``DIR/plans/<key>/`` from an earlier call, or the planner run as a
task on a worker), and submits the missing runs to an executor — at most a few per worker at
a time, so that an interrupted campaign loses only the runs in flight. Workers receive plain
data (scenario dict, seed, plan arrays) and return plain data; the parent writes each result
atomically to ``DIR/runs/run_NNNNNN.json`` (its log to ``run_NNNNNN.npz`` when asked) as it
arrives, whatever the order. Finally ``DIR/summary.csv`` (+ ``.parquet``) and
``DIR/summary.png`` are written from the run files, sorted by run index, so they do not
depend on the number of workers or the order of completion.

Executors: ``workers=N`` (default: the usable cores) → a local process pool (``spawn``, each
worker pinned to one BLAS/OpenMP thread); ``workers=0`` → in this process, one run at a time;
``scheduler="tcp://host:8786"`` → an existing Dask distributed cluster; ``executor=`` → any
``concurrent.futures.Executor`` (its workers must be able to import drake_mon).

Its parts, one module each: :mod:`.pool` (the executor), :mod:`.folder` (the folder, its lock
and resume), :mod:`.plans` (one plan per planning key, cached), :mod:`.scheduler` (runs in
flight, results written as they arrive, a dead worker's runs retried).

Folder layout::

    DIR/campaign.json        the campaign, its base scenario, fingerprint and run table
    DIR/plans/<key>/plan.npz one plan per distinct planning key (plan.json beside it)
    DIR/runs/run_NNNNNN.json one file per finished run: params, seed, status, metrics/error
    DIR/summary.csv          one row per run (summary.parquet with pyarrow)
    DIR/summary.png          success rate, worst miss and μ against the x parameter
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from pathlib import Path

from drake_mon.campaign.folder import Folder, load_done
from drake_mon.campaign.plans import fixed_plan, obtain_plans, plan_arrays_hash
from drake_mon.campaign.pool import RUNS_PER_WORKER, Pool
from drake_mon.campaign.scheduler import Progress, execute
from drake_mon.campaign.fields import base_scenario_dict
from drake_mon.campaign.fingerprint import fingerprint
from drake_mon.campaign.runs import expand_runs
from drake_mon.campaign.schema import Campaign, load_campaign
from drake_mon.util.errors import DrakeMonError
from drake_mon.planning.key import planning_key

CAMPAIGN_FORMAT = 1


class CampaignRunsFailed(DrakeMonError):
    """Some runs raised; they are recorded (and in the summary) — the campaign is complete
    otherwise. The command line ends with exit status 2."""


@dataclasses.dataclass
class CampaignResult:
    out_dir: Path
    n_runs: int
    computed: int
    """Runs computed (or recomputed) by this call."""
    resumed: int
    """Runs found finished in DIR/runs/ and kept."""
    errors: int
    """Runs whose record is an error (in the whole campaign)."""
    successes: int
    """Runs whose mission verdict is "success"."""
    rows: list
    """The summary rows (see :mod:`.summary`)."""
    summary_csv: Path
    seconds: float
    """Wall time of this call [s]."""


def run_campaign(campaign, out_dir, *, workers: int | None = None, executor=None,
                 scheduler: str | None = None, plan=None, progress: bool | None = None,
                 retry_failed: bool = False, max_in_flight: int | None = None,
                 runs_per_worker: int | None = RUNS_PER_WORKER) -> CampaignResult:
    """Runs (or resumes) a campaign into ``out_dir``.

    Runs already in ``out_dir/runs`` are kept.

    Args:
        campaign: a :class:`~.schema.Campaign` or the path of its YAML file.
        out_dir: the campaign's folder DIR.
        workers: local worker processes (default: the usable cores; 0: in this process).
        executor: any ``concurrent.futures.Executor`` instead.
        scheduler: the address of a Dask distributed scheduler instead.
        plan: a Plan or a plan path used by every run (overrides the campaign's ``plan``).
        progress: show a progress bar (None: as :mod:`drake_mon.util.progress` is configured —
            on a terminal from the command line, off in library use).
        retry_failed: redo the runs that raised.
        max_in_flight: runs submitted ahead (default 2 per worker).
        runs_per_worker: a local worker process is replaced after that many runs (None, the
            default: never; missions leave nothing behind).

    Returns:
        CampaignResult: the counts, the summary rows and the summary's path.

    Raises:
        CampaignRunsFailed: after writing the summary, if any run raised.
    """
    start = time.perf_counter()
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    base = base_scenario_dict(campaign)
    runs = expand_runs(campaign, base)
    n_runs = len(runs)
    keys = [planning_key(r.scenario) for r in runs]

    the_plan = fixed_plan(campaign, plan, runs, keys)
    fp, header = _header(campaign, base, runs, keys, the_plan if plan is not None else None)
    folder = Folder(out_dir, fp, header)
    pool = Pool(runs_per_worker)
    ok = False
    try:
        done = load_done(folder, n_runs, fp)
        if retry_failed:
            done = {i: rec for i, rec in done.items() if rec["status"] == "ok"}
        todo = [r for r in runs if r.index not in done]
        resumed = len(done)
        if todo:
            limit = pool.open(executor, scheduler, workers, len(todo), max_in_flight)
            bar = Progress(n_runs, resumed, campaign.name, progress)
            for record in done.values():
                bar.failed += record["status"] == "ok" and not record["metrics"].get("success")
                bar.errors += record["status"] != "ok"
            try:
                plans = obtain_plans(the_plan, todo, keys, folder, pool)
                execute(campaign, todo, keys, plans, folder, fp, pool, limit, bar)
            finally:
                bar.close()
        ok = True
    finally:
        pool.close(wait=ok)
        folder.close()

    return _summarized(campaign, folder, fp, base, n_runs, len(todo), resumed, start)


def _header(campaign, base: dict, runs, keys, given_plan) -> tuple:
    """(fingerprint, header) of the campaign's folder: the fingerprint of the campaign and its
    base scenario (with the arrays of ``given_plan``, a plan passed in rather than named by
    the campaign), and the header that lists every run with its setting, seed, parameters
    and planning key."""
    fp = fingerprint(campaign, base)
    if given_plan is not None:
        fp = hashlib.sha256((fp + plan_arrays_hash(given_plan.arrays())).encode()) \
            .hexdigest()[:16]
    header = {"format": CAMPAIGN_FORMAT, "fingerprint": fp,
              "campaign": dataclasses.asdict(campaign), "base_scenario": base,
              "n_runs": len(runs),
              "runs": [{"run": r.index, "setting": r.setting, "seed": r.seed,
                        "params": r.params, "plan_key": k} for r, k in zip(runs, keys)]}
    return fp, header


def _summarized(campaign, folder, fp: str, base: dict, n_runs: int, computed: int,
                resumed: int, start: float) -> CampaignResult:
    """Writes the summary of every run recorded in ``folder`` and returns the result; raises
    CampaignRunsFailed (after writing it) when any run raised. ``start``: the
    ``time.perf_counter()`` at the campaign's start."""
    from drake_mon.campaign.summary import summary_rows, write_summary
    records = load_done(folder, n_runs, fp)
    rows = summary_rows(campaign, [records[i] for i in sorted(records)], base)
    csv_path = write_summary(campaign, rows, folder.root)
    errors = sum(row["status"] != "ok" for row in rows)
    result = CampaignResult(out_dir=folder.root, n_runs=n_runs, computed=computed,
                            resumed=resumed, errors=errors,
                            successes=sum(bool(row["success"]) for row in rows),
                            rows=rows, summary_csv=csv_path,
                            seconds=time.perf_counter() - start)
    if errors:
        first = next(row for row in rows if row["status"] != "ok")
        raise CampaignRunsFailed(
            str(folder.root), f"{errors} of {n_runs} runs raised and are recorded with their "
            f"error in {csv_path.name} (first: run {first['run']}: {first['error']})")
    return result
