"""Sequential quadratic programming with exact Hessians, on Drake's Clarabel.

Drake's ``IpoptSolver`` gives IPOPT no Hessian (``eval_h`` is not implemented; IPOPT then runs
limited-memory quasi-Newton), yet every nonlinear row of Problem 1 is a quadratic form
(:mod:`.forms`), so the Hessian of the Lagrangian is Σ y_k ∇²g_k of precomputed matrices. This
module uses it: a trust-region Sℓ₁QP method (Fletcher's elastic SQP) whose subproblems are
convex QPs with second-order cones, solved by ``ClarabelSolver`` through one
``MathematicalProgram`` that is built once per solve and updated in place
(``UpdateCoefficients``).

At the iterate z with row multipliers y, the subproblem in the step d and the elastic slacks
s_b ≥ 0 (one per row block: a vehicle-segment or a pair-segment) is

    minimize   ∇f(z)ᵀd + ½ dᵀ B d + ρ Σ_b s_b
    subject to lo − g_b(z) − s_b ≤ J_b(z) d ≤ hi − g_b(z) + s_b      (linearized rows)
               A_eq d = 0,  A_in d ≥ b_in − A_in z                   (linear rows, exact)
               ‖P(z + d) − p‖ ≤ r                                     (cones, exact)
               ‖d‖_∞ ≤ Δ                                              (trust region)

As solved, the equalities are eliminated (d = T w with T a sparse null-space basis, see
:class:`_Subproblem`, so the trust region bounds w) and only the rows near their bounds enter
each QP (:attr:`SqpOptions.row_window`); a row the step would violate is added and the QP
re-solved (at most twice).

B is the Lagrangian Hessian ∇²f − Σ y_k ∇²g_k, assembled per block of variables (a vehicle's
segment with its cost, a pair-segment) and projected onto the PSD cone block by block, so that
the QP is convex. The step is accepted when the ℓ₁-of-blocks merit
φ = f + ρ Σ_b max_k violation_bk falls by at least a tenth of what the model predicts; a
rejected step gets one second-order correction (the rows' curvature along d moved into their
bounds), then the trust region shrinks. The penalty ρ only grows: to 1.5 × the largest block
sum of |y|, and doubled while a subproblem needs its slacks.

For the rows that bound pointwise-convex functions from below (speed², distance²) the
linearized rows are inner approximations (:mod:`.forms`), so a step that satisfies them keeps
speed ≥ v_min and separation ≥ d_safe everywhere.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions

from drake_mon.planning import linear
from drake_mon.planning.nlp import RowProgram


CLARABEL_OPTIONS = {"iterative_refinement_enable": False, "equilibrate_enable": False,
                    "tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7}
"""Measured on the paper scenario's subproblems: the same solutions (to the tolerance) in about
half the time. The rows are already scaled (:mod:`.nlp`) and the KKT systems small."""


RHO_MAX = 1e4
"""The largest penalty of the merit function."""

MAX_REJECTED = 30
"""A solve stalls after this many rejected steps in a row."""


@dataclasses.dataclass
class SqpOptions:
    """Tolerances and limits of :func:`solve_sqp`."""

    feasibility_tolerance: float = 1e-6
    """Largest row violation of a converged point, in the rows' units."""
    cost_tolerance: float = 1e-4
    """Converged when the model predicts a decrease below this fraction of max(1, |f|)."""
    max_iterations: int = 300
    row_window: float = 0.1
    """A row enters a subproblem while its slack is below this fraction of its spread (or when
    the step would violate it): rows far from their bounds stay out of the QPs."""
    initial_radius: float | None = None
    """Initial trust-region radius (∞ by default: the first rejected step sets it, or
    ``max_radius`` when that is set)."""
    max_radius: float | None = None
    """The largest trust-region radius [the null-space coordinates' unit: m] (None: no
    bound). Replans set it (:func:`drake_mon.planning.planner.solve_problem`'s
    ``trust_radius``): a step can then not throw an iterate hundreds of metres off, where
    the merit's penalty is still too small to refuse it."""


