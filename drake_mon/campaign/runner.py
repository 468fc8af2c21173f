"""Running a campaign: ``run_campaign(campaign, out_dir, ...)`` and ``drake-mon sweep``.

The parent process expands the campaign into runs (:func:`.schema.expand_runs`), finds the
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

Folder layout::

    DIR/campaign.json        the campaign, its base scenario, fingerprint and run table
    DIR/plans/<key>/plan.npz one plan per distinct planning key (plan.json beside it)
    DIR/runs/run_NNNNNN.json one file per finished run: params, seed, status, metrics/error
    DIR/summary.csv          one row per run (summary.parquet with pyarrow)
    DIR/summary.png          success rate, worst miss and μ against the x parameter
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import dataclasses
import fcntl
import hashlib
import multiprocessing
import os
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from drake_mon.campaign.schema import (Campaign, base_scenario_dict, expand_runs, fingerprint,
                                       load_campaign)
from drake_mon.campaign.threads import pin_threads
from drake_mon.campaign.worker import plan_task, run_task
from drake_mon import interrupts
from drake_mon.errors import DrakeMonError, FileFormatError, ScenarioError
from drake_mon.files import read_json, write_json, write_npz
from drake_mon.planning.io import load_plan, load_plan_for, save_plan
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


class _InlineExecutor(cf.Executor):
    """Runs each task at submission, in this process (``workers=0``: debugging, tiny runs)."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as e:  # noqa: BLE001 - delivered through the future
            future.set_exception(e)
        return future


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


RUNS_PER_WORKER = None
"""Local worker processes are not replaced (None). A mission builds no Python-subclassed
Drake system, which pydrake 1.51 never frees, so a worker's memory stays flat (1000 paper
missions in one process: +44 MB in all, +2.7 MB after the first 200; benchmarks/RESULTS.md).
``run_campaign(..., runs_per_worker=N)`` still replaces each worker after N runs."""


def _local_pool(workers: int, runs_per_worker: int | None = RUNS_PER_WORKER):
    # spawn: a fresh interpreter per worker (no fork of a process with threads, e.g. the
    # progress bar's), pinned before numpy and pydrake load.
    kwargs = dict(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                  initializer=pin_threads)
    if runs_per_worker and sys.version_info >= (3, 11):
        kwargs["max_tasks_per_child"] = int(runs_per_worker)
    return cf.ProcessPoolExecutor(**kwargs)


def _dask_executor(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise DrakeMonError("--scheduler", "needs dask.distributed: pip install "
                            "'drake-mon[campaign]'") from None
    try:
        client = Client(address, timeout=30)
    except Exception as e:  # noqa: BLE001 - any failure to connect is the user's to fix
        raise DrakeMonError("--scheduler", f"cannot connect to {address}: "
                            f"{' '.join(str(e).split())}") from None
    try:
        client.run(pin_threads)  # every worker now; each task pins again (late joiners)
    except Exception as e:  # noqa: BLE001
        client.close()
        raise DrakeMonError("--scheduler", f"the workers at {address} cannot run drake_mon "
                            f"(installed in their environment?): {e}") from None
    threads = max(1, sum(client.nthreads().values()))
    return client, client.get_executor(pure=False), 2 * threads


class _Pool:
    """The executor of one call: the caller's, a Dask client's, or a local pool we own (and
    may recreate when a worker process dies)."""

    def __init__(self, runs_per_worker=RUNS_PER_WORKER):
        self.executor = None
        self.owned = False
        self.client = None
        self.workers = 0
        self.runs_per_worker = runs_per_worker

    @property
    def recreatable(self) -> bool:
        return self.owned and isinstance(self.executor, cf.ProcessPoolExecutor)

    def open(self, executor, scheduler, workers, n_todo, max_in_flight) -> int:
        """Sets up the executor; returns the number of runs to keep in flight."""
        if executor is not None:
            self.executor = executor
            return max_in_flight or 2 * int(getattr(executor, "_max_workers", 0)
                                            or default_workers())
        if scheduler:
            self.client, self.executor, limit = _dask_executor(scheduler)
            return max_in_flight or limit
        n = default_workers() if workers is None else int(workers)
        if n < 0:
            raise DrakeMonError("--workers", f"must be ≥ 0, got {n}")
        self.workers = min(n, n_todo)
        self.owned = True
        self.executor = (_InlineExecutor() if self.workers == 0
                         else _local_pool(self.workers, self.runs_per_worker))
        return max_in_flight or max(1, 2 * self.workers)

    def recreate(self):
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.executor = _local_pool(self.workers, self.runs_per_worker)

    def close(self, wait: bool):
        if self.owned and self.executor is not None:
            self.executor.shutdown(wait=wait, cancel_futures=True)
        if self.client is not None:
            self.client.close()
        self.executor = None


class _Progress:
    def __init__(self, total: int, initial: int, desc: str, enabled: bool):
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, initial=initial, desc=desc, unit="run",
                                file=sys.stderr, dynamic_ncols=True, mininterval=0.5,
                                smoothing=0.1)
        self.failed = 0
        self.errors = 0

    def update(self, record: dict):
        if record["status"] != "ok":
            self.errors += 1
        elif not record["metrics"].get("success"):
            self.failed += 1
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, errors=self.errors, refresh=False)
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class _Folder:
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
        # Temporary files of a sweep that was killed while writing (atomic writes).
        for tmp in self.runs.glob(".run_*.tmp"):
            tmp.unlink(missing_ok=True)

    def run_json(self, index: int) -> Path:
        return self.runs / f"run_{index:06d}.json"

    def close(self):
        if not self._lock.closed:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()


