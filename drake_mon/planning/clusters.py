"""Solve what decouples apart: vehicles couple only through separation (Eq. 1), and only
where they come near each other.

:func:`plan_by_clusters` plans every vehicle alone first, samples every pair densely, and
couples only the pairs that come closer than the program's separation bound: the vehicles
joined by such pairs form a cluster, which is re-solved together with separation rows on the
pair-segments where its pairs come within a window of the bound, starting from the current
trajectories. Rounds repeat until no pair violates the bound (a re-solved cluster may come near
a vehicle outside it; the two clusters then merge). The work grows like the number of vehicles
plus the number of close pairs, not like the number of pairs.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse

from drake_mon.analysis.graphs import components
from drake_mon.planning.check import sample_fleet
from drake_mon.planning.problem import PlanningProblem

SEPARATION_WINDOW = 20.0
"""A coupled pair gets separation rows on every segment where its sampled distance is below
the program's bound plus this [m] (rows near activity; the rounds add any that were missed)."""

SAMPLES_PER_SEGMENT = 40
"""Samples per segment of the pair check between rounds (the final check samples ≥ 10⁴ per
vehicle)."""

COUPLING_MARGIN = 0.0
"""Pairs whose sampled distance is below the program's bound plus this [m] are coupled.
Measured on the ten-UAV benchmark: 1 m couples the whole fleet into one cluster (slower, and a
16 % costlier local optimum); 0 lets clusters grow only where a round needs it."""

MAX_ROUNDS = 8


@dataclasses.dataclass
class ClusterSolve:
    """One solve of one cluster: which vehicles, how many separation pair-segments, and what
    the solver reported."""

    vehicles: tuple
    pair_segments: int
    iterations: int
    status: str
    seconds: float
    pairs: tuple = ()
    """The (i, j, segments) with separation rows in this solve."""


def pair_distances(problem: PlanningProblem, control_points: np.ndarray) -> np.ndarray:
    """Smallest sampled distance (n, n, S) [m] of every pair on every segment (∞ on the
    diagonal)."""
    S = problem.segments
    _, p, _, _ = sample_fleet(problem, control_points, SAMPLES_PER_SEGMENT * S)
    p = p.reshape(problem.n, S, -1, 2)
    d = np.full((problem.n, problem.n, S), np.inf)
    for i in range(problem.n):
        if i + 1 < problem.n:
            dij = np.linalg.norm(p[i][None] - p[i + 1:], axis=-1).min(axis=-1)  # (n−i−1, S)
            d[i, i + 1:] = dij
            d[i + 1:, i] = dij
    return d


def _components(n: int, edges) -> list:
    """Connected components (sorted tuples) of the graph on range(n) with ``edges``
    (:func:`drake_mon.analysis.graphs.components`)."""
    edges = list(edges)
    rows = [i for i, _ in edges]
    cols = [j for _, j in edges]
    adjacency = scipy.sparse.coo_matrix((np.ones(len(edges)), (rows, cols)), shape=(n, n))
    return [tuple(c) for c in components(adjacency)]


class _Failed(Exception):
    pass


def plan_by_clusters(problem: PlanningProblem, start: np.ndarray, solve, tolerance: float,
                     succeeded=lambda status: True, pairs=()):
    """The fleet's control points from ``start`` (n, S, N+1, 2).

    ``solve(vehicles, pairs, control_points)`` solves Problem 1 for the cluster ``vehicles``
    with separation rows on ``pairs`` [(i, j, segments)] from the current control points and
    returns (control points of the whole fleet with the cluster's replaced, iterations,
    status). The rounds stop at the first solve whose status ``succeeded`` rejects (the log's
    last entry). ``pairs`` [(i, j, segments)] are coupled from the first solve on (a warm
    start passes those of the plan it starts from). Returns (control points,
    [ClusterSolve]).
    """
    cps = np.array(start, float)
    bound = problem.d_safe + problem.separation_margin
    log = []

    def run(vehicles, pairs):
        t0 = time.perf_counter()
        nonlocal cps
        cps, iterations, status = solve(list(vehicles), pairs, cps)
        log.append(ClusterSolve(tuple(vehicles), sum(len(s) for _, _, s in pairs), iterations,
                                status, time.perf_counter() - t0, tuple(pairs)))
        if not succeeded(status):
            raise _Failed

    coupled = {(min(i, j), max(i, j)): set(segs) for i, j, segs in pairs}
    try:
        _rounds(problem, run, lambda: cps, bound, tolerance, coupled)
    except _Failed:
        pass
    return cps, log


def _rounds(problem, run, current, bound, tolerance, coupled):
    """The clusters of ``coupled`` (each vehicle alone when there are none), then the rounds
    of coupling (module docstring)."""
    for cluster in _components(problem.n, coupled):
        members = set(cluster)
        run(cluster, [(i, j, tuple(sorted(segs))) for (i, j), segs in sorted(coupled.items())
                      if i in members and j in members])
    for _ in range(MAX_ROUNDS):
        d = pair_distances(problem, current())
        closest = d.min(axis=2)
        if not (closest < bound - tolerance).any():
            break
        changed = set()
        for i in range(problem.n):
            for j in range(i + 1, problem.n):
                if closest[i, j] >= bound + COUPLING_MARGIN and (i, j) not in coupled:
                    continue
                segs = coupled.setdefault((i, j), set())
                near = set(np.flatnonzero(d[i, j] < bound + SEPARATION_WINDOW).tolist())
                if not near <= segs:
                    segs |= near
                    changed.update((i, j))
        resolved = 0
        for cluster in _components(problem.n, coupled):
            if len(cluster) < 2 or not changed.intersection(cluster):
                continue
            resolved += 1
            members = set(cluster)
            pairs = [(i, j, tuple(sorted(segs))) for (i, j), segs in sorted(coupled.items())
                     if i in members and j in members]
            run(cluster, pairs)
        if not resolved:  # nothing new to couple: the solver could not separate them
            break
