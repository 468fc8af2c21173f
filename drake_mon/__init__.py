"""drake_mon: continuous monitoring of a path-constrained moving target by multiple UAVs.

The reference implementation of Tabasso, Kielas-Jensen, Cichella et al., "Continuous Monitoring
of a Path-Constrained Moving Target by Multiple UAVs" (JGCD 2021) as a Drake block diagram:
an offline Bernstein-polynomial planner (Problem 1), and online virtual-target tracking
(Problem 2), time coordination over a lossy switching network (Eq. 13/14) and the leaders'
pace law (Eq. 23), with the analysis of Theorem 1.

## Start here

A mission in five calls, each a page of this reference:

1. `drake_mon.scenario.load_scenario` — a scenario file, typed and validated
   (`drake_mon.scenario.Scenario`, every field with its unit);
2. `drake_mon.planning.planner.plan` — Problem 1: the trajectories
   (`drake_mon.planning.Plan`);
3. `drake_mon.mission.build_mission_diagram` — the block diagram (Drake `Diagram`) and the
   handles of its blocks; `drake_mon.mission.simulate` flies it and returns the log
   (`drake_mon.mission.log.MissionLog`); `drake_mon.mission.Mission` holds the diagram with
   its Simulator;
4. `drake_mon.metrics.evaluate_mission` — the run judged: intercepts, separation, Theorem 1's
   assumptions, the verdict (`drake_mon.metrics.MissionMetrics`);
5. `drake_mon.viz.figures.save_all` — the paper's figures from the log.

Then: the blocks (`drake_mon.systems`, one module per block of the paper's Fig. 2), the
analysis (`drake_mon.reports.verify.verify`: the PE condition, Theorem 1, certificates),
online replanning (`drake_mon.replanning`), campaigns
(`drake_mon.campaign.run_campaign`). The command line is `drake_mon.cli`; the README and
docs/ of the repository say what each command writes.
"""

__version__ = "0.1.0"
