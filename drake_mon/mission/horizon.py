"""How long a mission is flown: the horizon follows the virtual time, not the clock.

The schedule of a mission is in virtual time: vehicle i flies over the target when its
virtual time reaches its intercept time, γ_i(t) = T_i (Eq. 2 with T_i = iΔ). When the target
is slower than its nominal profile the pace law slows the fleet (γ̇_d < 1) and the intercepts
come late in clock time, after t_f for the last ones; a run that stops at t = t_f would judge
an intercept its vehicle never got to.

* **Default** (no ``t_final``): the run lasts at least t_f and then on until every vehicle's
  virtual time has passed its intercept by the margin m = Δ/4
  (:func:`~drake_mon.scenario.horizon.margin`, the half-width of the closest-approach window
  of the intercept records), i.e. until
  min_i (γ_i − T_i) ≥ m. Drake's Simulator checks it after every step past t_f through a
  monitor (``Simulator.set_monitor``) that returns ``EventStatus.ReachedTermination``. A run
  in which some γ_i never gets there ends at :func:`~drake_mon.scenario.horizon.longest`,
  the clock time by which every vehicle would have got there at the slowest pace the bounds
  allow,
  max(t_f, max_i (T_i + m − γ_i(0)) / (1 − max(γ̇_i,max, γ̇_d,max))) ((4), (17)); its
  intercepts are then "not reached".
* **Explicit** ``t_final`` (the scenario's, or ``simulate(t_final=...)``): the run lasts
  exactly t_final, whether or not every intercept has been reached by then.

Beyond t_f the plans' virtual targets continue straight at their end velocity
(:meth:`~drake_mon.planning.plan.Plan.virtual_target`); :func:`beyond_t_f` checks, after the
run, that the vehicles could fly that continuation as far as the run took them: the speed it
demands at the pace flown against the vehicle limits, and its separation against d_safe.
"""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
from pydrake.systems.analysis import SimulatorStatus
from pydrake.systems.framework import EventStatus

from drake_mon.scenario.horizon import longest, margin

ENDINGS = {
    "t_final": "the run ends at t_final = {t:g} s, as given",
    "t_f": "every intercept was passed by Δ/4 at t_f = {t:g} s",
    "intercepts passed": "the run went on past t_f until every intercept was passed by Δ/4, "
                         "at t = {t:.2f} s",
    "longest": "the run went on past t_f to the longest default run, t = {t:.2f} s, and some "
               "virtual time never passed its intercept by Δ/4",
    "schedule passed": "the run went on until every vehicle had passed its last scheduled "
                       "intercept by Δ/4, at t = {t:.2f} s (monitoring)",
    "max_duration": "the run went on to the longest monitoring run, t = {t:.2f} s, and some "
                    "vehicle never passed its last scheduled intercept by Δ/4",
}
"""Why a run ended (:attr:`Ending.reason`) and how the verdict says it."""


@dataclasses.dataclass(frozen=True)
class Ending:
    """When and why a run ended: ``t_end`` [s] and ``reason``, a key of :data:`ENDINGS`."""

    t_end: float
    reason: str

    def explain(self) -> str:
        return ENDINGS[self.reason].format(t=self.t_end)


@contextlib.contextmanager
def watched(simulator, on_step):
    """While open, ``on_step(context)`` (a progress bar's :meth:`monitor
    <drake_mon.util.progress.SimulationBar.monitor>`) is called after every step of
    ``simulator``; None installs nothing (no monitor, no per-step cost)."""
    if on_step is None:
        yield
        return

    succeeded = EventStatus.Succeeded()  # made once: the monitor runs after every step

    def monitor(root_context):
        on_step(root_context)
        return succeeded

    simulator.set_monitor(monitor)
    try:
        yield
    finally:
        simulator.clear_monitor()


def fly(simulator, scenario, plan, gamma_port, t_final: float | None = None,
        on_step=None) -> Ending:
    """Advances an initialized ``simulator`` of the mission to the end of the run.

    ``gamma_port`` is a port of the simulated diagram's subsystems carrying (γ_1 … γ_n);
    it is read only past t_f, by the monitor. ``t_final`` None: the default horizon;
    otherwise the run ends at t_final. ``on_step(context)``, when given, is called after
    every step (progress).
    """
    if t_final is not None:
        with watched(simulator, on_step):
            simulator.AdvanceTo(float(t_final))
        return Ending(float(t_final), "t_final")
    goal = np.asarray(plan.intercept_times, float) + margin(scenario)
    return fly_until_passed(simulator, gamma_port, goal, float(scenario.t_f),
                            longest(scenario), ("intercepts passed", "longest"), on_step)


