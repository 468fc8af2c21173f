"""What a worker does: plan one scenario, or simulate and evaluate one run.

Tasks are plain data (the scenario as a dict, a seed, the plan's arrays) and so are their
results, so they travel to any executor — a local process pool or a Dask cluster — and the
worker builds its own Diagram, once per shape: the runs of a campaign that differ in seeds,
sequences, initial conditions (and, for the vectorized blocks, gains and plan) re-run the
worker's diagram (:func:`drake_mon.mission.simulate` with ``reuse``; :data:`REUSE`).
Neither function raises for a failing mission: an exception
becomes ``{"status": "error", "error": ..., "traceback": ...}`` so that the run is recorded,
not lost. Each call first pins BLAS/OpenMP to one thread (:func:`.threads.pin_threads`).
"""

from __future__ import annotations

import functools
import json
import os
import platform
import resource
import threading
import time
import traceback

from drake_mon.util.threads import pin_threads

_LOCAL = threading.local()

REUSE = True
"""Whether a run re-arms the worker's built mission of the same shape (the same records bit
for bit as building it afresh; tests/test_campaign.py compares both)."""


def _pin(again: bool = False):
    """Pins once per thread (OpenMP's thread count is a per-thread setting, and an executor
    such as Dask's runs tasks on several threads of one process)."""
    if again or getattr(_LOCAL, "pinned", None) is None:
        _LOCAL.pinned = pin_threads(1)
    return _LOCAL.pinned


def worker_info(start: float, cpu_start: float = 0.0) -> dict:
    """pid, host, wall and CPU seconds of the task, peak resident memory [MB], threads."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux
    info = getattr(_LOCAL, "pinned", None) or {}
    return {"pid": os.getpid(), "host": platform.node(),
            "seconds": time.perf_counter() - start,
            "cpu_seconds": time.process_time() - cpu_start, "peak_rss_mb": rss,
            "blas_threads": info.get("openblas"), "omp_threads": info.get("openmp")}


def _error(e: BaseException) -> dict:
    return {"status": "error", "error": f"{type(e).__name__}: {' '.join(str(e).split())}",
            "traceback": traceback.format_exc()}


def plan_task(task: dict) -> dict:
    """``{"scenario": dict, "warm_start": {"arrays", "report"} or None}`` -> ``{"status":
    "ok", "arrays", "solver", "solver_status", "report"}`` from ``drake_mon.planning.plan``
    (or an error record)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    _pin()
    try:
        from drake_mon.planning import plan
        from drake_mon.planning.plan import Plan, PlanReport
        from drake_mon.scenario import scenario_from_dict
        warm = task.get("warm_start")
        warm = None if warm is None else Plan.from_arrays(
            warm["arrays"], report=PlanReport.from_dict(warm["report"]))
        result = plan(scenario_from_dict(task["scenario"]), warm_start=warm, progress=False)
        out = {"status": "ok", "arrays": result.arrays(), "solver": result.solver,
               "solver_status": result.solver_status, "report": result.report.to_dict()}
    except Exception as e:  # noqa: BLE001 - recorded for every run of this plan
        out = _error(e)
    _pin(again=True)  # the planner may have loaded new runtimes
    out["worker"] = worker_info(start, cpu_start)
    return out


@functools.lru_cache(maxsize=16)
def _scenario(text: str):
    """The validated Scenario of a JSON text (runs of one grid setting share it)."""
    from drake_mon.scenario import scenario_from_dict
    return scenario_from_dict(json.loads(text))


def run_task(task: dict) -> dict:
    """One mission: ``{"index", "scenario", "seed", "plan" (arrays), "coordination",
    "save_log", "mu_window"}`` -> ``{"status": "ok", "metrics", "mu_run", ["log"]}``."""
    start, cpu_start = time.perf_counter(), time.process_time()
    _pin()
    try:
        from drake_mon.metrics import evaluate_mission
        from drake_mon.mission import simulate
        from drake_mon.planning.plan import Plan

        scenario = _scenario(json.dumps(task["scenario"], sort_keys=True))
        plan = Plan.from_arrays(task["plan"])
        log = simulate(scenario, plan, seed=task["seed"],
                       coordination=task.get("coordination", True),
                       reuse=task.get("reuse", REUSE),
                       progress=False)  # the campaign's bar counts runs
        metrics = evaluate_mission(log, plan, scenario)
        metrics.sim_wall_seconds = float(log.wall_seconds)
        out = {"status": "ok", "metrics": metrics.to_dict(),
               "mu_run": run_mu(log, float(log.t[-1]), task.get("mu_window", 5.0))}
        if task.get("save_log"):
            out["log"] = log.arrays()
    except Exception as e:  # noqa: BLE001 - a failing run is recorded with its error
        out = _error(e)
    out["worker"] = worker_info(start, cpu_start)
    return out


def run_mu(log, t_end: float, T: float):
    """μ(T) of condition (9) over the graphs the run's network actually applied
    (:func:`drake_mon.analysis.graphs.mu`); None without coordination or when T > t_end."""
    from drake_mon.analysis.graphs import mu, run_signal  # here: after the threads are pinned

    if not log.coordination:
        return None
    try:
        value = mu(run_signal(log.graph_times, log.graph_adjacency, t_end), T)
    except Exception:  # noqa: BLE001 - a diagnostic, never the cause of a failed run
        return None
    return None if value != value else float(value)  # NaN: the record is shorter than T
