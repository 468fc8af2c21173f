"""A flyable plan by construction: the plan in force, then a holding loiter.

Before a replan solves anything, each vehicle already has somewhere to go: the rest of the
plan in force and then a holding pattern. :func:`fallback_plan` builds it in closed form from
the plan in force and the window's start γ_a, on the fleet's virtual time γ:

1. **The plan in force to its end** γ_e: its segments from the one holding γ_a on (the very
   same Bézier curves, so the switch changes nothing the vehicles fly before γ_e); from the
   straight continuation of a plan whose end is already behind γ_a, a straight segment.
2. **A transition** of degree N over h_t: the first three control points hold the end's
   p, p', p'' (C², :func:`hermite_ends`), the last three the loiter's entry (speed v_L,
   its heading, curvature ±1/R), the free middle ones those of least jerk.
3. **The loiter**: ``loops`` circles of radius R flown at v_L, each quarter circle a degree-N Bézier whose ends hold
   the circle's exact p, p', p'' (so the quarters join C²) and whose middle control points
   are the least-squares fit of the arc (radial error ≈ 1e-8 R at N = 7).

With one R and one ω_L for the fleet, vehicle i's loiter is c_i + R u(φ_i ± ω_L t) (u the
unit vector of an angle), so two vehicles turning the same way keep
|Δc + R(u(φ_i + σω_L t) − u(φ_j + σω_L t))| ≥ | |Δc| − 2R |sin((φ_i − φ_j)/2)| |
(:func:`closed_form_separation`; vehicles abreast with one heading keep their offsets).
Placement: for each R (:data:`RADII` × the tightest v_L/ω_max), sense σ and transition
length (:data:`STRETCH` × h_t), the vehicles are placed in turn, each choosing its entry —
straight ahead or turning in at once along the circle tangent at its end, after a distance set
by a mean speed of :data:`LEADS`, σ or −σ — as the first whose transition keeps the limits and
whose sampled path stays d_safe + :data:`SEPARATION_ROOM` from the vehicles placed before.
The whole plan is then checked by dense sampling (:func:`~drake_mon.planning.check.
check_flyable`) like any plan; the first placement that passes is returned.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from drake_mon import bernstein
from drake_mon.planning.check import check_flyable
from drake_mon.planning.plan import Plan, PlanReport

RADII = (1.5, 2.5, 4.0)
"""Loiter radii tried, as multiples of the tightest v_L/ω_max [m/m]."""

LEADS = (0.5, 0.25, 0.75, 0.0, 1.0)
"""A vehicle's transition's mean speed tried, as places between the least and the largest
of its end speed and v_L (widened by a tenth of the speed range, inside the limits): the
distance it covers in h_t, which places its circle; the first that keeps the closed-form
distance is taken."""

STRETCH = (1.0, 2.0, 4.0)
"""Transition durations tried, as multiples of the shortest h_t [s/s]."""

SEPARATION_ROOM = 1.0
"""Closed-form distance on the circles sought beyond d_safe [m] (the transitions and the
fit's ripple are the dense check's)."""

TURN_SHARE = 0.8
"""The loiter's turn rate ω_L as a share of the limit ω_max (room for the fit's ripple)."""

SPEED_SHARE = 0.1
"""The loiter's speed v_L = v_min + this × (v_max − v_min) [m/s]: slow, to lose time."""


@dataclasses.dataclass
class Fallback:
    """A fallback plan and how it was placed."""

    plan: Plan
    """On γ: the plan in force from the segment holding γ_a, the transitions, the loiters."""
    report: PlanReport
    """The dense check of the whole plan (speed, turn rate, separation, continuity)."""
    loiter_start: float
    """γ at which the first vehicle enters its loiter [s]."""
    radius: float
    turn: int
    """σ: +1 counter-clockwise, −1 clockwise."""
    centers: np.ndarray
    """(n, 2) loiter centres [m]."""
    closed_form_separation: float
    """The least pairwise distance on the circles by the closed form above [m]."""


@dataclasses.dataclass(frozen=True)
class _End:
    """A vehicle's state where the plan in force ends: γ, p, p', p''."""
    gamma: float
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray


def hermite_ends(p, v, a, duration: float, degree: int) -> np.ndarray:
    """The first three control points (3, 2) of a degree-N Bézier over ``duration`` whose
    start holds p [m], p' [m/s] and p'' [m/s²]; the last three, reversed, from the end's
    (p, −p', p'')."""
    N, h = degree, float(duration)
    P0 = np.asarray(p, float)
    P1 = P0 + np.asarray(v, float) * h / N
    P2 = 2.0 * P1 - P0 + np.asarray(a, float) * h * h / (N * (N - 1))
    return np.array([P0, P1, P2])


