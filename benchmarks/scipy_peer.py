"""The peers of the simulation benchmark: the same closed loop in plain numpy and scipy.

Benchmark-only code. It integrates the mission as one vectorized numpy right-hand side (the
way one would without Drake) that calls the mission's *own* law functions on arrays with
one entry per vehicle, so it cannot drift from the diagram when a law changes:

* the Tracker: :func:`~drake_mon.systems.vectorized.reference_from_table` (the plan's
  virtual targets p_i, p_i', p_i'') and :func:`~drake_mon.systems.tracker.kanayama_law`;
* the UAVs: :func:`~drake_mon.systems.uav.dubins_dynamics`;
* the time coordination, Eq. 13: :func:`~drake_mon.systems.coordination.neighbour_disagreement`
  and :func:`~drake_mon.systems.coordination.coordination_law`;
* the leaders' pace law, Eq. 23 in whichever form ``coordination.pace_law`` names:
  :func:`~drake_mon.systems.pace.measured_target_time` and
  :func:`~drake_mon.systems.pace.pace_law`, whose extra state (the rate-limited law's γ̇_d)
  the peer carries when the law returns its rate, the feedforward law's follower offset
  (:func:`~drake_mon.systems.pace.offset_rate`), and the initial state of ``PacePI``;

and the sampled parts: the network's updates (the pure functions of ``GraphProcess``: its
links and message vector; ``sampled`` or ``continuous`` delivery without delay) and the leaders'
sensor samples (``TargetSensor.sample_sequence``) at their rates. Two integrations of that one
right-hand side: :func:`simulate_scipy`, ``solve_ivp`` (RK45) restarted at every update (the
weak peer), and :func:`simulate_rk2`, a fixed-step RK2 (Heun, as Drake's
``RungeKutta2Integrator``) at the log step, the shipped integrator of the diagram (the
strong peer: a plain loop, no restart cost). The laws are looked up in their modules at
each call (``_pace.pace_law``), as the diagram's blocks do when they are built, so that a
law replaced there is flown by both. The benchmark fails when the strong peer's
position gap to the diagram exceeds :data:`GAP_LIMIT`.
"""

from __future__ import annotations

import types

import numpy as np
from scipy.integrate import solve_ivp

from drake_mon.mission import leader_sensors
from drake_mon.path import TargetModel
from drake_mon.systems import coordination as _coordination
from drake_mon.systems import pace as _pace
from drake_mon.systems import tracker as _tracker
from drake_mon.systems import uav as _uav
from drake_mon.systems import vectorized as _vectorized
from drake_mon.systems.network import GraphProcess
from drake_mon.systems.target_estimator import timing_samples

GAP_LIMIT = 1e-6
"""[m] The largest position gap between the diagram and the fixed-step peer the benchmark
accepts (both integrate the same laws with the same RK2 step: what is left is rounding)."""


def simulate_scipy(scenario, plan, seed=None, rtol=1e-6, atol=1e-8):
    """Simulates the mission with RK45; returns a dict with t, gamma, gamma_dot, uav_state
    (20 Hz)."""
    return _closed_loop(scenario, plan, seed, "rk45", rtol, atol)


def simulate_rk2(scenario, plan, seed=None):
    """Simulates the mission with fixed-step RK2 at the log step (``scenario.log_rate``);
    returns what :func:`simulate_scipy` returns."""
    return _closed_loop(scenario, plan, seed, "rk2")


def _rk2(rhs, t0, t1, x, h, args):
    """Heun's method from t0 to t1 in steps of h; (times, states (len, dim)) at each step's
    start, and the state at t1."""
    steps = max(1, int(round((t1 - t0) / h)))
    h = (t1 - t0) / steps
    times, states = [], []
    for k in range(steps):
        t = t0 + k * h
        times.append(t)
        states.append(x)
        k1 = rhs(t, x, *args)
        k2 = rhs(t + h, x + h * k1, *args)
        x = x + 0.5 * h * (k1 + k2)
    return np.array(times), np.array(states), x


class _Layout:
    """Where each block's state lies in the peer's state vector: [s, x (n), y (n), ψ (n),
    γ (n), γ̇ (n), χ_I (followers), the pace law's state (PacePI's: I, then γ̇_d if the law
    filters it, then the feedforward law's follower offset o)]."""

    def __init__(self, n, followers, pace_size):
        self.s = slice(0, 1)
        self.x, self.y, self.psi = (slice(1 + k * n, 1 + (k + 1) * n) for k in range(3))
        self.gamma, self.gamma_dot = slice(1 + 3 * n, 1 + 4 * n), slice(1 + 4 * n, 1 + 5 * n)
        chi_end = 1 + 5 * n + len(followers)
        self.chi = slice(1 + 5 * n, chi_end)
        self.pace = slice(chi_end, chi_end + pace_size)
        self.size = chi_end + pace_size


def _initial_state(scenario, plan, lay, pace0):
    from drake_mon.mission.initial import initial_poses
    x0 = np.zeros(lay.size)
    poses = initial_poses(scenario, plan)
    x0[lay.x], x0[lay.y], x0[lay.psi] = poses[:, 0], poses[:, 1], poses[:, 2]
    x0[lay.gamma] = [v.initial_gamma for v in scenario.vehicles]
    x0[lay.gamma_dot] = 1.0
    x0[lay.chi] = 1.0
    x0[lay.pace] = pace0
    return x0