def fly_until_passed(simulator, port, goal, t_f: float, until: float, endings,
                     on_step=None) -> Ending:
    """Advances ``simulator`` to ``t_f``, then on until every entry of ``port`` (a port of
    a subsystem of the simulated diagram) has reached ``goal`` (an array, or a function
    returning the goal in force: read at each check), at most until ``until`` [s]
    (a Simulator monitor: one port evaluation and one comparison per step). The ending's
    reason is "t_f" when the goal was reached by t_f, else ``endings[0]`` (reached) or
    ``endings[1]`` (``until`` reached first). ``on_step(context)``: called after every step."""
    with watched(simulator, on_step):
        simulator.AdvanceTo(t_f)
    system = port.get_system()
    context = simulator.get_context()
    # The monitor is handed this same root context after every step; its subcontext is
    # looked up once (a per-step check costs a few µs: one port evaluation, one comparison).
    port_context = system.GetMyContextFromRoot(context)

    goal_now = goal if callable(goal) else (lambda: goal)

    def passed() -> bool:
        return bool((port.Eval(port_context) >= goal_now()).all())

    if passed():
        return Ending(t_f, "t_f")

    succeeded = EventStatus.Succeeded()  # made once (1.4 µs a step, measured)

    def monitor(root_context):
        if on_step is not None:
            on_step(root_context)
        if passed():
            return EventStatus.ReachedTermination(system, "every intercept passed by Δ/4")
        return succeeded

    simulator.set_monitor(monitor)
    try:
        status = simulator.AdvanceTo(until)
    finally:
        simulator.clear_monitor()
    done = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    return Ending(float(context.get_time()), endings[0] if done else endings[1])


def beyond_t_f(log, plan, scenario) -> dict:
    """Whether the vehicles could fly the plans' continuation beyond t_f as far as the run
    took them, γ ∈ [t_f, max_i γ_i(t_end)].

    The continuation of vehicle i is p_i(γ) = p_i(t_f) + p_i'(t_f)(γ − t_f): straight (ω = 0),
    at the reference speed v_r = γ̇_i ‖p_i'(t_f)‖ at the pace γ̇_i flown. ``speed``: v_r over
    the log samples with γ_i > t_f against [v_min, v_max] (the tracker saturates its command
    there, so a v_r outside cannot be followed; in a steady wind w, the airspeed
    ‖γ̇_i p_i'(t_f) − w‖); ``separation``: the least distance
    ‖p_i(γ) − p_j(γ)‖ between the continuations over the interval against d_safe (in closed
    form: each difference is linear in γ). ``flown`` is False when no virtual time passed
    t_f; then nothing is checked and ``holds`` is True.
    """
    t_f = float(plan.t_f)
    gamma_max = float(np.max(log.gamma[-1]))
    out = {"flown": gamma_max > t_f, "gamma_max": gamma_max, "t_f": t_f, "holds": True,
           "speed": None, "separation": None}
    if not out["flown"]:
        return out
    names = scenario.names
    p = plan.evaluate([t_f], 0)[:, 0]
    v = plan.evaluate([t_f], 1)[:, 0]
    lim = scenario.limits
    beyond = log.gamma > t_f
    wind = getattr(scenario, "wind", None)
    if wind is None or wind.steady() == (0.0, 0.0):
        v_r = np.where(beyond, log.gamma_dot * np.linalg.norm(v, axis=1), np.nan)
    else:  # in a steady wind w the limits bound the airspeed ‖γ̇ p' − w‖
        air = log.gamma_dot[..., None] * v[None] - np.asarray(wind.steady(), float)
        v_r = np.where(beyond, np.linalg.norm(air, axis=-1), np.nan)
    k_lo, i_lo = np.unravel_index(np.nanargmin(v_r), v_r.shape)
    k_hi, i_hi = np.unravel_index(np.nanargmax(v_r), v_r.shape)
    low, high = float(v_r[k_lo, i_lo]), float(v_r[k_hi, i_hi])
    speed = {"holds": bool(low >= lim.v_min and high <= lim.v_max),
             "min": low, "min_vehicle": names[i_lo], "min_time": float(log.t[k_lo]),
             "max": high, "max_vehicle": names[i_hi], "max_time": float(log.t[k_hi]),
             "v_min": float(lim.v_min), "v_max": float(lim.v_max)}
    span = gamma_max - t_f
    worst = (np.inf, None, t_f)
    for i in range(plan.n):
        for j in range(i + 1, plan.n):
            d0, dv = p[i] - p[j], v[i] - v[j]
            s = float(np.clip(-(d0 @ dv) / max(dv @ dv, 1e-300), 0.0, span))
            d = float(np.linalg.norm(d0 + s * dv))
            if d < worst[0]:
                worst = (d, [names[i], names[j]], t_f + s)
    separation = {"holds": bool(worst[0] >= scenario.d_safe), "worst": worst[0],
                  "pair": worst[1], "gamma": worst[2], "limit": float(scenario.d_safe)}
    out.update(holds=speed["holds"] and separation["holds"], speed=speed,
               separation=separation)
    return out


def beyond_t_f_phrase(check: dict) -> str:
    """What the verdict says when :func:`beyond_t_f` fails ("" when it holds or was not
    checked)."""
    if check["holds"] is not False:
        return ""
    parts = []
    s = check["speed"]
    if s["min"] < s["v_min"]:
        parts.append(f"{s['min_vehicle']} would fly at {s['min']:.3g} m/s < v_min = "
                     f"{s['v_min']:g} m/s at t = {s['min_time']:.1f} s")
    if s["max"] > s["v_max"]:
        parts.append(f"{s['max_vehicle']} would fly at {s['max']:.3g} m/s > v_max = "
                     f"{s['v_max']:g} m/s at t = {s['max_time']:.1f} s")
    sep = check["separation"]
    if not sep["holds"]:
        parts.append(f"{sep['pair'][0]}–{sep['pair'][1]} planned {sep['worst']:.3f} m apart "
                     f"< d_safe = {sep['limit']:g} m at γ = {sep['gamma']:.1f} s")
    return (f"beyond t_f = {check['t_f']:g} s (to γ = {check['gamma_max']:.1f} s) the plans "
            "cannot be flown: " + ", ".join(parts))
