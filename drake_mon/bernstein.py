"""The Bernstein algebra the planner needs beyond Drake's ``BezierCurve``.

Drake's ``BezierCurve`` evaluates curves and their derivatives and gives
``AsLinearInControlPoints`` (the derivative's control points as a linear map of the curve's);
what it does not give, and Problem 1's constraints need, is the Bernstein form of *products*
of polynomials (‖ṗ‖², ẋÿ − ẏẍ, ‖p_i − p_j‖²) and degree elevation as a matrix acting on
coefficients. Every function here returns plain matrices so that a whole batch of curves is
transformed with one ``einsum``/``@``.

Convention: a degree-N polynomial on its segment is Σ_k c_k b_{k,N}(τ), τ ∈ [0, 1]; arrays of
coefficients have the Bernstein index on axis 0 (or the axis named).
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np


@lru_cache(maxsize=None)
def derivative_matrix(degree: int) -> np.ndarray:
    """D (N × N+1): control points of d/dτ of a degree-N curve are D @ c (per unit τ).

    Same map as ``BezierCurve.AsLinearInControlPoints(1)`` (transposed), on [0, 1].
    """
    N = degree
    D = np.zeros((N, N + 1))
    for k in range(N):
        D[k, k], D[k, k + 1] = -N, N
    D.setflags(write=False)
    return D


@lru_cache(maxsize=None)
def elevation_matrix(degree: int, by: int = 1) -> np.ndarray:
    """E ((N+by+1) × (N+1)): the same polynomial written at degree N + by is E @ c."""
    N, M = degree, degree + by
    E = np.zeros((M + 1, N + 1))
    for i in range(M + 1):
        for j in range(max(0, i - by), min(N, i) + 1):
            E[i, j] = comb(N, j) * comb(by, i - j) / comb(M, i)
    E.setflags(write=False)
    return E


@lru_cache(maxsize=None)
def product_tensor(m: int, n: int) -> np.ndarray:
    """W ((m+n+1) × (m+1) × (n+1)): the product of degree-m f and degree-n g has Bernstein
    coefficients h_k = Σ_ab W[k, a, b] f_a g_b."""
    W = np.zeros((m + n + 1, m + 1, n + 1))
    for a in range(m + 1):
        for b in range(n + 1):
            W[a + b, a, b] = comb(m, a) * comb(n, b) / comb(m + n, a + b)
    W.setflags(write=False)
    return W


@lru_cache(maxsize=None)
def basis_matrix(degree: int, tau: tuple) -> np.ndarray:
    """B (len(tau) × N+1): B @ c evaluates the polynomial at the points tau ∈ [0, 1]."""
    t = np.asarray(tau, float)[:, None]
    k = np.arange(degree + 1)[None, :]
    binom = np.array([comb(degree, j) for j in range(degree + 1)], float)[None, :]
    B = binom * t ** k * (1.0 - t) ** (degree - k)
    B.setflags(write=False)
    return B


def evaluate(coefficients: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Evaluates Bernstein polynomials (coefficients on axis 0) at tau ∈ [0, 1] by de Casteljau.

    Returns an array of shape tau.shape + coefficients.shape[1:].
    """
    c = np.asarray(coefficients, float)
    tau = np.asarray(tau, float)
    shape = tau.shape + (1,) * (c.ndim - 1)
    t = tau.reshape(shape)[None]
    b = np.broadcast_to(c.reshape((c.shape[0],) + (1,) * tau.ndim + c.shape[1:]),
                        (c.shape[0],) + tau.shape + c.shape[1:]).copy()
    for r in range(1, c.shape[0]):
        b = (1.0 - t) * b[:-1] + t * b[1:]
    return b[0]


@lru_cache(maxsize=None)
def bernstein_to_monomial(degree: int) -> np.ndarray:
    """M ((N+1) × (N+1)): power-basis coefficients a = M @ c, p(τ) = Σ_j a_j τ^j."""
    N = degree
    M = np.zeros((N + 1, N + 1))
    for k in range(N + 1):
        for j in range(k, N + 1):
            M[j, k] = comb(N, j) * comb(j, k) * (-1) ** (j - k)
    M.setflags(write=False)
    return M


@lru_cache(maxsize=None)
def gram_matrix(degree: int) -> np.ndarray:
    """G ((N+1) × (N+1)): G[a, b] = ∫₀¹ b_{a,N}(τ) b_{b,N}(τ) dτ, so that ∫₀¹ f g dτ = fᵀ G g
    for two degree-N polynomials in Bernstein form."""
    N = degree
    G = np.zeros((N + 1, N + 1))
    for a in range(N + 1):
        for b in range(N + 1):
            G[a, b] = comb(N, a) * comb(N, b) / (comb(2 * N, a + b) * (2 * N + 1))
    G.setflags(write=False)
    return G


@lru_cache(maxsize=None)
def derivative_chain(degree: int, order: int) -> np.ndarray:
    """The control points of the order-th τ-derivative of a degree-N curve, as a matrix
    ((N−order+1) × (N+1)): D_{N−order+1} ⋯ D_N."""
    M = np.eye(degree + 1)
    for r in range(order):
        M = derivative_matrix(degree - r) @ M
    M.setflags(write=False)
    return M
