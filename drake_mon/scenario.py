"""Typed mission scenarios: dataclasses read from YAML with ``yaml_load_typed``, and validation.

A scenario holds everything a mission needs: the target's path and its true (unknown to the
UAVs) speed profile, the fleet with its limits, the planner's options (Problem 1), the network,
the coordination gains (Eq. 13/14), the leaders' pace law (Eq. 23), the tracker (Problem 2) and
the simulator. It follows the pattern of Drake's ``examples/hardware_sim``: one dataclass tree,
loaded by :func:`load_scenario` with unknown keys as errors, then checked by
:func:`validate_scenario`, which raises :class:`~drake_mon.errors.ScenarioError` naming the
field at fault.

Units: metres, seconds, radians throughout. Vehicle indices in arrays are 0-based in the order
of ``vehicles``; the YAML refers to vehicles by ``name``.
"""

import dataclasses
import math
import typing
from pathlib import Path

import numpy as np

from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from drake_mon.errors import ScenarioError

Optional = typing.Optional


@dataclasses.dataclass
class PathSegment:
    """One piece of the target's planar path: a straight line (curvature 0) or a circular arc."""

    length: float = 10.0
    """Arc length of the piece [m], > 0."""

    curvature: float = 0.0
    """Signed curvature [1/m]; positive turns left (counter-clockwise)."""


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


@dataclasses.dataclass
class SpeedChange:
    """A change of the target's true speed: a smooth (C¹, smoothstep) ramp to a new speed."""

    time: float = 70.0
    """Clock time at which the ramp starts [s]."""

    speed: float = 1.0
    """Speed at the end of the ramp [m/s], > 0."""

    ramp: float = 5.0
    """Duration of the ramp [s], > 0."""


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


@dataclasses.dataclass
class VehicleConfig:
    """One UAV: its boundary conditions for Problem 1 and its initial state online."""

    name: str = "uav"
    """Unique name; the network's edges refer to vehicles by it."""

    leader: bool = False
    """Whether the vehicle sees the target (runs Eq. 23) — a leader of Eq. 13."""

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


@dataclasses.dataclass
class VehicleLimits:
    """The Dubins car's physical limits, the same for every vehicle."""

    v_min: float = 1.0
    """Minimum airspeed [m/s], > 0."""

    v_max: float = 3.0
    """Maximum airspeed [m/s], > v_min."""

    omega_max: float = 0.5
    """Maximum turn rate |ω| [rad/s], > 0."""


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
    """"sqp" (default: exact-Hessian SQP on Drake's Clarabel), "ipopt" or "snopt" (Drake's
    IpoptSolver and SnoptSolver, both quasi-Newton); see ``drake_mon.planning.planner``."""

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
    """IPOPT's ``limited_memory_max_history``: quasi-Newton pairs kept (Drake gives IPOPT no
    Hessian), ≥ 1."""

    dense_samples: int = 20000
    """Samples per vehicle of the after-solve check of every constraint, ≥ 10⁴."""


@dataclasses.dataclass
class GraphEpoch:
    """One graph of a switching schedule, in force for ``duration`` seconds."""

    duration: float = 1.0
    """How long the graph is in force [s], > 0."""

    edges: list[list[str]] = dataclasses.field(default_factory=list)
    """Undirected links as pairs of vehicle names."""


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


@dataclasses.dataclass
class TrackerConfig:
    """Virtual target tracking (Problem 2), Kanayama et al. (1990) gains."""

    k_x: float = 0.5
    """Along-track gain K_x [1/s]."""

    k_y: float = 0.05
    """Cross-track gain K_y [1/m²]."""

    k_theta: float = 0.6
    """Heading gain K_θ [1/m]."""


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
    """Simulated duration [s]; None means t_f."""

    log_rate: float = 20.0
    """Rate of the mission log [Hz], ≥ 20."""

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
        """t at which vehicle i flies over the target: its ``intercept_time`` or (i+1)Δ."""
        return [v.intercept_time if v.intercept_time is not None else (i + 1) * self.delta
                for i, v in enumerate(self.vehicles)]

    def duration(self) -> float:
        return self.t_f if self.t_final is None else self.t_final

    def intercept_headings(self) -> list[float]:
        """θ_i [rad]: each vehicle's ``intercept_heading``, or a uniform draw on [−π, π) from
        ``numpy.random.default_rng([random_seed, 1])`` (the paper's random approach angle)."""
        draws = np.random.default_rng([self.random_seed, 1]).uniform(-math.pi, math.pi, self.n)
        return [v.intercept_heading if v.intercept_heading is not None else float(draws[i])
                for i, v in enumerate(self.vehicles)]


