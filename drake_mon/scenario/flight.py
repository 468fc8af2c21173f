"""The flight sections of a scenario: the wind (``wind``) and the vehicle model
(``vehicle_model``, ``fixed_wing``).

The paper's UAV is a Dubins car in still air. These sections let a mission fly in a steady wind
with seeded gusts (:mod:`drake_mon.systems.wind`) and with a fixed-wing model that turns by
banking and whose bank angle and airspeed follow their commands with a lag
(:mod:`drake_mon.systems.fixed_wing`). A scenario without them flies the paper's model exactly
(the same log bit for bit; :func:`~drake_mon.scenario.scenario_to_dict` leaves them out).

Units: metres, seconds, radians. Directions are those the wind blows *toward* (a wind of
direction 0 pushes the vehicles along +x), measured counter-clockwise from +x.
"""


import dataclasses
import math
import typing

from drake_mon.scenario.validation import Fields

Optional = typing.Optional

VEHICLE_MODELS = ("dubins", "fixed_wing")
"""``vehicle_model``: the paper's Dubins car, or the fixed-wing model of
:mod:`drake_mon.systems.fixed_wing`."""

WIND_PLANNING = ("aware", "unaware")
"""``wind.planning``: Problem 1 with the airspeed and turn-rate limits on the velocity relative
to the steady wind (``aware``, :mod:`drake_mon.planning.wind`), or the still-air problem
(``unaware``: the ablation)."""

MAX_WIND = 100.0
"""Largest steady wind or gust intensity [m/s]."""


@dataclasses.dataclass
class WindConfig:
    """A steady wind plus gusts. The steady part is given either as ``velocity`` or as
    ``speed`` and ``direction`` (the campaign's polar form), not both."""

    velocity: Optional[list[float]] = None
    """Steady wind [w_x, w_y] [m/s]; None: from ``speed`` and ``direction``."""

    speed: float = 0.0
    """Steady wind speed [m/s] (with ``velocity`` None)."""

    direction: float = 0.0
    """Direction the steady wind blows toward [rad] (with ``velocity`` None)."""

    gust_intensity: float = 0.0
    """σ of each horizontal gust component [m/s] (0: no gusts)."""

    gust_length_scale: float = 50.0
    """Dryden length scale L of the gusts [m] (chosen: of the order of the scene's turns; the
    correlation time is L / V̄ with V̄ = ½(v_min + v_max), :func:`~drake_mon.systems.wind.
    gust_sequence`)."""

    gust_rate: float = 10.0
    """Rate at which the gust process is sampled and held [Hz] (chosen: 10 samples per second
    resolve correlation times ≥ 1 s)."""

    planning: str = "aware"
    """"aware": the plan keeps the airspeed and air-relative turn rate within the limits in the
    steady wind (:mod:`drake_mon.planning.wind`); "unaware": the still-air plan."""

    estimator_time_constant: float = 2.0
    """τ_w of the vehicles' wind estimator [s] (a first-order filter of ground minus air
    velocity, :mod:`drake_mon.systems.wind`; chosen: it averages gusts of correlation times
    below a few seconds while following a change of the steady wind within ~3τ_w)."""

    def steady(self) -> tuple:
        """(w_x, w_y) of the steady wind [m/s]."""
        if self.velocity is not None:
            return float(self.velocity[0]), float(self.velocity[1])
        return (float(self.speed) * math.cos(self.direction),
                float(self.speed) * math.sin(self.direction))

    def validate(self, f: Fields) -> None:
        f.vector("velocity", 2, bound=MAX_WIND, unit="m/s", names="[w_x, w_y]")
        f.number("speed", ge=0, le=MAX_WIND, unit="m/s")
        f.require(self.velocity is None or self.speed == 0.0, "speed",
                  f"give either wind.velocity or wind.speed and wind.direction, got both "
                  f"(speed {self.speed})")
        f.number("direction", ge=-4 * math.pi, le=4 * math.pi, unit="rad")
        f.number("gust_intensity", ge=0, le=MAX_WIND, unit="m/s")
        f.number("gust_length_scale", gt=0, le=1e6, unit="m")
        f.number("gust_rate", ge=1, le=1e3, unit="Hz")
        f.one_of("planning", WIND_PLANNING)
        f.number("estimator_time_constant", gt=0, le=1e4, unit="s")


@dataclasses.dataclass
class FixedWingConfig:
    """The fixed-wing model's parameters (:mod:`drake_mon.systems.fixed_wing`). The defaults
    are those of a small electric fixed-wing (≈ 2 kg, 1.5–2 m span) with its autopilot's inner
    loops closed: a roll loop of time constant 0.4 s, an airspeed (throttle and pitch) loop of
    1.5 s, bank limited to 35° (chosen; typical of such autopilots' defaults)."""

    bank_max: float = 0.61
    """φ_max, the largest bank angle [rad] (35°)."""

    bank_time_constant: float = 0.4
    """τ_φ of the roll autopilot: φ̇ = (φ_c − φ)/τ_φ [s]."""

    airspeed_time_constant: float = 1.5
    """τ_v of the airspeed autopilot: v̇_a = (v_c − v_a)/τ_v [s]."""

    gravity: float = 9.81
    """g [m/s²] of the coordinated turn ψ̇ = g tan φ / v_a."""

    def validate(self, f: Fields) -> None:
        f.number("bank_max", gt=0, lt=1.5, unit="rad")
        f.number("bank_time_constant", gt=0, le=100, unit="s")
        f.number("airspeed_time_constant", gt=0, le=100, unit="s")
        f.number("gravity", gt=0, le=100, unit="m/s²")


def validate_flight(scenario, f: Fields) -> None:
    """The flight sections against the rest of the scenario: the model's name, and a
    fixed-wing model able to turn at ω_max at the largest airspeed (g tan φ_max / v_max ≥
    ω_max), so that the tracker's turn-rate limit is one the model can fly."""
    f.one_of("vehicle_model", VEHICLE_MODELS)
    if scenario.vehicle_model != "fixed_wing":
        return
    fw, lim = scenario.fixed_wing, scenario.limits
    reach = fw.gravity * math.tan(fw.bank_max) / lim.v_max
    f.at("fixed_wing").require(
        reach >= lim.omega_max, "bank_max",
        f"must let the vehicle turn at limits.omega_max = {lim.omega_max} rad/s at v_max: "
        f"g tan φ_max / v_max = {reach:.4g} rad/s, got {fw.bank_max}")


def calm(wind) -> bool:
    """True for no wind section, or one with no steady wind and no gusts (still air)."""
    return wind is None or (wind.steady() == (0.0, 0.0) and wind.gust_intensity == 0.0)


def flies_paper_model(scenario) -> bool:
    """True when the scenario is the paper's Dubins car in still air: its mission diagram is
    the paper's, and its log that of a scenario without flight sections bit for bit."""
    return calm(scenario.wind) and scenario.vehicle_model == "dubins"
