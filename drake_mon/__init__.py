"""drake_mon: continuous monitoring of a path-constrained moving target by multiple UAVs.

The reference implementation of Tabasso, Kielas-Jensen, Cichella et al., "Continuous Monitoring
of a Path-Constrained Moving Target by Multiple UAVs" (JGCD 2021) as a Drake block diagram:
an offline Bernstein-polynomial planner (Problem 1), and online virtual-target tracking
(Problem 2), time coordination over a lossy switching network (Eq. 13/14) and the leaders'
pace law (Eq. 23), with the analysis of Theorem 1.
"""

__version__ = "0.1.0"