def _quarter_arc(degree: int) -> np.ndarray:
    """(N + 1, 2) control points of the unit quarter circle θ = πτ/2, τ ∈ [0, 1], centre 0:
    the ends hold the circle's p, dp/dτ, d²p/dτ², the middle points fit it by least squares."""
    N = degree
    k = 0.5 * math.pi
    head = hermite_ends([1.0, 0.0], [0.0, k], [-k * k, 0.0], 1.0, N)
    tail = hermite_ends([0.0, 1.0], [k, 0.0], [0.0, -k * k], 1.0, N)[::-1]  # reversed time
    cp = np.zeros((N + 1, 2))
    cp[:3], cp[N - 2:] = head, tail
    free = list(range(3, N - 2))
    if free:
        tau = np.linspace(0.0, 1.0, 64)
        B = bernstein.basis_matrix(N, tuple(tau))
        circle = np.stack([np.cos(k * tau), np.sin(k * tau)], axis=1)
        fixed = [j for j in range(N + 1) if j not in free]
        rhs = circle - B[:, fixed] @ cp[fixed]
        cp[free] = np.linalg.lstsq(B[:, free], rhs, rcond=None)[0]
    return cp


def _mean_speeds(speed, v_l, limits):
    """The transition mean speeds of :data:`LEADS` for a vehicle ending at ``speed`` [m/s]."""
    room = 0.1 * (limits.v_max - limits.v_min)
    lo = max(min(speed, v_l) - room, limits.v_min + 0.5 * room)
    hi = min(max(speed, v_l) + room, limits.v_max - 0.5 * room)
    return [lo + (hi - lo) * f for f in LEADS]


def _least_jerk(cp, N):
    """``cp`` with its free middle control points (3 … N−3) those of least ∫‖p‴‖² dτ
    (the ends' p, p', p'' held): a transition without needless speed or turn bumps."""
    free = list(range(3, N - 2))
    if not free:
        return cp
    D = bernstein.derivative_chain(N, 3)
    G = bernstein.gram_matrix(N - 3)
    Q = D.T @ G @ D
    fixed = [j for j in range(N + 1) if j not in free]
    out = cp.copy()
    out[free] = np.linalg.solve(Q[np.ix_(free, free)], -Q[np.ix_(free, fixed)] @ cp[fixed])
    return out


def _entry(end, radius, turn, option):
    """(centre, entry point, entry heading) of a vehicle's circle for ``option`` = (mode,
    length [m]): "straight" enters it ``length`` straight ahead of the end, heading as there;
    "arc" turns in at once, on the circle tangent at the end, and enters it after ``length``
    along it."""
    mode, length = option
    heading = math.atan2(end.v[1], end.v[0])
    u = np.array([math.cos(heading), math.sin(heading)])
    left = np.array([-u[1], u[0]])
    if mode == "straight":
        entry = end.p + u * length
        return entry + radius * turn * left, entry, heading
    centre = end.p + radius * turn * left
    heading_in = heading + turn * length / radius
    entry = centre - radius * turn * np.array([-math.sin(heading_in), math.cos(heading_in)])
    return centre, entry, heading_in


def closed_form_separation(centers, phases, radius) -> float:
    """The least pairwise distance of vehicles on circles of one radius, one turn rate and
    one sense, entered at one time: min over pairs of | |Δc| − 2R|sin(Δφ/2)| | [m] (∞ for
    one vehicle)."""
    best = math.inf
    for i, j in itertools.combinations(range(len(centers)), 2):
        dc = float(np.linalg.norm(centers[i] - centers[j]))
        chord = 2.0 * radius * abs(math.sin(0.5 * (phases[i] - phases[j])))
        best = min(best, abs(dc - chord))
    return best


