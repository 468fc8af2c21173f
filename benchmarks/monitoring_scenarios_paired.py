"""A second generator of monitoring missions, of another character than
:mod:`monitoring_scenarios` (issue 32): events that come in pairs, and tight bends.

``generate(seed)`` draws the fleet, network, intercept schedule and settings exactly as
:func:`monitoring_scenarios.generate` does (the same draws for the same seed), then replaces:

* the road: 8–12 pieces, straights of 20–80 m and bends of 20–50 m with |κ| ∈ [0.03, 0.06]
  1/m (at the sprint speed 1.4 m/s a bend of κ = 0.06 asks ω = 0.084 rad/s, a seventh of
  ω_max), at least 1.5 m of road per second of the watch;
* the target's profile: 1–2 pairs of events, each pair two changes 3–10 s apart — a stop of
  5–30 s (speed 10⁻⁶ m/s) then a sprint to 120–140 % for 20–60 s, or a slow-down to 40–70 %
  for 5–30 s then a sprint — each ramped over 2–5 s, back to the nominal speed after the
  sprint, the pairs at least 40 s apart and after the first plan's horizon t_f (the target
  never above 0.47 v_max = 1.4 m/s).

Drawn from ``numpy.random.default_rng([seed, 2])`` (independent of the first generator's
stream). :data:`SEEDS` are the benchmark's 30 (``bench_monitoring.py --generator paired``);
:func:`monitoring_scenarios.oracle` judges them.
"""

from __future__ import annotations

import numpy as np

import monitoring_scenarios as ms

SEEDS = tuple(range(4001, 4031))
"""The benchmark's 30 scenarios of this generator."""


def _pairs(rng, t_from: float, t_to: float):
    """1–2 pairs of events (module docstring) as speed changes, in order, not overlapping."""
    out, kinds, t = [], [], t_from + float(rng.uniform(0.0, 30.0))
    for _ in range(int(rng.integers(1, 3))):
        first = str(rng.choice(["stop", "slow"]))
        low = 1e-6 if first == "stop" else float(rng.uniform(0.4, 0.7))
        r1, r2, r3 = (float(rng.uniform(2.0, 5.0)) for _ in range(3))
        hold, gap = float(rng.uniform(5.0, 30.0)), float(rng.uniform(3.0, 10.0))
        sprint, length = float(rng.uniform(1.2, 1.4)), float(rng.uniform(20.0, 60.0))
        if t + r1 + hold + gap + r2 + length + r3 > t_to:
            break
        out.append({"time": round(t, 3), "speed": round(low, 6), "ramp": round(r1, 3)})
        t += r1 + hold
        out.append({"time": round(t, 3), "speed": 1.0, "ramp": round(r1, 3)})
        t += r1 + gap
        out.append({"time": round(t, 3), "speed": round(sprint, 6), "ramp": round(r2, 3)})
        t += r2 + length
        out.append({"time": round(t, 3), "speed": 1.0, "ramp": round(r3, 3)})
        t += r3 + 40.0 + float(rng.uniform(0.0, 40.0))
        kinds.append(f"{first}-then-sprint")
    return out, kinds


def generate(seed: int, small: bool = False) -> dict:
    """The scenario of ``seed`` as plain data (see the module docstring)."""
    data = ms.generate(seed, small)
    rng = np.random.default_rng([int(seed), 2])
    until = float(data["monitoring"]["until"])
    t_f = float(data["t_f"])
    data["target"]["path"]["segments"] = ms.road(rng, 1.5 * until + 100.0, curvature=(0.03, 0.06),
                                                  bend=(20.0, 50.0), straight=(20.0, 80.0),
                                                  pieces_min=8)
    changes, kinds = _pairs(rng, 1.5 * float(data["delta"]) if small else t_f, until - 40.0)
    data["target"]["speed_changes"] = changes
    data["name"] = f"monitoring_paired_{seed}"
    data["description"] = (data["description"].split(", events")[0]
                           + f", events {', '.join(kinds) or 'none'} (paired generator)")
    return data


def scenario(seed: int, small: bool = False):
    """The generated scenario of ``seed``, loaded and validated like a file."""
    from drake_mon.scenario import scenario_from_dict
    return scenario_from_dict(generate(seed, small))
