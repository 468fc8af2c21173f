"""Faults of a mission (beyond the paper): a vehicle lost, a sensor lost, a radio lost.

The scenario's ``faults`` list holds events of the simulation, each at a clock time:

* ``lost`` — the vehicle leaves the mission for good at ``at``: its links are cut from the
  first network update at or after ``at`` (it is neither heard nor hears), a leader's sensor
  stops measuring, its intercepts from then on are its loss's (the Replanner gives them to
  the vehicles left: the rotation of n − 1), and it is out of the separation check;
* ``sensor_lost`` — a vehicle with a sensor (a leader, or a follower with ``sensor: true``)
  stops measuring the target over [at, at + duration) (``duration`` None: for good): its
  measurements are NaN and its estimator predicts only;
* ``radio_lost`` — the vehicle is unheard and deaf over [at, at + duration): its links are
  cut, it coordinates by dead reckoning (Eq. 13 with no neighbour: a follower holds its
  pace χ_I, a leader follows its pace law) and flies the plan in force.

The Replanner learns of a fault at its first check at or after ``at + detection_delay``.
Everything here is plain data and its rules; the systems that replay a fault are
:mod:`drake_mon.systems.network` (links), :mod:`drake_mon.systems.target_timer` (sensor
samples) and :mod:`drake_mon.systems.replanner` (the fleet's response).
"""


import dataclasses
import math
import typing

from drake_mon.scenario.validation import Fields

Optional = typing.Optional

FAULT_KINDS = ("lost", "sensor_lost", "radio_lost")
"""The kinds of fault (module docstring)."""


@dataclasses.dataclass
class FaultConfig:
    """One fault: a vehicle loses itself, its sensor or its radio at clock time ``at``."""

    vehicle: str = ""
    """The vehicle's ``name``."""

    at: float = 0.0
    """Clock time of the fault [s], ≥ 0 and before the end of the longest run."""

    kind: str = "lost"
    """"lost", "sensor_lost" or "radio_lost" (:data:`FAULT_KINDS`)."""

    duration: Optional[float] = None
    """How long a sensor or radio stays lost [s], > 0; None: for good (a ``lost`` vehicle is
    always lost for good: no duration)."""

    detection_delay: float = 0.0
    """[s] ≥ 0: the Replanner learns of the fault at its first check at or after
    ``at + detection_delay`` (0: at the next check)."""

    def validate(self, f: Fields) -> None:
        f.text("vehicle", empty=False)
        f.one_of("kind", FAULT_KINDS)
        f.number("at", ge=0, le=1e6, unit="s")
        f.number("duration", gt=0, le=1e6, unit="s")
        f.number("detection_delay", ge=0, le=1e6, unit="s")
        f.require(self.kind != "lost" or self.duration is None, "duration",
                  f"a lost vehicle is lost for good (no duration), got {self.duration}")

    @property
    def until(self) -> float:
        """End of the fault [s] (∞ for good)."""
        return math.inf if self.duration is None else float(self.at) + float(self.duration)


def validate_faults(f: Fields, scenario, duration: float) -> None:
    """The faults against the rest of the scenario: a known vehicle, a time within the
    longest run ``duration`` [s], a sensor to lose, at least one vehicle left."""
    names = scenario.names
    lost = set()
    for j, fault in enumerate(scenario.faults):
        g = f.at("faults", j)
        g.require(fault.vehicle in names, "vehicle", f"names no vehicle ({', '.join(names)}), "
                  f"got {fault.vehicle!r}")
        g.require(fault.at < duration, "at", f"must be before the end of the longest run "
                  f"({duration:.4g} s), got {fault.at}")
        v = scenario.vehicles[names.index(fault.vehicle)]
        if fault.kind == "sensor_lost":
            g.require(v.leader or v.sensor, "kind", f"{fault.vehicle} has no sensor to lose "
                      "(neither a leader nor sensor: true), got 'sensor_lost'")
        if fault.kind == "lost":
            g.require(fault.vehicle not in lost, "vehicle", f"{fault.vehicle} is lost twice, "
                      f"got {fault.vehicle!r}")
            lost.add(fault.vehicle)
            g.require(len(lost) < scenario.n, "vehicle", "the faults would leave no vehicle "
                      f"(all {scenario.n} lost), got {fault.vehicle!r}")


def cuts(scenario) -> list:
    """(vehicle index, from, until) [s] of every fault that cuts a vehicle's links: lost
    (for good) and radio_lost."""
    names = scenario.names
    return [(names.index(f.vehicle), float(f.at), f.until) for f in scenario.faults
            if f.kind in ("lost", "radio_lost")]


def blind(scenario, vehicle: int) -> list:
    """(from, until) [s] of every interval over which ``vehicle``'s sensor measures nothing
    (its sensor_lost faults and its loss)."""
    name = scenario.names[vehicle]
    return [(float(f.at), f.until) for f in scenario.faults
            if f.vehicle == name and f.kind in ("lost", "sensor_lost")]


def lost_at(scenario) -> dict:
    """Vehicle index -> clock time [s] it is lost (``lost`` faults)."""
    names = scenario.names
    return {names.index(f.vehicle): float(f.at) for f in scenario.faults if f.kind == "lost"}


def handover_plan(scenario) -> list:
    """The hand-overs of the leader's role, in time order: when the sensor of every vehicle
    holding a leader's role is lost (:func:`blind`) — from t* on — the first follower with
    ``sensor: true`` that has not held a role and whose sensor works takes the role of the
    holder blinded last; a vehicle that took a role and then loses its sensor hands it on
    the same way (a chain). Each is decided at t* + that fault's ``detection_delay``, at
    the Replanner's next check (the check grid of ``monitoring.check_period`` when the
    mission replans), and takes effect at the next sensor sample t_h. Returns [{"channel":
    ℓ (the leader's pace-law channel), "from": the holder's index, "to": follower index,
    "blind_since": t*, "at": t_h}] [s]; the chain stops when no such follower is left."""
    leaders = scenario.leaders
    holders = list(leaders)  # the vehicle holding each channel's role
    spans = {i: blind(scenario, i) for i in range(scenario.n)}
    starts = sorted({a for i in spans for a, _ in spans[i]})
    out, since = [], -math.inf

    def blind_at(i, t):
        return any(a <= t + 1e-9 < b for a, b in spans[i])

    for t in starts:
        if t < since - 1e-9 or not all(blind_at(i, t) for i in holders):
            continue
        last = max(holders, key=lambda i: max(a for a, b in spans[i] if a <= t + 1e-9 < b))
        delay = max(float(f.detection_delay) for f in scenario.faults
                    if f.vehicle == scenario.names[last] and f.kind in ("lost", "sensor_lost")
                    and f.at <= t + 1e-9)
        decided = t + delay
        m = scenario.monitoring
        if m is not None and m.replan:
            decided = math.ceil(decided / m.check_period - 1e-9) * m.check_period
        period = 1.0 / scenario.target.sensor_rate
        at = math.ceil(decided / period - 1e-9) * period
        used = set(leaders) | {h["to"] for h in out}
        free = [j for j, v in enumerate(scenario.vehicles)
                if j not in used and v.sensor and not blind_at(j, at)]
        if not free:
            return out
        c = holders.index(last)
        out.append({"channel": c, "from": last, "to": free[0], "blind_since": float(t),
                    "at": float(at)})
        holders[c], since = free[0], at
    return out
