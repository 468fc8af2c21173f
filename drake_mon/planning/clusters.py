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

from drake_mon.util.graph import components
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

MAX_COUPLED = 8
"""Clusters of up to this many vehicles are solved as one program; larger ones by priority
planning (:func:`_priority_sweep`), a few vehicles at a time against the others' plans.
Measured (SQP, CPU seconds under load): twenty_uav's 18-vehicle program takes ~0.7 s per SQP
iteration and the sweep halves the plan's time at 4.6 % more cost; but splitting ten_uav's
8-vehicle cluster took 25 s instead of 2 s at 24 % more cost, and five_uav's 5-vehicle one
0.6 s instead of 0.5 s: up to 8 vehicles the coupled program is both faster and cheaper (see
benchmarks/RESULTS.md, "Issue 23")."""

PRIORITY_WINDOW = 3
"""Vehicles solved together in each step of a priority sweep (:func:`_priority_sweep`)."""

GROW = 2
"""A priority window whose solve fails is solved again grown by this many of its nearest
coupled vehicles at a time (:func:`_grown_window`), up to :data:`MAX_COUPLED` vehicles, before
the sweep gives up and the cluster is solved as one program."""

OBSTACLE_WINDOW = 5.0
"""A priority sweep's window gets separation rows from an earlier vehicle's plan on every
segment where they come within the program's bound plus this [m]. Measured on twenty_uav
(SQP): 5 m and 20 m give the same plan and time; IPOPT, which keeps every row in its KKT
system, pays for each (20 m: 440 s, 1532 iterations, loaded)."""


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
    obstacles: tuple = ()
    """The (i, j, segments) with separation rows of vehicle i from vehicle j's plan held
    fixed (a priority sweep's solves)."""
    discarded: bool = False
    """A failed solve of a priority sweep: its point was not taken (the window was grown, or
    the cluster solved as one program)."""
    accepted: bool = False
    """A priority window whose solve did not succeed but whose status ``window_accepts``
    takes (the SQP stalled at a feasible point): its point was taken."""


def pair_distances(problem: PlanningProblem, control_points: np.ndarray,
                   samples: int | None = None) -> np.ndarray:
    """Smallest sampled distance (n, n, S) [m] of every pair on every segment (∞ on the
    diagonal), at ``samples`` per vehicle (default :data:`SAMPLES_PER_SEGMENT` per segment;
    the dense check's number gives the check's own samples)."""
    S = problem.segments
    samples = SAMPLES_PER_SEGMENT * S if samples is None else samples
    _, p, _, _ = sample_fleet(problem, control_points, samples)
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
                     succeeded=lambda status: True, pairs=(), max_coupled=None, judge=None,
                     window_accepts=lambda status: False):
    """The fleet's control points from ``start`` (n, S, N+1, 2).

    ``solve(vehicles, pairs, control_points, obstacles=())`` solves Problem 1 for the cluster
    ``vehicles`` with separation rows on ``pairs`` [(i, j, segments)] and, for ``obstacles``
    [(i, j, segments)], separation rows of vehicle i from vehicle j's current plan held fixed,
    from the current control points, and returns (control points of the whole fleet with the
    cluster's replaced, iterations, status). The rounds stop at the first solve whose status
    ``succeeded`` rejects (the log's last entry). ``pairs`` [(i, j, segments)] are coupled
    from the first solve on (a warm start passes those of the plan it starts from).

    A cluster of more than ``max_coupled`` vehicles (default :data:`MAX_COUPLED`; None or 0
    means no limit) is solved by priority planning (:func:`_priority_sweep`) instead of as one
    program. ``judge(control_points)``, when given, is the dense pair check: (n, n, S) smallest
    distances [m] at the final check's sampling; once the rounds' coarse sampling finds no
    pair too near, pair-segments the judge finds too near are coupled and the rounds go on.
    A priority window's solve whose status ``window_accepts`` (a feasible stall) is taken
    like a success (``accepted`` in the log). Returns (control points, [ClusterSolve]).
    """
    cps = np.array(start, float)
    bound = problem.d_safe + problem.separation_margin
    log = []
    limit = MAX_COUPLED if max_coupled is None else (max_coupled or problem.n)

    def run(vehicles, pairs, obstacles=(), strict=True):
        t0 = time.perf_counter()
        nonlocal cps
        out, iterations, status = (solve(list(vehicles), pairs, cps, obstacles) if obstacles
                                   else solve(list(vehicles), pairs, cps))
        ok = succeeded(status)
        taken = not ok and not strict and window_accepts(status)
        ok = ok or taken
        log.append(ClusterSolve(tuple(vehicles), sum(len(s) for _, _, s in pairs), iterations,
                                status, time.perf_counter() - t0, tuple(pairs),
                                tuple(obstacles), discarded=not (ok or strict),
                                accepted=taken))
        if ok or strict:
            cps = out
        if strict and not ok:
            raise _Failed
        return ok

    coupled = {(min(i, j), max(i, j)): set(segs) for i, j, segs in pairs}
    try:
        _rounds(problem, run, lambda: cps, bound, tolerance, coupled, limit, judge)
    except _Failed:
        pass
    return cps, log


def priority(problem: PlanningProblem, vehicles) -> list:
    """The vehicles in priority order: the earlier intercept first (it has less time to give
    way), then the fleet's order."""
    return sorted(vehicles, key=lambda i: (problem.tasks[i].intercept.time, i))


def _pairs_within(coupled, members):
    return [(i, j, tuple(sorted(segs))) for (i, j), segs in sorted(coupled.items())
            if i in members and j in members and segs]


