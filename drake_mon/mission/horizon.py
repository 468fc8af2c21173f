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
(:meth:`~drake_mon.planning.plan.Plan.virtual_target`);
:func:`drake_mon.metrics.horizon.beyond_t_f` checks, after the run, that the vehicles could
fly that continuation as far as the run took them: the speed it demands at the pace flown
against the vehicle limits, and its separation against d_safe.
"""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
from pydrake.systems.analysis import SimulatorStatus
from pydrake.systems.framework import EventStatus

from drake_mon.replanning.schedule import final_goal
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

    succeeded = EventStatus.Succeeded()  # made once, not at every step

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


def fly_monitoring(simulator, scenario, target_time_port, t_final=None, on_step=None,
                   replanner=None) -> Ending:
    """Advances an initialized monitoring mission to the end of its run: ``t_final`` when
    given; otherwise at least t_f, then on until every vehicle's target virtual time has
    passed its last intercept by Δ/4 (a Simulator monitor on ``target_time``), at most until
    :meth:`Scenario.monitoring_duration`. With a ``replanner``, its last intercepts are
    those of the rotation in force (:attr:`Replanner.goal
    <drake_mon.systems.replanner.Replanner.goal>`: reassignments move them).
    ``on_step(context)``, when given, is called after every step (progress)."""
    if t_final is not None:
        with watched(simulator, on_step):
            simulator.AdvanceTo(float(t_final))
        return Ending(float(t_final), "t_final")
    goal = final_goal(scenario) if replanner is None else (lambda: replanner.goal)
    return fly_until_passed(simulator, target_time_port, goal, float(scenario.t_f),
                            scenario.monitoring_duration(), ("schedule passed", "max_duration"),
                            on_step)
