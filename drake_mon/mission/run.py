"""The run of a mission: :class:`Mission` (a built diagram with its Simulator and Context,
re-armed for another run by :meth:`Mission.reset`) and :func:`simulate`, which keeps the
missions it built for reuse by their :func:`~drake_mon.mission.reuse.shape_key`
(:mod:`drake_mon.mission.diagram` describes the diagram and the run). Times in s.
"""

from __future__ import annotations

import time as _time

from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from drake_mon.mission import horizon
from drake_mon.mission.collect import _check_finite, collect_log
from drake_mon.mission.diagram import (build_mission_diagram, leader_sensors, resolve_engine,
                                       sensor_samples)
from drake_mon.mission.flight import replay as replay_wind
from drake_mon.mission.initial import set_initial_conditions
from drake_mon.mission.log import MissionLog
from drake_mon.mission.reuse import _replans, shape_key
from drake_mon.path import TargetModel
from drake_mon.scenario import Scenario
from drake_mon.systems.network import GraphProcess
from drake_mon.util.progress import SimulationBar


class Mission:
    """A built mission: its Diagram, handles, Simulator and Context, initial conditions set.

    ``run()`` flies the run (:func:`drake_mon.mission.horizon.fly`) and returns its log. ``t_final``
    (default: the scenario's) ends the run there; None flies the default horizon: t_f, then
    on until every γ_i has passed its intercept by Δ/4, watched by a Simulator monitor on the
    fleet's γ (the ``gamma`` output of ``coordination``), at most until
    :func:`drake_mon.scenario.horizon.longest`. The sensor and network sequences are computed for the
    longest the run can last. Callers that need more (events that change the mission, a
    termination condition of their own) can use ``simulator`` directly before ``run``; a
    monitor of their own needs an explicit ``t_final`` (the default horizon sets its own past
    t_f and clears it at the end).
    """

    def __init__(self, scenario: Scenario, plan, *, seed: int | None = None,
                 coordination: bool = True, t_final: float | None = None,
                 engine: str = "auto"):
        self.scenario, self.plan = scenario, plan
        self.seed = scenario.random_seed if seed is None else int(seed)
        self.t_final = scenario.t_final if t_final is None else float(t_final)
        self.coordination = bool(coordination)
        self.engine = resolve_engine(engine, scenario.n)
        t_end = scenario.longest_duration() if self.t_final is None else self.t_final
        self.diagram, self.handles = build_mission_diagram(
            scenario, plan, seed=self.seed, coordination=coordination, t_end=t_end,
            engine=self.engine)
        self.shape = shape_key(scenario, plan, coordination=self.coordination,
                               t_final=self.t_final, engine=self.engine)
        self.simulator = Simulator(self.diagram)
        ApplySimulatorConfig(scenario.simulator, self.simulator)
        self.context = self.simulator.get_mutable_context()
        set_initial_conditions(scenario, plan, self.diagram, self.handles, self.context)
        self.runs = 0

    def reset(self, scenario: Scenario | None = None, plan=None, *, seed: int | None = None,
              t_final: float | None = None):
        """Re-arms the built diagram for another run, as if it had just been built for
        ``scenario``, ``plan`` and ``seed`` (each default: the current one): the Context back
        to its defaults (``SetDefaultContext``) at t = 0, the logs emptied, the sensor and
        network sequences of the new seed (and noise, dropout, schedule) replayed, the
        vectorized blocks' gains and plan set as Context parameters, the initial conditions
        set. The log of the next run is that of a fresh build bit for bit.

        Raises ValueError when the new run needs another diagram (:func:`shape_key`: other
        vehicles, blocks, baked gains or plan, horizon, or a network linking other pairs)."""
        scenario = self.scenario if scenario is None else scenario
        plan = self.plan if plan is None else plan
        seed = scenario.random_seed if seed is None else int(seed)
        t_final = scenario.t_final if t_final is None else float(t_final)
        key = shape_key(scenario, plan, coordination=self.coordination, t_final=t_final,
                        engine=self.engine)
        if key != self.shape:
            raise ValueError("this run needs another mission diagram")
        h, context = self.handles, self.context
        if h.delivery is not None:
            network = GraphProcess.of(scenario, seed)
            h.delivery.set_network(network)  # raises ValueError (before any change) if not
            h.network = network
        if h.sensors is not None:
            model = TargetModel(scenario.target)
            h.timers = leader_sensors(scenario, model, seed)
            h.sensors.set_values(sensor_samples(scenario, model, seed, h.t_end, h.timers))
        if h.flight is not None:
            replay_wind(scenario, h.flight, seed)
        self.diagram.SetDefaultContext(context)
        context.SetTime(0.0)
        for sink in h.logs.values():
            sink.FindMutableLog(context).Clear()

        def sub(block):
            return self.diagram.GetMutableSubsystemContext(block.system, context)

        if self.engine == "vectorized":
            h.tracker.set_gains(sub(h.tracker), scenario.tracker, scenario.limits)
            h.tracker.set_plan(sub(h.tracker), plan)
            if self.coordination:
                h.coordination.set_gains(sub(h.coordination), scenario.coordination)
        set_initial_conditions(scenario, plan, self.diagram, h, context)
        self.scenario, self.plan, self.seed, self.t_final = scenario, plan, seed, t_final

    def run(self, progress: bool | None = None) -> MissionLog:
        """Flies the run and returns its log; ``log.ending`` says when and why it ended.
        Raises StageError when the state left the reals. ``progress``: see :func:`simulate`."""
        start = _time.perf_counter()
        self.simulator.Initialize()
        gamma = self.handles.coordination.GetOutputPort("gamma")
        t_max = self.scenario.longest_duration() if self.t_final is None else self.t_final
        what = "simulating" if self.handles.coordinated else "simulating without coordination"
        with SimulationBar(t_max, f"{self.scenario.name}: {what}",
                           self.handles.replanner, enabled=progress) as bar:
            on_step = bar.monitor if bar.active else None
            if self.scenario.monitoring is not None:
                ending = horizon.fly_monitoring(self.simulator, self.scenario,
                                                self.handles.target_time or gamma,
                                                self.t_final, on_step=on_step,
                                                replanner=self.handles.replanner)
            else:
                ending = horizon.fly(self.simulator, self.scenario, self.plan, gamma,
                                     self.t_final, on_step=on_step)
        wall = _time.perf_counter() - start
        self.runs += 1
        log = collect_log(self.scenario, self.handles, self.context, self.seed, ending.t_end,
                          wall)
        log.ending = ending
        _check_finite(log)
        return log