@dataclasses.dataclass
class SqpResult:
    """The last accepted iterate (converged), or the best one (least violation, then least
    cost: any other status), and how the solve ended."""

    z: np.ndarray
    cost: float
    violation: float
    iterations: int
    qp_solves: int
    status: str
    """"converged", "iteration limit", "stalled" or "subproblem failed: …"."""
    qp_seconds: float
    multipliers: list

    @property
    def success(self) -> bool:
        return self.status == "converged"


class _Hessians:
    """The Lagrangian Hessian as PSD-projected blocks, one per distinct block of variables."""

    def __init__(self, program: RowProgram):
        keys, self.idx = {}, []

        def slot(ix):
            key = ix.tobytes()
            if key not in keys:
                keys[key] = len(self.idx)
                self.idx.append(ix)
            return keys[key]

        self.cost_slot = np.array([slot(ix) for ix in program.cost_idx])
        self.row_slot = [np.array([slot(ix) for ix in rb.idx]) if rb.curvature else None
                         for rb in program.rows]
        self.program = program
        dims = sorted({len(ix) for ix in self.idx})
        # Slots grouped by dimension, so that each group is one batched eigendecomposition.
        self.groups = []
        for dim in dims:
            members = np.array([s for s, ix in enumerate(self.idx) if len(ix) == dim])
            self.groups.append((dim, members))
        self.position = np.empty(len(self.idx), int)  # slot -> index within its group
        for _, members in self.groups:
            self.position[members] = np.arange(len(members))

    def blocks(self, multipliers):
        """[(slot indices, matrices)] per group: ∇²f − Σ y ∇²g per slot, PSD-projected."""
        p = self.program
        mats = {dim: np.zeros((len(m), dim, dim)) for dim, m in self.groups}
        dim_of = {s: len(self.idx[s]) for s in range(len(self.idx))}

        def add(slots, values):
            for s, M in zip(slots, values):
                mats[dim_of[s]][self.position[s]] += M

        add(self.cost_slot, p.cost_Q)
        for rb, slots, y in zip(p.rows, self.row_slot, multipliers):
            if slots is not None:
                add(slots, -rb.hessians(y))
        out = []
        for dim, members in self.groups:
            w, U = np.linalg.eigh(mats[dim])
            out.append((members, np.einsum("suk,sk,svk->suv", U, np.maximum(w, 0.0), U)))
        return out