def _solve_cluster(problem, run, cluster, coupled, limit, changed, current, bound):
    """Re-solves ``cluster``: as one program up to ``limit`` vehicles, else by a priority sweep
    (:func:`_priority_sweep`); a sweep whose solve fails falls back to the one program."""
    members = set(cluster)
    if len(cluster) <= limit or not _priority_sweep(problem, run, cluster, coupled, changed,
                                                    PRIORITY_WINDOW, current, bound):
        run(cluster, _pairs_within(coupled, members))


def _near_segments(problem, control_points, members, others, bound) -> dict:
    """{(i, j): segments} (i < j) where a vehicle of ``members`` and one of ``others`` come
    within ``bound`` + :data:`OBSTACLE_WINDOW` at the rounds' coarse sampling."""
    S = problem.segments
    _, p, _, _ = sample_fleet(problem, control_points, SAMPLES_PER_SEGMENT * S)
    p = p.reshape(problem.n, S, -1, 2)
    out = {}
    others = [w for w in others if w not in members]
    if not others:
        return out
    for u in members:
        d = np.linalg.norm(p[u][None] - p[others], axis=-1).min(axis=-1)  # (len(others), S)
        for w, dw in zip(others, d):
            near = np.flatnonzero(dw < bound + OBSTACLE_WINDOW)
            if len(near):
                out[(min(u, w), max(u, w))] = set(near.tolist())
    return out


def _priority_sweep(problem, run, cluster, coupled, changed, window: int, current,
                    bound) -> bool:
    """Priority planning of a cluster over a sliding window: in :func:`priority` order
    v_0, v_1, …, the vehicles v_k … v_{k+W−1} (W = ``window``) are solved as one program with
    their coupled pair-segments as separation rows, and with separation rows from the current
    (final) plans of the vehicles before v_k that come near them (moving obstacles: the
    pair-segments within the coupling window at the current plans join ``coupled``); then v_k
    is final and the window moves on by one; a window whose solve fails is grown by its
    nearest coupled vehicles (:func:`_grown_window`). So each vehicle is final after a solve that saw
    the next W − 1 vehicles' needs (a vehicle planned only for itself can park on a later
    vehicle's intercept), and every coupled pair-segment is held at the last solve of the
    later vehicle of its pair, against the final plan of the earlier. The sweep starts at the
    first window that holds a vehicle of ``changed`` (the windows before it see the same
    problem as before). Returns False at the first window that fails however grown."""
    order = priority(problem, cluster)
    first = min(order.index(v) for v in changed if v in order)
    for k in range(max(0, first - window + 1), max(1, len(order) - window + 1)):
        members = order[k:k + window]
        for key, segs in _near_segments(problem, current(), members, order[:k],
                                        bound).items():
            coupled.setdefault(key, set()).update(segs)
        pairs = _pairs_within(coupled, set(members))
        obstacles = [(u, w, tuple(sorted(coupled.get((min(u, w), max(u, w)), ()))))
                     for u in members for w in order[:k]]
        obstacles = [o for o in obstacles if o[2]]
        if not pairs and not obstacles:
            continue
        if not run(members, pairs, obstacles, strict=False) and not _grown_window(
                problem, run, members, order, k, coupled, current, bound):
            return False
    return True


def _grown_window(problem, run, members, order, k, coupled, current, bound) -> bool:
    """A failed window of a priority sweep solved again, grown by its :data:`GROW` nearest
    coupled vehicles at a time (the vehicles of ``order`` with a coupled pair-segment to one
    of the window's, nearest first by their smallest sampled distance to it; an earlier,
    final vehicle taken in is planned again, the others before v_k stay obstacles) until a
    solve succeeds or the window would exceed :data:`MAX_COUPLED` vehicles. Returns whether
    one succeeded."""
    grown = list(members)
    cluster = set(order)
    distance = pair_distances(problem, current()).min(axis=2)
    while len(grown) + 1 <= MAX_COUPLED:
        near = {w for (i, j), segs in coupled.items() if segs for u, w in ((i, j), (j, i))
                if u in grown and w not in grown and w in cluster}
        if not near:
            return False
        room = MAX_COUPLED - len(grown)
        grown += sorted(near, key=lambda w: (min(distance[u, w] for u in grown), w))[
            :min(GROW, room)]
        before = [w for w in order[:k] if w not in grown]
        for key, segs in _near_segments(problem, current(), grown, before, bound).items():
            coupled.setdefault(key, set()).update(segs)
        pairs = _pairs_within(coupled, set(grown))
        obstacles = [(u, w, tuple(sorted(coupled.get((min(u, w), max(u, w)), ()))))
                     for u in grown for w in before]
        if run(grown, pairs, [o for o in obstacles if o[2]], strict=False):
            return True
    return False


def _rounds(problem, run, current, bound, tolerance, coupled, limit=None, judge=None):
    """The clusters of ``coupled`` (each vehicle alone when there are none), then the rounds
    of coupling (module docstring)."""
    limit = limit or problem.n
    for cluster in _components(problem.n, coupled):
        _solve_cluster(problem, run, cluster, coupled, limit, set(cluster), current, bound)
    for _ in range(MAX_ROUNDS):
        d = pair_distances(problem, current())
        closest = d.min(axis=2)
        if not (closest < bound - tolerance).any():
            if judge is None:
                break
            # The coarse sampling sees no pair too near: the judge's dense sampling decides.
            d = judge(current())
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
            _solve_cluster(problem, run, cluster, coupled, limit, changed, current, bound)
        if not resolved:  # nothing new to couple: the solver could not separate them
            break
