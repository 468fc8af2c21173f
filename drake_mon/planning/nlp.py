"""Problem 1 for a cluster of vehicles as one nonlinear program with quadratic rows.

The program over z (the control points of the cluster's vehicles, one block of
:func:`~drake_mon.planning.linear.n_vars` after another):

    minimize   Σ_b ½ z_bᵀ Q_b z_b + q_bᵀ z_b + c            (convex quadratic cost blocks)
    subject to A_eq z = b_eq,  A_in z ≥ b_in               (linear, :mod:`.linear`)
               ‖P_c z − p_c‖ ≤ r_c                         (second-order cones: intercept balls)
               lo_k ≤ s · z_bᵀ H_k z_b ≤ hi_k               (quadratic rows, :class:`RowBlock`)

Both solver paths read this one description: :mod:`.sqp` (exact second-order SQP on Drake's
Clarabel) and :mod:`.transcription` (a ``MathematicalProgram`` for IPOPT and SNOPT), so the
constraints they solve cannot drift apart. Cost [m²/s³]: ∫‖p̈‖² dt per vehicle plus the optional
aiming term w‖p_i(t_i) − p_t(t_i)‖² (see :mod:`.transcription` for the choices).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from drake_mon.planning import linear
from drake_mon.planning.forms import separation_forms, speed_turn_forms
from drake_mon.planning.problem import PlanningProblem

INTERCEPT_MARGIN = 1e-3
"""The program asks for aim·ε(1 − margin): the row's value is of the order of ‖p_t‖², so a
solver's relative feasibility tolerance would otherwise let the miss exceed the bound slightly."""

SEPARATION_SCALE_LENGTH = 10.0
"""Separation rows are divided by this length squared [m²] so that their gradients are of the
order of the dynamics rows' (the solvers then need less of their own scaling)."""


@dataclasses.dataclass
class RowBlock:
    """Rows lo_k ≤ scale · (z_bᵀ H_k z_b + 2 l_bkᵀ z_b + c_bk) ≤ hi_k, z_b = z[idx_b], k < K,
    for every block b < B.

    All blocks share the forms H (K, V, V) (one segment's dynamics, or one pair-segment's
    separation); ``idx`` (B, V) holds each block's variables and ``labels`` (B,) names it
    ("dynamics[uav1, 3]", "separation[uav1-uav2, 0]"). The affine part l, c (``linear``,
    ``constant``; none for pure forms) is that of a form whose other variables are fixed: the
    separation from another vehicle's fixed plan (an obstacle, :func:`build_row_program`)."""

    group: str
    H: np.ndarray
    idx: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list
    spread: np.ndarray
    """(K,) the typical range of each row's values [row units]: the SQP leaves a row out of a
    subproblem while its slack exceeds a fraction of this (:mod:`.sqp`)."""
    scale: float = 1.0
    curvature: bool = True
    """Whether the rows' curvature enters the SQP's Hessian. False for the separation rows:
    they bound ‖p_i − p_j‖² (pointwise convex) from below, so their term −y ∇²g of the
    Lagrangian is negative semidefinite for y ≥ 0 and its PSD projection is zero; leaving
    their pair-blocks out of the Hessian keeps the vehicles' blocks apart in the QP."""
    linear: np.ndarray | None = None
    """(B, K, V) l_bk, or None."""
    constant: np.ndarray | None = None
    """(B, K) c_bk, or None."""

    @property
    def blocks(self) -> int:
        return len(self.idx)

    def values(self, z: np.ndarray):
        """Row values (B, K) and Jacobians (B, K, V) with respect to each block's variables."""
        Zb = z[self.idx]
        HZ = np.einsum("kuv,bv->bku", self.H, Zb)
        if self.linear is None:
            return self.scale * np.einsum("bku,bu->bk", HZ, Zb), 2.0 * self.scale * HZ
        G = HZ + self.linear
        value = np.einsum("bku,bu->bk", HZ + 2.0 * self.linear, Zb) + self.constant
        return self.scale * value, 2.0 * self.scale * G

    def violation(self, values: np.ndarray) -> np.ndarray:
        """The largest bound violation of each block (B,), ≥ 0."""
        return np.maximum(np.maximum(self.lo - values, values - self.hi), 0.0).max(axis=1)

    def hessians(self, multipliers: np.ndarray) -> np.ndarray:
        """Σ_k y_bk ∇²(row_bk) per block (B, V, V) for multipliers y (B, K)."""
        return 2.0 * self.scale * np.einsum("bk,kuv->buv", multipliers, self.H)


@dataclasses.dataclass
class Ball:
    """‖P z[cols] − center‖ ≤ radius [m]: a vehicle within the aim of the target."""

    cols: np.ndarray
    P: np.ndarray
    center: np.ndarray
    radius: float
    label: str


