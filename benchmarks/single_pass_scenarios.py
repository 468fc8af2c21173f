"""Seeded single-pass missions nobody tuned, whose target changes speed just before an
intercept (issue 32).

``generate(seed)`` draws one mission of the paper's kind (Problem 1 on [0, t_f], vehicle i
over the target at iΔ, no replanning) as plain scenario data, loaded with :func:`scenario`
through the same typed loader as a file:

* a road of bends and straights (:func:`monitoring_scenarios.road`: |κ| ≤ 0.04 1/m);
* 3–6 UAVs with 1–2 leaders, abreast 4 m apart 12 m behind the road's start (initial virtual
  times within ±0.05 s, pose offsets within ±1 m, ±0.1 rad), the paper's limits and d_safe;
* Δ = 150/n s × U(0.8, 1.2) (t_f ≈ 150 s, as the paper's mission);
* a lossy switching network: a random graph redrawn at 10 Hz (link probability 0.5–0.9),
  independent dropouts 5–25 %;
* the target's true profile: 1–2 speed changes, each to (1 ± U(0.10, 0.25)) times the speed
  before it (never outside [0.75, 1.25] of nominal: the pace authority γ̇_d,max = 0.25),
  ramped over U(2, 10) s, the ramp ending U(0, 15) s before the clock time at which the
  target, at its speed before the change, reaches the place of an intercept iΔ ≥ 20 s (each
  change before another intercept, drawn without replacement, in time order);
* the sensor, the pace law's gains and the rest as the shipped paper mission (σ = 0.05 m at
  10 Hz, θ = 0.95, k_p = 0.2, k_i = 0.05, the printed pace law unless a benchmark picks
  another).

The same seed gives the same scenario (numpy's PCG64 on the seed). :data:`SEEDS` are the
benchmark's 30 (benchmarks/bench_single_pass.py).
"""

from __future__ import annotations

import numpy as np

from monitoring_scenarios import fleet, fleet_size, road

SEEDS = tuple(range(3201, 3231))
"""The benchmark's 30 scenarios."""


def _changes(rng, delta: float, n: int):
    """1–2 speed changes (see the module docstring), in time order, not overlapping."""
    count = int(rng.integers(1, 3))
    eligible = [i * delta for i in range(1, n + 1) if i * delta >= 20.0]
    chosen = sorted(rng.choice(eligible, size=min(count, len(eligible)), replace=False))
    out, speed = [], 1.0
    t_e = d_e = 0.0  # the end of the last ramp (clock s) and the distance there (m)
    for T in chosen:
        ramp = float(rng.uniform(2.0, 10.0))
        lead = float(rng.uniform(0.0, 15.0))
        factor = 1.0 + float(rng.choice([-1.0, 1.0])) * float(rng.uniform(0.10, 0.25))
        new = float(np.clip(speed * factor, 0.8, 1.2))
        # The clock time at which the target, at its speed so far, reaches T's place.
        start = t_e + (float(T) - d_e) / speed - lead - ramp
        if start <= t_e or abs(new - speed) < 0.05:
            continue
        out.append({"time": round(start, 3), "speed": round(new, 6), "ramp": round(ramp, 3)})
        start, ramp = out[-1]["time"], out[-1]["ramp"]
        d_e += speed * (start - t_e) + ramp * (speed + new) / 2.0  # a smoothstep ramp
        speed, t_e = out[-1]["speed"], start + ramp
    return out


def generate(seed: int) -> dict:
    """The scenario of ``seed`` as plain data (see the module docstring)."""
    rng = np.random.default_rng(int(seed))
    n, n_l, leaders, delta = fleet_size(rng)
    t_f = n * delta
    vehicles = fleet(rng, n, leaders)
    pieces = road(rng, 1.3 * t_f + 60.0)
    changes = _changes(rng, delta, n)
    told = ", ".join(f"{c['speed']:.2f} over {c['ramp']:.1f} s from {c['time']:.1f} s"
                     for c in changes)
    return {
        "name": f"single_pass_{seed}",
        "description": (f"generated (seed {seed}): {n} UAVs, {n_l} leader(s), Δ = {delta} s; "
                        f"target to {told}"),
        "t_f": float(t_f), "delta": float(delta), "d_safe": 1.5,
        "random_seed": int(seed),
        "vehicles": vehicles,
        "limits": {"v_min": 0.8, "v_max": 3.0, "omega_max": 0.6},
        "target": {"path": {"start": [0.0, 0.0], "heading": 0.0, "segments": pieces},
                   "nominal_speed": 1.0, "speed_changes": changes,
                   "sensor_noise": 0.05, "sensor_rate": 10.0, "sensor_smoothing": 0.95},
        "planner": {"degree": 7, "segments": max(2, int(np.ceil(t_f / 25.0))),
                    "elevation": 2, "epsilon": 0.5},
        "network": {"rate": 10.0, "topology": "random",
                    "edge_probability": round(float(rng.uniform(0.5, 0.9)), 3),
                    "dropout_probability": round(float(rng.uniform(0.05, 0.25)), 3),
                    "delivery": "sampled"},
        "coordination": {"a": 1.75, "b": 4.25, "k": 0.6, "kp": 0.2, "ki": 0.05,
                         "gamma_dot_max": 0.3, "gamma_ddot_max": 0.1,
                         "gamma_dot_d_max": 0.25, "gamma_ddot_d_max": 0.1},
        "tracker": {"k_x": 0.5, "k_y": 0.05, "k_theta": 0.6},
        "log_rate": 20.0,
        "simulator": {"integration_scheme": "runge_kutta2", "max_step_size": 0.05,
                      "use_error_control": False},
    }


def scenario(seed: int, **overrides):
    """The generated scenario of ``seed``, loaded and validated like a file; ``overrides``:
    {section: {field: value}} merged in first (a benchmark's variant)."""
    from drake_mon.scenario import scenario_from_dict
    data = generate(seed)
    for section, fields in overrides.items():
        data[section] = {**data[section], **fields}
    return scenario_from_dict(data)