class _Subproblem:
    """The QP of the module docstring as one MathematicalProgram, updated in place.

    The step lives in the null space of the linear equalities (continuity, boundary poses and
    headings): d = T w with T the sparse basis of :func:`~.linear.nullspace_basis`, so the QP
    has no equality rows and a third fewer variables (measured: the equalities tripled the
    time per interior-point iteration of Clarabel). Every map onto the step (row Jacobians,
    Hessian blocks, cones, heading rows) is composed with the rows of T it touches."""

    def __init__(self, program: RowProgram, hessians: _Hessians, T: sp.csc_matrix,
                 tolerance: float):
        self.p = program
        self.tolerance = tolerance  # rows count as met within it, as in the merit
        self.h = hessians
        self.T = T
        self.Tr = T.tocsr()
        self.Tr.sum_duplicates()  # sorted, unique column indices per row (:meth:`_restrict`)
        prog = self.prog = MathematicalProgram()
        nw = T.shape[1]
        self.w = prog.NewContinuousVariables(nw, "w")
        nb = [rb.blocks for rb in program.rows]
        self.slack_offset = np.concatenate([[0], np.cumsum(nb)])
        self.s = prog.NewContinuousVariables(int(self.slack_offset[-1]), "s")
        self.grad_cost = prog.AddLinearCost(np.zeros(nw), 0.0, self.w)
        self.slack_cost = prog.AddLinearCost(np.ones(len(self.s)), 0.0, self.s)
        prog.AddBoundingBoxConstraint(0.0, np.inf, self.s)
        # Hessian slots in w: each slot's z-block reaches the columns of T its rows touch.
        self.slot_support, self.slot_T, self.quad = [], [], []
        for ix in hessians.idx:
            supp, Ts = self._restrict(ix)
            self.slot_support.append(supp)
            self.slot_T.append(Ts)
            self.quad.append(prog.AddQuadraticCost(np.eye(len(supp)), np.zeros(len(supp)),
                                                   self.w[supp], is_convex=True))
        self.A_in_w = (program.A_in @ T).tocsc()
        self.ineq = prog.AddLinearConstraint(self.A_in_w, np.zeros(self.A_in_w.shape[0]),
                                             np.full(self.A_in_w.shape[0], np.inf), self.w)
        self.cones = []
        for ball in program.balls:
            supp, Tc = self._restrict(ball.cols)
            A = np.vstack([np.zeros((1, len(supp))), ball.P @ Tc])
            self.cones.append((A, prog.AddLorentzConeConstraint(
                A, np.r_[ball.radius, -ball.center], self.w[supp])))
        self.box = prog.AddBoundingBoxConstraint(-np.inf, np.inf, self.w)
        # Row groups: each block's z-variables reach a padded set of w-columns.
        self.row_support, self.row_T = [], []
        for rb in program.rows:
            restricted = [self._restrict(ix) for ix in rb.idx]
            width = max(len(sp_) for sp_, _ in restricted)
            supp = np.zeros((rb.blocks, width), int)
            Tb = np.zeros((rb.blocks, rb.idx.shape[1], width))
            for b, (sp_, Ts) in enumerate(restricted):
                supp[b, :len(sp_)] = sp_
                Tb[b, :, :len(sp_)] = Ts
            self.row_support.append(supp)
            self.row_T.append(Tb)
        # Linearized rows: per row group, one sparse binding for the lower bounds and one for
        # the finite upper bounds, over [w, s]; only the rows selected by ``select`` enter.
        # (A binding made with no rows is ignored by the solver even after it gets rows, so an
        # empty selection is written as one row that always holds, 0 ≥ −1.)
        self.xs = np.concatenate([self.w, self.s])
        self._empty = (sp.csc_matrix((1, len(self.xs))), np.full(1, -1.0), np.full(1, np.inf))
        self.lower = [prog.AddLinearConstraint(*self._empty, self.xs) for _ in program.rows]
        self.upper = [prog.AddLinearConstraint(*self._empty, self.xs) for _ in program.rows]
        self.masks = None
        self.solver = ClarabelSolver()
        self.options = SolverOptions()
        for name, value in CLARABEL_OPTIONS.items():
            self.options.SetOption(self.solver.solver_id(), name, value)

    def _restrict(self, ix):
        """(w-columns, dense rows of T) reached by the z-variables ``ix``. Read from T's CSR
        arrays directly: scipy's fancy row and column indexing cost ~1 ms a call, and a
        20-vehicle program has thousands of blocks (measured: 16 of 84 s on twenty_uav)."""
        Tr = self.Tr
        ix = np.asarray(ix)
        starts, counts = Tr.indptr[ix], Tr.indptr[ix + 1] - Tr.indptr[ix]
        first = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
        pos = first + np.arange(int(counts.sum()))
        supp, col = np.unique(Tr.indices[pos], return_inverse=True)
        M = np.zeros((len(ix), len(supp)))
        M[np.repeat(np.arange(len(ix)), counts), col] = Tr.data[pos]
        return supp, M

    def step(self, w: np.ndarray) -> np.ndarray:
        return self.T @ w

    def update(self, z, grad, hessian_blocks, rho, radius):
        p = self.p
        self.grad_cost.evaluator().UpdateCoefficients(self.T.T @ grad, 0.0)
        self.slack_cost.evaluator().UpdateCoefficients(np.full(len(self.s), rho), 0.0)
        for members, mats in hessian_blocks:
            for s, M in zip(members, mats):
                Ts = self.slot_T[s]
                self.quad[s].evaluator().UpdateCoefficients(Ts.T @ M @ Ts, np.zeros(Ts.shape[1]),
                                                            0.0, True)
        self.ineq.evaluator().set_bounds(p.b_in - p.A_in @ z, np.full(p.A_in.shape[0], np.inf))
        for (A, binding), ball in zip(self.cones, p.balls):
            binding.evaluator().UpdateCoefficients(
                A, np.r_[ball.radius, ball.P @ z[ball.cols] - ball.center])
        self.box.evaluator().set_bounds(np.full(len(self.w), -radius),
                                        np.full(len(self.w), radius))

    def select(self, values, window: float, extra=None):
        """Chooses the rows of the subproblems: a row enters while its slack is below
        ``window`` × its spread (:class:`~.nlp.RowBlock`), or when ``extra`` (per group, a
        (B, K) mask) names it. Returns the (lower, upper) masks per group."""
        masks = []
        for g, (rb, c) in enumerate(zip(self.p.rows, values)):
            lower = (c - rb.lo[None, :]) < window * rb.spread[None, :]
            upper = (rb.hi[None, :] - c) < window * rb.spread[None, :]
            if extra is not None:
                lower |= extra[g] & np.isfinite(rb.lo)[None, :]
                upper |= extra[g] & np.isfinite(rb.hi)[None, :]
            masks.append((lower, upper))
        self.masks = masks
        return masks

    def set_rows(self, values, jacobians, shift):
        """The selected linearized rows at the current point; ``shift`` (per group, (B, K))
        moves the bounds by the rows' second-order change along a rejected step."""
        nw, n_cols = len(self.w), len(self.xs)
        for g, rb in enumerate(self.p.rows):
            c = values[g] if shift is None else values[g] + shift[g]
            for side, binding in ((0, self.lower[g]), (1, self.upper[g])):
                b, k = np.nonzero(self.masks[g][side])
                m = len(b)
                if m == 0:
                    binding.evaluator().UpdateCoefficients(*self._empty)
                    continue
                Jw = np.einsum("rv,rvw->rw", jacobians[g][b, k], self.row_T[g][b])
                W = Jw.shape[1]
                sign = 1.0 if side == 0 else -1.0
                data = np.concatenate([Jw.reshape(-1), np.full(m, sign)])
                rows = np.concatenate([np.repeat(np.arange(m), W), np.arange(m)])
                cols = np.concatenate([self.row_support[g][b].reshape(-1),
                                       nw + self.slack_offset[g] + b])
                A = sp.csc_matrix((data, (rows, cols)), shape=(m, n_cols))
                if side == 0:
                    binding.evaluator().UpdateCoefficients(
                        A, rb.lo[k] - self.tolerance - c[b, k], np.full(m, np.inf))
                else:
                    binding.evaluator().UpdateCoefficients(
                        A, np.full(m, -np.inf), rb.hi[k] + self.tolerance - c[b, k])

    def solve(self):
        result = self.solver.Solve(self.prog, None, self.options)
        if not result.is_success():
            return None
        x = result.get_x_val()  # [w, s]: the program's variables in the order made
        w, s = x[:len(self.w)], x[len(self.w):]
        self.last_w_step = float(np.abs(w).max(initial=0.0))
        d = self.step(w)
        y = []
        for g, rb in enumerate(self.p.rows):
            yg = np.zeros((rb.blocks, len(rb.H)))
            for side, binding in ((0, self.lower[g]), (1, self.upper[g])):
                mask = self.masks[g][side]
                if mask.any():
                    yg[mask] += np.asarray(result.GetDualSolution(binding))
            y.append(yg)
        return d, s, y, float(result.get_optimal_cost())