def _load_done(folder: _Folder, n_runs: int, fp: str) -> dict:
    done = {}
    for path in sorted(folder.runs.glob("run_*.json")):
        record = read_json(path)
        index = record.get("run")
        if record.get("fingerprint") != fp or not isinstance(index, int) \
                or not 0 <= index < n_runs or path != folder.run_json(index):
            raise FileFormatError(str(path), "is not a run of this campaign")
        done[index] = record
    return done


def _plan_arrays_hash(arrays: dict) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(memoryview(__import__("numpy").ascontiguousarray(arrays[name], float)))
    return h.hexdigest()[:16]


def run_campaign(campaign, out_dir, *, workers: int | None = None, executor=None,
                 scheduler: str | None = None, plan=None, progress: bool = True,
                 retry_failed: bool = False, max_in_flight: int | None = None,
                 runs_per_worker: int | None = RUNS_PER_WORKER) -> CampaignResult:
    """Runs (or resumes) a campaign into ``out_dir``; returns a :class:`CampaignResult`.

    ``campaign``: a :class:`~.schema.Campaign` or the path of its YAML file. ``plan``: a Plan
    or a plan path used by every run (overrides the campaign's ``plan``). Runs already in
    ``out_dir/runs`` are kept (``retry_failed=True`` redoes those that raised). Raises
    :class:`CampaignRunsFailed` after writing the summary if any run raised.
    ``runs_per_worker``: a local worker process is replaced after that many runs (None, the
    default: never; missions leave nothing behind). ``max_in_flight``: runs submitted ahead (default 2 per worker).
    """
    start = time.perf_counter()
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    base = base_scenario_dict(campaign)
    runs = expand_runs(campaign, base)
    n_runs = len(runs)
    keys = [planning_key(r.scenario) for r in runs]

    fixed_plan = _fixed_plan(campaign, plan, runs, keys)
    fp = fingerprint(campaign, base)
    if fixed_plan is not None and plan is not None:
        fp = hashlib.sha256((fp + _plan_arrays_hash(fixed_plan.arrays())).encode()) \
            .hexdigest()[:16]
    header = {"format": CAMPAIGN_FORMAT, "fingerprint": fp,
              "campaign": dataclasses.asdict(campaign), "base_scenario": base,
              "n_runs": n_runs,
              "runs": [{"run": r.index, "setting": r.setting, "seed": r.seed,
                        "params": r.params, "plan_key": k} for r, k in zip(runs, keys)]}
    folder = _Folder(out_dir, fp, header)
    pool = _Pool(runs_per_worker)
    ok = False
    try:
        done = _load_done(folder, n_runs, fp)
        if retry_failed:
            done = {i: rec for i, rec in done.items() if rec["status"] == "ok"}
        todo = [r for r in runs if r.index not in done]
        resumed = len(done)
        if todo:
            limit = pool.open(executor, scheduler, workers, len(todo), max_in_flight)
            bar = _Progress(n_runs, resumed, campaign.name, progress)
            for record in done.values():
                bar.failed += record["status"] == "ok" and not record["metrics"].get("success")
                bar.errors += record["status"] != "ok"
            try:
                plans = _obtain_plans(fixed_plan, todo, keys, folder, pool)
                _execute(campaign, todo, keys, plans, folder, fp, pool, limit, bar)
            finally:
                bar.close()
        ok = True
    finally:
        pool.close(wait=ok)
        folder.close()

    from drake_mon.campaign.summary import summary_rows, write_summary
    records = _load_done(folder, n_runs, fp)
    rows = summary_rows(campaign, [records[i] for i in sorted(records)], base)
    csv_path = write_summary(campaign, rows, folder.root)
    errors = sum(row["status"] != "ok" for row in rows)
    result = CampaignResult(out_dir=folder.root, n_runs=n_runs, computed=len(todo),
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


def _fixed_plan(campaign: Campaign, plan, runs, keys):
    from drake_mon.planning.plan import Plan

    source = plan if plan is not None else campaign.plan
    if source is None:
        return None
    fixed = source if isinstance(source, Plan) else load_plan(source)
    if len(set(keys)) > 1:
        varied = sorted({field for r in runs for field in r.params})
        raise ScenarioError("plan", "the campaign varies fields the plan depends on "
                            f"({', '.join(varied)}), but gives one fixed plan; remove plan: "
                            "to plan each setting")
    n = len(runs[0].scenario["vehicles"])
    if fixed.n != n:
        raise ScenarioError("plan", f"the plan has {fixed.n} vehicles, the scenario {n}")
    return fixed


def _obtain_plans(fixed_plan, todo, keys, folder, pool):
    """key -> ("ok", arrays) or ("error", message) for every key of the runs to do: the
    fixed plan, a plan cached in DIR/plans/<key>/, or one planned now on a worker (once per
    key, in parallel) and cached."""
    if fixed_plan is not None:
        arrays = fixed_plan.arrays()
        return {keys[r.index]: ("ok", arrays) for r in todo}
    from drake_mon.planning.plan import Plan, PlanReport

    plans, needed = {}, {}
    for r in todo:
        key = keys[r.index]
        if key in plans or key in needed:
            continue
        cached = load_plan_for(folder.plans / key, r.scenario)
        if cached is not None:
            plans[key] = ("ok", cached.arrays())
        else:
            needed[key] = r.scenario
    if not needed:
        return plans
    print(f"drake-mon: planning {len(needed)} distinct plan(s) for {len(todo)} runs",
          file=sys.stderr)
    warm = _warm_starts(needed, folder)
    futures = {pool.executor.submit(plan_task, {"scenario": s, "warm_start": warm.get(key)}): key
               for key, s in needed.items()}
    for future in cf.as_completed(futures):
        key = futures[future]
        try:
            result = future.result()
        except BrokenProcessPool as e:
            result = {"status": "error", "error": f"the planning worker died ({e})"}
        except Exception as e:  # noqa: BLE001
            result = {"status": "error", "error": f"{type(e).__name__}: {e}"}
        if result["status"] == "ok":
            p = Plan.from_arrays(result["arrays"], solver=result["solver"],
                                 solver_status=result["solver_status"],
                                 report=PlanReport.from_dict(result["report"]))
            save_plan(p, needed[key], folder.plans / key)
            plans[key] = ("ok", p.arrays())
        else:
            plans[key] = ("error", f"planning failed: {result['error']}")
    if pool.recreatable and getattr(pool.executor, "_broken", False):
        pool.recreate()
    return plans


def _warm_starts(needed: dict, folder) -> dict:
    """key -> {"arrays", "report"} of the cached plan nearest to each scenario to plan
    (``planning.warm.nearest_plan``): a campaign point that changes a planning field starts
    from the plan of the nearest point already planned."""
    from drake_mon.planning.problem import build_problem
    from drake_mon.planning.warm import nearest_plan
    from drake_mon.scenario import scenario_from_dict

    cached = [load_plan(f) for f in sorted(folder.plans.glob("*/plan.npz"))]
    if not cached:
        return {}
    out = {}
    for key, s in needed.items():
        try:
            best = nearest_plan(build_problem(scenario_from_dict(s)), cached)
        except Exception:  # noqa: BLE001 - the planning task reports the scenario's error
            continue
        if best is not None:
            out[key] = {"arrays": best.arrays(), "report": best.report.to_dict()}
    return out


def _execute(campaign, todo, keys, plans, folder, fp, pool, limit, bar):
    """Submits the runs (at most ``limit`` in flight) and writes each result as it arrives.

    A local worker process that dies (segfault, out of memory) breaks the pool: the pool is
    recreated and the runs that were in flight are retried one at a time; one that breaks the
    pool while alone is recorded as failed.
    """
    pending = collections.deque()
    for r in todo:
        status, value = plans[keys[r.index]]
        if status != "ok":
            _write_record(folder, fp, r, keys[r.index],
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
            _write_record(folder, fp, r, keys[r.index], result, bar)
        if broken is not None:
            suspects.extend(in_flight.values())  # they all failed with the pool
            in_flight.clear()
            for r in [r for r in suspects if not pool.recreatable or r.index in alone]:
                suspects.remove(r)
                _write_record(folder, fp, r, keys[r.index],
                              {"status": "error", "worker": None,
                               "error": f"the worker process died running this run ({broken})"},
                              bar)
            if pool.recreatable:
                pool.recreate()
            elif suspects:
                for r in list(suspects):
                    suspects.remove(r)
                    _write_record(folder, fp, r, keys[r.index],
                                  {"status": "error", "worker": None,
                                   "error": f"the executor broke ({broken})"}, bar)


def _write_record(folder, fp, run, key, result, bar):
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