def _right_hand_side(scenario, plan, lay, continuous):
    """f(t, x, messages, samples) of the closed loop, from the mission's law functions."""
    n = scenario.n
    leaders, followers = np.array(scenario.leaders, int), np.array(scenario.followers, int)
    nl = len(leaders)
    c = scenario.coordination
    limits = scenario.limits
    gains = types.SimpleNamespace(k_x=scenario.tracker.k_x, k_y=scenario.tracker.k_y,
                                  k_theta=scenario.tracker.k_theta)
    model = TargetModel(scenario.target)
    table = _vectorized.reference_table(plan)
    regions = max(plan.segments + 2, 3)
    offsets = np.arange(n) * regions
    feedforward = c.pace_law == "feedforward" and nl and len(followers)
    offset = c.pace_law == "feedforward"  # PacePI's state o, whether followers read it or not

    def rhs(t, x, msgs, samples):
        g, gd = x[lay.gamma], x[lay.gamma_dot]
        pose = (x[lay.x], x[lay.y], x[lay.psi])
        ref = _vectorized.reference_from_table(table, g, n, regions, plan.degree, offsets)
        command = _tracker.kanayama_law(pose, ref, gd, gains, limits)
        if continuous:  # the neighbours' current γ_j over the links of the last update
            A = msgs[0]
            e = _coordination.neighbour_disagreement(g, A @ g, 0.0, msgs[1], t, t)
        else:
            e = _coordination.neighbour_disagreement(g, msgs[:n], msgs[n:2 * n],
                                                     msgs[2 * n:3 * n], msgs[3 * n], t)
        pace_x = x[lay.pace]
        gamma_t = _pace.measured_target_time(samples[:, 0], samples[:, 1], samples[:, 2], t)
        flown = pace_x[nl:2 * nl] if len(pace_x) > nl else None
        gamma_dot_d, integral_dot, _, flown_dot = _pace.pace_law(
            g[leaders], gamma_t, pace_x[:nl], c, flown, samples[:, 1])
        pace = np.empty(n)
        pace[leaders] = gamma_dot_d
        pace[followers] = x[lay.chi]
        if feedforward:  # the followers' offset o, the filtered mean estimated rate
            pace[followers] += pace_x[2 * nl]
        gamma_ddot, chi_dot = _coordination.coordination_law(g, gd, pace, e, c)
        out = np.empty_like(x)
        out[lay.s] = model.true.speed(t)
        out[lay.x], out[lay.y], out[lay.psi] = _uav.dubins_dynamics(pose, command)
        out[lay.gamma] = gd
        out[lay.gamma_dot] = gamma_ddot
        out[lay.chi] = chi_dot[followers]
        pace_dot = [integral_dot] + ([] if flown_dot is None else [flown_dot])
        if offset:
            pace_dot.append([_pace.offset_rate(pace_x[2 * nl], samples[:, 1], c)])
        out[lay.pace] = np.concatenate(pace_dot)
        return out

    return rhs


def _closed_loop(scenario, plan, seed, method, rtol=1e-6, atol=1e-8):
    seed = scenario.random_seed if seed is None else seed
    net = scenario.network
    if net.delay.bound > 0 or net.delivery not in ("sampled", "continuous"):
        raise ValueError("the peer flies the undelayed sampled or continuous network only")
    continuous = net.delivery == "continuous"
    n = scenario.n
    model = TargetModel(scenario.target)
    network = GraphProcess(net, scenario.names, seed)
    t_end = scenario.duration()
    # The leaders' sensor samples (exogenous: the target's true trajectory and seeded noise).
    sensor_samples = timing_samples(scenario.target, leader_sensors(scenario, model, seed),
                                    t_end)[0].reshape(-1, len(scenario.leaders), 3)
    period = network.period
    assert abs(1.0 / scenario.target.sensor_rate - period) < 1e-12, "one sampling rate"
    log_times = np.arange(int(round(t_end * scenario.log_rate)) + 1) / scenario.log_rate
    pace0 = _pace.PacePI("peer/pace", scenario.coordination, len(scenario.leaders)).initial_state()
    lay = _Layout(n, scenario.followers, len(pace0))
    rhs = _right_hand_side(scenario, plan, lay, continuous)
    x = _initial_state(scenario, plan, lay, pace0)

    logs = []
    K = int(np.floor(t_end / period + 1e-9))
    for k in range(K + 1):
        t_k = k * period
        A = network.adjacency_at(k)
        msgs = ((A, A.sum(axis=1)) if continuous
                else GraphProcess.messages(A, x[lay.gamma], x[lay.gamma_dot], t_k))
        samples = sensor_samples[k]
        t_next = min((k + 1) * period, t_end)
        if t_next <= t_k + 1e-12:
            logs.append((np.array([t_k]), x[:, None]))
            break
        if method == "rk2":
            times, states, x = _rk2(rhs, t_k, t_next, x, 1.0 / scenario.log_rate,
                                    (msgs, samples))
            logs.append((times, states.T))
            continue
        inside = log_times[(log_times >= t_k - 1e-9) & (log_times < t_next - 1e-9)]
        sol = solve_ivp(rhs, (t_k, t_next), x, method="RK45", rtol=rtol, atol=atol,
                        t_eval=np.clip(np.append(inside, t_next), t_k, t_next),
                        args=(msgs, samples))
        logs.append((sol.t[:-1], sol.y[:, :-1]))
        x = sol.y[:, -1]
    t = np.concatenate([a for a, _ in logs])
    y = np.concatenate([b for _, b in logs], axis=1).T
    return {"t": t, "gamma": y[:, lay.gamma], "gamma_dot": y[:, lay.gamma_dot],
            "uav_state": np.stack([y[:, lay.x], y[:, lay.y], y[:, lay.psi]], axis=-1)}