def _feasible_start(program: RowProgram, z0: np.ndarray):
    """(T, z): the null-space basis of the cluster's equalities (vehicle by vehicle) and z0
    moved onto them by the least-norm correction (a no-op for the planner's own starts)."""
    nv = linear.n_vars(program.problem)
    A = program.A_eq.toarray()
    blocks, z = [], z0.copy()
    for a in range(len(program.vehicles)):
        cols = slice(a * nv, (a + 1) * nv)
        rows = np.flatnonzero(np.abs(A[:, cols]).sum(axis=1) > 0)
        Aa = A[np.ix_(rows, np.arange(nv) + a * nv)]
        r = program.b_eq[rows] - Aa @ z[cols]
        if np.abs(r).max(initial=0.0) > 1e-12:
            z[cols] += np.linalg.lstsq(Aa, r, rcond=None)[0]
        blocks.append(linear.nullspace_basis(Aa))
    return sp.block_diag(blocks, format="csc"), z


def _working_set_step(p: RowProgram, qp, vals, jacs, opts: SqpOptions):
    """The QP step over a working set of rows: the rows near their bounds
    (``opts.row_window``), then, up to twice more, also every row left out that the
    linearized step would violate. Returns (the QP's solution or None, seconds in the QP
    solver, QP solves)."""
    seconds, solves, extra, sol = 0.0, 0, None, None
    for _ in range(3):
        qp.select(vals, opts.row_window, extra)
        qp.set_rows(vals, jacs, shift=None)
        t0 = time.perf_counter()
        sol = qp.solve()
        seconds += time.perf_counter() - t0
        solves += 1
        if sol is None:
            break
        # A row left out must not be violated by the linearized step; if one is, it enters.
        lin = [v + np.einsum("bkv,bv->bk", J, sol[0][rb.idx])
               for rb, v, J in zip(p.rows, vals, jacs)]
        missed = [((l < rb.lo - opts.feasibility_tolerance) & ~m[0])
                  | ((l > rb.hi + opts.feasibility_tolerance) & ~m[1])
                  for l, rb, m in zip(lin, p.rows, qp.masks)]
        if not any(x.any() for x in missed):
            break
        extra = [x | m[0] | m[1] for x, m in zip(missed, qp.masks)]
    return sol, seconds, solves