def load_scenario(path) -> Scenario:
    """Reads a scenario YAML file; unknown keys and ill-typed values raise ScenarioError."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(str(path), "no such scenario file")
    return parse_scenario(path.read_text(), source=str(path))


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parses and validates scenario YAML text."""
    import yaml

    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except (RuntimeError, ValueError, TypeError, AssertionError, KeyError,
            yaml.YAMLError) as e:
        raise ScenarioError(source, f"invalid YAML for a scenario: {_one_line(e)}") from None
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
        out[f.name] = value
    return out


def scenario_from_dict(data: dict) -> Scenario:
    """Inverse of :func:`scenario_to_dict` (validated)."""
    from pydrake.common.yaml import yaml_dump
    return parse_scenario(yaml_dump(data), source="<dict>")


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split())


def _require(condition: bool, where: str, message: str):
    if not condition:
        raise ScenarioError(where, message)


def _finite(x) -> bool:
    return x is not None and math.isfinite(x)


def validate_scenario(s: Scenario) -> None:
    """Checks every field; raises ScenarioError naming the first one at fault."""
    _require(_finite(s.t_f) and s.t_f > 0, "t_f", f"must be > 0 s, got {s.t_f}")
    _require(_finite(s.delta) and s.delta > 0, "delta", f"must be > 0 s, got {s.delta}")
    _require(_finite(s.d_safe) and s.d_safe >= 0, "d_safe", f"must be ≥ 0 m, got {s.d_safe}")
    _require(s.random_seed >= 0, "random_seed", "must be ≥ 0")
    _require(s.t_final is None or (_finite(s.t_final) and s.t_final > 0), "t_final",
             "must be > 0 s")
    _require(_finite(s.log_rate) and s.log_rate >= 20, "log_rate", "must be ≥ 20 Hz")

    lim = s.limits
    _require(_finite(lim.v_min) and lim.v_min > 0, "limits.v_min",
             f"must be > 0 m/s, got {lim.v_min}")
    _require(_finite(lim.v_max) and lim.v_max > lim.v_min, "limits.v_max",
             f"must be > limits.v_min ({lim.v_min} m/s), got {lim.v_max}")
    _require(_finite(lim.omega_max) and lim.omega_max > 0, "limits.omega_max",
             f"must be > 0 rad/s, got {lim.omega_max}")

    c = s.coordination
    for name in ("a", "b", "k", "kp", "ki", "gamma_ddot_max", "gamma_ddot_d_max"):
        value = getattr(c, name)
        _require(_finite(value) and value > 0, f"coordination.{name}",
                 f"must be > 0, got {value}")
    _require(0 < c.gamma_dot_max < 1, "coordination.gamma_dot_max",
             f"must lie in (0, 1), got {c.gamma_dot_max}")
    _require(0 < c.gamma_dot_d_max < 1, "coordination.gamma_dot_d_max",
             f"must lie in (0, 1), got {c.gamma_dot_d_max}")

    tr = s.tracker
    for name in ("k_x", "k_y", "k_theta"):
        value = getattr(tr, name)
        _require(_finite(value) and value > 0, f"tracker.{name}", f"must be > 0, got {value}")

    _validate_target(s.target)
    _validate_vehicles(s)
    _validate_planner(s)
    _validate_network(s)


def _validate_target(t: TargetConfig) -> None:
    _require(len(t.path.start) == 2, "target.path.start", "must be [x, y]")
    _require(len(t.path.segments) >= 1, "target.path.segments", "needs at least one piece")
    for j, seg in enumerate(t.path.segments):
        _require(_finite(seg.length) and seg.length > 0, f"target.path.segments[{j}].length",
                 f"must be > 0 m, got {seg.length}")
        _require(_finite(seg.curvature), f"target.path.segments[{j}].curvature", "must be finite")
    _require(_finite(t.nominal_speed) and t.nominal_speed > 0, "target.nominal_speed",
             f"must be > 0 m/s, got {t.nominal_speed}")
    last = -math.inf
    for j, ch in enumerate(t.speed_changes):
        where = f"target.speed_changes[{j}]"
        _require(_finite(ch.speed) and ch.speed > 0, where + ".speed",
                 f"must be > 0 m/s, got {ch.speed}")
        _require(_finite(ch.ramp) and ch.ramp > 0, where + ".ramp", "must be > 0 s")
        _require(_finite(ch.time) and ch.time >= last, where + ".time",
                 "speed changes must be in time order and not overlap")
        last = ch.time + ch.ramp
    _require(_finite(t.sensor_noise) and t.sensor_noise >= 0, "target.sensor_noise",
             "must be ≥ 0 m")
    _require(_finite(t.sensor_rate) and t.sensor_rate > 0, "target.sensor_rate", "must be > 0 Hz")
    _require(0 <= t.sensor_smoothing < 1, "target.sensor_smoothing", "must lie in [0, 1)")


