"""The ``vehicles`` and ``limits`` sections: each UAV's boundary conditions for Problem 1
and initial state online, and the Dubins car's limits shared by the fleet. Units: metres,
seconds, radians."""

import dataclasses
import typing

from drake_mon.scenario.validation import Fields
from drake_mon.scenario.limits import MAX_LENGTH, MAX_TIME, MAX_ANGLE, MAX_SPEED, MAX_TURN_RATE


Optional = typing.Optional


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
