"""The ``planner`` section: Problem 1 transcribed with piecewise Bernstein polynomials
(degree, segments, the intercept and separation margins, the solver and its tolerances)."""

import dataclasses

from drake_mon.scenario.validation import Fields
from drake_mon.util import tolerance
from drake_mon.scenario.limits import MAX_LENGTH


@dataclasses.dataclass
class PlannerConfig:
    """Problem 1 transcribed with piecewise Bernstein polynomials."""

    degree: int = 7
    """Order N of each Bézier segment, ≥ 3 (two control points pinned at each end)."""

    segments: int = 6
    """Number S of Bézier segments of equal duration on [0, t_f], C² at the joints."""

    elevation: int = 4
    """Extra degrees of elevation of each constraint polynomial before its Bernstein
    coefficients are bounded (tighter convex-hull guarantees, more constraints)."""

    epsilon: float = 0.5
    """Intercept relaxation ε of Eq. 2 [m]: the hard bound ‖p_i(t_i) − p_t(t_i)‖ ≤ ε."""

    intercept_aim: float = 0.05
    """The program bounds the planned miss ‖p_i(t_i) − p_t(t_i)‖ by ``intercept_aim``·ε, in
    (0, 1] (dimensionless); Eq. 2 and the after-solve check keep ε. The paper asks each
    vehicle to fly over the target and ε only bounds the miss, but the acceleration cost
    gains by cutting the corner, so its optimum sits on the edge of whatever ball the program
    allows: with 1 the plan passes at ≈ ε and a small tracking error flips the online
    verdict; with the default it passes within 0.05 ε."""

    intercept_weight: float = 0.0
    """Weight w of an aiming term w Σ_i ‖p_i(t_i) − p_t(t_i)‖² added to the cost ∫‖p̈‖² dt
    [1/s³] (both terms in m²/s³), ≥ 0; 0 (default) leaves it out. With SNOPT, w = 100 puts
    the planned miss below 10⁻³ m in the shipped scenarios; Drake's IPOPT (L-BFGS, no
    Hessian) stalls at μ = 10⁻² on the paper scenario with any w tried (4 to 100), hence the
    default aims by ``intercept_aim`` instead."""

    separation_margin: float = 0.5
    """Extra distance [m], ≥ 0, the program keeps between vehicles beyond d_safe: it asks
    ‖p_i − p_j‖ ≥ d_safe + margin, while Eq. 1 and the after-solve check keep d_safe. A plan
    whose separation is active at exactly d_safe is violated by any tracking or coordination
    error online; the default leaves room for the ~0.1 m they reach after the transient."""

    pace_margin: bool = True
    """Plan with the limits shrunk so that the plan stays flyable at any pace γ̇ allowed by (4):
    v ∈ [v_min/(1−γ̇_max), v_max/(1+γ̇_max)], |ω| ≤ ω_max/(1+γ̇_max)."""

    solver: str = "sqp"
    """"sqp" (default: exact-Hessian SQP on Drake's Clarabel), "ipopt" (IPOPT with the exact
    Hessian and MUMPS through cyipopt: the extra ``drake-mon[ipopt]``), "ipopt_drake" or
    "snopt" (Drake's IpoptSolver and SnoptSolver, both quasi-Newton); see
    ``drake_mon.planning.planner``."""

    max_iterations: int = 3000
    """Solver iteration limit."""

    tolerance: float = 1e-6
    """Solver constraint (feasibility) tolerance, in the constraints' units; the after-solve
    check allows it relative to the scene size (metres, ≥ 1)."""

    optimality_tolerance: float = 1e-3
    """Solver optimality tolerance (IPOPT ``tol``, SNOPT ``Major optimality tolerance``),
    dimensionless. Feasibility is held to ``tolerance``; a looser optimality tolerance only
    stops the quasi-Newton solver sooner on a slightly costlier plan."""

    ipopt_memory: int = 20
    """IPOPT's ``limited_memory_max_history`` for ``solver: ipopt_drake``: quasi-Newton pairs
    kept (Drake gives IPOPT no Hessian), ≥ 1."""

    dense_samples: int = 20000
    """Samples per vehicle of the after-solve check of every constraint, ≥ 10⁴."""

    def validate(self, f: Fields) -> None:
        f.require(self.degree >= 3, "degree", f"N = {self.degree} is too small for the "
                  "boundary conditions (position and heading at both ends of a segment need "
                  f"N ≥ 3), got {self.degree}")
        f.require(self.degree <= 20, "degree", f"N > 20 is numerically unsound; add segments, "
                  f"got {self.degree}")
        f.integer("segments", ge=1, le=1000)
        f.integer("elevation", ge=0, le=20)
        f.number("epsilon", ge=0, le=MAX_LENGTH, unit="m")
        f.number("intercept_aim", gt=0, le=1)
        f.number("intercept_weight", ge=0, le=1e9, unit="1/s³")
        f.number("separation_margin", ge=0, le=MAX_LENGTH, unit="m")
        f.one_of("solver", ("sqp", "ipopt", "ipopt_drake", "snopt"))
        f.integer("max_iterations", ge=1, le=10 ** 6)
        f.number("tolerance", gt=0, le=1)
        f.number("optimality_tolerance", gt=0, le=1)
        f.integer("ipopt_memory", ge=1, le=1000)
        f.integer("dense_samples", ge=10 ** 4, le=10 ** 6)
