"""The semidefinite-programming kit of the certificates: the solvers (SCS, Clarabel, CSDP —
the drake wheel's — or "auto" by size), a solve that reports (result, solver, status), the
:class:`Certificate` record, symmetric matrix variables whose LMIs are built numerically, and
the bisection on a decay rate λ [1/s] whose every trial is re-checked numerically.

"auto" picks Clarabel (interior point, accurate) up to :data:`AUTO_CLARABEL_MAX` and SCS
(first order, whose work grows more slowly with the size) above; CSDP is only used when asked
for."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_mon.analysis.linalg import generalized_eigvalsh
from pydrake.solvers import ClarabelSolver, CsdpSolver, ScsSolver, SolverOptions

SOLVERS = {"scs": ScsSolver, "clarabel": ClarabelSolver, "csdp": CsdpSolver}


@dataclasses.dataclass
class Certificate:
    """A re-checked Lyapunov certificate.

    ``rate`` [1/s] is the decay rate proved by ``P`` (recomputed from P, see module doc);
    ``margin`` the smallest eigenvalue margin of the re-check, normalized by λ_max(P)
    (≥ 0 means every matrix inequality holds for ``rate``); ``P`` the certificate (a list of
    matrices for the periodic P(t)); ``solver``/``status`` of the last successful solve;
    ``kappa1``, ``kappa2`` the bound constants it gives (None where not derived).
    """

    kind: str
    rate: float
    margin: float
    P: object
    solver: str
    status: str
    solves: int
    seconds: float
    kappa1: float | None = None
    kappa2: float | None = None
    message: str = ""

    def summary(self) -> dict:
        return {"kind": self.kind, "rate": self.rate, "margin": self.margin,
                "solver": self.solver, "status": self.status, "solves": self.solves,
                "seconds": self.seconds, "kappa1": self.kappa1, "kappa2": self.kappa2,
                "message": self.message}


AUTO_CLARABEL_MAX = 2000
""""auto" uses Clarabel up to this size (the sum of the LMI sizes) and SCS above."""


def pick_solver(name: str, size: int):
    """The solver instance for ``name`` ("auto": Clarabel up to AUTO_CLARABEL_MAX, then SCS)."""
    if name == "auto":
        name = "clarabel" if size <= AUTO_CLARABEL_MAX else "scs"
    return name, SOLVERS[name]()


def solve_program(prog, solver_name, size, eps=None):
    """Solves ``prog`` with ``pick_solver(solver_name, size)``: (result, solver name, status)."""
    name, solver = pick_solver(solver_name, size)
    options = SolverOptions()
    if name == "scs" and eps is not None:
        options.SetOption(solver.solver_id(), "eps_abs", eps)
        options.SetOption(solver.solver_id(), "eps_rel", eps)
    result = solver.Solve(prog, None, options)
    return result, name, str(result.get_solution_result()).split(".")[-1]




def _generalized_min(F, P):
    """min eigenvalue of P^{-1/2} F P^{-1/2} (P ≻ 0): the largest c with F ⪰ cP."""
    return float(generalized_eigvalsh(F, P)[0])


def _sym_basis(N):
    """Upper-triangle index pairs and the symmetric basis matrices E_k of an N×N matrix."""
    iu = np.triu_indices(N)
    E = np.zeros((len(iu[0]), N, N))
    k = np.arange(len(iu[0]))
    E[k, iu[0], iu[1]] = 1.0
    E[k, iu[1], iu[0]] = 1.0
    return iu, E


class SymmetricVariable:
    """A symmetric matrix of decision variables handled numerically (no symbolic matmul).

    ``lmi(prog, maps, const)`` adds Σ_l maps_l(P_l) + const ⪰ 0 through
    ``AddLinearMatrixInequalityConstraint`` with the maps applied to the basis matrices in
    numpy — Drake's object-array matrix products are the slow part of a large SDP in Python.
    """

    def __init__(self, prog, N, name):
        self.N = N
        self.iu, self.E = _sym_basis(N)
        self.vars = prog.NewContinuousVariables(len(self.iu[0]), name)

    def value(self, result):
        x = result.GetSolution(self.vars)
        P = np.zeros((self.N, self.N))
        P[self.iu] = x
        return P + P.T - np.diag(np.diag(P))


def add_lmi(prog, terms, const):
    """Σ (map applied to each basis of its variable) + const ⪰ 0; terms = [(var, f)]."""
    F = [np.asarray(const, float)]
    xs = []
    for var, f in terms:
        F.extend(list(f(var.E)))
        xs.append(var.vars)
    prog.AddLinearMatrixInequalityConstraint(F, np.concatenate(xs))


def bisect_rate(solve, rate_of, hi, rel_tol, max_solves, lo=0.0, best=None, solves=0,
                last=("", "")):
    """Bisection on the decay rate λ in (0, hi] for an SDP family.

    ``solve(λ)`` returns (certificate or None, solver name, status) for the SDP at the trial
    rate λ (asked with a small over-shoot, λ(1 + rel_tol/4)); ``rate_of(certificate)`` re-checks
    the rate the returned certificate proves, numerically — a trial counts as certified only
    when that re-check reaches it. ``lo``, ``best``, ``solves``, ``last`` continue a search
    already started. Returns (best (rate, certificate, name, status) or None, solves,
    (name, status) of the last solve, (lo, hi) the final bracket: hi is the last trial that
    failed, or the initial hi when none did).
    """
    trial = 0.5 * (lo + hi)
    while solves < max_solves and (hi - lo) > rel_tol * max(lo, 1e-12):
        cert, name, status = solve(trial * (1 + rel_tol / 4))
        solves += 1
        last = (name, status)
        proved = rate_of(cert) if cert is not None else -math.inf
        if proved >= trial * (1 - rel_tol / 4) and proved > 0:
            lo = max(lo, min(proved, hi))
            if best is None or proved > best[0]:
                best = (proved, cert, name, status)
        else:
            hi = trial
        trial = 0.5 * (lo + hi)
    return best, solves, last, (lo, hi)
