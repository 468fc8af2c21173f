"""The whole scenario: :class:`Scenario`, its top-level fields and sections, the rules that
tie the sections together (fleet, monitoring, horizon, the work a run asks for) and the
quantities derived from it (leaders, intercept times and headings, durations)."""

import dataclasses
import math
import typing

import numpy as np

from pydrake.systems.analysis import SimulatorConfig

from drake_mon.scenario.horizon import longest, slowest_pace
from drake_mon.scenario.faults import FaultConfig, validate_faults
from drake_mon.scenario.flight import FixedWingConfig, WindConfig, validate_flight
from drake_mon.scenario.validation import Fields, fmt
from drake_mon.util import tolerance
from drake_mon.util.receive_grid import receive_grid
from drake_mon.scenario.limits import (MAX_LENGTH, MAX_TIME, MAX_RATE, MAX_SELECTION_VALUES,
    MAX_SELECTION_PRODUCT, MAX_DELAY_WORK, MAX_SEED, MAX_EVENTS, MAX_LOG_VALUES, MAX_GRAPH_VALUES,
    MAX_PLANNER_VARIABLES, MAX_FIT_VALUES, MIN_FIT_SENSOR_PERIODS, MAX_INTERCEPTS)
from drake_mon.scenario.control import CoordinationConfig, TrackerConfig
from drake_mon.scenario.monitoring import MonitoringConfig
from drake_mon.scenario.network import NetworkConfig
from drake_mon.scenario.planner import PlannerConfig
from drake_mon.scenario.simulator import validate_simulator
from drake_mon.scenario.target import TargetConfig
from drake_mon.scenario.vehicles import VehicleConfig, VehicleLimits


Optional = typing.Optional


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
        validate_simulator(f.at("simulator"), self.longest_duration(), self._duration_text)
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