@dataclasses.dataclass
class RowProgram:
    """The program of the module docstring for the cluster ``vehicles`` (problem indices)."""

    problem: PlanningProblem
    vehicles: list
    n_vars: int
    cost_idx: np.ndarray  # (C, V) variables of each cost block
    cost_Q: np.ndarray  # (C, V, V)
    cost_q: np.ndarray  # (C, V)
    cost_constant: float
    A_eq: sp.csr_matrix
    b_eq: np.ndarray
    A_in: sp.csr_matrix
    b_in: np.ndarray
    balls: list
    rows: list  # of RowBlock

    def cost(self, z: np.ndarray) -> float:
        Zc = z[self.cost_idx]
        return float(0.5 * np.einsum("cu,cuv,cv->", Zc, self.cost_Q, Zc)
                     + np.einsum("cu,cu->", self.cost_q, Zc) + self.cost_constant)

    def cost_gradient(self, z: np.ndarray) -> np.ndarray:
        g = np.zeros(self.n_vars)
        Zc = z[self.cost_idx]
        np.add.at(g, self.cost_idx, np.einsum("cuv,cv->cu", self.cost_Q, Zc) + self.cost_q)
        return g

    def offset(self, vehicle: int) -> int:
        """First variable of problem vehicle ``vehicle`` in z."""
        return self.vehicles.index(vehicle) * linear.n_vars(self.problem)

    def pack(self, control_points: np.ndarray) -> np.ndarray:
        """z from the fleet's control points (n, S, N+1, 2)."""
        return np.concatenate([control_points[i].reshape(-1) for i in self.vehicles])

    def unpack(self, z: np.ndarray, into: np.ndarray) -> np.ndarray:
        """Writes the cluster's control points from z into ``into`` (n, S, N+1, 2)."""
        nv = linear.n_vars(self.problem)
        for a, i in enumerate(self.vehicles):
            into[i] = z[a * nv:(a + 1) * nv].reshape(into.shape[1:])
        return into


def segment_indices(problem: PlanningProblem, offset: int, k: int) -> np.ndarray:
    """The V = 2(N+1) variable indices of segment k of the vehicle starting at ``offset``."""
    V = 2 * (problem.degree + 1)
    return offset + k * V + np.arange(V)


