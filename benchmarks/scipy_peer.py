"""The peers of the simulation benchmark: the same closed loop in plain numpy and scipy.

Benchmark-only code. It integrates the mission written as one vectorized numpy right-hand side
(the way one would without Drake): Target, Dubins UAVs, Kanayama tracking of p_i(γ_i), Eq. 13
with the network's messages (sampled delivery), the leaders' PacePI, and the sampled parts
(network updates and the leaders' sensor samples at their rates). Two integrations of that one
right-hand side: :func:`simulate_scipy`, ``solve_ivp`` (RK45) restarted at every update (the
weak peer), and :func:`simulate_rk2`, a fixed-step RK2 (Heun, as Drake's
``RungeKutta2Integrator``) at the log step, the shipped integrator of the diagram (the
strong peer: a plain loop, no restart cost). It draws the same graph sequence and sensor
samples as the Drake mission (the pure functions GraphProcess and TargetSensor), so both simulations fly the same mission;
the benchmark checks that their logs agree.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from drake_mon import bernstein
from drake_mon.mission import leader_sensors
from drake_mon.path import TargetModel
from drake_mon.systems.coordination import coordination_law, neighbour_disagreement
from drake_mon.systems.network import GraphProcess


class _PlanTable:
    """All vehicles' virtual targets at once: power-basis coefficients, uniform segments."""

    def __init__(self, plan):
        self.breaks = plan.segment_breaks
        self.h = np.diff(self.breaks)
        assert np.allclose(self.h, self.h[0]), "the peer assumes equal segments"
        N = plan.degree
        M = bernstein.bernstein_to_monomial(N)
        a = np.einsum("jk,iskd->isdj", M, plan.control_points)  # (n, S, 2, N+1) in τ
        self.a0 = a
        self.a1 = np.arange(1, N + 1) * a[..., 1:] / self.h[0]
        self.a2 = np.arange(1, N) * self.a1[..., 1:] / self.h[0]
        self.p_end = plan.evaluate([self.breaks[-1]], 0)[:, 0]
        self.v_end = plan.evaluate([self.breaks[-1]], 1)[:, 0]
        self.p_start = plan.evaluate([self.breaks[0]], 0)[:, 0]
        self.v_start = plan.evaluate([self.breaks[0]], 1)[:, 0]

    @staticmethod
    def _horner(c, tau):
        acc = c[..., -1]
        for j in range(c.shape[-1] - 2, -1, -1):
            acc = acc * tau[:, None] + c[..., j]
        return acc

    def __call__(self, gamma):
        n = len(gamma)
        S = len(self.h)
        k = np.clip(np.floor((gamma - self.breaks[0]) / self.h[0]).astype(int), 0, S - 1)
        tau = (gamma - self.breaks[k]) / self.h[0]
        idx = np.arange(n)
        p = self._horner(self.a0[idx, k], tau)
        d = self._horner(self.a1[idx, k], tau)
        dd = self._horner(self.a2[idx, k], tau)
        after = gamma > self.breaks[-1]
        before = gamma < self.breaks[0]
        if after.any():
            g = (gamma - self.breaks[-1])[:, None]
            p = np.where(after[:, None], self.p_end + self.v_end * g, p)
            d = np.where(after[:, None], self.v_end, d)
            dd = np.where(after[:, None], 0.0, dd)
        if before.any():
            g = (gamma - self.breaks[0])[:, None]
            p = np.where(before[:, None], self.p_start + self.v_start * g, p)
            d = np.where(before[:, None], self.v_start, d)
            dd = np.where(before[:, None], 0.0, dd)
        return p, d, dd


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


