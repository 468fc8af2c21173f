"""The initial guess of the planner: Dubins legs between the required poses, lengthened with
loops where v_min forces the vehicle to fly farther than the shortest path, flown at constant
speed and fitted with the piecewise Bézier curve by equality-constrained least squares.

The fit satisfies every linear constraint of the program exactly (continuity, boundary
positions and headings, the intercept position and heading), so the solver starts on the
linear constraint set, with speeds and turn rates near the middle of their ranges.

Why loops: between two required poses (t₀, p₀, ψ₀) and (t₁, p₁, ψ₁) the vehicle must fly at
least v_min(t₁ − t₀). When the shortest (Dubins) path is shorter, a smooth local solver
started from it cannot find the extra length — lengthening a straight line sideways changes
the speed only to second order — so the guess already contains it: k full circles of radius r
inserted along the leg, 2πkr = v_c(t₁ − t₀) − L_Dubins, with the cruise speed v_c and r chosen
so that the turn rate v_c/r stays at half the limit.
"""

from __future__ import annotations

import math

import numpy as np

from drake_mon import bernstein
from drake_mon.planning import linear
from drake_mon.planning.dubins import PieceChain, constant_speed_witness, dubins_path
from drake_mon.planning.problem import PlanningProblem, VehicleTask

TURN_FRACTION = 0.5
"""Turn rate of the guess's arcs and loops as a fraction of the plan's ω_max."""

SPEED_MARGIN = 0.1
"""The guess's cruise speeds keep this fraction of (v_max − v_min) from either limit."""

DETOUR_WIDENING = (1.0, 2.0, 4.0, 8.0)
"""Turn radii of the detour candidates, as multiples of the guess's turn radius v/(f ω_max)."""


def bending_energy(chain: PieceChain, speed: float) -> float:
    """∫‖p̈‖² dt [m²/s³] of ``chain`` flown at constant ``speed``: Σ v³κ²ℓ over its pieces
    (the planner's cost, for comparing candidate guesses)."""
    return float(sum(speed ** 3 * kappa ** 2 * ell for kappa, ell in chain.pieces))


LENGTH_TOLERANCE = 0.005
"""A lengthened leg is accepted within this fraction of the length it should have."""


def _bisect_length(make, lo: float, hi: float, length: float, steps: int = 30):
    """The chain ``make(x)`` whose length is ``length`` (within LENGTH_TOLERANCE), x ∈ [lo, hi]
    by bisection (length increasing in x); None when the length jumps over ``length`` (the
    Dubins word changed)."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        chain = make(mid)
        if abs(chain.length - length) <= LENGTH_TOLERANCE * length:
            return chain
        if chain.length >= length:
            hi = mid
        else:
            lo = mid
    return None


def _wider(p0, h0, p1, h1, radius, length):
    """The Dubins path of the smallest radius ≥ ``radius`` whose length is ``length``: wider
    turns fly farther at a lower turn rate. None when no radius up to 10⁴ × gives it."""
    def make(r):
        return dubins_path(p0, h0, p1, h1, r)
    r = radius
    for _ in range(40):
        if make(1.25 * r).length >= length:
            return _bisect_length(make, r, 1.25 * r, length)
        r *= 1.25
    return None


def _detour(p0, h0, p1, h1, radius, length, left: bool):
    """From (p0, h0) to (p1, h1) through a waypoint beside the midpoint of the chord, heading
    along the chord, offset so that the whole path has ``length``: one wide bulge instead of
    loops. None when no offset gives that length."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    chord = p1 - p0
    D = float(np.linalg.norm(chord))
    if D < 1e-9:
        return None
    u = chord / D
    n = np.array([-u[1], u[0]]) * (1.0 if left else -1.0)
    hw = math.atan2(u[1], u[0])
    mid = 0.5 * (p0 + p1)

    def make(delta):
        a = dubins_path(p0, h0, mid + delta * n, hw, radius)
        b = dubins_path(mid + delta * n, hw, p1, h1, radius)
        return PieceChain(p0, h0, a.pieces + b.pieces)

    hi = max(D, radius)
    for _ in range(30):
        if make(hi).length >= length:
            return _bisect_length(make, 0.0, hi, length)
        hi *= 2.0
    return None


