"""Pin a process's BLAS and OpenMP thread pools to one thread (``threadpoolctl``).

A campaign runs one mission per worker process and as many workers as cores; a BLAS or
OpenMP pool inside a worker (IPOPT was seen using more than one core) would oversubscribe
the machine; the Replanner pins the pools while it solves (:mod:`drake_mon.replanning`).
:func:`pin_threads` sets the usual environment variables — honoured by libraries loaded
afterwards (in a fresh worker, numpy and pydrake load after it) — and limits every pool
already loaded in the process with ``threadpoolctl.threadpool_limits``. Found here by
``threadpoolctl.threadpool_info()`` once numpy, scipy and pydrake are loaded: numpy's OpenBLAS
(``libscipy_openblas64_``), scipy's OpenBLAS (``libscipy_openblas``) and Drake's OpenMP
(``libgomp``); tests/test_threads.py checks that all of them end at one thread. Idempotent.
"""

import contextlib
import os

from threadpoolctl import threadpool_info, threadpool_limits

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def pin_threads(n: int = 1) -> dict:
    """Limits BLAS and OpenMP to ``n`` threads in this process; returns :func:`thread_info`."""
    for var in THREAD_VARIABLES:
        os.environ[var] = str(n)
    threadpool_limits(limits=n)  # not as a context: the limits stay
    return thread_info()


def thread_info() -> dict:
    """The thread settings in force: the environment and, per API ("openblas", "openmp"),
    the largest thread count of the loaded pools (absent when none is loaded)."""
    info = {"env": {var: os.environ.get(var) for var in THREAD_VARIABLES[:3]}}
    for pool in threadpool_info():
        key = "openblas" if pool["internal_api"] == "openblas" else (
            "openmp" if pool["user_api"] == "openmp" else pool["internal_api"])
        info[key] = max(info.get(key, 0), int(pool["num_threads"]))
    return info


@contextlib.contextmanager
def one_blas_thread():
    """BLAS and OpenMP on one thread inside the block, every pool's setting restored afterwards
    (``threadpoolctl.threadpool_limits``).

    For work on small matrices: on the shared 2-core machine a threaded BLAS made a replan's
    initial-guess solves 3–4× slower (drake_mon.replanning), and verify's eigenvalues of a
    148 × 148 monodromy 34× slower (1.1 s against 0.033 s at load 17)."""
    with threadpool_limits(limits=1):
        yield
