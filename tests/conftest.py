"""Shared test set-up: run from the repository root, Agg backend, helpers importable, and the
CI mode.

CI mode (``DRAKE_MON_CI=1``, which ``.ci/run`` sets): a skip is a failure. Every skip in this
suite stands for something a user of a full install would have — an optional package
(``importorskip`` of nbformat, nbclient, distributed), a tool (Graphviz ``dot``, Chromium and
its driver), a module a notebook needs, a git checkout — so on CI, where ``make test`` installs
all of them, a skip can only mean a missing dependency, and it must fail the run, saying what
was skipped and why. Outside CI the skips stay, with their reasons in pytest's summary (``-ra``).
An expected failure (``xfail``) is not a skip and is left alone.
"""

import os
import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
os.chdir(ROOT)

CI_VARIABLE = "DRAKE_MON_CI"


def ci_mode() -> bool:
    """True when the suite runs under ``.ci/run`` (``DRAKE_MON_CI`` set and not ``0``/empty)."""
    return os.environ.get(CI_VARIABLE, "") not in ("", "0")


def _skip_reason(longrepr) -> str:
    # A skip's longrepr is (path, line, "Skipped: reason").
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        path, line, message = longrepr
        return f"{message} ({path}:{line})"
    return str(longrepr)


def _as_ci_failure(report) -> None:
    report.outcome = "failed"
    report.longrepr = (f"{CI_VARIABLE} is set: a skip is a failure on CI (a dependency or "
                       f"tool is missing). {_skip_reason(report.longrepr)}")


def pytest_configure(config):
    if ci_mode():
        # A module skipped at collection is a collection error on CI; run the rest anyway so
        # that one run lists every missing dependency.
        config.option.continue_on_collection_errors = True


def pytest_report_header(config):
    if ci_mode():
        return f"CI mode ({CI_VARIABLE}={os.environ[CI_VARIABLE]}): skips are failures"
    return None


LONG_VARIABLE = "DRAKE_MON_LONG"


def pytest_collection_modifyitems(config, items):
    """Deselects the ``long`` tests (the real runs of what the suite runs as a quick
    variant: tests/test_readme.py) unless ``DRAKE_MON_LONG`` is set: deselected, not
    skipped, so the default suite and CI stay within their time budget."""
    if os.environ.get(LONG_VARIABLE, "") not in ("", "0"):
        return
    long = [item for item in items if item.get_closest_marker("long") is not None]
    if long:
        config.hook.pytest_deselected(items=long)
        items[:] = [item for item in items if item.get_closest_marker("long") is None]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """On CI, a skipped test (``pytest.skip``, ``skipif``, ``importorskip`` in a test or a
    fixture) is reported as failed."""
    outcome = yield
    report = outcome.get_result()
    if ci_mode() and report.skipped and not hasattr(report, "wasxfail"):
        _as_ci_failure(report)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    """On CI, a module skipped while it is collected (a module-level ``importorskip``) is a
    collection error."""
    outcome = yield
    report = outcome.get_result()
    if ci_mode() and report.skipped:
        _as_ci_failure(report)
