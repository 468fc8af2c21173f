"""The nonlinear rows of Problem 1 as quadratic forms of the control points.

Every nonlinear constraint of the transcription bounds a Bernstein coefficient of a product
polynomial, and each such coefficient is a quadratic form g_k(z) = zᵀ H_k z of the control
points z of one segment (dynamics) or of two vehicles' segments (separation), with H_k
precomputed from the derivative, product and elevation matrices of :mod:`drake_mon.bernstein`:

- dynamics, over one segment's V = 2(N+1) variables: the coefficients of ‖ṗ‖² in
  [v_min², v_max²] and those of ω_max‖ṗ‖² ∓ (ẋÿ − ẏẍ) ≥ 0, so that v_min ≤ ‖ṗ‖ ≤ v_max and
  |ω| ≤ ω_max for all t (convex hull property);
- separation, over [segment of vehicle i, segment of vehicle j]: the coefficients of
  ‖p_i − p_j‖² ≥ (d_safe + margin)².

The coefficients of ‖ṗ‖² and ‖p_i − p_j‖² are coefficients of pointwise convex functions, so
the first-order expansion of their forms at z₀ is the Bernstein form of the pointwise
under-estimator 2ṗ·ṗ₀ − ‖ṗ₀‖² (resp. for p_i − p_j): bounding the linearized coefficients from
below bounds the true speed (resp. distance) from below everywhere. :mod:`~.sqp` relies on it.
"""

from __future__ import annotations

import numpy as np

from drake_mon import bernstein
from drake_mon.planning.problem import PlanningProblem


def speed_turn_forms(problem: PlanningProblem):
    """H (3K × V × V) over one segment's V = 2(N+1) variables: rows ‖ṗ‖² (K coefficients),
    ω_max‖ṗ‖² − (ẋÿ − ẏẍ) (K) and ω_max‖ṗ‖² + (ẋÿ − ẏẍ) (K), K = 2N − 1 + elevation."""
    N, h, e = problem.degree, problem.h, problem.elevation
    D1 = bernstein.derivative_chain(N, 1)  # (N, N+1)
    D2 = bernstein.derivative_chain(N, 2)  # (N−1, N+1)
    # ‖ṗ‖²: degree 2N−2, elevated by e.
    W = bernstein.product_tensor(N - 1, N - 1)
    Wq = np.einsum("ka,abc->kbc", bernstein.elevation_matrix(2 * N - 2, e), W) if e else W
    Tq = np.einsum("kab,aj,bl->kjl", Wq, D1, D1) / h ** 2
    Tq = 0.5 * (Tq + Tq.transpose(0, 2, 1))
    # ẋÿ − ẏẍ: degree 2N−3, elevated by e + 1.
    W = bernstein.product_tensor(N - 1, N - 2)
    Wr = np.einsum("ka,abc->kbc", bernstein.elevation_matrix(2 * N - 3, e + 1), W)
    Tr = np.einsum("kab,aj,bl->kjl", Wr, D1, D2) / h ** 3
    A = Tr - Tr.transpose(0, 2, 1)  # r_k = xᵀ A_k y
    E01 = np.array([[0.0, 1.0], [0.0, 0.0]])
    Hq = np.einsum("kjl,de->kjdle", Tq, np.eye(2)).reshape(len(Tq), 2 * N + 2, 2 * N + 2)
    Hr = np.einsum("kjl,de->kjdle", A, E01).reshape(len(A), 2 * N + 2, 2 * N + 2)
    Hr = 0.5 * (Hr + Hr.transpose(0, 2, 1))
    w = problem.limits.omega_max
    return np.concatenate([Hq, w * Hq - Hr, w * Hq + Hr])


def separation_forms(problem: PlanningProblem):
    """H (K × 2V × 2V) over [segment of vehicle i, segment of vehicle j]: the Bernstein
    coefficients of ‖p_i − p_j‖², degree 2N elevated by ``elevation``."""
    N, e = problem.degree, problem.elevation
    W = bernstein.product_tensor(N, N)
    if e:
        W = np.einsum("ka,abc->kbc", bernstein.elevation_matrix(2 * N, e), W)
    W = 0.5 * (W + W.transpose(0, 2, 1))
    V = 2 * N + 2
    Hs = np.einsum("kjl,de->kjdle", W, np.eye(2)).reshape(len(W), V, V)
    sign = np.array([[1.0, -1.0], [-1.0, 1.0]])
    return np.einsum("ab,kuv->kaubv", sign, Hs).reshape(len(W), 2 * V, 2 * V)
