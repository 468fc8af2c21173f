"""Pin a process's BLAS and OpenMP thread pools to one thread.

A campaign runs one mission per worker process and as many workers as cores; a BLAS or
OpenMP pool inside a worker (IPOPT was seen using more than one core) would oversubscribe
the machine; the Replanner pins the pools while it solves (:mod:`drake_mon.replanning`). :func:`pin_threads` sets the usual environment variables — honoured by
libraries loaded afterwards (in a fresh worker, numpy and pydrake load after it) — and calls
the thread-setting functions of the OpenBLAS and OpenMP runtimes already loaded in the
process (found in ``/proc/self/maps``), so it also works in a process that imported numpy
first. It imports nothing but the standard library; idempotent.
"""

import contextlib
import ctypes
import os

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")

_OPENBLAS_SET = ("openblas_set_num_threads", "openblas_set_num_threads64_",
                 "scipy_openblas_set_num_threads", "scipy_openblas_set_num_threads64_")
_OPENBLAS_GET = ("openblas_get_num_threads", "openblas_get_num_threads64_",
                 "scipy_openblas_get_num_threads", "scipy_openblas_get_num_threads64_")


def _loaded_libraries():
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if ".so" in line}
    except OSError:
        return []
    return sorted(p for p in paths if p.startswith("/"))


def _call_first(lib, names, *args):
    for name in names:
        fn = getattr(lib, name, None)
        if fn is not None:
            return fn(*args)
    return None


def pin_threads(n: int = 1) -> dict:
    """Limits BLAS and OpenMP to ``n`` threads in this process; returns :func:`thread_info`."""
    for var in THREAD_VARIABLES:
        os.environ[var] = str(n)
    for path in _loaded_libraries():
        name = os.path.basename(path).lower()
        try:
            if "openblas" in name:
                _call_first(ctypes.CDLL(path), _OPENBLAS_SET, ctypes.c_int(n))
            elif "gomp" in name or "libomp" in name or "iomp" in name:
                fn = getattr(ctypes.CDLL(path), "omp_set_num_threads", None)
                if fn is not None:
                    fn(ctypes.c_int(n))
        except OSError:
            continue
    return thread_info()


def thread_info() -> dict:
    """The thread settings in force: the environment and each loaded runtime's own count."""
    info = {"env": {var: os.environ.get(var) for var in THREAD_VARIABLES[:3]}}
    for path in _loaded_libraries():
        name = os.path.basename(path).lower()
        try:
            if "openblas" in name:
                lib = ctypes.CDLL(path)
                value = _call_first(lib, _OPENBLAS_GET)
                if value is not None:
                    info["openblas"] = int(value)
            elif "gomp" in name or "libomp" in name or "iomp" in name:
                fn = getattr(ctypes.CDLL(path), "omp_get_max_threads", None)
                if fn is not None:
                    info["openmp"] = int(fn())
        except OSError:
            continue
    return info


@contextlib.contextmanager
def one_blas_thread():
    """OpenBLAS on one thread inside the block, the process's setting restored afterwards.

    For work on small matrices: on the shared 2-core machine a threaded BLAS made a replan's
    initial-guess solves 3–4× slower (drake_mon.replanning), and verify's eigenvalues of a
    148 × 148 monodromy 34× slower (1.1 s against 0.033 s at load 17)."""
    env = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    before = thread_info().get("openblas")
    pin_threads(1)
    try:
        yield
    finally:
        if before is not None and before != 1:
            pin_threads(before)
        for v, value in env.items():
            if value is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = value
