"""The linear part of Problem 1 for one vehicle, as matrices on its control points.

A vehicle's decision variables are its control points c[k, j, d] (segment k < S, Bernstein
index j ≤ N, coordinate d ∈ {x, y}), flattened in that order: index (k(N+1) + j)·2 + d.
Linear in them: C² continuity at the joints, the boundary positions (and, for a replan, the
start velocity and acceleration), every heading (the end
tangent of a segment is parallel to (cos θ, sin θ): cross product 0, dot product ≥ 0), and the
intercept's position as an affine map (the ε-ball around the target is the one quadratic
constraint, added by the transcription).
"""

from __future__ import annotations

import math

import numpy as np

from drake_mon import bernstein
from drake_mon.planning.problem import PlanningProblem, VehicleTask


def n_vars(problem: PlanningProblem) -> int:
    """Decision variables per vehicle."""
    return problem.segments * (problem.degree + 1) * 2


def index(problem: PlanningProblem, k: int, j: int, d: int) -> int:
    return (k * (problem.degree + 1) + j) * 2 + d


def point_map(problem: PlanningProblem, k: int, tau: float, derivative: int = 0) -> np.ndarray:
    """P (2 × n_vars): P @ z is the derivative-th time derivative of p at τ of segment k."""
    N, h = problem.degree, problem.h
    chain = bernstein.derivative_chain(N, derivative)  # (N−r+1, N+1)
    basis = bernstein.basis_matrix(N - derivative, (float(tau),))[0] @ chain / h ** derivative
    P = np.zeros((2, n_vars(problem)))
    for j in range(N + 1):
        for d in range(2):
            P[d, index(problem, k, j, d)] = basis[j]
    return P


def _tangent_map(problem: PlanningProblem, k: int, tau: float) -> np.ndarray:
    """T (2 × n_vars): a positive multiple of the velocity at τ of segment k; at the ends of a
    segment the control-point difference itself (c₁ − c₀ or c_N − c_{N−1})."""
    N = problem.degree
    if tau in (0.0, 1.0):
        a, b = (0, 1) if tau == 0.0 else (N - 1, N)
        T = np.zeros((2, n_vars(problem)))
        for d in range(2):
            T[d, index(problem, k, b, d)] = 1.0
            T[d, index(problem, k, a, d)] = -1.0
        return T
    return point_map(problem, k, tau, 1) * problem.h / N


def _heading_rows(problem, k, tau, theta):
    """Rows (cross, dot) of the heading constraint: cross = 0, dot ≥ 0."""
    T = _tangent_map(problem, k, tau)
    c, s = math.cos(theta), math.sin(theta)
    cross = c * T[1] - s * T[0]
    dot = c * T[0] + s * T[1]
    return cross, dot


def _heading_offsets(problem, theta):
    """(cross_rhs, dot_lb) of the heading rows: 0 in still air; in the air mass (problem.wind
    w) the ground tangent is T + w h/N (T = q̇ h/N, :func:`_tangent_map`), so the rows read
    cross(T) = −(h/N) cross(w) and dot(T) ≥ −(h/N) dot(w)."""
    wx, wy = problem.wind
    if wx == 0.0 and wy == 0.0:
        return 0.0, 0.0
    c, s = math.cos(theta), math.sin(theta)
    k = problem.h / problem.degree
    return -k * (c * wy - s * wx), -k * (c * wx + s * wy)


