"""drake_mon.util.threads on threadpoolctl: every BLAS and OpenMP pool loaded here ends at one thread."""

import os

import numpy as np
import pytest
import scipy.linalg  # noqa: F401 - loads scipy's own OpenBLAS
from pydrake.solvers import MathematicalProgram, Solve  # noqa: F401 - loads Drake's libgomp
from threadpoolctl import threadpool_info, threadpool_limits

from drake_mon.util.threads import one_blas_thread
from drake_mon.util.threads import THREAD_VARIABLES, pin_threads, thread_info


def _pools():
    return [(p["internal_api"], p["prefix"], p["num_threads"]) for p in threadpool_info()]


def test_pin_threads_covers_every_pool_found_here():
    env = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    try:
        with threadpool_limits(limits=None):  # restores every pool's count on exit
            with threadpool_limits(limits=2):
                before = _pools()
            info = pin_threads(1)
            after = _pools()
    finally:
        for v, value in env.items():
            if value is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = value
    # The three pools of this environment: numpy's and scipy's OpenBLAS, Drake's libgomp.
    apis = [api for api, _, _ in after]
    assert apis.count("openblas") >= 2 and "openmp" in apis, before
    assert all(n == 1 for _, _, n in after), after
    assert info["openblas"] == 1 and info["openmp"] == 1
    assert info["env"]["OMP_NUM_THREADS"] == "1"


def test_one_blas_thread_pins_and_restores():
    with threadpool_limits(limits=None):
        threadpool_limits(limits=2)
        # Each pool as it is now: 2, or 1 for a single-threaded build (the OpenBLAS 0.3.15
        # that cyipopt-wheels bundles stays at 1 — loaded once a planner test ran IPOPT).
        before = _pools()
        assert any(n == 2 for _, _, n in before), before
        with one_blas_thread():
            assert all(n == 1 for _, _, n in _pools())
            assert np.linalg.solve(np.eye(3) * 2.0, np.ones(3)) == pytest.approx(0.5)
        assert _pools() == before
        assert thread_info()["openblas"] == 2