def _loops(p0, h0, p1, h1, T, v_lo, v_hi, w, left):
    """The shortest Dubins path with k full loops inserted, k the smallest with a feasible
    speed, and its speed; None when no k up to 49 gives one."""
    chain = dubins_path(p0, h0, p1, h1, v_lo / w)
    for k in range(1, 50):
        if T <= 2.0 * math.pi * k / w:
            return None
        lower = max(v_lo, chain.length / (T - 2.0 * math.pi * k / w))
        if lower <= v_hi:
            v = lower + 0.25 * (v_hi - lower)
            chain = dubins_path(p0, h0, p1, h1, v / w)
            r = (v * T - chain.length) / (2.0 * math.pi * k)
            if r * w >= v * 0.999 or k == 49:
                return chain.with_loops(k, r, left), v
    return None


LEG_SOURCES = ("fit", "witness")
"""How :func:`initial_guess` flies a leg that must lose time. "fit" (default): the candidates
of :func:`_leg` (wider turns, a bulge, loops) picked by bending energy. "witness" (kept
for comparison): for the first leg of a re-anchored vehicle (a replan window's, from the
join pose to the intercept) the constant-speed flight of
:func:`drake_mon.planning.dubins.constant_speed_witness` — a Dubins path of radius ρ with k
loiter circles, flown at one speed in the guess's speed range with the turn rate at most
TURN_FRACTION ω_max (the fit where the witness finds none). The SQP needs several times
the iterations from the witness, and more of its guesses fall below v_min after the
least-squares fit (benchmarks/bench_window_guess.py; benchmarks/RESULTS.md, "Issue 20b"):
the Bézier segments of a window round the loiter circles off, so the loiter the guess flies
is not the one the fit keeps."""


def _witness_leg(p0, h0, p1, h1, T, problem: PlanningProblem, left: bool):
    """(chain, speed) of the constant-speed witness for a leg that must lose time (the
    Dubins path at the guess's cruise speed is shorter than v_lo T), or None."""
    if p1 is None or h1 is None:
        return None
    lim = problem.limits
    span = lim.v_max - lim.v_min
    v_lo, v_hi = lim.v_min + SPEED_MARGIN * span, lim.v_max - SPEED_MARGIN * span
    w = TURN_FRACTION * lim.omega_max
    if dubins_path(p0, h0, p1, h1, v_lo / w).length >= v_lo * T:
        return None  # no time to lose: the Dubins legs of _leg fly it
    found = constant_speed_witness(p0, h0, p1, h1, T, v_lo, v_hi, w)
    if found is None:
        return None
    v, rho, k = found
    chain = dubins_path(p0, h0, p1, h1, rho).with_loops(k, rho, left)
    return chain, chain.length / T


def _leg(p0, h0, p1, h1, T, problem: PlanningProblem, left: bool):
    """A PieceChain from (p0, h0) to (p1, h1) and its constant speed for a leg of T seconds.

    When the shortest path is too short for the leg at the slowest cruise speed, the vehicle
    must waste distance; the candidates are a Dubins path of wider turns, a wide bulge to
    one side of the chord (:func:`_detour`) and inserted loops (:func:`_loops`), and the one
    with the least bending energy (the planner's cost) is taken. Wide, gentle paths start the
    solver near the optimum, where loops start it far away.
    """
    lim = problem.limits
    span = lim.v_max - lim.v_min
    v_lo, v_hi = lim.v_min + SPEED_MARGIN * span, lim.v_max - SPEED_MARGIN * span
    w = TURN_FRACTION * lim.omega_max
    if p1 is None:  # free end position: fly straight on at the middle speed
        v = 0.5 * (v_lo + v_hi)
        return PieceChain(p0, h0, [(0.0, v * T)]), v
    D = float(np.linalg.norm(np.asarray(p1) - np.asarray(p0)))
    v = min(max(D / T, v_lo), v_hi)
    for _ in range(2):
        chain = dubins_path(p0, h0, p1, h1, v / w)
        L = chain.length
        if L / T > v_hi:
            v = L / T
        elif L / T >= v_lo:
            return chain, L / T
        else:
            break
    if L / T > v_hi:  # too far even for the guess; let the solver try
        tight = dubins_path(p0, h0, p1, h1, (L / T) / lim.omega_max)
        return tight, tight.length / T
    # Too short: lengthen it to the cruise speed a quarter into the feasible range.
    v = v_lo + 0.25 * (v_hi - v_lo)
    candidates = []
    for candidate in [_wider(p0, h0, p1, h1, v / w, v * T)] + [
            _detour(p0, h0, p1, h1, f * v / w, v * T, left) for f in DETOUR_WIDENING]:
        if candidate is not None:  # (not ``chain``: the fallback below is the Dubins path)
            candidates.append((candidate, candidate.length / T))
    looped = _loops(p0, h0, p1, h1, T, v_lo, v_hi, w, left)
    if looped is not None:
        candidates.append(looped)
    if not candidates:
        return chain, max(L / T, v_lo)
    return min(candidates, key=lambda c: bending_energy(c[0], c[1]))


