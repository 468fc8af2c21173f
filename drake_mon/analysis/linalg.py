"""The small dense linear algebra the certificates need, on scipy.linalg (a dependency).

* :func:`expm` — the matrix exponential, ``scipy.linalg.expm`` (Al-Mohy & Higham 2009);
* :func:`sqrtm_psd` — the symmetric square root of a symmetric positive semidefinite matrix;
* :func:`generalized_eigvalsh` — eigenvalues of F x = λ P x for symmetric F and P ≻ 0,
  ascending: ``scipy.linalg.eigh(F, P)`` (LAPACK ``sygvd``).

Issue 28 replaced the hand-written [13/13] Padé expm and Cholesky reduction here: on the shipped
scenarios the certificates and rates are unchanged to 1e-9 (tests/test_analysis_reference.py),
the two agree to 6·10⁻¹⁶ relative on random matrices of size 8–58. Measured per call (shared
2-core machine, load 4.5): expm 83/383/1513 µs (scipy) against 154/211/417 µs (the Padé code)
at sizes 8/28/58, generalized eigenvalues 58/186/363 µs against 108/251/471 µs; the analysis
calls these tens of times around SDP solves of seconds, so the difference does not show.
scipy brings its own OpenBLAS (a pool apart from numpy's): unpinned, on two threads of a
loaded machine, it made the Stein certificate 4–17× slower (benchmarks/RESULTS.md, issue 28).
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
