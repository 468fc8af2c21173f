"""The small dense linear algebra the certificates need, on scipy.linalg (a dependency).

* :func:`expm` — the matrix exponential, ``scipy.linalg.expm`` (Al-Mohy & Higham 2009);
* :func:`sqrtm_psd` — the symmetric square root of a symmetric positive semidefinite matrix;
* :func:`generalized_eigvalsh` — eigenvalues of F x = λ P x for symmetric F and P ≻ 0,
  ascending: ``scipy.linalg.eigh(F, P)`` (LAPACK ``sygvd``).

On the shipped scenarios the certificates and rates agree with their reference values to
1e-9 (tests/test_analysis_reference.py). The analysis calls these tens of times around SDP
solves of seconds (their cost per call: benchmarks/RESULTS.md, "Library replacements and the
free-heading Dubins (issue 28)"). scipy brings its own OpenBLAS (a pool apart from numpy's),
which :mod:`drake_mon.util.threads` pins: unpinned, on two threads of a loaded machine, it
makes the Stein certificate several times slower.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

expm = scipy.linalg.expm


def sym(M) -> np.ndarray:
    M = np.asarray(M, float)
    return 0.5 * (M + M.T)


def sqrtm_psd(P) -> np.ndarray:
    w, V = np.linalg.eigh(sym(P))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def generalized_eigvalsh(F, P) -> np.ndarray:
    """Ascending eigenvalues of F x = λ P x, i.e. of P^{-1/2} F P^{-1/2} (P symmetric positive
    definite; raises numpy.linalg.LinAlgError when it is not)."""
    return scipy.linalg.eigh(sym(F), sym(P), eigvals_only=True)


def distinct(matrices) -> list:
    """The matrices without repeats (exact equality), in order of first appearance."""
    out = []
    for A in matrices:
        if not any(np.array_equal(A, B) for B in out):
            out.append(A)
    return out