def sampled_guess_path(problem: PlanningProblem, task: VehicleTask, times, vehicle: int,
                       legs: str = "fit"):
    """Positions and velocities (len(times), 2) of the guess path of one vehicle (``legs``:
    see LEG_SOURCES)."""
    pts = task.waypoints(problem.t_f)
    if pts[-1][0] < problem.t_f:
        pts.append((problem.t_f, None, None))
    times = np.asarray(times, float)
    pos = np.empty((len(times), 2))
    vel = np.empty((len(times), 2))
    p0, h0 = pts[0][1], pts[0][2]
    for j in range(len(pts) - 1):
        t0, t1 = pts[j][0], pts[j + 1][0]
        p1, h1 = pts[j + 1][1], pts[j + 1][2]
        left = vehicle % 2 == 0
        witness = legs == "witness" and j == 0 and task.start_velocity is not None
        found = _witness_leg(p0, h0, p1, h1, t1 - t0, problem, left) if witness else None
        chain, v = found or _leg(p0, h0, p1, h1, t1 - t0, problem, left)
        m = (times >= t0) & ((times <= t1) if j == len(pts) - 2 else (times < t1))
        s = (times[m] - t0) * (chain.length / (t1 - t0))
        pos[m], th = chain.sample(s)
        speed = chain.length / (t1 - t0)
        vel[m] = speed * np.stack([np.cos(th), np.sin(th)], axis=-1)
        p0, h0 = chain.end_pose()
        if p1 is not None:
            p0 = np.asarray(p1, float)
        if h1 is not None:
            h0 = h1
    return pos, vel


def initial_guess(problem: PlanningProblem, samples_per_segment: int = 0,
                  velocity_weight: float = 3.0, smoothing: float = 1.0,
                  legs: str = "fit") -> np.ndarray:
    """Control points (n, S, N+1, 2) of the initial guess (``legs``: see LEG_SOURCES).

    Least squares on the positions and velocities (weighted by ``velocity_weight`` seconds)
    of the guess paths at ``samples_per_segment`` points per segment, plus ``smoothing`` times
    ∫‖p̈‖² dt, subject to the linear constraints with the exact intercept position.
    """
    N, S, h = problem.degree, problem.segments, problem.h
    m = samples_per_segment or 4 * (N + 1)
    tau = (np.arange(m) + 0.5) / m
    B0 = bernstein.basis_matrix(N, tuple(tau))
    B1 = bernstein.basis_matrix(N - 1, tuple(tau)) @ bernstein.derivative_matrix(N) / h
    nv = linear.n_vars(problem)
    # Sample matrix for one coordinate, kron'd for (x, y) interleaving.
    A0 = np.kron(np.eye(S), np.kron(B0, np.eye(2)))  # (S m 2, nv)
    A1 = np.kron(np.eye(S), np.kron(B1, np.eye(2)))
    times = (np.arange(S)[:, None] * h + tau[None, :] * h).reshape(-1)
    Q = linear.acceleration_cost(problem)
    H = A0.T @ A0 + velocity_weight ** 2 * (A1.T @ A1) + smoothing * Q
    out = np.empty((problem.n, S, N + 1, 2))
    for i, task in enumerate(problem.tasks):
        pos, vel = sampled_guess_path(problem, task, times, i, legs)
        A_eq, b_eq, _, _ = linear.linear_constraints(problem, task, exact_intercept=True)
        g = A0.T @ pos.reshape(-1) + velocity_weight ** 2 * (A1.T @ vel.reshape(-1))
        ne = A_eq.shape[0]
        K = np.block([[H, A_eq.T], [A_eq, np.zeros((ne, ne))]])
        rhs = np.concatenate([g, b_eq])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:  # redundant boundary rows: the least-squares solution
            sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
        out[i] = sol[:nv].reshape(S, N + 1, 2)
    return out