def _validate_vehicles(s: Scenario) -> None:
    _require(s.n >= 2, "vehicles", f"needs at least 2 vehicles, got {s.n}")
    names = s.names
    for i, v in enumerate(s.vehicles):
        where = f"vehicles[{i}]"
        _require(bool(v.name) and names.count(v.name) == 1, where + ".name",
                 f"names must be unique and non-empty, got {v.name!r}")
        _require(len(v.initial_position) == 2, where + ".initial_position", "must be [x, y]")
        _require(v.final_position is None or len(v.final_position) == 2,
                 where + ".final_position", "must be [x, y] or null")
        _require(len(v.initial_pose_offset) == 3, where + ".initial_pose_offset",
                 "must be [dx, dy, dpsi]")
        _require(_finite(v.initial_gamma), where + ".initial_gamma", "must be finite")
    n_l = len(s.leaders)
    _require(n_l >= 1, "vehicles", "needs at least one leader (leader: true)")
    _require(n_l < s.n, "vehicles",
             f"needs n_l < n (Problem 3): {n_l} leaders among {s.n} vehicles")
    for i, t in enumerate(s.intercept_times()):
        _require(_finite(t) and 0 < t <= s.t_f, f"vehicles[{i}].intercept_time",
                 f"intercept at t = {t} s lies outside (0, t_f = {s.t_f} s]")
        if t == s.t_f:
            v = s.vehicles[i]
            _require(v.final_position is None, f"vehicles[{i}].final_position",
                     "must be null when the vehicle intercepts the target at t_f")


def _validate_planner(s: Scenario) -> None:
    p = s.planner
    _require(p.degree >= 3, "planner.degree",
             f"N = {p.degree} is too small for the boundary conditions (position and heading "
             "at both ends of a segment need N ≥ 3)")
    _require(p.degree <= 20, "planner.degree", "N > 20 is numerically unsound; add segments")
    _require(p.segments >= 1, "planner.segments", "must be ≥ 1")
    _require(0 <= p.elevation <= 20, "planner.elevation", "must lie in [0, 20]")
    _require(_finite(p.epsilon) and p.epsilon >= 0, "planner.epsilon", "must be ≥ 0 m")
    _require(_finite(p.separation_margin) and p.separation_margin >= 0,
             "planner.separation_margin", "must be ≥ 0 m")
    _require(_finite(p.intercept_aim) and 0 < p.intercept_aim <= 1, "planner.intercept_aim",
             "must lie in (0, 1]")
    _require(_finite(p.intercept_weight) and p.intercept_weight >= 0,
             "planner.intercept_weight", "must be ≥ 0 1/s³")
    _require(p.solver in ("sqp", "ipopt", "snopt"), "planner.solver",
             f"must be 'sqp', 'ipopt' or 'snopt', got {p.solver!r}")
    _require(p.max_iterations >= 1, "planner.max_iterations", "must be ≥ 1")
    _require(_finite(p.tolerance) and p.tolerance > 0, "planner.tolerance", "must be > 0")
    _require(_finite(p.optimality_tolerance) and p.optimality_tolerance > 0,
             "planner.optimality_tolerance", "must be > 0")
    _require(p.ipopt_memory >= 1, "planner.ipopt_memory", "must be ≥ 1")
    _require(p.dense_samples >= 10000, "planner.dense_samples", "must be ≥ 10⁴")


def _validate_network(s: Scenario) -> None:
    net = s.network
    _require(_finite(net.rate) and net.rate > 0, "network.rate", "must be > 0 Hz")
    _require(net.topology in ("schedule", "random"), "network.topology",
             f"must be 'schedule' or 'random', got {net.topology!r}")
    _require(0 <= net.edge_probability <= 1, "network.edge_probability", "must lie in [0, 1]")
    _require(0 <= net.dropout_probability < 1, "network.dropout_probability",
             "must lie in [0, 1)")
    names = set(s.names)
    for j, epoch in enumerate(net.schedule):
        where = f"network.schedule[{j}]"
        _require(_finite(epoch.duration) and epoch.duration > 0, where + ".duration",
                 "must be > 0 s")
        for e, edge in enumerate(epoch.edges):
            _require(len(edge) == 2 and edge[0] != edge[1], f"{where}.edges[{e}]",
                     "an edge is a pair of two different vehicle names")
            for name in edge:
                _require(name in names, f"{where}.edges[{e}]", f"unknown vehicle {name!r}")
