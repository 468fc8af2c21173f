"""The ``monitoring`` section: continuous monitoring over an open horizon — repeated
intercepts, the replanner's triggers and the window problem's options. Times are virtual
times of the target unless they say clock [s]."""

import dataclasses
import typing

from drake_mon.scenario.validation import Fields
from drake_mon.scenario.limits import MAX_TIME


Optional = typing.Optional

TRIGGERS = ("window", "coordination")
"""The replanner's triggers (:mod:`drake_mon.replanning`)."""


@dataclasses.dataclass
class MonitoringConfig:
    """Continuous monitoring over an open horizon: repeated intercepts and online replanning
    (:mod:`drake_mon.replanning`). Times are virtual times of the target (its nominal clock,
    η_t) unless they say clock."""

    until: float = 600.0
    """Intercepts are scheduled up to this virtual time [s] (≥ t_f): vehicle i over the
    target at T_i (its first intercept, iΔ by default), then every ``period``."""

    period: Optional[float] = None
    """Time between two intercepts of one vehicle [s]; None: nΔ (the fleet takes turns)."""

    repeat_heading: str = "path"
    """Heading θ of the repeated intercepts: "path" (along the target's path there) or "same"
    (the vehicle's first θ_i again)."""

    replan: bool = True
    """Replan online (False: the fleet flies the first plan and its straight continuation:
    the ablation)."""

    triggers: list[str] = dataclasses.field(default_factory=lambda: list(TRIGGERS))
    """Which triggers replan: "window" (the window in force runs out: a vehicle has passed
    the intercept it was planned for, or the fleet's virtual time is within ``lead`` of the
    window's end) and "coordination" (γ̇_d saturated for ``saturation_time``
    or |γ_t − γ_i| of a leader beyond ``gamma_error``)."""

    tail: Optional[float] = None
    """How far a replan's window reaches past the last intercept in it [s]; None: Δ/2."""

    lead: float = 20.0
    """Window trigger: replan when the fleet's mean virtual time is within this of the end
    of the current window [s]."""

    saturation_time: float = 4.0
    """Coordination trigger: every leader's γ̇_d at its bound (17) at every check for this
    long [clock s]."""

    gamma_error: float = 1.5
    """Coordination trigger: a leader's |γ̂_t − γ_i| (as its pace law sees it) beyond this [s]."""

    holdoff: float = 2.0
    """No coordination-triggered replan within this long after a plan switch [clock s]."""

    drift: Optional[float] = 1.0
    """Coordination trigger on the prediction: replan when the clock time at which the
    target will reach some vehicle's next intercept, predicted at the leaders' measured
    rate (clamped to [min_rate, max_rate]), differs from the plan's prediction (at the
    warp's rate) by more than the plan absorbs: max(``drift``, ``drift_share`` ×
    γ̇_d,max × the time to go) [clock s] (at least ``holdoff`` after the last switch). It
    catches a target that slows, stops or sprints as soon as the leaders measure it. None:
    off."""

    drift_share: float = 0.2
    """The share of the pace law's authority γ̇_d,max over the time to go that the drift
    trigger leaves to coordination [–]."""

    rate_window: float = 4.0
    """The target's rate that the drift trigger predicts with is the slope of a least-squares
    line through the leaders' samples of γ̂_t over the last this
    many clock seconds, with its standard error σ_r from ``target.sensor_noise`` (per
    sample σ_γ = sensor_noise / nominal_speed; σ_r = σ_γ/√Σ(t_k − t̄)²;
    :mod:`drake_mon.replanning.prediction`) [clock s]. 4 s: a stop ramped over 4 s reads 0.94 of
    the old rate 2.5 s into the ramp and 0.04 2.5 s after it (the α-β rate r̂ at θ = 0.95:
    0.92 and 0.34), and at the generator's σ = 0.05 m one leader's σ_r is 0.007."""

    drift_sigmas: float = 3.0
    """The drift trigger absorbs, beyond max(``drift``, ``drift_share`` × γ̇_d,max × the time
    to go), this many standard errors of the predicted arrival (time to go × σ_r / r²) [–]:
    a rate that the sensor noise alone could explain does not replan (3: a false trigger at
    well under 1 % of the checks of a steady target)."""

    miss_share: Optional[float] = 0.5
    """Coordination trigger in metres (``predicted_miss``): replan when some vehicle's
    predicted miss at its next intercept — |timing error| × target.nominal_speed, the timing
    error the estimated target time at the vehicle's planned arrival against the intercept's
    (the estimate: the Kalman filter's with ``target.estimator: kalman``, else the leaders'
    samples and the ``rate_window`` fit), plus ``miss_sigmas`` standard deviations of it, plus
    the vehicle's tracking error now — exceeds this share of ``planner.epsilon`` [–] (at
    least ``holdoff`` after the last switch; :func:`drake_mon.replanning.prediction.predicted_miss`).
    It also makes a stop a hold: once the estimated rate is within ``miss_sigmas`` σ of 0 one
    ``stop`` replan flies the fallback of the plan in force (a loiter) under a warp that slides
    with the estimate, and no coordination or window trigger fires until the rate is above
    2 ``miss_sigmas`` σ (a ``moved`` replan; :mod:`drake_mon.replanning.hold`). 0.5 (the
    default): half of ε for the timing error, the other half left to what the plan and the
    tracking do between two checks. None: off — the fixed-second ``gamma_error`` and
    ``drift`` triggers alone, and a stop is planned at ``min_rate`` (diagrams/long_watch.yaml
    names it)."""

    miss_sigmas: float = 3.0
    """Standard deviations of the estimated target time at the arrival that the
    ``predicted_miss`` trigger adds to the timing error, and of the rate within which the
    target counts as stopped [–] (3: a steady target's noise alone triggers at well under
    1 % of the checks)."""

    check_period: float = 0.1
    """Period of the replanner's checks [clock s] (its one Python callback per check;
    benchmarks/RESULTS.md, "Replanning", compares 0.5 s)."""

    latency: float = 0.5
    """The new plan takes effect this long after the trigger [clock s]: the configured bound
    on the solve time, so that the same seed gives the same log bit for bit. Rounded up to
    the check grid. A solve that takes longer is flagged ``late`` in its replan record."""

    pace_blend: float = 5.0
    """Over this long after a switch [clock s] the leaders' pace law fades from the old warp's
    view of the target to the new one (its error is continuous, γ̇_d ramps); 0: it sees the
    new warp at once (γ̇_d steps at a switch)."""

    measured_latency: bool = False
    """When a solve takes longer than ``latency``, switch when it is done (rounded up to the
    check grid) instead of at ``latency``: honest timing, not reproducible bit for bit."""

    min_lead: float = 3.0
    """An intercept less than this ahead of the switch [virtual s] is left to the plan in
    force (the new window plans the vehicle's next one)."""

    min_rate: float = 0.4
    """Smallest target rate γ̇_t the replanner plans for (a stopped target is planned as
    one that creeps at this rate) [–]. 0.4: a target slowed to 50 % planned for at a
    higher clamped rate leaves coordination (pace ≥ 1 − γ̇_d,max) short, with a saturation
    replan every few seconds at the same clamped rate; lower still makes the windows of a
    stop long for ``max_segments``."""

    max_rate: float = 2.0
    """Largest target rate the replanner plans for [–]."""

    segments: Optional[int] = None
    """Bézier segments of a replan's window; None: as many as keep them as long as the
    first plan's (t_f/planner.segments), at most ``max_segments``."""

    max_segments: int = 12
    """Most Bézier segments of a window (bounds the planner's work)."""

    match_curvature: bool = True
    """Join the new plan C² (p'' continuous: curvature and turn rate too), not only C¹."""

    skip_after_failure: bool = True
    """A replan that fails right after a failed one (no switch between them) is tried once
    more giving up the next intercept of the vehicle nearest to it (logged as ``skipped``):
    one intercept lost instead of a cascade of failed replans while the fleet flies on
    beyond the plan in force."""

    relax: bool = True
    """A window that cannot be planned with hard intercepts (infeasible, or the solver
    stalls) is solved again with the intercepts soft (their miss penalized by
    ``relax_weight``, their heading error by ``relax_heading_weight``; vehicle limits,
    separation and the join hard): the fleet gets the flyable plan that comes closest,
    logged as ``relaxed`` with each intercept's planned miss and heading error
    (:func:`drake_mon.replanning.solve_window`). ``skip_after_failure`` then applies only
    when the relaxed window fails too."""

    reassign: bool = True
    """The fleet, not the vehicle, watches the target: an intercept of a replan's window that
    its vehicle cannot make (sooner than it can get there at best) goes to a free vehicle
    that can, and the rotation shifts from then on (each following intercept to the next
    vehicle in order; :func:`drake_mon.replanning.assign`), logged as
    ``reassigned``; false: the vehicle keeps it (the relaxed window flies its closest
    approach)."""

    relax_weight: float = 100.0
    """Weight w of a relaxed window's miss penalty w Σ‖p_i(t_i) − p_t(t_i)‖² [1/s³] (the cost
    is the acceleration energy ∫‖p̈‖² dt, a few m²/s³ per window: a 1 m miss costs more than
    any smoothness it buys)."""

    relax_heading_weight: float = 25.0
    """Weight w_h of a relaxed window's heading penalty w_h Σ v⊥² [1/s], v⊥ = ‖v‖ sin(ψ − θ)
    the velocity normal to the intercept heading θ [m/s] (the heading is kept within 90° of
    θ; :attr:`drake_mon.planning.problem.PlanningProblem.heading_weight`). 25: at 2 m/s a
    heading error of 0.1 rad costs as much as a 0.1 m miss — a relaxed window gives up
    heading before position, which is what an intercept is judged on; 0: the heading stays
    hard."""

    accept_stalled: bool = True
    """Accept a replan whose SQP stalled when its point passes the dense-sampling check of
    every constraint group and holds the join (a feasible plan, not a converged optimum;
    :func:`drake_mon.planning.planner.solve_problem`); false: such a replan fails."""

    max_duration: Optional[float] = None
    """Longest run [clock s]; None: (until + Δ/4)/(1 − max(γ̇_i,max, γ̇_d,max)). The run ends
    once every vehicle has passed its last scheduled intercept by Δ/4."""

    def validate(self, f: Fields) -> None:
        f.number("until", gt=0, le=MAX_TIME, unit="s")
        f.number("period", gt=0, le=MAX_TIME, unit="s")
        f.one_of("repeat_heading", ("path", "same"))
        for j, name in enumerate(self.triggers):
            f.require(name in TRIGGERS, "triggers", f"must be one of {', '.join(TRIGGERS)}, "
                      f"got {name!r}", index=j)
        f.number("tail", gt=0, le=MAX_TIME, unit="s")
        f.number("lead", gt=0, le=MAX_TIME, unit="s")
        f.number("saturation_time", gt=0, le=MAX_TIME, unit="s")
        f.number("gamma_error", gt=0, le=MAX_TIME, unit="s")
        f.number("holdoff", ge=0, le=MAX_TIME, unit="s")
        f.number("check_period", ge=1e-3, le=MAX_TIME, unit="s")
        f.number("latency", ge=0, le=MAX_TIME, unit="s")
        f.number("pace_blend", ge=0, le=MAX_TIME, unit="s")
        f.number("min_lead", ge=0, le=MAX_TIME, unit="s")
        f.number("min_rate", gt=0, le=1, unit="")
        f.number("max_rate", ge=1, le=10, unit="")
        f.integer("segments", ge=1, le=1000)
        f.integer("max_segments", ge=1, le=1000)
        f.require(self.segments is None or self.segments <= self.max_segments, "segments",
                  f"must be ≤ monitoring.max_segments ({self.max_segments}), got "
                  f"{self.segments}")
        f.number("max_duration", gt=0, le=MAX_TIME, unit="s")
        f.number("relax_weight", gt=0, le=1e9, unit="1/s³")
        f.number("relax_heading_weight", ge=0, le=1e9, unit="1/s")
        f.number("drift", gt=0, le=MAX_TIME, unit="s")
        f.number("drift_share", ge=0, le=1, unit="")
        f.number("rate_window", gt=0, le=MAX_TIME, unit="s")
        f.number("drift_sigmas", ge=0, le=100, unit="")
        f.number("miss_share", gt=0, le=1, unit="")
        f.number("miss_sigmas", ge=0, le=100, unit="")


def without_replanning(scenario):
    """The scenario with ``monitoring.replan`` false (the ablation)."""
    return dataclasses.replace(scenario, monitoring=dataclasses.replace(
        scenario.monitoring, replan=False))
