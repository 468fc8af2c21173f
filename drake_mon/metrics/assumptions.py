"""Theorem 1's assumptions (4), (5), (17), (18) judged from the laws, not from the log.

(4) |γ̇_i − 1| ≤ γ̇_i,max, (5) |γ̈_i| ≤ γ̈_i,max, (17) |γ̇_d − 1| ≤ γ̇_d,max and (18)
|γ̈_d| ≤ γ̈_d,max are statements about what the coordination law (Eq. 13) and the pace law
(Eq. 23) output. Here they are evaluated by the very functions the mission's blocks are built
from — :func:`~drake_mon.systems.coordination.coordination_law`,
:func:`~drake_mon.systems.coordination.neighbour_disagreement`,
:func:`~drake_mon.systems.pace.pace_law`, :func:`~drake_mon.systems.pace.measured_target_time`
— on the run's continuous state (γ, γ̇, χ_I and the PacePI state, from the log) and on its
discrete inputs, which are pure functions of the scenario and seed: the leaders' sensor samples
(:meth:`~drake_mon.systems.target_timer.TargetSensor.sample_sequence`) and the network's
messages ([A_kγ(t_k), A_kγ̇(t_k), d_k, t_k] of :meth:`GraphProcess.messages`, or A_kγ(t) for
continuous delivery).

The inputs change only at events (sensor samples, network updates); between events the laws
are smooth in the state. Every quantity is evaluated at every event time τ, one-sided: τ⁺ with
the inputs that start at τ (t = 0⁺ included) and, for τ > 0, τ⁻ with those that end there.
The log's own sample times are not evaluation points, so the verdict and the worst values do
not depend on ``log_rate`` (the state at an event that is not a log sample is interpolated:
γ by cubic Hermite with γ̇, the others linearly). γ̈_d is the derivative of the pace law along
the flow with its inputs held (a one-sided difference of the law over 10⁻⁷ s; the paper's law is
piecewise linear in the state and time, so this is exact to rounding), and a jump
γ̇_d(τ⁺) ≠ γ̇_d(τ⁻) — the paper's law at every sensor sample — violates (18) outright: it is
reported with its size and time.

A monitoring run's pace input passes through the replanner's warp, which is not a pure function
of the scenario, and an old log has no PacePI state: for those the bounds fall back to finite
differences of the log, and say so (``method``).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from drake_mon.systems.coordination import coordination_law, neighbour_disagreement
from drake_mon.systems.network import GraphProcess
from drake_mon.systems.pace import measured_target_time, pace_law
from drake_mon.systems.target_estimator import timing_samples

EPS = 1e-7
"""The step [s] of the one-sided derivative of the pace law along the flow."""

JUMP_TOLERANCE = 1e-9
"""|γ̇_d(τ⁺) − γ̇_d(τ⁻)| above this is a jump (a discontinuous pace) [–]."""


def _interpolate(t_log, values, t, derivative=None):
    """values (K, m) at times t (M,): exact at log times, cubic Hermite with ``derivative``
    (K, m) or linear in between."""
    t_log = np.asarray(t_log, float)
    j = np.clip(np.searchsorted(t_log, t, side="right") - 1, 0, len(t_log) - 2)
    h = t_log[j + 1] - t_log[j]
    s = ((t - t_log[j]) / h)[:, None]
    y0, y1 = values[j], values[j + 1]
    if derivative is None:
        out = (1 - s) * y0 + s * y1
    else:
        d0, d1 = derivative[j] * h[:, None], derivative[j + 1] * h[:, None]
        out = ((2 * s ** 3 - 3 * s ** 2 + 1) * y0 + (s ** 3 - 2 * s ** 2 + s) * d0
               + (-2 * s ** 3 + 3 * s ** 2) * y1 + (s ** 3 - s ** 2) * d1)
    exact = np.abs(t_log[np.clip(np.searchsorted(t_log, t), 0, len(t_log) - 1)] - t) < 1e-9
    k = np.clip(np.searchsorted(t_log, t), 0, len(t_log) - 1)
    out[exact] = values[k[exact]]
    return out


def applicable(log, scenario) -> str:
    """"" when the laws can be evaluated on this log, else why not."""
    if not log.coordination:
        return "no coordination"
    if getattr(log, "pace_state", None) is None:
        return "the log has no PacePI state (an older file)"
    if scenario.monitoring is not None and scenario.monitoring.replan:
        return "a replanning run: the pace law's input passes through the replanner's warp"
    return ""


def law_values(log, scenario, sensors=None) -> dict:
    """γ̇, γ̈ (Eq. 13), γ̇_d, γ̈_d (Eq. 23) from the laws at every event, one-sided.

    Args:
        log: the MissionLog (with ``pace_state``).
        scenario: the Scenario flown.
        sensors: the leaders' TargetSensors (default: ``mission.leader_sensors`` of the log's
            seed — the sensors the mission replayed).

    Returns:
        dict of arrays over the evaluation points (each event time τ as τ⁺, then every τ > 0
        as τ⁻, sorted by time): ``t`` (M,), ``side`` (+1 / −1), ``gamma_dot`` (M, n),
        ``gamma_ddot`` (M, n), ``gamma_dot_d`` (M, n_l), ``gamma_ddot_d`` (M, n_l); and
        ``jumps``: (times (J,), sizes (J, n_l)) of γ̇_d(τ⁺) − γ̇_d(τ⁻) at every τ > 0.
    """
    c = scenario.coordination
    t_log = np.asarray(log.t, float)
    n, leaders = log.n, [int(i) for i in np.atleast_1d(log.leaders)]
    followers = [i for i in range(n) if i not in leaders]
    n_l = len(leaders)
    network, sensor_times, update_times, events, samples = _events(log, scenario, sensors)

    # The continuous state at the events.
    gamma_dot = _interpolate(t_log, log.gamma_dot, events)
    gamma = _interpolate(t_log, log.gamma, events, derivative=log.gamma_dot)
    chi = (_interpolate(t_log, log.chi_I[:, followers], events) if followers
           else np.zeros((len(events), 0)))
    pace_state = _interpolate(t_log, np.asarray(log.pace_state, float), events)
    integral = pace_state[:, :n_l]
    flown = pace_state[:, n_l:2 * n_l] if pace_state.shape[1] >= 2 * n_l else None
    offset = pace_state[:, 2 * n_l] if pace_state.shape[1] > 2 * n_l else None

    # Messages of every update, from the state at the update (the mission's Network).
    k_upd = np.arange(len(update_times))
    A = network.adjacency_sequence(len(update_times))
    upd_index = np.searchsorted(events, np.round(update_times, 12))
    g_u, gd_u = gamma[upd_index], gamma_dot[upd_index]
    continuous = scenario.network.delivery == "continuous"

    st = SimpleNamespace(
        c=c, n=n, leaders=leaders, followers=followers, events=events, gamma=gamma,
        gamma_dot=gamma_dot, chi=chi, integral=integral, flown=flown, offset=offset, A=A,
        k_upd=k_upd,
        update_times=update_times, g_u=g_u, gd_u=gd_u, continuous=continuous,
        sensor_times=sensor_times, samples=samples)
    return _one_sided(events, gamma_dot, _laws_at(st, +1), _laws_at(st, -1))


def _laws_at(st: SimpleNamespace, side: int) -> tuple:
    """(γ̇_d, γ̈_d, γ̈) at every event with the inputs of ``side`` (+1: from τ, −1: to τ), the
    state of the run at the events in ``st`` (:func:`law_values`)."""
    events, gamma = st.events, st.gamma
    # τ⁺: the last update at or before τ; τ⁻: the last one strictly before τ.
    ks = np.clip(np.searchsorted(st.update_times, events + 1e-9 * side, side="right") - 1,
                 0, len(st.update_times) - 1)
    Ak = st.A[ks]
    if st.continuous:
        S = np.einsum("mij,mj->mi", Ak, gamma)
        R = np.zeros_like(S)
    else:
        S = np.einsum("mij,mj->mi", Ak, st.g_u[ks])
        R = np.einsum("mij,mj->mi", Ak, st.gd_u[ks])
    d = Ak.sum(axis=2)
    t_k = st.update_times[st.k_upd[ks]][:, None]
    disagreement = neighbour_disagreement(gamma, S, R, d, t_k, events[:, None])
    # The leaders' sensor sample in force.
    js = np.searchsorted(st.sensor_times, events + 1e-9 * side, side="right") - 1
    sample = st.samples[js + 1]  # (M, n_l, 3); row 0 is the sample before the first
    v, I_dot, _, y_dot = _pace_at(st, sample, 0.0)
    rates = (I_dot, y_dot)
    v_step = _pace_at(st, sample, side * EPS, rates)[0]
    gamma_ddot_d = (v_step - v) / (side * EPS)
    pace = np.empty((len(events), st.n))
    pace[:, st.leaders] = v
    pace[:, st.followers] = st.chi
    if st.followers and st.offset is not None:  # feedforward: the followers' offset o
        pace[:, st.followers] += st.offset[:, None]
    gamma_ddot, _ = coordination_law(gamma, st.gamma_dot, pace, disagreement, st.c)
    return v, gamma_ddot_d, gamma_ddot


def _pace_at(st: SimpleNamespace, sample, dt: float, state_rates=None):
    """The pace law (Eq. 23) at events + dt [s] with the leaders' state advanced along its
    rates ``state_rates`` = (İ, ẏ) (None: the state at the events), reading the sensor
    ``sample`` in force."""
    g_lead = st.gamma[:, st.leaders]
    if state_rates is None:
        gl, I, y = g_lead, st.integral, st.flown
    else:
        gl = g_lead + dt * st.gamma_dot[:, st.leaders]
        I = st.integral + dt * state_rates[0]
        y = None if st.flown is None else st.flown + dt * state_rates[1]
    gt = measured_target_time(sample[..., 0], sample[..., 1], sample[..., 2],
                              st.events[:, None] + dt)
    return pace_law(gl, gt, I, st.c, y, sample[..., 1])


def _events(log, scenario, sensors):
    """The events of a run and what the laws read at them: the mission's Network (its graph
    process), the sensor sample times, the update times, the events (their union, sorted) and
    the leaders' sensor samples in force ((K + 1, n_l, 3): row k + 1 is sample k, row 0 the
    initial sample before k = 0)."""
    from drake_mon.mission import leader_sensors
    from drake_mon.path import TargetModel

    t_end = float(np.asarray(log.t, float)[-1])
    if sensors is None:
        sensors = leader_sensors(scenario, TargetModel(scenario.target), int(log.seed))
    network = GraphProcess.of(scenario, int(log.seed))
    sensor_times = sensors[0].sample_times(t_end)
    update_times = network.update_times(t_end)
    events = np.unique(np.round(np.concatenate([sensor_times, update_times]), 12))
    table, _ = timing_samples(scenario.target, sensors, t_end)
    samples = table.reshape(len(sensor_times), len(sensors), 3)  # (Ks, n_l, 3)
    initial = np.array([s.initial_sample(0.0)[0] for s in sensors])
    samples = np.concatenate([initial[None], samples])
    return network, sensor_times, update_times, events, samples


def _one_sided(events, gamma_dot, plus, minus) -> dict:
    """The law values of both sides merged in time order (τ⁺ at every event, τ⁻ at every
    τ > 0) and the jumps of γ̇_d between them (the dict :func:`law_values` returns)."""
    later = events > 0
    jumps = plus[0][later] - minus[0][later]
    order = np.argsort(np.concatenate([events, events[later]]), kind="stable")

    def both(i):
        return np.concatenate([plus[i], minus[i][later]])[order]

    return {"t": np.concatenate([events, events[later]])[order],
            "side": np.concatenate([np.ones(len(events)), -np.ones(int(later.sum()))])[order],
            "gamma_dot": np.concatenate([gamma_dot, gamma_dot[later]])[order],
            "gamma_dot_d": both(0), "gamma_ddot_d": both(1), "gamma_ddot": both(2),
            "jumps": (events[later], jumps)}


def jump_summary(times, sizes) -> dict | None:
    """The largest jump of γ̇_d, when, and how many events had one (None: γ̇_d continuous)."""
    a = np.abs(np.asarray(sizes)).max(axis=1) if np.size(sizes) else np.zeros(0)
    bad = a > JUMP_TOLERANCE
    if not bad.any():
        return None
    j = int(np.argmax(a))
    first = int(np.nonzero(bad)[0][0])
    return {"size": float(a[j]), "time": float(times[j]), "count": int(bad.sum()),
            "first_size": float(a[first]), "first_time": float(times[first])}