def _closed_loop(scenario, plan, seed, method, rtol=1e-6, atol=1e-8):
    seed = scenario.random_seed if seed is None else seed
    n = scenario.n
    leaders = np.array(scenario.leaders)
    followers = np.array(scenario.followers)
    c, tr, lim = scenario.coordination, scenario.tracker, scenario.limits
    model = TargetModel(scenario.target)
    table = _PlanTable(plan)
    network = GraphProcess(scenario.network, scenario.names, seed)
    t_end = scenario.duration()
    # The leaders' sensor samples (exogenous: the target's true trajectory and seeded noise).
    sensor_samples = [sensor.sample_sequence(t_end)
                      for sensor in leader_sensors(scenario, model, seed)]
    period = network.period
    assert abs(1.0 / scenario.target.sensor_rate - period) < 1e-12, "one sampling rate"
    log_times = np.arange(int(round(t_end * scenario.log_rate)) + 1) / scenario.log_rate

    # State: [s, x (n), y (n), ψ (n), γ (n), γ̇ (n), χ_I (followers), I (leaders)].
    nf, nl = len(followers), len(leaders)
    ix = slice(1, 1 + n)
    iy = slice(1 + n, 1 + 2 * n)
    ipsi = slice(1 + 2 * n, 1 + 3 * n)
    ig = slice(1 + 3 * n, 1 + 4 * n)
    igd = slice(1 + 4 * n, 1 + 5 * n)
    ichi = slice(1 + 5 * n, 1 + 5 * n + nf)
    iint = slice(1 + 5 * n + nf, 1 + 5 * n + nf + nl)

    x0 = np.zeros(1 + 5 * n + nf + nl)
    p0 = plan.evaluate([0.0], 0)[:, 0]
    d0 = plan.evaluate([0.0], 1)[:, 0]
    offsets = np.array([v.initial_pose_offset for v in scenario.vehicles])
    x0[ix] = p0[:, 0] + offsets[:, 0]
    x0[iy] = p0[:, 1] + offsets[:, 1]
    x0[ipsi] = np.arctan2(d0[:, 1], d0[:, 0]) + offsets[:, 2]
    x0[ig] = [v.initial_gamma for v in scenario.vehicles]
    x0[igd] = 1.0
    x0[ichi] = 1.0

    def rhs(t, x, msgs, samples):
        px, py, psi = x[ix], x[iy], x[ipsi]
        g, gd = x[ig], x[igd]
        p, d, dd = table(g)
        # Kanayama tracking (tracker.py).
        sp = np.hypot(d[:, 0], d[:, 1])
        v_r = sp * gd
        omega_r = gd * (d[:, 0] * dd[:, 1] - d[:, 1] * dd[:, 0]) / (sp * sp)
        cs, sn = np.cos(psi), np.sin(psi)
        dx, dy = p[:, 0] - px, p[:, 1] - py
        ex = cs * dx + sn * dy
        ey = -sn * dx + cs * dy
        cos_e = (d[:, 0] * cs + d[:, 1] * sn) / sp
        sin_e = (d[:, 1] * cs - d[:, 0] * sn) / sp
        v = np.clip(v_r * cos_e + tr.k_x * ex, lim.v_min, lim.v_max)
        w = np.clip(omega_r + v_r * (tr.k_y * ey + tr.k_theta * sin_e), -lim.omega_max,
                    lim.omega_max)
        # Eq. 13 with the messages (coordination.py) and the pace law (pace.py); the gains
        # are read by the mission's own law functions from the scenario's config.
        S, R, d, t_k = msgs[:n], msgs[n:2 * n], msgs[2 * n:3 * n], msgs[3 * n]
        e = neighbour_disagreement(g, S, R, d, t_k, t)
        gamma_t = samples[:, 0] + samples[:, 1] * (t - samples[:, 2])
        err = gamma_t - g[leaders]
        u = 1.0 + c.kp * err + c.ki * x[iint]
        hi, lo = 1.0 + c.gamma_dot_d_max, 1.0 - c.gamma_dot_d_max
        gdd_d = np.clip(u, lo, hi)
        wind = ((u > hi) & (err > 0)) | ((u < lo) & (err < 0))
        pace = np.empty(n)
        pace[leaders] = gdd_d
        pace[followers] = x[ichi]
        gamma_ddot, chi_dot = coordination_law(g, gd, pace, e, c)
        out = np.empty_like(x)
        out[0] = model.true.speed(t)
        out[ix] = v * cs
        out[iy] = v * sn
        out[ipsi] = w
        out[ig] = gd
        out[igd] = gamma_ddot
        out[ichi] = chi_dot[followers]
        out[iint] = np.where(wind, 0.0, err)
        return out

    logs = []
    x = x0
    K = int(np.floor(t_end / period + 1e-9))
    for k in range(K + 1):
        t_k = k * period
        A = network.adjacency_at(k)
        msgs = GraphProcess.messages(A, x[ig], x[igd], t_k)
        samples = np.array([seq[k] for seq in sensor_samples])
        t_next = min((k + 1) * period, t_end)
        if t_next <= t_k + 1e-12:
            logs.append((np.array([t_k]), x[:, None]))
            break
        if method == "rk2":
            times, states, x = _rk2(rhs, t_k, t_next, x, 1.0 / scenario.log_rate,
                                    (msgs, samples.copy()))
            logs.append((times, states.T))
            continue
        inside = log_times[(log_times >= t_k - 1e-9) & (log_times < t_next - 1e-9)]
        sol = solve_ivp(rhs, (t_k, t_next), x, method="RK45", rtol=rtol, atol=atol,
                        t_eval=np.clip(np.append(inside, t_next), t_k, t_next),
                        args=(msgs, samples.copy()))
        logs.append((sol.t[:-1], sol.y[:, :-1]))
        x = sol.y[:, -1]
    t = np.concatenate([a for a, _ in logs])
    y = np.concatenate([b for _, b in logs], axis=1).T
    return {"t": t, "gamma": y[:, ig], "gamma_dot": y[:, igd],
            "uav_state": np.stack([y[:, ix], y[:, iy], y[:, ipsi]], axis=-1)}