def build_row_program(problem: PlanningProblem, vehicles, pairs=(), obstacles=(),
                      fixed=None) -> RowProgram:
    """Problem 1 for the vehicles ``vehicles`` (indices into ``problem.tasks``), with the
    separation rows of ``pairs``: (i, j, segments) with i, j in ``vehicles``; and of
    ``obstacles``: (i, j, segments) with i in ``vehicles`` and j a vehicle outside them whose
    plan is held fixed at ``fixed[j]`` (control points (S, N+1, 2)): a moving obstacle. Its
    rows are the separation forms with j's variables fixed, ‖p_i − p_j‖² ≥ (d_safe + margin)²
    as a quadratic of z_i with an affine part (:class:`RowBlock`)."""
    vehicles = list(vehicles)
    N, S = problem.degree, problem.segments
    nv = linear.n_vars(problem)
    V = 2 * (N + 1)
    G = linear.acceleration_cost(problem)[:V, :V]
    offsets = {i: a * nv for a, i in enumerate(vehicles)}

    cost_idx, cost_Q, cost_q, const = [], [], [], 0.0
    eq_blocks, eq_rhs, in_blocks, in_rhs, balls = [], [], [], [], []
    dyn_idx, dyn_labels = [], []
    for i in vehicles:
        task = problem.tasks[i]
        off = offsets[i]
        P = linear.intercept_position_map(problem, task)
        aim_cols = np.flatnonzero(np.abs(P).sum(axis=0))
        aim_seg = int(aim_cols[0] // V)
        pt = task.intercept.target
        w = problem.intercept_weight
        w_h = problem.heading_weight
        if w_h > 0:  # a soft heading: w_h v⊥² = ½ zᵀ(2 w_h n nᵀ)z, n on the intercept segment
            normal = linear.intercept_normal_map(problem, task)
            head_seg = int(np.flatnonzero(normal)[0] // V)
        for k in range(S):
            Qk, qk = 2.0 * G, np.zeros(V)
            if w > 0 and problem.epsilon > 0 and k == aim_seg:
                # w ‖P z − p_t‖² = ½ zᵀ(2w PᵀP)z − 2w p_tᵀP z + w ‖p_t‖².
                Pk = P[:, k * V:(k + 1) * V]
                Qk = Qk + 2.0 * w * Pk.T @ Pk
                qk = qk - 2.0 * w * Pk.T @ pt
                const += w * float(pt @ pt)
            if w_h > 0 and k == head_seg:
                nk = normal[k * V:(k + 1) * V]
                Qk = Qk + 2.0 * w_h * np.outer(nk, nk)
            cost_idx.append(segment_indices(problem, off, k))
            cost_Q.append(Qk)
            cost_q.append(qk)
            dyn_idx.append(segment_indices(problem, off, k))
            dyn_labels.append(f"dynamics[{task.name}, {k}]")
        A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
        if problem.epsilon > 0:
            eps = problem.intercept_aim * problem.epsilon * (1.0 - INTERCEPT_MARGIN)
            balls.append(Ball(cols=off + aim_cols, P=P[:, aim_cols], center=pt.copy(),
                              radius=eps, label=f"intercept_position[{task.name}]"))
        else:
            A_eq, b_eq = np.vstack([A_eq, P]), np.concatenate([b_eq, pt])
        eq_blocks.append(A_eq)
        eq_rhs.append(b_eq)
        in_blocks.append(A_in)
        in_rhs.append(lb_in)

    rows = [_dynamics_rows(problem, dyn_idx, dyn_labels)]
    pairs = [(i, j, tuple(segs)) for i, j, segs in pairs if segs]
    if pairs:
        rows.append(_separation_rows(problem, offsets, pairs))
    obstacles = [(i, j, tuple(segs)) for i, j, segs in obstacles if segs]
    if obstacles:
        rows.append(_obstacle_rows(problem, offsets, obstacles, fixed))
    A_eq, A_in = sp.block_diag(eq_blocks, format="csr"), sp.block_diag(in_blocks, format="csr")
    A_eq.eliminate_zeros()  # block_diag of dense blocks stores their zeros
    A_in.eliminate_zeros()
    return RowProgram(
        problem=problem, vehicles=vehicles, n_vars=nv * len(vehicles),
        cost_idx=np.array(cost_idx), cost_Q=np.array(cost_Q), cost_q=np.array(cost_q),
        cost_constant=const,
        A_eq=A_eq, b_eq=np.concatenate(eq_rhs), A_in=A_in, b_in=np.concatenate(in_rhs),
        balls=balls, rows=rows)


def _dynamics_rows(problem: PlanningProblem, idx: list, labels: list) -> RowBlock:
    """The speed and turn-rate rows of every segment (``idx``: its variables): v_min² ≤ ‖p'‖²
    ≤ v_max² [m²/s²] and the two one-sided turn-rate forms ≥ 0 (|ω| ≤ ω_max)."""
    lim = problem.limits
    dyn = speed_turn_forms(problem)
    K = dyn.shape[0] // 3
    return RowBlock(group="dynamics", H=dyn, idx=np.array(idx), labels=labels,
                    lo=np.concatenate([np.full(K, lim.v_min ** 2), np.zeros(2 * K)]),
                    hi=np.concatenate([np.full(K, lim.v_max ** 2), np.full(2 * K, np.inf)]),
                    spread=np.concatenate([np.full(K, lim.v_max ** 2 - lim.v_min ** 2),
                                           np.full(2 * K, 2.0 * lim.omega_max * lim.v_max ** 2)]))


def _separation_rows(problem: PlanningProblem, offsets: dict, pairs) -> RowBlock:
    """The separation rows ‖p_i − p_j‖² ≥ (d_safe + margin)² [m², scaled by
    1/SEPARATION_SCALE_LENGTH²] of each pair (i, j, segments) on its segments."""
    sep = separation_forms(problem)
    scale = 1.0 / SEPARATION_SCALE_LENGTH ** 2
    idx, labels = [], []
    for i, j, segs in pairs:
        for k in segs:
            idx.append(np.concatenate([segment_indices(problem, offsets[i], k),
                                       segment_indices(problem, offsets[j], k)]))
            labels.append(f"separation[{problem.names[i]}-{problem.names[j]}, {k}]")
    bound = (problem.d_safe + problem.separation_margin) ** 2 * scale
    return RowBlock(group="separation", H=sep, idx=np.array(idx), labels=labels,
                    lo=np.full(len(sep), bound), hi=np.full(len(sep), np.inf),
                    spread=np.full(len(sep), bound), scale=scale, curvature=False)


def _obstacle_rows(problem: PlanningProblem, offsets: dict, obstacles, fixed) -> RowBlock:
    """The separation rows of vehicle i from the fixed plan of vehicle j on the given
    segments: with x = [z_i, c_j], xᵀHx = z_iᵀH_ii z_i + 2 (H_ij c_j)ᵀ z_i + c_jᵀH_jj c_j."""
    sep = separation_forms(problem)
    V = 2 * (problem.degree + 1)
    H_ii, H_ij, H_jj = sep[:, :V, :V], sep[:, :V, V:], sep[:, V:, V:]
    scale = 1.0 / SEPARATION_SCALE_LENGTH ** 2
    idx, labels, lin, const = [], [], [], []
    for i, j, segs in obstacles:
        cj = np.asarray(fixed[j], float)
        for k in segs:
            c = cj[k].reshape(-1)
            idx.append(segment_indices(problem, offsets[i], k))
            lin.append(np.einsum("kuv,v->ku", H_ij, c))
            const.append(np.einsum("u,kuv,v->k", c, H_jj, c))
            labels.append(f"separation[{problem.names[i]}-{problem.names[j]} (fixed), {k}]")
    bound = (problem.d_safe + problem.separation_margin) ** 2 * scale
    K = len(sep)
    return RowBlock(group="obstacle", H=np.ascontiguousarray(H_ii), idx=np.array(idx),
                    labels=labels, lo=np.full(K, bound), hi=np.full(K, np.inf),
                    spread=np.full(K, bound), scale=scale, curvature=False,
                    linear=np.array(lin), constant=np.array(const))
