"""Problem 1 for a cluster as a Drake ``MathematicalProgram``, for IPOPT and SNOPT.

The program is the :class:`~drake_mon.planning.nlp.RowProgram` of the cluster, written with
Drake's bindings: the cost blocks as ``AddQuadraticCost``; the linear rows one binding per row
over its nonzero columns (Drake treats a binding's Jacobian as dense over its variables); each
intercept ball ‖P z − p_t‖² ≤ r² as ``AddQuadraticConstraint``; the quadratic rows one Python
binding per block (a vehicle-segment or a pair-segment), evaluated by :class:`QuadraticForms`
with one ``einsum`` and its exact Jacobian.

Aiming: the paper asks each vehicle to fly over the target and ε (Eq. 2) only bounds the miss,
but the acceleration cost gains by cutting the corner, so its optimum sits on the edge of the
ball the program allows. The program therefore bounds the miss by a·ε, a =
``planner.intercept_aim`` (default 0.05), while Eq. 2 and the dense check keep ε; an optional
aiming cost w‖p_i(t_i) − p_t(t_i)‖² (w = ``planner.intercept_weight``) does the same.

For AutoDiffXd input the callbacks take ``ExtractValue``/``ExtractGradient`` and return
``InitializeAutoDiff(value, J @ gradient)``, so no symbolic expression or AutoDiff arithmetic is
built per control point.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import MathematicalProgram, QuadraticConstraint

from drake_mon.planning.nlp import RowProgram


class QuadraticForms:
    """A constraint callback g(z) = [z_bᵀ H_k z_b]_{b, k} over ``blocks`` consecutive blocks of
    the binding's variables (block-diagonal Jacobian), scaled by ``scale``.

    Float input returns the value; AutoDiffXd input returns InitializeAutoDiff(value,
    J @ gradient) with J the exact Jacobian, computed with plain numpy.
    """

    def __init__(self, H: np.ndarray, blocks: int, scale: float = 1.0, linear=None,
                 constant=None):
        self.H = np.ascontiguousarray(H * scale)
        self.blocks = blocks
        self.K, self.V, _ = H.shape
        self.rows = self.K * blocks
        self._diag = np.arange(blocks)
        # The affine part s(2 l_bkᵀ z_b + c_bk) of a form with fixed variables (an obstacle).
        self.L = (np.zeros((blocks, self.K, self.V)) if linear is None
                  else scale * np.asarray(linear, float).reshape(blocks, self.K, self.V))
        self.c = (np.zeros((blocks, self.K)) if constant is None
                  else scale * np.asarray(constant, float).reshape(blocks, self.K))

    def _forms(self, z):
        """Z (b, V), half the gradient (b, K, V): H_k z_b + l_bk, and the values (b, K)."""
        Z = np.asarray(z, float).reshape(self.blocks, self.V)
        HZ = np.einsum("kuv,bv->bku", self.H, Z)  # (b, K, V): H_k z_b
        value = np.einsum("bku,bu->bk", HZ + 2.0 * self.L, Z) + self.c
        return Z, HZ + self.L, value

    def values_and_jacobian(self, z):
        """Value (rows,) and the dense Jacobian (rows, blocks·V)."""
        _, G, value = self._forms(z)
        J = np.zeros((self.blocks, self.K, self.blocks, self.V))
        J[self._diag, :, self._diag, :] = 2.0 * G
        return value.reshape(-1), J.reshape(self.rows, -1)

    def __call__(self, z):
        if z.dtype == object:
            x = ExtractValue(z).reshape(-1)
            grad = ExtractGradient(z)
            _, G, value = self._forms(x)
            # J @ grad with J block diagonal (blocks of 2 (H z_b + l_b)), block by block and
            # without BLAS (whose threads only cost time at these sizes).
            dvalue = np.einsum("bku,buc->bkc", 2.0 * G,
                               grad.reshape(self.blocks, self.V, -1)).reshape(self.rows, -1)
            return InitializeAutoDiff(value.reshape(-1), dvalue).reshape(-1)
        return self._forms(z)[2].reshape(-1)


def build_program(program: RowProgram):
    """(MathematicalProgram, z): ``program`` written with Drake's bindings (module docstring);
    z (n_vars,) are its decision variables in the order of ``program``."""
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(program.n_vars, "c")
    for ix, Q, q in zip(program.cost_idx, program.cost_Q, program.cost_q):
        prog.AddQuadraticCost(Q, q, z[ix], is_convex=True)
    if program.cost_constant:
        prog.AddLinearCost(np.zeros(1), program.cost_constant, z[:1])
    A_eq, A_in = program.A_eq.tocsr(), program.A_in.tocsr()
    for r in range(A_eq.shape[0]):
        row = A_eq.getrow(r)
        prog.AddLinearEqualityConstraint(row.data[None, :], [program.b_eq[r]], z[row.indices])
    for r in range(A_in.shape[0]):
        row = A_in.getrow(r)
        prog.AddLinearConstraint(row.data[None, :], [program.b_in[r]], [np.inf], z[row.indices])
    for ball in program.balls:
        # ‖P z − p‖² ≤ r²: ½ zᵀ(2PᵀP)z − 2pᵀP z ≤ r² − ‖p‖².
        P, pc = ball.P, ball.center
        prog.AddQuadraticConstraint(
            2.0 * P.T @ P, -2.0 * P.T @ pc, -np.inf, ball.radius ** 2 - float(pc @ pc),
            z[ball.cols], QuadraticConstraint.HessianType.kPositiveSemidefinite)
    for rb in program.rows:
        forms = QuadraticForms(rb.H, 1, rb.scale)
        for b, (ix, label) in enumerate(zip(rb.idx, rb.labels)):
            if rb.linear is not None:  # an obstacle's rows: each block its own affine part
                forms = QuadraticForms(rb.H, 1, rb.scale, rb.linear[b], rb.constant[b])
            binding = prog.AddConstraint(forms, rb.lo, rb.hi, z[ix])
            binding.evaluator().set_description(label)
    return prog, z
