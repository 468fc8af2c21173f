"""Seeded monitoring scenarios nobody tuned, and the oracle that judges them (issue 20).

``generate(seed)`` draws one continuous-monitoring mission as plain scenario data (the
schema of :mod:`drake_mon.scenario`, loaded with :func:`scenario(seed)` through the same
typed loader as a file):

* a road of 6–10 pieces: straights of 30–150 m and bends of 30–80 m whose curvature
  |κ| ∈ [0.01, 0.04] 1/m stays inside what the fleet can follow over the target (at the
  sprint speed 1.4 m/s a bend of κ = 0.04 asks ω = 0.056 rad/s, a tenth of ω_max), at least
  1.5 m of road per second of the watch;
* 3–6 UAVs with 1–2 leaders, starting abreast 4 m apart 12 m behind the road's start
  (initial virtual times within ±0.05 s and pose offsets within ±1 m, ±0.1 rad, as in the
  shipped scenarios), the paper's limits (v ∈ [0.8, 3] m/s, ω ≤ 0.6 rad/s) and d_safe = 1.5 m;
* a lossy switching network: a random graph redrawn at 10 Hz (link probability 0.5–0.9) and
  independent dropouts (5–25 %);
* the target's true profile with 1–3 events, each after the first plan's horizon t_f and
  apart from the others by at least 20 s: slow to 50–90 % for 20–100 s, stop for 10–40 s
  (speed 10⁻⁶ m/s), sprint to 110–140 % for 20–80 s, each ramped over 3–5 s;
* intercepts every Δ (150/n s × U(0.8, 1.2), so that each vehicle's turn comes every
  ≈ 150 s as in the shipped long watches) for ``until`` ∈ [400, 600] s of the target's
  virtual time; everything else (triggers, holdoffs, rates) at the defaults.

The same seed gives the same scenario (numpy's PCG64 on the seed). ``SEEDS`` is the fixed
list of the benchmark (benchmarks/bench_monitoring.py); ``small`` draws short missions for the
tests (``until`` 200–260 s, the events from 1.5 Δ on, inside the first plan's horizon), and
``SMALL_SEEDS`` are three of them with 3–4 UAVs and at least one event.

The oracle (:func:`oracle`) says which scheduled intercepts the fleet could have met at all,
given the target's true future (the simulation knows it): intercept k of vehicle i asks the
pose (p_t(T_ik), θ_ik) at the clock time t_ik at which the true target reaches the virtual time
T_ik. It is reachable when some earlier reachable pose of that vehicle (its start at t = 0,
or one of its earlier intercepts at its true time) has a flyable leg to it: by
:func:`drake_mon.planning.reach.leg_reachable` with the vehicle's own limits (the fleet could
fly at pace 1 knowing the future; no pace margin), decided by Dubins bounds and, between them,
by the planner itself on that leg. Separation from the other vehicles is not part of the
oracle (it only makes fewer intercepts reachable, never more).
"""

from __future__ import annotations

import math

import numpy as np

SEEDS = tuple(range(2001, 2031))
"""The benchmark's 30 scenarios."""

SMALL_SEEDS = (23, 27, 30)
"""Short missions for ``make test``: 3 UAVs each, a slow, a stop and a sprint (the first three
small seeds from 11 on with one event of each kind)."""


