"""Typed mission scenarios: dataclasses read from YAML with ``yaml_load_typed``, and validation.

A scenario holds everything a mission needs: the target's path and its true (unknown to the
UAVs) speed profile, the fleet with its limits, the planner's options (Problem 1), the network,
the coordination gains (Eq. 13/14), the leaders' pace law (Eq. 23), the tracker (Problem 2) and
the simulator. It follows the pattern of Drake's ``examples/hardware_sim``: one dataclass tree,
loaded by :func:`load_scenario` (through :mod:`drake_mon.scenario.typed_yaml`: UTF-8, no duplicate or
unknown keys, types as ``yaml_load_typed`` reads them, each error naming the full field path),
then checked by :func:`validate_scenario`, which raises :class:`~drake_mon.util.errors.ScenarioError`
naming the field at fault. Each dataclass states the rules of its fields in its ``validate``
method (see :mod:`drake_mon.scenario.validation`); every number must be finite whatever its rule.

Bounds beyond any mission of this model (``MAX_LENGTH`` and the others below) keep the
arithmetic on the inputs — squares, t_f^k in the planner's cost, divisions — finite in double
precision and the work a run asks for (simulator steps, sampled events, log size, planner
size) bounded, so that a typo or a wrong unit is an error, not an overflow or a hang.

Units: metres, seconds, radians throughout. Vehicle indices in arrays are 0-based in the order
of ``vehicles``; the YAML refers to vehicles by ``name``.
"""

import dataclasses
import math
import typing

import numpy as np

from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_mon.scenario import typed_yaml
from drake_mon.scenario.horizon import longest, slowest_pace
from drake_mon.scenario.faults import FaultConfig, validate_faults
from drake_mon.scenario.flight import FixedWingConfig, WindConfig, validate_flight
from drake_mon.scenario.validation import Fields, fmt, validate
from drake_mon.util import tolerance
from drake_mon.util.receive_grid import receive_grid

Optional = typing.Optional

MAX_LENGTH = 1e6
"""Largest coordinate, length or distance [m] (1000 km)."""
MAX_TIME = 1e6
"""Largest time or duration [s] (11.6 days)."""
MAX_ANGLE = 4 * math.pi
"""Largest magnitude of a heading or heading offset [rad]: two turns either way, room for
any heading written unwrapped, while a heading written in degrees (90) is caught."""
MIN_SPEED, MAX_SPEED = 1e-6, 1e3
"""Range of the target's speeds and bound of the vehicles' [m/s] (times = lengths / speeds
stay below 10¹²)."""
MAX_TURN_RATE = 100.0
"""Largest ω_max [rad/s]."""
MAX_CURVATURE = 1e3
"""Largest |curvature| of a path piece [1/m] (radius ≥ 1 mm)."""
MIN_DURATION = 1e-6
"""Shortest speed ramp or graph epoch [s]."""
MAX_RATE = 1e4
"""Largest sensor, network or log rate [Hz]."""
MAX_GAIN = 1e4
"""Largest coordination or tracker gain (each in its own unit)."""
MAX_DELAY = 10.0
"""Largest communication delay [s]: ten times the exact delay margin of the paper's network
(drake_mon.analysis.delay; about 1 s at its gains), so any delay beyond it is a run that
diverges, and the delay line of a run stays a few hundred messages long."""
DELAY_DISTRIBUTIONS = ("uniform", "exponential")
"""Distributions of a random delay per message (``network.delay.distribution``)."""
MAX_SELECTION_VALUES = 5 * 10 ** 6
"""Most values a random delay replays (drake_mon.systems.delivery: per ordered pair ~2 pieces
per message, 1 value each (sampled: a message per update) or 2 (continuous: one per 10 ms
sample); ~180 bytes each, ~1 GB)."""
MAX_SELECTION_PRODUCT = 2 * 10 ** 5
"""Most entries of a random delay's selection matrix, 2n(n − 1) × 2n(M + 1) with M + 1 the
messages kept (formed at every receive tick: ~1 ms at the bound)."""
MAX_DELAY_WORK = 10 ** 9
"""Most value operations a delayed network may cost a run, counted before anything is built
(:meth:`Scenario.delay_work`): a constant delay shifts its delay line, (M + 1)(3n + 1)
values, at every sample tick; a random one forms its selection matrix, 2n(n − 1) × 2n(M + 1)
entries, at every receive tick. At the bound a run spends about a second on a constant delay
and ten on a random one (benchmarks/RESULTS.md, issue 36). Each factor within its own bound,
the product is not (10 s of delay on a 10⁴ Hz network: 10¹¹)."""
MAX_SEED = 2 ** 63 - 1
"""Largest random seed (mission.npz stores it as int64)."""
MAX_EVENTS = 10 ** 6
"""Most updates of one sampled stream in a run (sensor samples, network updates, log
samples): each costs a Python call, some 50 µs."""
MAX_STEPS = 10 ** 6
"""Most simulator steps a run may ask for by ``simulator.max_step_size``."""
MAX_LOG_VALUES = 10 ** 7
"""Most log samples × vehicles (the mission log holds ~10 float64 per vehicle and sample:
at most ~800 MB)."""
MAX_GRAPH_VALUES = 10 ** 8
"""Most network updates × n² (the graph history, float64 adjacency per update, before
compression: at most 800 MB)."""
MAX_PLANNER_VARIABLES = 10 ** 5
"""Most decision variables n·S·(N+1)·2 of Problem 1."""
MIN_ACCURACY = 1e-8
"""Smallest ``simulator.accuracy``: an error-controlled integrator asked for less takes ever
smaller steps (measured on 20 s of the paper mission: radau3 2.6 s at 10⁻⁸, 258 s at 10⁻¹⁰)."""
MAX_REALTIME_SECONDS = 3600.0
"""Longest wall time a positive ``simulator.target_realtime_rate`` may pace a run to [s]."""
MAX_FIT_VALUES = 10 ** 8
"""Most samples the drift trigger's rate fit reads over a run: its checks × the leaders'
samples in ``monitoring.rate_window`` (each check fits them afresh, ~0.1 µs each)."""
MIN_FIT_SENSOR_PERIODS = 2
"""``monitoring.rate_window`` spans at least this many sensor periods: the fit's samples then
hold at least three sample times (one time alone has no slope: 0/0)."""
MAX_INTERCEPTS = 10 ** 4
"""Most intercepts a monitoring section schedules (n × the intercepts of each vehicle up to
``monitoring.until``): each one is a replan window of the planner (0.1–1 s each)."""