def linear_constraints(problem: PlanningProblem, task: VehicleTask, exact_intercept=False):
    """(A_eq, b_eq, A_in, lb_in): A_eq z = b_eq and A_in z ≥ lb_in for one vehicle.

    With ``exact_intercept`` the intercept position is an equality too (the initial guess
    uses it; the program relaxes it to the ε-ball).
    """
    N, S = problem.degree, problem.segments
    nv = n_vars(problem)
    eq_rows, eq_rhs, in_rows, in_lb = [], [], [], []

    def unit(k, j, d, w=1.0, row=None):
        row = np.zeros(nv) if row is None else row
        row[index(problem, k, j, d)] += w
        return row

    # C² continuity at the joints (equal segment durations, so the differences match).
    for k in range(S - 1):
        for d in range(2):
            eq_rows.append(unit(k, N, d, 1.0, unit(k + 1, 0, d, -1.0)))
            r = unit(k, N, d, 1.0, unit(k, N - 1, d, -1.0))
            eq_rows.append(unit(k + 1, 1, d, -1.0, unit(k + 1, 0, d, 1.0, r)))
            r = unit(k, N, d, 1.0, unit(k, N - 1, d, -2.0, unit(k, N - 2, d, 1.0)))
            eq_rows.append(unit(k + 1, 2, d, -1.0, unit(k + 1, 1, d, 2.0,
                                                         unit(k + 1, 0, d, -1.0, r))))
            eq_rhs += [0.0, 0.0, 0.0]

    # Start pose.
    for d in range(2):
        eq_rows.append(unit(0, 0, d))
        eq_rhs.append(task.start[d])
    if task.start_velocity is None:
        cross, dot = _heading_rows(problem, 0, 0.0, task.start_heading)
        rhs, lb = _heading_offsets(problem, task.start_heading)
        eq_rows.append(cross)
        eq_rhs.append(rhs)
        in_rows.append(dot)
        in_lb.append(lb)
    else:
        # Re-anchoring (optional): p'(0) = N (c₁ − c₀)/h, p''(0) = N(N−1)(c₂ − 2c₁ + c₀)/h²
        # (the heading row would be dependent on these, so it is left out).
        h = problem.h
        for d in range(2):
            eq_rows.append(unit(0, 1, d, 1.0, unit(0, 0, d, -1.0)))
            eq_rhs.append(h * float(task.start_velocity[d]) / N)
        if task.start_acceleration is not None:
            for d in range(2):
                eq_rows.append(unit(0, 2, d, 1.0, unit(0, 1, d, -2.0, unit(0, 0, d, 1.0))))
                eq_rhs.append(h * h * float(task.start_acceleration[d]) / (N * (N - 1)))

    # Final pose where given.
    if task.final is not None:
        for d in range(2):
            eq_rows.append(unit(S - 1, N, d))
            eq_rhs.append(task.final[d])
    if task.final_heading is not None:
        cross, dot = _heading_rows(problem, S - 1, 1.0, task.final_heading)
        rhs, lb = _heading_offsets(problem, task.final_heading)
        eq_rows.append(cross)
        eq_rhs.append(rhs)
        in_rows.append(dot)
        in_lb.append(lb)

    # Intercept heading (and position when exact); a soft heading keeps only dot ≥ 0 (its
    # cross product is penalized in the cost, :func:`intercept_normal_map`).
    ic = task.intercept
    cross, dot = _heading_rows(problem, ic.segment, ic.tau, ic.heading)
    rhs, lb = _heading_offsets(problem, ic.heading)
    if problem.heading_weight <= 0:
        eq_rows.append(cross)
        eq_rhs.append(rhs)
    in_rows.append(dot)
    in_lb.append(lb)
    if exact_intercept:
        P = intercept_position_map(problem, task)
        eq_rows += [P[0], P[1]]
        eq_rhs += [ic.target[0], ic.target[1]]
    return (np.array(eq_rows), np.array(eq_rhs), np.array(in_rows), np.array(in_lb))


def intercept_normal_map(problem: PlanningProblem, task: VehicleTask) -> np.ndarray:
    """n (n_vars,): n @ z = v⊥, the component of the velocity at the intercept normal to its
    heading θ, ‖v‖ sin(ψ − θ) [m/s] — the heading row's cross product scaled by N/h (its
    tangent is the velocity × h/N, or at a break the control-point difference, the same)."""
    ic = task.intercept
    cross, _ = _heading_rows(problem, ic.segment, ic.tau, ic.heading)
    return cross * (problem.degree / problem.h)


def intercept_position_map(problem: PlanningProblem, task: VehicleTask) -> np.ndarray:
    """P (2 × n_vars): P @ z = p_i(t_intercept)."""
    ic = task.intercept
    return point_map(problem, ic.segment, ic.tau, 0)


def acceleration_cost(problem: PlanningProblem) -> np.ndarray:
    """Q (n_vars × n_vars): zᵀ Q z = ∫₀^{t_f} ‖p̈(t)‖² dt for one vehicle, in closed form:
    on each segment p̈ = h⁻² Σ_a α_a b_{a,N−2}(τ) with α = D_{N−1} D_N c, so the integral is
    h⁻³ αᵀ G α with G the Bernstein Gram matrix of degree N−2."""
    N, S, h = problem.degree, problem.segments, problem.h
    D2 = bernstein.derivative_chain(N, 2)
    block = D2.T @ bernstein.gram_matrix(N - 2) @ D2 / h ** 3  # (N+1, N+1)
    seg = np.kron(block, np.eye(2))
    return np.kron(np.eye(S), seg)


def nullspace_basis(A_eq: np.ndarray, tolerance: float = 1e-12):
    """A sparse basis T (n × (n − m)) of the null space of the m × n ``A_eq`` (full row rank),
    as a scipy CSC matrix: every z with A_eq z = A_eq z₀ is z₀ + T w.

    Sparse elimination: each row in turn picks as its dependent variable the column, among its
    nonzeros not taken yet, that appears in the fewest rows (ties: the largest coefficient);
    the other columns are free, and T = [−A_B⁻¹ A_F; I] in that split. For Problem 1's rows
    (continuity at a joint touches the six control points around it, a heading row one or two
    segments) the dependent variables are the first control points of each segment and the
    pinned or aligned end points, so each column of T touches one or two segments.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spl

    A = np.asarray(A_eq, float)
    m, n = A.shape
    nz = np.abs(A) > tolerance
    counts = nz.sum(axis=0)
    taken = np.zeros(n, bool)
    basic = []
    for r in range(m):
        cols = np.flatnonzero(nz[r] & ~taken)
        if len(cols) == 0:
            raise ValueError(f"equality row {r} is dependent on the others")
        key = np.lexsort((-np.abs(A[r, cols]), counts[cols]))
        c = int(cols[key[0]])
        taken[c] = True
        basic.append(c)
    free = np.flatnonzero(~taken)
    lu = spl.splu(sp.csc_matrix(A[:, basic]))
    TB = -lu.solve(A[:, free])
    TB[np.abs(TB) < tolerance] = 0.0
    T = np.zeros((n, len(free)))
    T[basic] = TB
    T[free, np.arange(len(free))] = 1.0
    return sp.csc_matrix(T)