def simulate(scenario: Scenario, plan, *, seed: int | None = None, coordination: bool = True,
             t_final: float | None = None, engine: str = "auto",
             reuse: bool = True, progress: bool | None = None) -> MissionLog:
    """Simulates the mission with Drake's Simulator and returns its log.

    ``seed`` (default: the scenario's) seeds the sensor noise and the network; the same seed
    gives the same log bit for bit. ``coordination=False`` flies the nominal timing.
    ``t_final`` (default: the scenario's) ends the run at that time; None flies the default
    horizon of :mod:`drake_mon.mission.horizon` (at least t_f, then on until every vehicle's virtual
    time has passed its intercept). The log's ``ending`` says when and why the run ended.
    ``engine``: :data:`ENGINES`. ``progress``: a bar of the simulated time on stderr (None: as
    :mod:`drake_mon.util.progress` is configured, off unless the command line turned it on); it
    does not change the run.

    With ``reuse`` (the default) the diagram of an earlier call of the same shape
    (:func:`shape_key`) is re-armed (:meth:`Mission.reset`) instead of built again: the
    same log bit for bit, without the build, and nothing new for pydrake to keep
    (:data:`REUSED` missions are kept, the oldest dropped first; a mission in use is out of
    the store, so threads never share one). A mission that replans is always built afresh.
    """
    t_final = scenario.t_final if t_final is None else float(t_final)
    engine = resolve_engine(engine, scenario.n)
    if not reuse or _replans(scenario, coordination):  # a Replanner keeps records: fresh
        return Mission(scenario, plan, seed=seed, coordination=coordination,
                       t_final=t_final, engine=engine).run(progress=progress)
    key = shape_key(scenario, plan, coordination=coordination, t_final=t_final,
                    engine=engine)
    mission = _REUSABLE.pop(key, None)
    if mission is not None:
        try:
            mission.reset(scenario, plan, seed=seed, t_final=t_final)
        except ValueError:  # a network linking other pairs: a diagram of its own
            mission = None
    if mission is None:
        mission = Mission(scenario, plan, seed=seed, coordination=coordination,
                          t_final=t_final, engine=engine)
    try:
        return mission.run(progress=progress)
    finally:
        _REUSABLE[key] = mission  # most recently used last
        while len(_REUSABLE) > REUSED:
            _REUSABLE.pop(next(iter(_REUSABLE)))


REUSED = 4
"""How many built missions :func:`simulate` keeps for reuse (of distinct shapes)."""

_REUSABLE: dict = {}
