"""The ``simulator`` section: Drake's ``SimulatorConfig``, checked here (it is a C++
struct, with no ``validate`` of its own) against the run's duration."""

from pydrake.systems.analysis import GetIntegrationSchemes

from drake_mon.scenario.validation import Fields, fmt
from drake_mon.util import tolerance
from drake_mon.scenario.limits import MAX_TIME, MAX_STEPS, MIN_ACCURACY, MAX_REALTIME_SECONDS


def validate_simulator(f: Fields, duration: float, duration_text) -> None:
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
