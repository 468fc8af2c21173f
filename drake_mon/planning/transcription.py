"""Problem 1 as one Drake ``MathematicalProgram`` for the whole fleet.

Decision variables: every vehicle's control points (see :mod:`drake_mon.planning.linear` for
the layout), S Bézier segments of degree N on equal pieces of [0, t_f].

Cost (convex quadratic in the control points, ``AddQuadraticCost``):

    J = Σ_i ∫₀^{t_f} ‖p̈_i(t)‖² dt  +  w Σ_i ‖p_i(t_i) − p_t(t_i)‖²     [m²/s³]

the first term in closed form through the Bernstein Gram matrix (one cost per vehicle and
segment), the second an optional aiming term, w = ``planner.intercept_weight`` [1/s³]
(default 0: left out).

Aiming: the paper asks each vehicle to fly over the target and ε (Eq. 2) only bounds the
miss, but the acceleration cost gains by cutting the corner, so its optimum sits on the edge
of the ball the program allows. The program therefore bounds the miss by
a·ε, a = ``planner.intercept_aim`` (default 0.05), while Eq. 2 and the dense check keep ε.
(The aiming cost does the same with SNOPT; Drake's IPOPT, quasi-Newton, stalls with it.)

Constraints:

- linear (``AddLinearEqualityConstraint`` / ``AddLinearConstraint``, one row per binding over
  its nonzero columns): C² continuity at the joints, start position and heading, final
  position and heading where given, intercept heading θ_i;
- intercept position: ‖p_i(t_i) − p_t(t_i)‖² ≤ (a ε)² (``AddQuadraticConstraint``);
- dynamics, one Python binding per vehicle: the Bernstein coefficients (after ``elevation``
  degrees of elevation) of ‖ṗ‖² lie in [v_min², v_max²], and those of ω_max‖ṗ‖² ∓ (ẋÿ − ẏẍ)
  are ≥ 0, so v_min ≤ ‖ṗ‖ ≤ v_max and |ω| ≤ ω_max for all t (convex hull property);
- separation, one Python binding per pair: the Bernstein coefficients of ‖p_i − p_j‖² (after
  elevation) are ≥ (d_safe + m)² on every segment, so ‖p_i(t) − p_j(t)‖ ≥ d_safe + m for all
  t (m = ``planner.separation_margin``, room for the online tracking error; the check keeps
  d_safe).

Every nonlinear row is a quadratic form of the binding's variables, g_k(z) = zᵀ H_k z, with
H_k precomputed from the derivative, product and elevation matrices of :mod:`drake_mon.bernstein`.
The callbacks evaluate the value and the exact Jacobian J = 2 H z with one ``einsum`` each; for
AutoDiffXd input they take ``ExtractValue``/``ExtractGradient`` and return
``InitializeAutoDiff(value, J @ gradient)``, so no symbolic expression or AutoDiff arithmetic
is built per control point.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import MathematicalProgram, QuadraticConstraint

from drake_mon import bernstein
from drake_mon.planning import linear
from drake_mon.planning.problem import PlanningProblem


# ----- the quadratic forms of one segment -----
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


class QuadraticForms:
    """A constraint callback g(z) = [z_bᵀ H_k z_b]_{b, k} over ``blocks`` consecutive blocks of
    the binding's variables (block-diagonal Jacobian), scaled by ``scale``.

    Float input returns the value; AutoDiffXd input returns InitializeAutoDiff(value,
    J @ gradient) with J the exact Jacobian, computed with plain numpy.
    """

    def __init__(self, H: np.ndarray, blocks: int, scale: float = 1.0):
        self.H = np.ascontiguousarray(H * scale)
        self.blocks = blocks
        self.K, self.V, _ = H.shape
        self.rows = self.K * blocks
        self._diag = np.arange(blocks)

    def _forms(self, z):
        Z = np.asarray(z, float).reshape(self.blocks, self.V)
        HZ = np.einsum("kuv,bv->bku", self.H, Z)  # (b, K, V): H_k z_b
        return Z, HZ

    def values_and_jacobian(self, z):
        """Value (rows,) and the dense Jacobian (rows, blocks·V)."""
        Z, HZ = self._forms(z)
        J = np.zeros((self.blocks, self.K, self.blocks, self.V))
        J[self._diag, :, self._diag, :] = 2.0 * HZ
        return np.einsum("bku,bu->bk", HZ, Z).reshape(-1), J.reshape(self.rows, -1)

    def __call__(self, z):
        if z.dtype == object:
            x = ExtractValue(z).reshape(-1)
            grad = ExtractGradient(z)
            Z, HZ = self._forms(x)
            value = np.einsum("bku,bu->bk", HZ, Z).reshape(-1)
            # J @ grad with J block diagonal (blocks of 2 H z_b), block by block and without
            # BLAS (whose threads only cost time at these sizes).
            dvalue = np.einsum("bku,buc->bkc", 2.0 * HZ,
                               grad.reshape(self.blocks, self.V, -1)).reshape(self.rows, -1)
            return InitializeAutoDiff(value, dvalue).reshape(-1)
        Z, HZ = self._forms(z)
        return np.einsum("bku,bu->bk", HZ, Z).reshape(-1)


@dataclasses.dataclass
class Transcription:
    """The program and its variables: ``X[i]`` (n_vars,) the control points of vehicle i."""

    prog: MathematicalProgram
    X: list
    problem: PlanningProblem
    pairs: list
    """The (i, j, segments) with a separation binding."""

    def control_points(self, result) -> np.ndarray:
        p = self.problem
        return np.stack([result.GetSolution(x) for x in self.X]).reshape(
            p.n, p.segments, p.degree + 1, 2)

    def set_initial_guess(self, guess: np.ndarray, initial_guess_target=None):
        for i, x in enumerate(self.X):
            self.prog.SetInitialGuess(x, guess[i].reshape(-1))


INTERCEPT_MARGIN = 1e-3
"""The program asks for ε(1 − margin): the row's value is of the order of ‖p_t‖², so a
solver's relative feasibility tolerance would otherwise let the miss exceed ε slightly."""

