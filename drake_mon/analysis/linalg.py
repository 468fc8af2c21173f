"""The small dense linear algebra the certificates need, in numpy (scipy is not a dependency).

* :func:`expm` — matrix exponential, scaling and squaring with the [13/13] Padé approximant
  (Higham 2005, the algorithm behind scipy.linalg.expm, without its lower-degree shortcuts);
* :func:`sqrtm_psd` — the symmetric square root of a symmetric positive semidefinite matrix;
* :func:`generalized_eigvalsh` — eigenvalues of F x = λ P x for symmetric F and P ≻ 0,
  ascending, by a Cholesky reduction.
"""

from __future__ import annotations

import math

import numpy as np

_PADE13 = (64764752532480000., 32382376266240000., 7771770303897600., 1187353796428800.,
           129060195264000., 10559470521600., 670442572800., 33522128640., 1323241920.,
           40840800., 960960., 16380., 182., 1.)


def expm(A) -> np.ndarray:
    """e^A for a square real matrix."""
    A = np.asarray(A, float)
    n = A.shape[0]
    norm = np.linalg.norm(A, 1)
    s = max(0, int(math.ceil(math.log2(norm / 5.371920351148152))) if norm > 0 else 0)
    A = A / (2.0 ** s)
    b = _PADE13
    I = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
             + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * I)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * I
    R = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    return R


def sym(M) -> np.ndarray:
    M = np.asarray(M, float)
    return 0.5 * (M + M.T)


def sqrtm_psd(P) -> np.ndarray:
    w, V = np.linalg.eigh(sym(P))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def generalized_eigvalsh(F, P) -> np.ndarray:
    """Ascending eigenvalues of P^{-1/2} F P^{-1/2} (P symmetric positive definite)."""
    L = np.linalg.cholesky(sym(P))
    Li = np.linalg.inv(L)
    return np.linalg.eigvalsh(sym(Li @ sym(F) @ Li.T))


def distinct(matrices) -> list:
    """The matrices without repeats (exact equality), in order of first appearance."""
    out = []
    for A in matrices:
        if not any(np.array_equal(A, B) for B in out):
            out.append(A)
    return out
