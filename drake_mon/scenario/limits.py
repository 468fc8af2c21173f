"""The bounds of a scenario's numbers: beyond any mission of this model, they keep the
arithmetic on the inputs — squares, t_f^k in the planner's cost, divisions — finite in double
precision and the work a run asks for (simulator steps, sampled events, log size, planner
size) bounded, so that a typo or a wrong unit is an error, not an overflow or a hang.

Units: metres, seconds, radians, hertz.
"""

import math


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
entries, at every receive tick. At the bound a run spends seconds on it
(benchmarks/RESULTS.md, "Issue 36"). Each factor within its own bound,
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
smaller steps, the run's time growing by orders of magnitude below it."""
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