def _vehicle_pieces(N, end, v_l, radius, turn, option, h_t, loops):
    """(segments (1 + 4 loops, N + 1, 2), centre, phase at the loiter's start): the
    transition of h_t from the end to the entry of ``option`` (:func:`_entry`), then the
    quarter circles."""
    centre, entry, heading = _entry(end, radius, turn, option)
    u = np.array([math.cos(heading), math.sin(heading)])
    inward = (centre - entry) / radius
    cp = np.zeros((N + 1, 2))
    cp[:3] = hermite_ends(end.p, end.v, end.a, h_t, N)
    cp[N - 2:] = hermite_ends(entry, -v_l * u, (v_l * v_l / radius) * inward, h_t, N)[::-1]
    segs = [_least_jerk(cp, N)]
    # Quarter circles: the unit arc from angle 0 (the point (1, 0)), mirrored for a
    # clockwise turn, rotated to the entry's angle seen from the centre.
    start = math.atan2(entry[1] - centre[1], entry[0] - centre[0])
    local = _quarter_arc(N) * np.array([1.0, float(turn)])
    for q in range(4 * loops):
        ang = start + turn * q * 0.5 * math.pi
        rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        segs.append(centre + radius * local @ rot.T)
    return np.array(segs), centre, start


def _within(cp, duration, limits, count: int = 48) -> bool:
    """Whether the Bézier ``cp`` over ``duration`` [s] keeps the speed and turn rate limits
    at ``count`` samples."""
    N = cp.shape[0] - 1
    tau = tuple(np.linspace(0.0, 1.0, count))
    v = bernstein.basis_matrix(N - 1, tau) @ (bernstein.derivative_chain(N, 1) @ cp) / duration
    a = (bernstein.basis_matrix(N - 2, tau) @ (bernstein.derivative_chain(N, 2) @ cp)
         / duration ** 2)
    speed = np.linalg.norm(v, axis=1)
    omega = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(speed, 1e-12) ** 2
    return bool(speed.min() >= limits.v_min and speed.max() <= limits.v_max
                and np.abs(omega).max() <= limits.omega_max)


def _positions(segs, count: int = 24):
    """Positions (S·count, 2) sampled evenly in each of ``segs``."""
    N = segs.shape[1] - 1
    B = bernstein.basis_matrix(N, tuple(np.linspace(0.0, 1.0, count)))
    return np.matmul(B, segs).reshape(-1, 2)


def _place(N, ends, v_l, radius, turn, options, h_t, loops, wanted, limits, absent=()):
    """Each vehicle's transition among its ``options[i]``, turning ``turn`` and then the
    other way, greedily in order: the first whose sampled distance to the vehicles placed
    before it (those not ``absent``) stays ≥ ``wanted`` [m], else the one that keeps it the
    largest. Returns (pieces (n, 1 + 4 loops, N + 1, 2), centres, phases)."""
    placed, centres, phases, samples = [], [], [], []
    for i, (end, opts) in enumerate(zip(ends, options)):
        best = None
        for strict in (True, False):  # no transition within the limits: the check says why
            for sense, option in itertools.product((turn, -turn), opts):
                segs, c, ph = _vehicle_pieces(N, end, v_l, radius, sense, option, h_t, loops)
                if strict and not _within(segs[0], h_t, limits):
                    continue
                pos = _positions(segs)
                d = min((float(np.linalg.norm(pos - q, axis=1).min()) for q in samples),
                        default=math.inf)
                if best is None or d > best[0] + 1e-9 or d >= wanted:
                    best = (d, segs, c, ph, pos)
                if d >= wanted:
                    break
            if best is not None:
                break
        _, segs, c, ph, pos = best
        placed.append(segs)
        centres.append(c)
        phases.append(ph)
        if i not in absent:
            samples.append(pos)
    return np.array(placed), np.array(centres), np.array(phases)


def _kept(plan: Plan, gamma_a: float):
    """(control points (n, K, N + 1, 2), breaks (K + 1,)): the segments of the plan in force
    from the one holding γ_a to its end; none (the breaks [γ_a]) when its end is behind γ_a."""
    b = np.asarray(plan.segment_breaks, float)
    if gamma_a >= b[-1]:
        return np.zeros((plan.n, 0, plan.degree + 1, 2)), np.array([float(gamma_a)])
    k0 = int(np.clip(np.searchsorted(b, gamma_a, side="right") - 1, 0, len(b) - 2))
    return plan.control_points[:, k0:], b[k0:]


