"""The crash-tolerant scheduler of a campaign: submits the runs (a few per worker in flight,
so that an interrupted campaign loses only those), writes each result atomically to
``DIR/runs/run_NNNNNN.json`` as it arrives, and retries one at a time the runs that were in
flight when a local worker process died.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
from concurrent.futures.process import BrokenProcessPool

from drake_mon.util import interrupts, progress
from drake_mon.campaign.worker import run_task
from drake_mon.util.files import write_json, write_npz


class Progress:
    """The campaign's bar (:class:`drake_mon.util.progress.Bar`): runs done over all runs (a
    resumed campaign starts at the runs found), with the missions that failed their
    requirements and the runs that raised; its rate and ETA are tqdm's."""

    def __init__(self, total: int, initial: int, desc: str, enabled: bool | None):
        self.bar = progress.Bar(total, desc, unit="run", initial=initial, enabled=enabled)
        self.failed = 0
        self.errors = 0

    def update(self, record: dict):
        if record["status"] != "ok":
            self.errors += 1
        elif not record["metrics"].get("success"):
            self.failed += 1
        self.bar.update(1, failed=self.failed, errors=self.errors)

    def close(self):
        self.bar.close()


def execute(campaign, todo, keys, plans, folder, fp, pool, limit, bar):
    """Submits the runs (at most ``limit`` in flight) and writes each result as it arrives.

    A local worker process that dies (segfault, out of memory) breaks the pool: the pool is
    recreated and the runs that were in flight are retried one at a time; one that breaks the
    pool while alone is recorded as failed.

    Args:
        campaign: the Campaign.
        todo: the RunSpecs to run.
        keys: the planning key of every run index.
        plans: key -> ("ok", arrays), ("error", message) or ("invalid", None): the runs of
            an invalid key run without a plan, and the run task records each one's own error
            (:func:`.plans.obtain_plans`).
        folder: the campaign's Folder.
        fp: the campaign's fingerprint.
        pool: the Pool.
        limit: runs in flight at most.
        bar: the Progress.
    """
    pending = collections.deque()
    for r in todo:
        status, value = plans[keys[r.index]]
        if status == "error":
            write_record(folder, fp, r, keys[r.index],
                          {"status": "error", "error": value, "worker": None}, bar)
            continue
        pending.append(r)
    suspects = collections.deque()  # runs in flight when a local worker died
    alone = set()  # runs submitted on their own (a pool break is then theirs)
    in_flight = {}

    def task(r):
        arrays = plans[keys[r.index]][1]
        return {"index": r.index, "scenario": r.scenario, "seed": r.seed, "plan": arrays,
                "coordination": campaign.coordination, "save_log": campaign.save_logs,
                "mu_window": campaign.plot.mu_window}

    while pending or suspects or in_flight:
        if suspects:
            if not in_flight:
                r = suspects.popleft()
                alone.add(r.index)
                in_flight[pool.executor.submit(run_task, task(r))] = r
        else:
            while pending and len(in_flight) < limit:
                r = pending.popleft()
                in_flight[pool.executor.submit(run_task, task(r))] = r
        finished, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
        broken = None
        for future in sorted(finished, key=lambda f: in_flight[f].index):
            r = in_flight.pop(future)
            try:
                result = future.result()
            except BrokenProcessPool as e:
                broken = broken or e
                suspects.append(r)
                continue
            except Exception as e:  # noqa: BLE001 - e.g. a Dask worker killed, pickling
                result = {"status": "error", "error": f"{type(e).__name__}: "
                          f"{' '.join(str(e).split())}", "worker": None}
            write_record(folder, fp, r, keys[r.index], result, bar)
        if broken is not None:
            suspects.extend(in_flight.values())  # they all failed with the pool
            in_flight.clear()
            for r in [r for r in suspects if not pool.recreatable or r.index in alone]:
                suspects.remove(r)
                write_record(folder, fp, r, keys[r.index],
                              {"status": "error", "worker": None,
                               "error": f"the worker process died running this run ({broken})"},
                              bar)
            if pool.recreatable:
                pool.recreate()
            elif suspects:
                for r in list(suspects):
                    suspects.remove(r)
                    write_record(folder, fp, r, keys[r.index],
                                  {"status": "error", "worker": None,
                                   "error": f"the executor broke ({broken})"}, bar)


def write_record(folder, fp, run, key, result, bar):
    """Writes DIR/runs/run_NNNNNN.json (and its log) for one finished run.

    Args:
        folder: the campaign's Folder.
        fp: the campaign's fingerprint.
        run: the RunSpec.
        key: its planning key.
        result: what the worker returned (:func:`.worker.run_task`).
        bar: the Progress.
    """
    # After Ctrl-C a result is no result: a run interrupted inside a solver comes back as
    # an error ("Exception while evaluating SNOPT costs ...: KeyboardInterrupt") and would
    # be kept as such on resume.
    interrupts.check()
    record = {"run": run.index, "setting": run.setting, "seed": run.seed,
              "params": run.params, "plan_key": key, "fingerprint": fp,
              "status": result["status"]}
    if result["status"] == "ok":
        record["metrics"] = result["metrics"]
        record["mu_run"] = result.get("mu_run")
        if "log" in result:
            write_npz(folder.runs / f"run_{run.index:06d}.npz", result["log"])
            record["log"] = f"run_{run.index:06d}.npz"
    else:
        record["error"] = result.get("error", "unknown error")
        if result.get("traceback"):
            record["traceback"] = result["traceback"]
    record["worker"] = result.get("worker")
    write_json(folder.run_json(run.index), record)
    bar.update(record)