def _events(rng, t_from: float, t_to: float):
    """1–3 target events as speed changes (clock times), in order, not overlapping."""
    count = int(rng.integers(1, 4))
    kinds = rng.choice(["slow", "stop", "sprint"], size=count)
    out, t = [], t_from + float(rng.uniform(0.0, 40.0))
    for kind in kinds:
        ramp = float(rng.uniform(3.0, 5.0))
        if kind == "slow":
            speed, length = float(rng.uniform(0.5, 0.9)), float(rng.uniform(20.0, 100.0))
        elif kind == "stop":
            speed, length = 1e-6, float(rng.uniform(10.0, 40.0))
        else:
            speed, length = float(rng.uniform(1.1, 1.4)), float(rng.uniform(20.0, 80.0))
        if t + length + 2 * ramp > t_to:
            break
        out.append({"time": round(t, 3), "speed": round(speed, 6), "ramp": round(ramp, 3)})
        t += length + ramp
        out.append({"time": round(t, 3), "speed": 1.0, "ramp": round(ramp, 3)})
        t += ramp + float(rng.uniform(20.0, 80.0))
    return out, [str(k) for k in kinds[:len(out) // 2]]


def fleet_size(rng):
    """(n, n_l, leaders, Δ [s]) of a generated fleet: 3–6 UAVs, 1–2 of them leaders, Δ within
    ±20 % of 150 s / n."""
    n = int(rng.integers(3, 7))
    n_l = int(rng.integers(1, 3))
    leaders = set(int(x) for x in rng.choice(n, size=n_l, replace=False))
    delta = round(150.0 / n * float(rng.uniform(0.8, 1.2)), 1)
    return n, n_l, leaders, delta


def fleet(rng, n: int, leaders) -> list[dict]:
    """The vehicles of a generated fleet: abreast 4 m apart at x = −12 m, heading +x, with
    small drawn initial virtual-time and pose offsets."""
    vehicles = []
    for i in range(n):
        y = 4.0 * ((n - 1) / 2.0 - i)
        v = {"name": f"uav{i + 1}", "initial_position": [-12.0, round(y, 3)],
             "initial_heading": 0.0,
             "initial_gamma": round(float(rng.uniform(-0.05, 0.05)), 4),
             "initial_pose_offset": [round(float(rng.uniform(-1, 1)), 3),
                                     round(float(rng.uniform(-1, 1)), 3),
                                     round(float(rng.uniform(-0.1, 0.1)), 3)]}
        if i in leaders:
            v["leader"] = True
        vehicles.append(v)
    return vehicles


def road(rng, length_needed: float, curvature=(0.01, 0.04), bend=(30.0, 80.0),
         straight=(30.0, 150.0), pieces_min: int = 6):
    """The target's road: straights and bends in turn (lengths [m] and |curvature| [1/m]
    drawn uniformly from the given ranges, a bend's sense at random) until it is
    ``length_needed`` [m] long and has at least ``pieces_min`` pieces."""
    pieces, total, is_bend = [], 0.0, False
    while total < length_needed or len(pieces) < pieces_min:
        if is_bend:
            kappa = float(rng.uniform(*curvature)) * float(rng.choice([-1.0, 1.0]))
            length = float(rng.uniform(*bend))
        else:
            kappa, length = 0.0, float(rng.uniform(*straight))
        pieces.append({"length": round(length, 3), "curvature": round(kappa, 5)})
        total += length
        is_bend = not is_bend
    return pieces


def generate(seed: int, small: bool = False) -> dict:
    """The scenario of ``seed`` as plain data (see the module docstring)."""
    rng = np.random.default_rng(int(seed))
    n, n_l, leaders, delta = fleet_size(rng)
    t_f = n * delta
    until = float(rng.uniform(200.0, 260.0) if small else rng.uniform(400.0, 600.0))
    until = max(until, t_f + delta)
    segments = max(2, int(math.ceil(t_f / 25.0)))
    vehicles = fleet(rng, n, leaders)
    changes, kinds = _events(rng, 1.5 * delta if small else t_f, until - 40.0)
    return {
        "name": f"monitoring_{seed}",
        "description": (f"generated (seed {seed}): {n} UAVs, {n_l} leader(s), Δ = {delta} s, "
                        f"until {until:.0f} s, events {', '.join(kinds) or 'none'}"),
        "t_f": float(t_f), "delta": float(delta), "d_safe": 1.5,
        "random_seed": int(seed),
        "vehicles": vehicles,
        "limits": {"v_min": 0.8, "v_max": 3.0, "omega_max": 0.6},
        "target": {"path": {"start": [0.0, 0.0], "heading": 0.0,
                            "segments": road(rng, 1.5 * until + 100.0)},
                   "nominal_speed": 1.0, "speed_changes": changes,
                   "sensor_noise": 0.05, "sensor_rate": 10.0, "sensor_smoothing": 0.95},
        "planner": {"degree": 7, "segments": segments, "elevation": 2, "epsilon": 0.5},
        "network": {"rate": 10.0, "topology": "random",
                    "edge_probability": round(float(rng.uniform(0.5, 0.9)), 3),
                    "dropout_probability": round(float(rng.uniform(0.05, 0.25)), 3),
                    "delivery": "sampled"},
        "coordination": {"a": 1.75, "b": 4.25, "k": 0.6, "kp": 0.2, "ki": 0.05,
                         "gamma_dot_max": 0.3, "gamma_ddot_max": 0.1,
                         "gamma_dot_d_max": 0.25, "gamma_ddot_d_max": 0.1},
        "tracker": {"k_x": 0.5, "k_y": 0.05, "k_theta": 0.6},
        "monitoring": {"until": round(until, 1), "replan": True},
        "log_rate": 20.0,
        "simulator": {"integration_scheme": "runge_kutta2", "max_step_size": 0.05,
                      "use_error_control": False},
    }


def scenario(seed: int, small: bool = False):
    """The generated scenario of ``seed``, loaded and validated like a file."""
    from drake_mon.scenario import scenario_from_dict
    return scenario_from_dict(generate(seed, small))


# ----- the oracle ----------------------------------------------------------------------------
def true_clock_time(model, T: float) -> float:
    """The clock time at which the true target reaches virtual time T (its nominal place)
    [s]: the root of distance_true(t) = v_nom T (bisection; the profile is increasing)."""
    goal = model.nominal.distance(np.float64(T))
    lo, hi = 0.0, max(1.0, 2.0 * T)
    while float(model.true.distance(np.float64(hi))) < goal:
        hi *= 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if float(model.true.distance(np.float64(mid))) < goal:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def oracle(scen) -> list[dict]:
    """Per scheduled intercept (vehicle by vehicle, in order): ``vehicle``, ``index``,
    ``scheduled_time`` T_ik, ``clock_time`` t_ik (true), ``reachable`` and ``how`` (the
    decision of :func:`drake_mon.planning.reach.leg_reachable` for the witness leg, or why
    none exists). See the module docstring."""
    from drake_mon import replanning
    from drake_mon.path import TargetModel
    from drake_mon.planning.reach import leg_reachable

    model = TargetModel(scen.target)
    lim = scen.limits
    out = []
    for i, times in enumerate(replanning.schedule(scen)):
        v = scen.vehicles[i]
        p0 = np.asarray(v.initial_position, float) + np.asarray(v.initial_pose_offset[:2])
        poses = [(0.0, p0, float(v.initial_heading) + float(v.initial_pose_offset[2]))]
        for k, T in enumerate(times):
            t = true_clock_time(model, T)
            p = np.asarray(model.nominal_position(T), float).reshape(2)
            th = replanning.intercept_heading(scen, model, i, k)
            rec = {"vehicle": scen.names[i], "index": k, "scheduled_time": float(T),
                   "clock_time": float(t), "reachable": False, "how": "no witness leg"}
            for t0, q0, h0 in reversed(poses):
                ok, how = leg_reachable(q0, h0, p, th, t - t0, lim.v_min, lim.v_max,
                                        lim.omega_max, float(scen.planner.epsilon), scen)
                if ok:
                    rec.update(reachable=True, how=how)
                    break
                rec["how"] = how
            if rec["reachable"]:
                poses.append((t, p, th))
            out.append(rec)
    return out