def _penalty(rho: float, slack, y, tolerance: float) -> float:
    """The merit's penalty weight after an accepted step: doubled (to RHO_MAX) while the QP
    needed slack, else at least 1.5 × the largest block sum of the multipliers."""
    needs_slack = float(slack.max(initial=0.0)) > tolerance
    block_sums = max((float(np.abs(yg).sum(axis=1).max(initial=0.0)) for yg in y),
                     default=0.0)
    return min(2.0 * rho, RHO_MAX) if needs_slack else max(rho, 1.5 * block_sums)


def solve_sqp(program: RowProgram, z0: np.ndarray, options: SqpOptions | None = None,
              callback=None, multipliers=None) -> SqpResult:
    """Solves ``program`` from z0 (see the module docstring).

    ``multipliers``: initial row multipliers, one (B, K) array per row group (default zero),
    e.g. those of an earlier solve of the same vehicles: the first subproblems then already
    have the Lagrangian's curvature. ``callback(iteration, cost, violation,
    predicted_decrease)``, when given, is called after every accepted step (progress reports).
    """
    opts = options or SqpOptions()
    p = program
    hess = _Hessians(p)
    T, z = _feasible_start(p, np.asarray(z0, float))
    qp = _Subproblem(p, hess, T, opts.feasibility_tolerance)
    cap = np.inf if opts.max_radius is None else float(opts.max_radius)
    radius = min(opts.initial_radius or cap, cap)
    rho = 1.0

    def evaluate(x):
        return _evaluate(p, x, opts.feasibility_tolerance)

    vals, jacs, f, viol = evaluate(z)
    best = (viol, f, z)  # the best iterate: least violation, then least cost
    y = ([np.zeros((rb.blocks, len(rb.H))) for rb in p.rows] if multipliers is None
         else [np.asarray(m, float).copy() for m in multipliers])
    qp_seconds, qp_solves, failures, rejected = 0.0, 0, 0, 0
    status = "iteration limit"
    it = 0
    for it in range(1, opts.max_iterations + 1):
        qp.update(z, p.cost_gradient(z), hess.blocks(y), rho, radius)
        sol, seconds, solves = _working_set_step(p, qp, vals, jacs, opts)
        qp_seconds += seconds
        qp_solves += solves
        if sol is None:
            failures += 1
            if failures >= 4:
                status = "subproblem failed: Clarabel found no solution of the QP"
                break
            radius *= 0.25
            continue
        failures = 0
        d, s, y_qp, model = sol
        # The model's value at d = 0: the penalty on the rows as the QP linearized them.
        model0 = rho * _linearized_violation(p, vals, opts.feasibility_tolerance)
        pred = model0 - model
        step = qp.last_w_step  # the trust region bounds the step's null-space coordinates
        if viol <= opts.feasibility_tolerance and pred <= opts.cost_tolerance * max(1.0, abs(f)):
            status = "converged"
            break
        trial = z + d
        t_vals, t_jacs, t_f, t_viol = evaluate(trial)
        ratio = ((f + rho * viol) - (t_f + rho * t_viol)) / pred if pred > 0 else -1.0
        if ratio < 0.1:
            corrected, seconds = _second_order_correction(p, qp, z, d, vals, jacs, t_vals,
                                                          f + rho * viol, rho, pred, evaluate)
            qp_seconds += seconds
            qp_solves += 1
            if corrected is not None:
                trial, t_vals, t_jacs, t_f, t_viol, ratio = corrected
        if ratio >= 0.1:
            z, vals, jacs, f, viol = trial, t_vals, t_jacs, t_f, t_viol
            y = y_qp
            if _better(viol, f, best, opts.feasibility_tolerance):
                best = (viol, f, z)
            if ratio > 0.5 and step > 0.99 * radius:
                radius = min(3.0 * radius, cap)
            rho = _penalty(rho, s, y, opts.feasibility_tolerance)
            if callback is not None:
                callback(it, f, viol, pred)
        else:
            radius = 0.3 * step
        rejected = 0 if ratio >= 0.1 else rejected + 1
        if radius < 1e-9 * (1.0 + float(np.abs(z).max())) or rejected >= MAX_REJECTED:
            status = "stalled"
            break
    if status != "converged" and best[2] is not z:
        viol, f, z = best  # not converged: the best iterate, with its own true violation
    return SqpResult(z=z, cost=f, violation=viol, iterations=it, qp_solves=qp_solves,
                     status=status, qp_seconds=qp_seconds, multipliers=y)