@dataclasses.dataclass
class PathSegment:
    """One piece of the target's planar path: a straight line (curvature 0) or a circular arc."""

    length: float = 10.0
    """Arc length of the piece [m], > 0."""

    curvature: float = 0.0
    """Signed curvature [1/m]; positive turns left (counter-clockwise)."""

    def validate(self, f: Fields) -> None:
        f.number("length", gt=0, le=MAX_LENGTH, unit="m")
        f.number("curvature", ge=-MAX_CURVATURE, le=MAX_CURVATURE, unit="1/m")


@dataclasses.dataclass
class PathConfig:
    """The target's known path: pieces of constant curvature joined with continuous heading."""

    start: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    """Start point [x, y] [m]."""

    heading: float = 0.0
    """Heading at the start [rad], measured from the x axis."""

    segments: list[PathSegment] = dataclasses.field(
        default_factory=lambda: [PathSegment()])
    """The pieces in order; beyond the last one the path continues straight."""

    def validate(self, f: Fields) -> None:
        f.vector("start", 2, bound=MAX_LENGTH, unit="m", names="[x, y]")
        f.number("heading", ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")
        f.require(len(self.segments) >= 1, "segments", "needs at least one piece, got none")


@dataclasses.dataclass
class SpeedChange:
    """A change of the target's true speed: a smooth (C¹, smoothstep) ramp to a new speed."""

    time: float = 70.0
    """Clock time at which the ramp starts [s]."""

    speed: float = 1.0
    """Speed at the end of the ramp [m/s], > 0."""

    ramp: float = 5.0
    """Duration of the ramp [s], > 0."""

    def validate(self, f: Fields) -> None:
        f.number("time", ge=0, le=MAX_TIME, unit="s")
        f.number("speed", ge=MIN_SPEED, le=MAX_SPEED, unit="m/s")
        f.number("ramp", ge=MIN_DURATION, le=MAX_TIME, unit="s")


@dataclasses.dataclass
class TargetConfig:
    """The ground target and the leaders' sensor that measures it."""

    path: PathConfig = dataclasses.field(default_factory=PathConfig)

    nominal_speed: float = 1.0
    """Speed of the nominal profile that the planner knows [m/s], > 0. η_t inverts it."""

    speed_changes: list[SpeedChange] = dataclasses.field(default_factory=list)
    """The true profile: nominal until the first change, then each ramp in turn (unknown to
    the UAVs)."""

    sensor_noise: float = 0.0
    """Standard deviation of the leaders' measurement of the target position, per axis [m]."""

    sensor_rate: float = 10.0
    """Rate at which the leaders measure the target and update γ_t [Hz]."""

    sensor_smoothing: float = 0.8
    """θ of the sensor's critically damped α-β tracker on γ_t, in [0, 1) (0: no smoothing)."""

    estimator: str = "alpha_beta"
    """What the fleet reads of the target's timing: "alpha_beta" — each leader's own α-β
    tracker (``sensor_smoothing``); "kalman" — one Kalman filter on the target's virtual time
    and rate from every leader's samples, with covariances
    (drake_mon.systems.target_estimator)."""

    estimator_acceleration: float = 0.1
    """a of the Kalman filter's process noise q = (a / nominal_speed)² · 1 s [m/s²]: how fast
    the filter lets the target's speed change (chosen default: a 20 % change over 2 s)."""

    def validate(self, f: Fields) -> None:
        f.number("nominal_speed", ge=MIN_SPEED, le=MAX_SPEED, unit="m/s")
        last = -math.inf
        for j, ch in enumerate(self.speed_changes):
            f.at("speed_changes", j).require(
                tolerance.ge(ch.time, last), "time", "speed changes must be in time order and not "
                f"overlap (the previous ramp ends at {fmt(last)} s), got {ch.time}")
            last = ch.time + ch.ramp
        f.number("sensor_noise", ge=0, le=MAX_LENGTH, unit="m")
        f.number("sensor_rate", gt=0, le=MAX_RATE, unit="Hz")
        f.number("sensor_smoothing", ge=0, lt=1)
        f.one_of("estimator", ("alpha_beta", "kalman"))
        f.number("estimator_acceleration", gt=0, le=MAX_SPEED, unit="m/s²")


@dataclasses.dataclass
class VehicleConfig:
    """One UAV: its boundary conditions for Problem 1 and its initial state online."""

    name: str = "uav"
    """Unique name; the network's edges refer to vehicles by it."""

    leader: bool = False
    """Whether the vehicle sees the target (runs Eq. 23) — a leader of Eq. 13."""

    sensor: bool = False
    """A follower that carries a sensor too (a leader always does): it can lose it
    (``faults``' sensor_lost) and takes the leader's role when the last leader loses its
    sensor (drake_mon.systems.replanner)."""

    initial_position: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    """p_i(0) [x, y] [m]."""

    initial_heading: float = 0.0
    """ψ_i(0) [rad]."""

    final_position: Optional[list[float]] = None
    """p_i(t_f) [x, y] [m]; None leaves it free."""

    final_heading: Optional[float] = None
    """ψ_i(t_f) [rad]; None leaves it free."""

    intercept_time: Optional[float] = None
    """Time of the vehicle's fly-over [s]; None means iΔ for the i-th vehicle (1-based)."""

    intercept_heading: Optional[float] = None
    """θ_i, the heading at the fly-over [rad]; None draws it uniformly from the scenario seed."""

    initial_gamma: float = 0.0
    """γ_i(0), the initial virtual time [s] (the paper starts from 0)."""

    initial_pose_offset: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.0])
    """Actual start pose minus planned start pose [dx m, dy m, dψ rad] (initial tracking error)."""

    def validate(self, f: Fields) -> None:
        f.text("name", empty=False)
        f.vector("initial_position", 2, bound=MAX_LENGTH, unit="m", names="[x, y]")
        f.number("initial_heading", ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")
        f.vector("final_position", 2, bound=MAX_LENGTH, unit="m", names="[x, y] or null")
        f.number("final_heading", ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")
        f.number("intercept_time", gt=0, le=MAX_TIME, unit="s")
        f.number("intercept_heading", ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")
        f.number("initial_gamma", ge=-MAX_TIME, le=MAX_TIME, unit="s")
        offset = self.initial_pose_offset
        f.require(len(offset) == 3, "initial_pose_offset", f"must be [dx, dy, dpsi], got {offset}")
        for i, bound, unit in ((0, MAX_LENGTH, "m"), (1, MAX_LENGTH, "m"), (2, MAX_ANGLE, "rad")):
            f.number("initial_pose_offset", ge=-bound, le=bound, unit=unit, index=i)


@dataclasses.dataclass
class VehicleLimits:
    """The Dubins car's physical limits, the same for every vehicle."""

    v_min: float = 1.0
    """Minimum airspeed [m/s], > 0."""

    v_max: float = 3.0
    """Maximum airspeed [m/s], > v_min."""

    omega_max: float = 0.5
    """Maximum turn rate |ω| [rad/s], > 0."""

    def validate(self, f: Fields) -> None:
        f.number("v_min", gt=0, le=MAX_SPEED, unit="m/s")
        f.number("v_max", le=MAX_SPEED, unit="m/s")
        f.require(self.v_max > self.v_min, "v_max", f"must be > limits.v_min ({self.v_min} "
                  f"m/s), got {self.v_max}")
        f.number("omega_max", gt=0, le=MAX_TURN_RATE, unit="rad/s")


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


@dataclasses.dataclass
class GraphEpoch:
    """One graph of a switching schedule, in force for ``duration`` seconds."""

    duration: float = 1.0
    """How long the graph is in force [s], > 0."""

    edges: list[list[str]] = dataclasses.field(default_factory=list)
    """Undirected links as pairs of vehicle names."""

    def validate(self, f: Fields) -> None:
        f.number("duration", ge=MIN_DURATION, le=MAX_TIME, unit="s")
        for e, edge in enumerate(self.edges):
            f.require(len(edge) == 2 and edge[0] != edge[1], "edges", "an edge is a pair of "
                      f"two different vehicle names, got {edge}", index=e)


@dataclasses.dataclass
class DelayConfig:
    """The communication delay of every message (beyond the paper's assumption 2): a message
    sent at update t_k reaches its neighbour at t_k + τ_k and is used from then on.

    Either a constant delay, ``{seconds: τ}`` (τ_k = τ), or a bounded random one, ``{max:
    τ_max, distribution: uniform}``: each message (update k, receiver i, sender j) has its own
    τ_k,ij in [0, τ_max], drawn from the seeded stream ``default_rng([seed, 3, block])``
    (:data:`drake_mon.systems.delivery.DELAY_STREAM`; the network's links use stream 2, the
    sensors 10 + ℓ, so no other draw changes) and taken on the receive grid of period
    δ = h/q ≤ 10 ms (h the network period): τ_k,ij = δ·⌊τ̃/δ⌋, τ̃ from the distribution. A
    receiver uses the freshest message that has arrived from each sender (an older one
    arriving later is ignored). Sampled delivery: a message per update, dead-reckoned from
    its stamp t_k; continuous: a message per δ-sample s with its own delay τ_s, which gives
    γ_j(t − τ_s) (dead-reckoned from s) until a fresher sample arrives."""

    seconds: float = 0.0
    """The constant delay τ [s], ≥ 0 (0, the default, is the paper's network)."""

    max: Optional[float] = None
    """The bound τ_max [s] of a random delay per message (unset: the constant ``seconds``);
    0 ≤ τ_max ≤ 10 s, not together with ``seconds``."""

    distribution: Optional[str] = None
    """The distribution of a random delay on [0, τ_max]: "uniform" (the default when ``max``
    is given), or "exponential" (of mean ``mean`` before truncation, truncated at τ_max:
    most messages fast, a tail of slow ones); only with ``max``."""

    mean: Optional[float] = None
    """[s] The exponential distribution's mean 1/λ before truncation (> 0, ≤ 10 s); only, and
    required, with distribution "exponential"."""

    def validate(self, f: Fields) -> None:
        f.number("seconds", ge=0, le=MAX_DELAY, unit="s")
        f.number("max", ge=0, le=MAX_DELAY, unit="s")
        f.number("mean", gt=0, le=MAX_DELAY, unit="s")
        if self.max is None:
            f.require(self.distribution is None, "distribution",
                      "a distribution needs max (the bound of the random delay), got "
                      f"{self.distribution!r} without it")
            f.require(self.mean is None, "mean", "a mean needs max and distribution "
                      f"exponential, got {self.mean} without them")
            return
        f.require(self.seconds == 0, "max", "give either seconds (a constant delay) or max "
                  f"(a random one), not both: got seconds {self.seconds} and max {self.max}")
        if self.distribution is not None:
            f.one_of("distribution", DELAY_DISTRIBUTIONS)
        exponential = self.law == "exponential"
        f.require(exponential == (self.mean is not None), "mean",
                  "the exponential distribution needs its mean (and only it has one), got "
                  f"distribution {self.law!r} with mean {self.mean}")

    @property
    def random(self) -> bool:
        """A random delay per message (``max`` given)."""
        return self.max is not None

    @property
    def bound(self) -> float:
        """The largest delay of any message [s]."""
        return float(self.max if self.max is not None else self.seconds)

    @property
    def law(self) -> str:
        """The random delay's distribution ("uniform" unless given)."""
        return self.distribution or "uniform"


@dataclasses.dataclass
class NetworkConfig:
    """The communication network: a switching topology times independent packet dropouts."""

    rate: float = 10.0
    """Communication rate [Hz]: links are redrawn and messages exchanged at this rate."""

    topology: str = "schedule"
    """"schedule" (the graphs of ``schedule``, repeated periodically) or "random" (each pair
    linked independently with ``edge_probability`` at each update)."""

    schedule: list[GraphEpoch] = dataclasses.field(default_factory=list)
    """The graph schedule for topology "schedule"; empty means the complete graph."""

    edge_probability: float = 0.5
    """Link probability of the random graph process, in [0, 1]."""

    dropout_probability: float = 0.0
    """Probability that a link of the topology loses its message at an update, in [0, 1)."""

    delivery: str = "sampled"
    """What a working link delivers: "sampled" (default) — at each update the neighbour's
    (γ_j, γ̇_j) of that instant, dead-reckoned in between; "continuous" — the neighbour's
    current γ_j while the link is up (Eq. 13/14 exactly, L(t) constant between updates)."""

    delay: DelayConfig = dataclasses.field(default_factory=DelayConfig)
    """The communication delay (``{seconds: τ}``, or ``{max: τ_max, distribution: uniform}``
    for a random delay per message); none by default (the paper's assumption 2). Sampled:
    the message of t_k (stamped t_k) is used from t_k + τ on, dead-reckoned as without delay;
    continuous: the neighbour's γ_j(t − τ)."""

    def validate(self, f: Fields) -> None:
        f.number("rate", gt=0, le=MAX_RATE, unit="Hz")
        f.one_of("topology", ("schedule", "random"))
        f.number("edge_probability", ge=0, le=1)
        f.number("dropout_probability", ge=0, lt=1)
        f.one_of("delivery", ("sampled", "continuous"))


@dataclasses.dataclass
class CoordinationConfig:
    """Time coordination (Eq. 13/14), the pace law (Eq. 23) and their bounds (4), (5), (17), (18)."""

    a: float = 1.75
    """Coupling gain a of Eq. 13 [1/s²]."""

    b: float = 4.25
    """Damping gain b of Eq. 13 [1/s]."""

    k: float = 0.6
    """Integral gain k of the followers' χ_I in Eq. 13 [1/s²]."""

    kp: float = 0.5
    """Proportional gain of the pace law Eq. 23 (stabilizing sign, see PacePI) [1/s]."""

    ki: float = 0.05
    """Integral gain of the pace law Eq. 23 [1/s²]."""

    gamma_dot_max: float = 0.3
    """γ̇_i,max of (4): 1 − γ̇_i,max ≤ γ̇_i ≤ 1 + γ̇_i,max, in (0, 1)."""

    gamma_ddot_max: float = 0.1
    """γ̈_i,max of (5) [1/s]."""

    gamma_dot_d_max: float = 0.25
    """γ̇_d,max of (17); PacePI saturates γ̇_d to 1 ± γ̇_d,max."""

    gamma_ddot_d_max: float = 0.1
    """γ̈_d,max of (18) [1/s]."""

    pace_law: str = "paper"
    """What the leaders fly (drake_mon.systems.pace): "paper" — Eq. 23's output, which jumps
    at every sensor sample (so (18) fails); "rate_limited" — Eq. 23's output through a
    first-order filter whose rate is clipped to γ̈_d,max, so (17) and (18) hold by
    construction; "feedforward" — the same filter on r̂ + k_p e + k_i I, the target's
    estimated rate (through the warp) fed forward in place of Eq. 23's 1."""

    pace_bandwidth: float = 2.0
    """ω of the rate-limited pace law [1/s] (its filter's bandwidth; ignored by "paper")."""

    def validate(self, f: Fields) -> None:
        for name in ("a", "b", "k", "kp", "ki", "gamma_ddot_max", "gamma_ddot_d_max",
                     "pace_bandwidth"):
            f.number(name, gt=0, le=MAX_GAIN)
        f.one_of("pace_law", ("paper", "rate_limited", "feedforward"))
        f.number("gamma_dot_max", gt=0, lt=1)
        f.number("gamma_dot_d_max", gt=0, lt=1)


@dataclasses.dataclass
class TrackerConfig:
    """Virtual target tracking (Problem 2), Kanayama et al. (1990) gains."""

    k_x: float = 0.5
    """Along-track gain K_x [1/s]."""

    k_y: float = 0.05
    """Cross-track gain K_y [1/m²]."""

    k_theta: float = 0.6
    """Heading gain K_θ [1/m]."""

    def validate(self, f: Fields) -> None:
        for name in ("k_x", "k_y", "k_theta"):
            f.number(name, gt=0, le=MAX_GAIN)


TRIGGERS = ("window", "coordination")
"""The replanner's triggers (:mod:`drake_mon.mission.replanning`)."""


@dataclasses.dataclass
class MonitoringConfig:
    """Continuous monitoring over an open horizon: repeated intercepts and online replanning
    (:mod:`drake_mon.mission.replanning`). Times are virtual times of the target (its nominal clock,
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
    :mod:`drake_mon.mission.prediction`) [clock s]. 4 s: a stop ramped over 4 s reads 0.94 of
    the old rate 2.5 s into the ramp and 0.04 2.5 s after it (the α-β rate r̂ at θ = 0.95:
    0.92 and 0.34), and at the generator's σ = 0.05 m one leader's σ_r is 0.007."""

    drift_sigmas: float = 3.0
    """The drift trigger absorbs, beyond max(``drift``, ``drift_share`` × γ̇_d,max × the time
    to go), this many standard errors of the predicted arrival (time to go × σ_r / r²) [–]:
    a rate that the sensor noise alone could explain does not replan (3: a false trigger at
    well under 1 % of the checks of a steady target)."""

    miss_share: Optional[float] = None
    """Coordination trigger in metres (``predicted_miss``): replan when some vehicle's
    predicted miss at its next intercept — |timing error| × target.nominal_speed, the timing
    error the estimated target time at the vehicle's planned arrival against the intercept's
    (the estimate: the Kalman filter's with ``target.estimator: kalman``, else the leaders'
    samples and the ``rate_window`` fit), plus ``miss_sigmas`` standard deviations of it, plus
    the vehicle's tracking error now — exceeds this share of ``planner.epsilon`` [–] (at
    least ``holdoff`` after the last switch; :func:`drake_mon.mission.prediction.predicted_miss`).
    It also makes a stop a hold: once the estimated rate is within ``miss_sigmas`` σ of 0
    one ``stop`` replan plans the window at ``min_rate`` and no coordination trigger fires
    until the rate is above 2 ``miss_sigmas`` σ (a ``moved`` replan). None (the default): off,
    the shipped scenarios fly ``gamma_error`` and ``drift`` as before; 0.5 is the value
    measured in benchmarks/RESULTS.md (issue 32): half of ε for the timing error, the other
    half left to what the plan and the tracking do between two checks."""

    miss_sigmas: float = 3.0
    """Standard deviations of the estimated target time at the arrival that the
    ``predicted_miss`` trigger adds to the timing error, and of the rate within which the
    target counts as stopped [–] (3: a steady target's noise alone triggers at well under
    1 % of the checks)."""

    check_period: float = 0.1
    """Period of the replanner's checks [clock s] (its one Python callback, ~0.2 ms each;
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
    one that creeps at this rate) [–]. 0.4 (issue 20; it was 0.75): a target slowed to
    50 % was planned for at 0.75 and left coordination (pace ≥ 1 − γ̇_d,max) short, with a
    saturation replan every few seconds at the same clamped rate; lower still makes the
    windows of a stop long for ``max_segments``."""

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
    (:func:`drake_mon.mission.replanning.solve_window`). ``skip_after_failure`` then applies only
    when the relaxed window fails too."""

    reassign: bool = True
    """The fleet, not the vehicle, watches the target: an intercept of a replan's window that
    its vehicle cannot make (sooner than it can get there at best) goes to a free vehicle
    that can, and the rotation shifts from then on (each following intercept to the next
    vehicle in order; :func:`drake_mon.mission.replanning.assign`), logged as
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


@dataclasses.dataclass
class Scenario:
    """A whole mission."""

    name: str = "mission"
    description: str = ""

    t_f: float = 150.0
    """Mission duration t_f of Problem 1 [s]."""

    delta: float = 50.0
    """Δ of Eq. 2: vehicle i (1-based) flies over the target at t = iΔ [s]."""

    d_safe: float = 1.5
    """Minimum inter-vehicle distance of Eq. 1 [m]."""

    random_seed: int = 0
    """Seed of every random draw of a run: θ_i, sensor noise, network."""

    vehicles: list[VehicleConfig] = dataclasses.field(default_factory=list)
    limits: VehicleLimits = dataclasses.field(default_factory=VehicleLimits)
    target: TargetConfig = dataclasses.field(default_factory=TargetConfig)
    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)
    network: NetworkConfig = dataclasses.field(default_factory=NetworkConfig)
    coordination: CoordinationConfig = dataclasses.field(default_factory=CoordinationConfig)
    tracker: TrackerConfig = dataclasses.field(default_factory=TrackerConfig)

    simulator: SimulatorConfig = dataclasses.field(
        default_factory=lambda: SimulatorConfig(
            integration_scheme="runge_kutta3", max_step_size=0.1, accuracy=1e-4))
    """Drake's simulator and integrator settings."""

    t_final: Optional[float] = None
    """Simulated duration [s]: the run ends at t_final whether or not every intercept has
    been reached by then. None (default): the horizon follows the virtual time — at least
    t_f, then on until every vehicle's virtual time has passed its intercept by Δ/4, at most
    :func:`drake_mon.scenario.horizon.longest` (see :mod:`drake_mon.mission.horizon`)."""

    log_rate: float = 20.0
    """Rate of the mission log [Hz], ≥ 20."""

    monitoring: Optional[MonitoringConfig] = None
    """Continuous monitoring with repeated intercepts and online replanning; None (default):
    the paper's single plan on [0, t_f]."""

    faults: list[FaultConfig] = dataclasses.field(default_factory=list)
    """Events of the run (beyond the paper): a vehicle lost, a sensor or a radio lost, each
    at a clock time (:mod:`drake_mon.scenario.faults`); none by default."""

    wind: Optional[WindConfig] = None
    """A steady wind with gusts (:mod:`drake_mon.scenario.flight`); None (default): still air."""

    vehicle_model: str = "dubins"
    """"dubins" (the paper's model) or "fixed_wing" (bank-angle and airspeed dynamics,
    :mod:`drake_mon.systems.fixed_wing`)."""

    fixed_wing: FixedWingConfig = dataclasses.field(default_factory=FixedWingConfig)
    """The fixed-wing model's parameters (read with ``vehicle_model: fixed_wing``)."""

    def validate(self, f: Fields) -> None:
        f.text("name")
        f.number("t_f", gt=0, le=MAX_TIME, unit="s")
        f.number("delta", gt=0, le=MAX_TIME, unit="s")
        f.number("d_safe", ge=0, le=MAX_LENGTH, unit="m")
        f.integer("random_seed", ge=0, le=MAX_SEED)
        f.number("t_final", gt=0, le=MAX_TIME, unit="s")
        f.number("log_rate", ge=20, le=MAX_RATE, unit="Hz")
        self._validate_fleet(f)
        self._validate_monitoring(f)
        self._validate_horizon(f)
        _validate_simulator(f.at("simulator"), self.longest_duration(), self._duration_text)
        self._validate_sizes(f)
        self._validate_monitoring_sizes(f)
        validate_faults(f, self, self.longest_duration())
        validate_flight(self, f)

    def _validate_monitoring(self, f: Fields) -> None:
        """The monitoring section against the rest of the scenario."""
        m = self.monitoring
        if m is None:
            return
        g = f.at("monitoring")
        g.require(m.until >= self.t_f, "until", f"must be ≥ t_f = {fmt(self.t_f)} s (the first "
                  f"plan's window), got {m.until}")
        last = max(self.intercept_times())
        period = self.monitoring_period()
        g.require(tolerance.ge(period, last - min(self.intercept_times())), "period",
                  "must be ≥ the "
                  f"spread of the first intercepts ({fmt(last - min(self.intercept_times()))} "
                  f"s) so that each window holds one intercept per vehicle, got {period}")
        g.require(m.max_rate > m.min_rate, "max_rate", f"must be > monitoring.min_rate "
                  f"({m.min_rate}), got {m.max_rate}")
        g.require(tolerance.le(period / m.min_rate, MAX_TIME), "min_rate",
                  lambda: f"a target planned at this rate stretches a window of one period "
                  f"({fmt(period)} s) to {period / m.min_rate:.3g} clock s (at most "
                  f"{fmt(MAX_TIME)} s): must be ≥ {period / MAX_TIME:.3g}, got {m.min_rate}")
        if m.drift is not None:
            shortest = MIN_FIT_SENSOR_PERIODS / self.target.sensor_rate
            g.require(tolerance.ge(m.rate_window, shortest), "rate_window",
                      lambda: f"must be ≥ {MIN_FIT_SENSOR_PERIODS} sensor periods "
                      f"({fmt(shortest)} s at target.sensor_rate = "
                      f"{fmt(self.target.sensor_rate)} Hz): a shorter window holds one sample "
                      f"time and the drift trigger's rate fit has no slope, got {m.rate_window}")
        g.require(m.lead < self.t_f, "lead", f"must be < t_f = {fmt(self.t_f)} s (the first "
                  f"window would be replanned at once), got {m.lead}")
        if m.replan:
            g.require(len(m.triggers) >= 1, "triggers", "needs at least one trigger when "
                      "monitoring.replan is true, got none")
        if m.max_duration is not None:
            g.require(m.max_duration >= self.t_f, "max_duration", f"must be ≥ t_f = "
                      f"{fmt(self.t_f)} s, got {m.max_duration}")

    def _validate_monitoring_sizes(self, f: Fields) -> None:
        """The work a monitoring section asks for, counted from its fields before anything
        is scheduled: intercepts (replan windows) and the replanner's checks."""
        m = self.monitoring
        if m is None:
            return
        g = f.at("monitoring")
        period = self.monitoring_period()
        count = sum((m.until - T) / period + 1 for T in self.intercept_times())
        g.require(count <= MAX_INTERCEPTS, "period" if m.period is not None else "until",
                  lambda: f"would schedule {count:.3g} intercepts ({self.n} vehicles every "
                  f"{fmt(period)} s up to until = {fmt(m.until)} s; at most "
                  f"{fmt(MAX_INTERCEPTS)}), got {m.period if m.period is not None else m.until}")
        d = self.longest_duration()
        checks = d / m.check_period
        g.require(tolerance.le(checks, MAX_EVENTS), "check_period",
                  lambda: f"would check {checks:.3g} times in "
                  f"{d:.4g} s (at most {fmt(MAX_EVENTS)}), got {m.check_period}")
        if m.drift is not None:
            kept = len(self.leaders) * (m.rate_window * self.target.sensor_rate + 1)
            g.require(tolerance.le(checks * kept, MAX_FIT_VALUES), "rate_window",
                      lambda: f"the drift trigger's rate fit would read {kept:.3g} samples "
                      f"at each of {checks:.3g} checks, {checks * kept:.3g} in all (at most "
                      f"{fmt(MAX_FIT_VALUES)}): lower rate_window, check_period's count or "
                      f"target.sensor_rate, got {m.rate_window}")
        g.require(m.check_period <= m.lead, "check_period",
                  lambda: f"must be ≤ monitoring.lead = "
                  f"{fmt(m.lead)} s (the window trigger needs a check within its lead; a "
                  f"longer period may never check before a window runs out), got "
                  f"{m.check_period}")

    def monitoring_period(self) -> float:
        """The monitoring section's intercept period [s] (nΔ unless given)."""
        m = self.monitoring
        return float(m.period) if m is not None and m.period is not None else \
            self.n * float(self.delta)

    def monitoring_duration(self) -> float:
        """The longest run of a monitoring mission [clock s] (``monitoring.max_duration``)."""
        m = self.monitoring
        if m.max_duration is not None:
            return float(m.max_duration)
        return (float(m.until) + 0.25 * float(self.delta)) / slowest_pace(self)

    def _duration_field(self) -> str:
        return "t_f" if self.t_final is None else "t_final"

    def _validate_horizon(self, f: Fields) -> None:
        """Without t_final, the longest default run (drake_mon.scenario.horizon) must be a duration."""
        if self.t_final is not None or self.monitoring is not None:
            return
        d = longest(self)
        f.require(tolerance.le(d, MAX_TIME), "t_final",
                  lambda: f"must be given: the longest default run, until "
                  f"every intercept is passed at the slowest pace (4) and (17) allow "
                  f"({slowest_pace(self):.3g}), would be {d:.3g} s (at most {fmt(MAX_TIME)} s), "
                  "got None")

    def _duration_text(self) -> str:
        """The longest run in words, for the messages of the size rules."""
        d = self.longest_duration()
        if self.t_final is not None:
            return f"t_final = {fmt(d)} s"
        return (f"the longest default run (t_f = {fmt(self.t_f)} s, on until every intercept "
                f"is passed; see drake_mon.mission.horizon) = {d:.4g} s")

    def _validate_fleet(self, f: Fields) -> None:
        """The vehicles together: count, unique names, leaders, intercept times, edges."""
        n, names = self.n, self.names
        f.require(n >= 2, "vehicles", f"needs at least 2 vehicles, got {n}")
        for i, v in enumerate(self.vehicles):
            f.at("vehicles", i).require(names.count(v.name) == 1, "name",
                                        f"names must be unique, got {v.name!r} twice")
        n_l = len(self.leaders)
        f.require(n_l >= 1, "vehicles", "needs at least one leader (leader: true), got none")
        f.require(n_l < n, "vehicles",
                  f"needs n_l < n (Problem 3), got {n_l} leaders among {n} vehicles")
        for i, t in enumerate(self.intercept_times()):
            v = f.at("vehicles", i)
            v.require(0 < t <= self.t_f, "intercept_time",
                      f"intercept at t = {t} s lies outside (0, t_f = {self.t_f} s]")
            if t == self.t_f:
                v.require(self.vehicles[i].final_position is None, "final_position",
                          "must be null when the vehicle intercepts the target at t_f, got "
                          f"{self.vehicles[i].final_position}")
        known = set(names)
        for j, epoch in enumerate(self.network.schedule):
            for e, edge in enumerate(epoch.edges):
                for name in edge:
                    f.at("network").at("schedule", j).require(
                        name in known, "edges", f"names no vehicle ({', '.join(names)}), got "
                        f"{name!r}", index=e)

    def _validate_sizes(self, f: Fields) -> None:
        """The work a run asks for: sampled events, log and graph history, planner size."""
        d, n = self.longest_duration(), self.n
        field, text = self._duration_field(), self._duration_text  # messages built on failure
        samples = d * self.log_rate
        f.require(tolerance.le(samples, MAX_EVENTS) and tolerance.le(samples * n,
                                                                     MAX_LOG_VALUES), field,
                  lambda: f"the log would hold {samples:.3g} samples × {n} vehicles in "
                  f"{text()} (at "
                  f"most {fmt(MAX_EVENTS)} samples and {fmt(MAX_LOG_VALUES)} samples × "
                  f"vehicles); lower {field} or log_rate, got {getattr(self, field)}")
        sensor, n_l = d * self.target.sensor_rate, max(1, len(self.leaders))
        f.at("target").require(tolerance.le(sensor * n_l, MAX_EVENTS), "sensor_rate",
                               lambda: f"{sensor:.3g} sensor samples × {n_l} leaders in "
                               f"{text()} (at most {fmt(MAX_EVENTS)} samples of all the "
                               f"leaders' sensors), got {self.target.sensor_rate}")
        updates = d * self.network.rate
        f.at("network").require(
            tolerance.le(updates, MAX_EVENTS) and tolerance.le(updates * n * n,
                                                               MAX_GRAPH_VALUES), "rate",
            lambda: f"{updates:.3g} network updates of {n} vehicles in {text()} (at most "
            f"{fmt(MAX_EVENTS)} updates and {fmt(MAX_GRAPH_VALUES)} updates × n²), got "
            f"{self.network.rate}")
        delay = self.network.delay
        work, factors = self.delay_work()
        f.at("network").at("delay").require(
            tolerance.le(work, MAX_DELAY_WORK), "max" if delay.random else "seconds",
            lambda: f"the delayed network would cost {work:.3g} value operations over "
            f"{text()}: {factors} (at most {fmt(MAX_DELAY_WORK)}); lower the product, got "
            f"{delay.bound}")
        if delay.random:
            q = receive_grid(1.0 / self.network.rate)
            ticks = updates * q
            continuous = self.network.delivery == "continuous"
            messages, entries = (ticks, 2) if continuous else (updates, 1)
            slots = tolerance.ceil_count(delay.max * self.network.rate
                                         * (q if continuous else 1), 1.0) + 1
            values = 2 * messages * entries * n * (n - 1)
            product = 2 * n * (n - 1) * 2 * n * slots
            f.at("network").at("delay").require(
                ticks <= MAX_EVENTS and values <= MAX_SELECTION_VALUES
                and product <= MAX_SELECTION_PRODUCT, "max",
                lambda: f"a random delay of {n} vehicles over {text()} would replay "
                f"{values:.3g} selection values on {ticks:.3g} receive ticks with a "
                f"{product:.3g}-entry selection (at most {fmt(MAX_SELECTION_VALUES)} values, "
                f"{fmt(MAX_EVENTS)} ticks, {fmt(MAX_SELECTION_PRODUCT)} entries); lower max, "
                f"the network rate or the fleet, got {delay.max}")
        p = self.planner
        variables = n * p.segments * (p.degree + 1) * 2
        f.at("planner").require(variables <= MAX_PLANNER_VARIABLES, "segments",
                                lambda: f"Problem 1 would have {variables} variables "
                                f"n·S·(N+1)·2 "
                                f"(at most {fmt(MAX_PLANNER_VARIABLES)}), got {p.segments}")

    def delay_work(self) -> tuple:
        """(work, factors): the value operations a delayed network costs the longest run
        (:data:`MAX_DELAY_WORK`) and the product in words, naming the fields of its
        factors; (0, "") without a delay."""

        net, n = self.network, self.n
        delay, h = net.delay, 1.0 / net.rate
        if delay.bound == 0:
            return 0.0, ""
        q = receive_grid(h)
        ticks = self.longest_duration() * net.rate * q  # receive ticks δ = h/q
        continuous = net.delivery == "continuous"
        if delay.random:
            slots = tolerance.ceil_count(delay.bound, h / q if continuous else h) + 1
            entries = 2 * n * (n - 1) * 2 * n * slots
            return ticks * entries, (
                f"{ticks:.3g} receive ticks (network.rate × q = {q} × the run's duration) × a "
                f"{entries:.3g}-entry selection (2n(n − 1) × 2n(M + 1), n = {n} vehicles, "
                f"M + 1 = {slots} messages kept: network.delay.max × network.rate"
                f"{' × q' if continuous else ''})")
        period = h / q if continuous else h
        ticks = ticks if continuous else ticks / q
        slots = tolerance.floor_count(delay.bound, period) + 1
        size = 3 * n + 1
        clock = f"sample ticks (network.rate × q = {q}" if continuous else \
            "updates (network.rate"
        return ticks * slots * size, (
            f"{ticks:.3g} {clock} × the run's duration) × a delay line of {slots} messages "
            f"(network.delay.seconds × network.rate{' × q' if continuous else ''}) × {size} "
            f"values (3n + 1, n = {n} vehicles)")

    # ----- derived quantities -----
    @property
    def n(self) -> int:
        return len(self.vehicles)

    @property
    def leaders(self) -> list[int]:
        """0-based indices of the leaders."""
        return [i for i, v in enumerate(self.vehicles) if v.leader]

    @property
    def followers(self) -> list[int]:
        return [i for i, v in enumerate(self.vehicles) if not v.leader]

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.vehicles]

    def intercept_times(self) -> list[float]:
        """t at which vehicle i flies over the target: its ``intercept_time`` or (i+1)Δ, t_f
        when within :data:`~drake_mon.util.tolerance.REL_TOL` of it (6 × 26.6 s is
        159.60000000000002 s, meant as t_f = 159.6 s)."""
        return [tolerance.snap(v.intercept_time if v.intercept_time is not None
                               else (i + 1) * self.delta, self.t_f)
                for i, v in enumerate(self.vehicles)]

    def duration(self) -> float:
        """t_final when given, else t_f [s]: how long a run lasts at least (a default run
        may go on past t_f, up to :meth:`longest_duration`)."""
        return self.t_f if self.t_final is None else self.t_final

    def longest_duration(self) -> float:
        """The longest a run lasts [s]: t_final when given, else
        :func:`drake_mon.scenario.horizon.longest` (the bounds on the work of a run use it)."""
        if self.t_final is not None:
            return self.t_final
        if self.monitoring is not None:
            return self.monitoring_duration()
        return longest(self)

    def intercept_headings(self) -> list[float]:
        """θ_i [rad]: each vehicle's ``intercept_heading``, or a uniform draw on [−π, π) from
        ``numpy.random.default_rng([random_seed, 1])`` (the paper's random approach angle)."""
        draws = np.random.default_rng([self.random_seed, 1]).uniform(-math.pi, math.pi, self.n)
        return [v.intercept_heading if v.intercept_heading is not None else float(draws[i])
                for i, v in enumerate(self.vehicles)]


def _validate_simulator(f: Fields, duration: float, duration_text) -> None:
    """Drake's SimulatorConfig (its rules live here: it is a C++ struct); ``duration_text()``
    says the run's duration in words (called only for a message)."""
    sim = f.obj
    f.require(sim.integration_scheme != "cenic", "integration_scheme", "cenic integrates a "
              "MultibodyPlant and the mission diagram has none, got 'cenic'")
    f.one_of("integration_scheme", tuple(s for s in GetIntegrationSchemes() if s != "cenic"))
    f.number("max_step_size", gt=0, le=MAX_TIME, unit="s")
    shortest = duration / MAX_STEPS
    f.require(tolerance.ge(sim.max_step_size, shortest), "max_step_size",
              lambda: f"must be ≥ {shortest:.3g} s (at most {fmt(MAX_STEPS)} steps in "
              f"{duration_text()}), got {sim.max_step_size}")
    f.number("accuracy", ge=MIN_ACCURACY, le=1)
    f.require(sim.start_time == 0, "start_time",
              f"must be 0 (a mission starts at t = 0), got {sim.start_time}")
    f.number("target_realtime_rate", ge=0)
    rate = sim.target_realtime_rate
    f.require(rate == 0 or tolerance.le(duration / rate, MAX_REALTIME_SECONDS),
              "target_realtime_rate",
              lambda: f"would pace {duration_text()} to "
              f"{duration / rate if rate else 0:.3g} s of wall "
              f"time (at most {MAX_REALTIME_SECONDS:g} s; 0 runs as fast as possible), "
              f"got {rate}")


def load_scenario(path) -> Scenario:
    """Reads a scenario YAML file; raises FileFormatError for a file that is not one and
    ScenarioError naming the field for ill-typed, unknown or invalid fields."""
    scenario = typed_yaml.load_typed(Scenario, path=path, what="scenario")
    validate_scenario(scenario)
    return scenario


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parses and validates scenario YAML text."""
    scenario = typed_yaml.load_typed(Scenario, text=text, where=source, what="scenario")
    validate_scenario(scenario)
    return scenario


def scenario_to_dict(scenario: Scenario) -> dict:
    """The scenario as plain data (for JSON sidecars and worker processes)."""
    out = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if isinstance(value, SimulatorConfig):
            names = [getattr(k, "name", k) for k in SimulatorConfig.__fields__]
            value = {k: getattr(value, k) for k in names if k != "publish_every_time_step"}
        elif dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        elif isinstance(value, list):
            value = [dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v for v in value]
        if f.name in _FLIGHT_DEFAULTS and value == _FLIGHT_DEFAULTS[f.name]():
            continue  # the flight sections at their defaults: the paper's data, unchanged
        out[f.name] = value
    return out


_FLIGHT_DEFAULTS = {"wind": lambda: None, "vehicle_model": lambda: "dubins",
                    "fixed_wing": lambda: dataclasses.asdict(FixedWingConfig())}
"""The flight fields (drake_mon.scenario.flight) that :func:`scenario_to_dict` leaves out at
their defaults, so that a still-air Dubins scenario's data (sidecars, campaign fingerprints,
diagram shape keys) is what it was before they existed."""


def scenario_from_dict(data: dict) -> Scenario:
    """Inverse of :func:`scenario_to_dict` (validated)."""
    from pydrake.common.yaml import yaml_dump
    return parse_scenario(yaml_dump(data), source="<dict>")


def validate_scenario(s: Scenario) -> None:
    """Checks every field; raises ScenarioError naming the first one at fault."""
    validate(s)