SEPARATION_SCALE_LENGTH = 10.0
"""Separation rows are divided by this length squared [m²] so that their gradients are of
the order of the dynamics rows' (IPOPT then needs less of its own scaling)."""


def build_program(problem: PlanningProblem, pairs=None,
                  per_segment: bool = True) -> Transcription:
    """The MathematicalProgram of Problem 1 (see the module docstring). ``pairs`` lists the
    separation bindings as (i, j, segments) (default: every pair on every segment). With ``per_segment`` each
    vehicle's dynamics and each pair's separation is bound once per segment (Drake treats a
    binding's Jacobian as dense over its variables, and rows of one segment depend on that
    segment's control points only); otherwise once per vehicle and per pair."""
    N, S = problem.degree, problem.segments
    nv = linear.n_vars(problem)
    V = 2 * (N + 1)
    prog = MathematicalProgram()
    X = [prog.NewContinuousVariables(nv, f"c_{name}") for name in problem.names]

    Q = linear.acceleration_cost(problem)[:V, :V]
    lim = problem.limits
    dyn = speed_turn_forms(problem)
    K = dyn.shape[0] // 3
    B = 1 if per_segment else S  # blocks per binding
    groups = [list(range(k, k + 1)) for k in range(S)] if per_segment else [list(range(S))]
    dyn_lb = np.tile(np.concatenate([np.full(K, lim.v_min ** 2), np.zeros(2 * K)]), B)
    dyn_ub = np.tile(np.concatenate([np.full(K, lim.v_max ** 2), np.full(2 * K, np.inf)]), B)
    dyn_fn = QuadraticForms(dyn, B)

    for i, task in enumerate(problem.tasks):
        x = X[i]
        for k in range(S):
            prog.AddQuadraticCost(2.0 * Q, np.zeros(V), x[k * V:(k + 1) * V], is_convex=True)
        A_eq, b_eq, A_in, lb_in = linear.linear_constraints(problem, task)
        for row, rhs in zip(A_eq, b_eq):
            cols = np.flatnonzero(row)
            prog.AddLinearEqualityConstraint(row[cols][None, :], [rhs], x[cols])
        for row, lb in zip(A_in, lb_in):
            cols = np.flatnonzero(row)
            prog.AddLinearConstraint(row[cols][None, :], [lb], [np.inf], x[cols])
        # Intercept within ε of the target: ‖P z − p_t‖² ≤ ε².
        P = linear.intercept_position_map(problem, task)
        cols = np.flatnonzero(np.abs(P).sum(axis=0))
        Pc = P[:, cols]
        pt = task.intercept.target
        w = problem.intercept_weight
        if w > 0 and problem.epsilon > 0:
            # w ‖P z − p_t‖² = ½ zᵀ(2w PᵀP)z − 2w p_tᵀP z + w ‖p_t‖².
            prog.AddQuadraticCost(2.0 * w * Pc.T @ Pc, -2.0 * w * Pc.T @ pt,
                                  w * float(pt @ pt), x[cols], is_convex=True)
        if problem.epsilon > 0:
            eps = problem.intercept_aim * problem.epsilon * (1.0 - INTERCEPT_MARGIN)
            prog.AddQuadraticConstraint(
                2.0 * Pc.T @ Pc, -2.0 * Pc.T @ pt, -np.inf,
                eps ** 2 - float(pt @ pt), x[cols],
                QuadraticConstraint.HessianType.kPositiveSemidefinite)
        else:
            prog.AddLinearEqualityConstraint(Pc, pt, x[cols])
        for seg in groups:
            xs = np.concatenate([x[k * V:(k + 1) * V] for k in seg])
            binding = prog.AddConstraint(dyn_fn, dyn_lb, dyn_ub, xs)
            binding.evaluator().set_description(f"dynamics[{task.name}, {seg[0]}]")

    if pairs is None:
        pairs = [(i, j, tuple(range(S))) for i in range(problem.n)
                 for j in range(i + 1, problem.n)]
    sep = separation_forms(problem)
    scale = 1.0 / SEPARATION_SCALE_LENGTH ** 2
    sep_fn = QuadraticForms(sep, B, scale)
    Ks = sep.shape[0]
    sep_lb = np.full(Ks * B, (problem.d_safe + problem.separation_margin) ** 2 * scale)
    sep_ub = np.full(Ks * B, np.inf)
    for i, j, segs in pairs:
        for seg in ([[k] for k in segs] if per_segment else [list(range(S))]):
            xs = np.concatenate([np.concatenate([X[i][k * V:(k + 1) * V],
                                                 X[j][k * V:(k + 1) * V]]) for k in seg])
            binding = prog.AddConstraint(sep_fn, sep_lb, sep_ub, xs)
            binding.evaluator().set_description(
                f"separation[{problem.names[i]}-{problem.names[j]}, {seg[0]}]")
    return Transcription(prog=prog, X=X, problem=problem, pairs=list(pairs))
