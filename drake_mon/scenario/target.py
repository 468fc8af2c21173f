"""The ``target`` section: the target's known path, its true (unknown to the UAVs) speed
profile and the leaders' sensor that measures it. Units: metres, seconds, radians."""

import dataclasses
import math

from drake_mon.scenario.validation import Fields, fmt
from drake_mon.util import tolerance
from drake_mon.scenario.limits import (MAX_LENGTH, MAX_TIME, MAX_ANGLE, MIN_SPEED, MAX_SPEED,
    MAX_CURVATURE, MIN_DURATION, MAX_RATE)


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

    estimator: str = "kalman"
    """What the fleet reads of the target's timing: "kalman" (the default) — one Kalman
    filter on the target's virtual time and rate from every leader's samples, with
    covariances (drake_mon.systems.target_estimator); "alpha_beta" — each leader's own α-β
    tracker (``sensor_smoothing``)."""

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
