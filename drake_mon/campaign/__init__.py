"""Monte-Carlo campaigns (``drake-mon sweep CAMPAIGN.yaml -o DIR [--workers N]
[--scheduler ADDR]``, :mod:`drake_mon.commands.sweep`).

A campaign (:mod:`.schema`; its field paths :mod:`.fields`, its runs and seeds :mod:`.runs`,
its :mod:`.fingerprint`) is a base scenario, the parameters to vary (grids and random
distributions), the number of runs and a master seed. The runner (:mod:`.runner`, with
:mod:`.pool`, :mod:`.folder`, :mod:`.plans`, :mod:`.scheduler`) expands it into a table of runs — each a concrete scenario and a simulation seed drawn from
``numpy.random.SeedSequence(master_seed).spawn`` — plans once per distinct planning-relevant
part of the scenario, and executes the runs on any ``concurrent.futures.Executor``: a local
process pool by default, a Dask distributed cluster with ``--scheduler``. Every finished run is
written atomically to ``DIR/runs/``; re-running resumes. :mod:`.summary` writes
``DIR/summary.csv`` (and ``summary.parquet`` with pyarrow) and ``DIR/summary.png``.

This package's ``__init__`` imports nothing heavy (names are loaded on first use), so that a
fresh worker process can pin its BLAS/OpenMP threads (:mod:`drake_mon.util.threads`) before numpy and
pydrake load.
"""

_EXPORTS = {
    "Campaign": "schema", "ParameterSpec": "schema", "PlotConfig": "schema",
    "RunSpec": "runs", "load_campaign": "schema", "parse_campaign": "schema",
    "expand_runs": "runs", "planning_key": "drake_mon.planning.key",
    "run_campaign": "runner", "CampaignResult": "runner",
    "CampaignRunsFailed": "runner",
    "read_summary": "summary", "write_summary": "summary", "summary_rows": "summary",
    "plot_summary": "summary",
    "run_task": "worker", "plan_task": "worker",
    "pin_threads": "drake_mon.util.threads",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'drake_mon.campaign' has no attribute {name!r}")
    import importlib
    if "." not in module:
        module = f"drake_mon.campaign.{module}"
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # loaded once (and visible to pdoc's `make docs`)
    return value
