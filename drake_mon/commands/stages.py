"""The library stages a command runs, each inside :func:`drake_mon.util.errors.stage` naming
the fields most likely at fault when it fails on input that passed validation: loading the
scenario, planning (or reading ``--plan``), simulating."""

from __future__ import annotations

from drake_mon.util.errors import stage

PLANNING_SUSPECTS = ("planner.solver, planner.max_iterations, planner.tolerance, the vehicles' "
                     "positions and headings, limits")
SIMULATION_SUSPECTS = ("simulator.integration_scheme, simulator.max_step_size, "
                       "simulator.accuracy, the coordination and tracker gains")


def load_scenario(path):
    """The scenario of the file ``path``, validated (:func:`drake_mon.scenario.load_scenario`)."""
    from drake_mon.scenario import load_scenario as load
    return load(path)


def plan_for(scenario, plan_path, warm_start=None, workers=1):
    """(plan, planned): the plan of ``--plan`` (checked against the scenario) or a new one
    (from the plan file ``warm_start`` when given; ``workers`` processes for the clusters
    solved apart)."""
    from drake_mon.planning import load_plan, plan

    if plan_path:
        return load_plan(plan_path, scenario=scenario), False
    from drake_mon.util import progress

    start = None if warm_start is None else load_plan(warm_start)
    with stage("planning", PLANNING_SUSPECTS):
        return plan(scenario, warm_start=start, progress=progress.enabled(),
                    workers=workers), True


def simulate(scenario, the_plan, **kwargs):
    """The mission's log (:func:`drake_mon.mission.simulate` with ``kwargs``)."""
    from drake_mon.mission import simulate as run

    with stage("simulation", SIMULATION_SUSPECTS):
        return run(scenario, the_plan, **kwargs)