def fallback_plan(plan: Plan, gamma_a: float, limits, d_safe: float, *, loops: int = 2,
                  samples: int = 4000, tolerance: float = 1e-6,
                  check_limits=None, names=None, absent=()) -> Fallback | None:
    """The fallback of the fleet flying ``plan`` from γ_a [s] (see the module docstring).

    ``limits`` (a :class:`~drake_mon.planning.problem.PlanningLimits`) set the loiter's
    speed v_L and turn rate ω_L; the dense check runs at ``check_limits`` (default
    ``limits``) and d_safe [m] (``names``: the vehicles', for its report) over the vehicles
    not ``absent`` (indices of vehicles that have left the mission: their rows are built
    but neither checked nor kept apart from). Returns the first placement that passes it;
    when none does, the one of largest closed-form separation, whose report names what
    fails; None for a plan of degree below 5 (no C² transition of that degree)."""
    N = plan.degree
    if N < 5:
        return None
    kept, breaks = _kept(plan, gamma_a)
    g_end = float(breaks[-1])
    ends = []
    for i in range(plan.n):
        (x, y), (dx, dy), _ = plan.virtual_target(i, np.array([g_end]))
        straight = g_end > float(plan.segment_breaks[-1])  # p'' = 0 on the continuation
        acc = np.zeros(2) if straight else plan.evaluate([g_end], 2, vehicles=[i])[0, 0]
        ends.append(_End(g_end, np.array([x[0], y[0]]), np.array([dx[0], dy[0]]), acc))
    v_l = limits.v_min + SPEED_SHARE * (limits.v_max - limits.v_min)
    omega_l = TURN_SHARE * limits.omega_max
    # h_t: time to change speed at a tenth of the speed range per second and to unwind the
    # end's curvature (a quarter of the tightest circle's period at least)
    speeds = [float(np.linalg.norm(e.v)) for e in ends]
    h_t = max(0.5 * math.pi / limits.omega_max,
              max(abs(s - v_l) for s in speeds) / (0.1 * (limits.v_max - limits.v_min)))
    check_limits = limits if check_limits is None else check_limits
    names = list(names) if names else [f"vehicle {i + 1}" for i in range(plan.n)]
    present = [i for i in range(plan.n) if i not in set(absent)]
    best = None
    for stretch, mult, turn in itertools.product(STRETCH, RADII, (1, -1)):
        T = stretch * h_t
        radius = max(mult * v_l / limits.omega_max, v_l / omega_l)
        options = [[(mode, T * m) for mode in ("straight", "arc")
                    for m in _mean_speeds(sp, v_l, limits)] for sp in speeds]
        pieces, centers, phases = _place(N, ends, v_l, radius, turn, options, T, loops,
                                         d_safe + SEPARATION_ROOM, check_limits, absent)
        h_q = 0.5 * math.pi * radius / v_l
        fb_breaks = np.concatenate([breaks, g_end + T + h_q * np.arange(4 * loops + 1)])
        fb = dataclasses.replace(
            plan, control_points=np.concatenate([kept, pieces], axis=1),
            segment_breaks=fb_breaks, t_f=float(fb_breaks[-1]), solver="fallback",
            solver_status="constructed", report=PlanReport())
        fb.report = check_flyable(fb_breaks, fb.control_points[present], check_limits, d_safe,
                                  samples, tolerance, [names[i] for i in present])
        cand = Fallback(fb, fb.report, g_end + T, radius, turn, centers,
                        closed_form_separation(centers[present], phases[present], radius))
        if fb.report.feasible:
            return cand
        if best is None or _badness(fb.report) < _badness(best.report):
            best = cand
    return best


def _badness(report) -> float:
    """How far a report is from feasible: the sum of its violated margins' sizes."""
    return float(sum(-m for m in report.margins.values() if m < -report.tolerance))


def flyable_fallback(plan: Plan, gamma_a: float, limits, own_limits, d_safe: float,
                     names, samples: int = 4000, tolerance: float = 1e-6,
                     absent=()) -> Fallback:
    """:func:`fallback_plan` at the plan's ``limits`` (with the pace margin) and, when no
    placement passes there, checked at the vehicles' ``own_limits`` (flyable at pace 1);
    the vehicles ``absent`` (indices) are out of both checks.
    Raises PlanningError when neither passes: the state of the plan in force is already
    outside what the vehicles can fly (the message names the vehicle and the constraint)."""
    from drake_mon.planning.check import describe_violations
    from drake_mon.util.errors import PlanningError

    fb = None
    for check in (limits, own_limits):
        fb = fallback_plan(plan, gamma_a, limits, d_safe, samples=samples,
                           tolerance=tolerance, check_limits=check, names=names,
                           absent=absent)
        if fb is None:
            raise PlanningError("planner", f"no fallback: the plan's degree {plan.degree} "
                                "is below 5 (no C² transition to a loiter)")
        if fb.report.feasible:
            return fb
    raise PlanningError("planner", "no flyable fallback from the plan in force at γ = "
                        f"{gamma_a:.2f} s, even at the vehicles' own limits: "
                        + describe_violations(fb.report))