def _evaluate(p: RowProgram, x, tolerance: float):
    """(row values, row Jacobians, cost, violation) of ``p`` at x. The merit counts
    violations beyond the feasibility ``tolerance`` only: a converged point then sits on a
    flat merit, and rows at their bounds within the tolerance do not turn a large penalty
    into rejected steps (the Maratos effect)."""
    vals, jacs = zip(*(rb.values(x) for rb in p.rows))
    viol = sum(float(np.maximum(rb.violation(v) - tolerance, 0.0).sum())
               for rb, v in zip(p.rows, vals))
    return list(vals), list(jacs), p.cost(x), viol


def _linearized_violation(p: RowProgram, vals, tolerance: float) -> float:
    """The QP model's penalty at d = 0 over ρ: each row block's worst violation beyond
    ``tolerance``, summed."""
    return sum(float(np.maximum(np.maximum(rb.lo - v, v - rb.hi).max(axis=1)
                                - tolerance, 0.0).sum())
               for rb, v in zip(p.rows, vals))


def _second_order_correction(p: RowProgram, qp, z, d, vals, jacs, t_vals, merit: float,
                             rho: float, pred: float, evaluate):
    """The second-order correction of a rejected step d: the rows' curvature along d moved
    into their bounds and the QP solved again. Returns ((trial, values, Jacobians, cost,
    violation, ratio) when the corrected step passes the ratio test, else None; the QP's
    seconds); ``merit`` = f + ρ·violation at z."""
    shift = [tv - v - np.einsum("bkv,bv->bk", J, d[rb.idx])
             for rb, tv, v, J in zip(p.rows, t_vals, vals, jacs)]
    qp.set_rows(vals, jacs, shift)
    t0 = time.perf_counter()
    sol2 = qp.solve()
    seconds = time.perf_counter() - t0
    if sol2 is None:
        return None, seconds
    c_trial = z + sol2[0]
    c_vals, c_jacs, c_f, c_viol = evaluate(c_trial)
    c_ratio = (merit - (c_f + rho * c_viol)) / pred if pred > 0 else -1
    if c_ratio < 0.1:
        return None, seconds
    return (c_trial, c_vals, c_jacs, c_f, c_viol, c_ratio), seconds

def _better(viol: float, cost: float, best, tolerance: float) -> bool:
    """Whether (viol, cost) beats the best iterate so far: less violation, or both within
    the tolerance and a smaller cost."""
    b_viol, b_cost, _ = best
    if viol <= tolerance and b_viol <= tolerance:
        return cost < b_cost
    return viol < b_viol
