"""Small helpers shared by the notebooks (not part of the package).

``QUICK`` is True when the test suite runs a notebook in its quick mode (tests/test_notebooks.py
sets ``DRAKE_MON_NOTEBOOK_TEST=1``), in the spirit of the ``running_as_notebook`` flag of
Tedrake's underactuated notebooks: long work is shortened there, and only there. The suite also
runs every notebook once in full mode, as a user does.

:func:`plan_cached` solves Problem 1 with the real planner. A run of a notebook never writes a
tracked file: a full run plans afresh and keeps the plan in ``notebooks/out/plans/<name>/``
(ignored by git); the quick mode uses the stored plan of ``notebooks/plans/<name>/`` when it was
made for exactly the same scenario and passes the planner's dense-sampling check again, so that
each notebook runs in seconds on the 2-core machine (the planner has its own tests), and plans
(into ``notebooks/out/``) when it was not. The stored plans are refreshed only on request:
``python notebooks/nbhelpers.py --store-plans`` runs every notebook with
``DRAKE_MON_STORE_PLANS=1``, which makes :func:`plan_cached` plan and write
``notebooks/plans/<name>/``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

QUICK = os.environ.get("DRAKE_MON_NOTEBOOK_TEST") == "1"
STORE = os.environ.get("DRAKE_MON_STORE_PLANS") == "1"
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
STORED = HERE / "plans"
"""Stored plans (tracked by git; written only with DRAKE_MON_STORE_PLANS=1)."""
FRESH = HERE / "out" / "plans"
"""Plans made by notebook runs (ignored by git)."""
NOTEBOOKS = ("01_paper_reproduction", "02_verification", "03_your_own_mission",
             "04_long_watch", "05_delay")


def _stored_plan(scenario, folder):
    """The plan in ``folder`` if it was saved for a scenario with the same planning key
    (``drake_mon.planning.key``) and passes the dense check again."""
    from drake_mon.planning.check import check_plan
    from drake_mon.planning.io import load_plan_for
    from drake_mon.planning.planner import check_tolerance
    from drake_mon.planning.problem import build_problem

    stored = load_plan_for(folder, scenario)
    if stored is None:
        return None
    problem = build_problem(scenario)
    stored.report = check_plan(problem, stored.control_points, scenario.planner.dense_samples,
                               check_tolerance(problem, scenario.planner.tolerance))
    return stored if stored.report.feasible else None


def plan_cached(scenario, *, replan: bool | None = None):
    """(plan, how): the plan of ``scenario`` and "planned in … s" or "stored plan …".

    ``replan`` None means: re-plan unless QUICK and a usable stored plan exists (see the module
    doc). Writes only under ``notebooks/out/`` — or ``notebooks/plans/`` when
    DRAKE_MON_STORE_PLANS=1.
    """
    from drake_mon.planning import plan, save_plan

    if replan is None:
        replan = not QUICK or STORE
    if not replan:
        stored = _stored_plan(scenario, STORED / scenario.name)
        if stored is not None:
            return stored, ("stored plan (notebooks/plans/, made by `python notebooks/"
                            "nbhelpers.py --store-plans`), checked again by dense sampling")
    start = time.perf_counter()
    result = plan(scenario)
    seconds = time.perf_counter() - start
    folder = (STORED if STORE else FRESH) / scenario.name
    save_plan(result, scenario, folder)
    where = folder.relative_to(ROOT)
    return result, f"planned in {seconds:.1f} s (kept in {where}/)"


def show(fig, dpi: int = 90):
    """Displays a matplotlib figure as a PNG (under any backend, Agg included) and closes it."""
    import io

    import matplotlib.pyplot as plt
    from IPython.display import Image, display
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buf.getvalue(), format="png"))


def store_plans():
    """Runs every notebook (quick mode) with DRAKE_MON_STORE_PLANS=1: the stored plans of
    ``notebooks/plans/`` are made afresh by the current planner. The notebooks themselves are
    not rewritten (their outputs are discarded)."""
    import sys

    import nbformat
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient

    class ThisPython(KernelManager):
        def format_kernel_cmd(self, extra_arguments=None):
            return [sys.executable, "-m", "ipykernel_launcher", "-f", self.connection_file]

    env = dict(os.environ, DRAKE_MON_STORE_PLANS="1", DRAKE_MON_NOTEBOOK_TEST="1",
               MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(HERE), str(ROOT), env.get("PYTHONPATH", "")])
    old = dict(os.environ)
    os.environ.update(env)
    try:
        for name in NOTEBOOKS:
            nb = nbformat.read(HERE / f"{name}.ipynb", as_version=4)
            client = NotebookClient(nb, timeout=None, resources={"metadata": {"path": str(HERE)}})
            client.kernel_manager_class = ThisPython
            client.execute()
            print(f"{name}: stored plans refreshed")
    finally:
        os.environ.clear()
        os.environ.update(old)


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store-plans", action="store_true",
                        help="re-make the stored plans of notebooks/plans/")
    if parser.parse_args().store_plans:
        store_plans()
    else:
        parser.print_help()
