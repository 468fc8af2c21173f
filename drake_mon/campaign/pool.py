"""The executor of a campaign: a local process pool (``spawn``, each worker pinned to one
BLAS/OpenMP thread), the caller's ``concurrent.futures.Executor``, a Dask distributed cluster,
or this process (``workers=0``); :class:`Pool` owns it for one call and recreates a local pool
whose worker died.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys

from drake_mon.util import drake_log
from drake_mon.util.threads import pin_threads
from drake_mon.util.errors import DrakeMonError


class InlineExecutor(cf.Executor):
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
Drake system, which pydrake 1.51 never frees, so a worker's memory stays flat (benchmarks/RESULTS.md,
"Campaigns").
``run_campaign(..., runs_per_worker=N)`` still replaces each worker after N runs."""


def prepare_worker() -> dict:
    """A worker process's setup: one BLAS/OpenMP thread (returns
    :func:`~drake_mon.util.threads.thread_info`), and Drake's log lines kept off its stderr
    (:mod:`drake_mon.util.drake_log`: a run's failure is its record, not a line)."""
    drake_log.keep_drake_log()
    return pin_threads()


def local_pool(workers: int, runs_per_worker: int | None = RUNS_PER_WORKER):
    # spawn: a fresh interpreter per worker (no fork of a process with threads, e.g. the
    # progress bar's), pinned before numpy and pydrake load.
    kwargs = dict(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                  initializer=prepare_worker)
    if runs_per_worker and sys.version_info >= (3, 11):
        kwargs["max_tasks_per_child"] = int(runs_per_worker)
    return cf.ProcessPoolExecutor(**kwargs)


def dask_executor(address: str):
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
        client.run(prepare_worker)  # every worker now; each task pins again (late joiners)
    except Exception as e:  # noqa: BLE001
        client.close()
        raise DrakeMonError("--scheduler", f"the workers at {address} cannot run drake_mon "
                            f"(installed in their environment?): {e}") from None
    threads = max(1, sum(client.nthreads().values()))
    return client, client.get_executor(pure=False), 2 * threads


class Pool:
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
            self.client, self.executor, limit = dask_executor(scheduler)
            return max_in_flight or limit
        n = default_workers() if workers is None else int(workers)
        if n < 0:
            raise DrakeMonError("--workers", f"must be ≥ 0, got {n}")
        self.workers = min(n, n_todo)
        self.owned = True
        self.executor = (InlineExecutor() if self.workers == 0
                         else local_pool(self.workers, self.runs_per_worker))
        return max_in_flight or max(1, 2 * self.workers)

    def recreate(self):
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.executor = local_pool(self.workers, self.runs_per_worker)

    def close(self, wait: bool):
        if self.owned and self.executor is not None:
            self.executor.shutdown(wait=wait, cancel_futures=True)
        if self.client is not None:
            self.client.close()
        self.executor = None
