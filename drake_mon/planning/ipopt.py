"""Problem 1 for a cluster through IPOPT with the exact Lagrangian Hessian (``cyipopt``).

Drake's ``IpoptSolver`` implements no ``eval_h``, so IPOPT behind it runs limited-memory
quasi-Newton (hundreds of iterations per cluster). Every nonlinear row of the
:class:`~drake_mon.planning.nlp.RowProgram` is a quadratic form of the control points
(:mod:`.forms`), so the Hessian of IPOPT's Lagrangian

    σ ∇²f + Σ_k λ_k ∇²g_k = σ Σ_b Q_b + Σ_balls λ 2PᵀP + Σ_blocks Σ_k λ_bk 2 s H_k

is a sum of precomputed matrices weighted by the multipliers. This module gives IPOPT that
Hessian and the sparse Jacobians through ``cyipopt`` (the optional extra ``drake-mon[ipopt]``:
the PyPI wheel ``cyipopt-wheels`` bundles IPOPT 3.14 with MUMPS), reading the same row
description as the SQP (:mod:`.sqp`) and Drake's solvers (:mod:`.transcription`).

Constraint vector g(z), in this order: A_eq z (= b_eq), A_in z (≥ b_in), one row
‖P z − p‖² ≤ r² per intercept ball, and every row block's rows (block by block, row by row).
Each block's Jacobian and Hessian are stored only on the entries its forms can reach (the
union of the nonzero pattern of H_k over the block's rows), the Hessian's lower triangle with
repeated entries summed once into IPOPT's pattern (``np.bincount``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp

from drake_mon.planning.nlp import RowProgram

INFINITY = 1e20
"""IPOPT treats bounds beyond ``nlp_upper_bound_inf`` (10¹⁹) as absent."""

OPTIONS = {
    "print_level": 0,
    "sb": "yes",
    "linear_solver": "mumps",
    # The adaptive barrier update: fewer iterations than the monotone one from μ = 10⁻² on
    # the shipped scenarios at the same tolerance, and no costlier local optimum on the
    # ten-vehicle one.
    "mu_strategy": "adaptive",
}
"""IPOPT options beyond tolerance and iteration limit (which come from the scenario)."""

TOLERANCE_FACTOR = 1e-2
"""IPOPT's ``tol`` is this × ``planner.optimality_tolerance``. The costs are small numbers
(10⁻²–1 m²/s³ per vehicle) and IPOPT's ``tol`` bounds the scaled dual infeasibility
absolutely: at 10⁻³ (the quasi-Newton solvers' setting) IPOPT stopped ten_uav's single-vehicle
solves 3–150 % above the SQP's costs, at 10⁻⁵ within 0.1 % for ~30 % more iterations
(Newton converges fast near the optimum)."""

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def available() -> bool:
    """Whether ``cyipopt`` imports (the extra ``drake-mon[ipopt]`` is installed)."""
    try:
        import cyipopt  # noqa: F401
    except ImportError:
        return False
    return True


@dataclasses.dataclass
class IpoptResult:
    """How one solve ended: the point, IPOPT's status, iterations and where the time went."""

    z: np.ndarray
    status: str
    """IPOPT's ApplicationReturnStatus name, e.g. "Solve_Succeeded"."""
    iterations: int
    seconds: float
    """Wall time of the ``solve`` call [s]."""
    evaluation_seconds: float
    """Of ``seconds``, the time in this module's callbacks (cost, rows, Jacobian, Hessian)."""
    multipliers: np.ndarray

    @property
    def ipopt_seconds(self) -> float:
        """Time inside IPOPT itself (MUMPS, line search, barrier updates) [s]."""
        return self.seconds - self.evaluation_seconds

    @property
    def success(self) -> bool:
        return self.status in SUCCESS


def _pattern(rb):
    """(K, V) mask: the variables each row's gradient can depend on, in any block."""
    mask = np.abs(rb.H).sum(axis=2) > 0
    if rb.linear is not None:
        mask |= np.abs(rb.linear).sum(axis=0) > 0
    return mask


class ExactHessianNLP:
    """The cyipopt problem object of ``program``: objective, gradient, constraints, sparse
    Jacobian and exact Lagrangian Hessian (module docstring)."""

    def __init__(self, program: RowProgram):
        p = self.p = program
        n = p.n_vars
        A_eq, A_in = p.A_eq.tocoo(), p.A_in.tocoo()
        m_eq, m_in, m_ball = A_eq.shape[0], A_in.shape[0], len(p.balls)
        self.row_offsets = []
        off = m_eq + m_in + m_ball
        for rb in p.rows:
            self.row_offsets.append(off)
            off += rb.blocks * len(rb.H)
        self.m = off
        self.A_lin = sp.vstack([p.A_eq, p.A_in], format="csr")
        # Jacobian pattern: linear rows, ball rows (dense over their columns), row blocks.
        rows = [A_eq.row, m_eq + A_in.row]
        cols = [A_eq.col, A_in.col]
        self.lin_nnz = A_eq.nnz + A_in.nnz
        self.lin_data = np.concatenate([A_eq.data, A_in.data])
        for c, ball in enumerate(p.balls):
            rows.append(np.full(len(ball.cols), m_eq + m_in + c))
            cols.append(ball.cols)
        self.jac_masks = []
        for rb, r0 in zip(p.rows, self.row_offsets):
            mask = _pattern(rb)  # (K, V)
            k, u = np.nonzero(mask)
            b = np.arange(rb.blocks)[:, None]
            rows.append((r0 + b * len(rb.H) + k[None, :]).reshape(-1))
            cols.append(rb.idx[:, u].reshape(-1))
            self.jac_masks.append((k, u))
        self.jac_rows = np.concatenate(rows).astype(np.int64)
        self.jac_cols = np.concatenate(cols).astype(np.int64)
        # Hessian: every contribution's (row, col) in the lower triangle, summed by bincount.
        keys, self.hess_parts = [], []

        def lower(idx, mask):
            """The entries (u, v), u ≥ v, of the symmetric local ``mask``, each as the global
            lower-triangle key of every block (an unordered pair of variables once)."""
            u, v = np.nonzero(np.tril(mask))
            R, C = idx[:, u], idx[:, v]
            keys.append((np.maximum(R, C) * n + np.minimum(R, C)).reshape(-1))
            return u, v

        self.cost_uv = lower(p.cost_idx, np.abs(p.cost_Q).sum(axis=0) > 0)
        self.ball_uv = [lower(ball.cols[None, :], np.ones((len(ball.cols),) * 2, bool))
                        for ball in p.balls]
        self.row_uv = [lower(rb.idx, np.abs(rb.H).sum(axis=0) > 0) for rb in p.rows]
        allkeys = np.concatenate(keys)
        uniq, self.hess_inverse = np.unique(allkeys, return_inverse=True)
        self.hess_rows, self.hess_cols = uniq // n, uniq % n
        self.hess_nnz = len(uniq)
        self.evaluation_seconds = 0.0
        self.iterations = 0

    # --- bounds -----------------------------------------------------------------------
    def bounds(self):
        """(cl, cu) of g."""
        p = self.p
        cl = [p.b_eq, p.b_in, np.full(len(p.balls), -INFINITY)]
        cu = [p.b_eq, np.full(len(p.b_in), INFINITY),
              np.array([b.radius ** 2 for b in p.balls])]
        for rb in p.rows:
            cl.append(np.tile(rb.lo, rb.blocks))
            cu.append(np.tile(rb.hi, rb.blocks))
        cl, cu = np.concatenate(cl), np.concatenate(cu)
        return np.clip(cl, -INFINITY, INFINITY), np.clip(cu, -INFINITY, INFINITY)

    # --- callbacks --------------------------------------------------------------------
    def objective(self, z):
        t0 = time.perf_counter()
        f = self.p.cost(z)
        self.evaluation_seconds += time.perf_counter() - t0
        return f

    def gradient(self, z):
        t0 = time.perf_counter()
        g = self.p.cost_gradient(z)
        self.evaluation_seconds += time.perf_counter() - t0
        return g

    def constraints(self, z):
        t0 = time.perf_counter()
        p = self.p
        out = [self.A_lin @ z]
        out.append(np.array([float(np.sum((b.P @ z[b.cols] - b.center) ** 2))
                             for b in p.balls]))
        for rb in p.rows:
            out.append(rb.values(z)[0].reshape(-1))
        g = np.concatenate(out)
        self.evaluation_seconds += time.perf_counter() - t0
        return g

    def jacobianstructure(self):
        return self.jac_rows, self.jac_cols

    def jacobian(self, z):
        t0 = time.perf_counter()
        out = [self.lin_data]
        for b in self.p.balls:
            out.append(2.0 * (b.P @ z[b.cols] - b.center) @ b.P)
        for rb, (k, u) in zip(self.p.rows, self.jac_masks):
            out.append(rb.values(z)[1][:, k, u].reshape(-1))
        J = np.concatenate(out)
        self.evaluation_seconds += time.perf_counter() - t0
        return J

    def hessianstructure(self):
        return self.hess_rows, self.hess_cols

    def hessian(self, z, lagrange, obj_factor):
        t0 = time.perf_counter()
        p = self.p
        u, v = self.cost_uv
        parts = [obj_factor * p.cost_Q[:, u, v].reshape(-1)]
        m0 = p.A_eq.shape[0] + p.A_in.shape[0]
        for c, (b, (u, v)) in enumerate(zip(p.balls, self.ball_uv)):
            parts.append(2.0 * lagrange[m0 + c] * (b.P.T @ b.P)[u, v])
        for rb, r0, (u, v) in zip(p.rows, self.row_offsets, self.row_uv):
            y = lagrange[r0:r0 + rb.blocks * len(rb.H)].reshape(rb.blocks, len(rb.H))
            parts.append(rb.hessians(y)[:, u, v].reshape(-1))
        h = np.bincount(self.hess_inverse, weights=np.concatenate(parts),
                        minlength=self.hess_nnz)
        self.evaluation_seconds += time.perf_counter() - t0
        return h

    def intermediate(self, alg_mod, iter_count, *args):
        self.iterations = int(iter_count)
        return True


def solve_ipopt(program: RowProgram, z0: np.ndarray, tolerance: float = 1e-6,
                optimality_tolerance: float = 1e-3, max_iterations: int = 3000,
                            options=None, callback=None) -> IpoptResult:
    """Solves ``program`` from z0 with IPOPT (exact Hessian, MUMPS). ``options`` adds or
    replaces IPOPT options; ``callback(iteration, cost, violation)``, when given, is called
    every IPOPT iteration with IPOPT's objective and primal infeasibility (progress reports)."""
    import cyipopt

    nlp = ExactHessianNLP(program)
    if callback is not None:
        def intermediate(alg_mod, iter_count, obj_value, inf_pr, *args):
            nlp.iterations = int(iter_count)
            callback(int(iter_count), float(obj_value), float(inf_pr))
            return True
        nlp.intermediate = intermediate
    cl, cu = nlp.bounds()
    n = program.n_vars
    problem = cyipopt.Problem(n=n, m=nlp.m, problem_obj=nlp, lb=np.full(n, -INFINITY),
                              ub=np.full(n, INFINITY), cl=cl, cu=cu)
    values = {"tol": TOLERANCE_FACTOR * optimality_tolerance, "constr_viol_tol": tolerance,
              "max_iter": max_iterations, **OPTIONS, **(options or {})}
    for k, v in values.items():
        problem.add_option(k, v)
    t0 = time.perf_counter()
    z, info = problem.solve(np.asarray(z0, float))
    seconds = time.perf_counter() - t0
    return IpoptResult(z=np.asarray(z), status=_status_name(info["status"]),
                       iterations=nlp.iterations, seconds=seconds,
                       evaluation_seconds=nlp.evaluation_seconds,
                       multipliers=np.asarray(info["mult_g"]))


_STATUS = {0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
           3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates",
           5: "User_Requested_Stop", 6: "Feasible_Point_Found",
           -1: "Maximum_Iterations_Exceeded", -2: "Restoration_Failed",
           -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded",
           -5: "Maximum_WallTime_Exceeded", -10: "Not_Enough_Degrees_Of_Freedom",
           -11: "Invalid_Problem_Definition", -12: "Invalid_Option",
           -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception",
           -101: "NonIpopt_Exception_Thrown", -102: "Insufficient_Memory",
           -199: "Internal_Error"}
"""IPOPT's ApplicationReturnStatus codes (IpReturnCodes_inc.h)."""


def _status_name(code: int) -> str:
    return _STATUS.get(int(code), f"status {int(code)}")
