"""Plans that switch at events: the Tracker's reference law with the plan as an input.

The Tracker of a single plan (:mod:`drake_mon.systems.tracker`) writes the plan's coefficients
into its symbolic expressions as constants, so the plan is fixed when the diagram is built.
For online replanning (:mod:`drake_mon.replanning`) the same law takes the plan as input
vectors instead, which the Replanner holds in its discrete state and hands over through state
output ports: Drake copies them in C++, so a plan switch costs nothing between the
Replanner's events and takes effect at one.

A plan of S segments has R = S + 2 regions (before the plan | segment 0 … S−1 | after the
plan, where it continues straight at its end velocity, as :meth:`Plan.virtual_target` does).
The law holds a window of ``WINDOW`` = 3 consecutive regions r₀ … r₀+2 — the one the fleet's
virtual time is in and its neighbours — and the Replanner slides the window at its periodic
check when the fleet moves on (segments last tens of seconds, the check comes every 0.1 s):
a SymbolicVectorSystem costs ~0.17 µs per input variable and evaluation to fill its
environment, so the whole plan as input (R = 8: 393 variables for 3 vehicles) cost ~100 µs
per evaluation, the window (147 variables) ~35 µs (benchmarks/RESULTS.md, "Replanning").

Inputs, for n vehicles and degree N: ``plan_scale`` = [t_mid, 1/h] (u = (γ − t_mid)/h, the
scaled virtual time, formed by :func:`scale_law`) and

    ``plan`` = [1/h, b₀, b₁, then per vehicle WINDOW × 2 × (N + 1) power coefficients]

with b₀, b₁ the starts (in u) of the window's 2nd and 3rd regions (1e30 when the window
reaches past the plan's last region) and region w of vehicle i holding x(u) = Σ_j a_j u^j,
then y(u). The derivatives in virtual time are p' = (1/h) Σ_j j a_j u^(j−1) and
p'' = (1/h)² Σ_j j(j−1) a_j u^(j−2).

The mission flies the law as :class:`SwitchableReference`, a Python LeafSystem
(:func:`reference_at`, in Python floats: one call per evaluation, no symbolic environment);
the vectorized engine's tracker evaluates it for a large fleet in numpy
(:func:`reference_from_window`). Both do the arithmetic of :func:`switchable_reference_law`,
the same law as symbolic expressions, operation for operation: the tests compare the three
bit for bit.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools

import numpy as np
from pydrake.symbolic import if_then_else
from pydrake.systems.framework import LeafSystem
from scipy.special import comb

from drake_mon import bernstein
from drake_mon.systems.block import SymbolicLaw, variables

PAD = 1e30
"""Region bound of unused segments (never reached by u)."""


WINDOW = 3
"""Regions of a plan the reference law holds at a time."""


def plan_vector_size(n: int, degree: int, regions: int = WINDOW) -> int:
    """Length of the ``plan`` input for n vehicles of degree N holding ``regions`` regions."""
    return 1 + (regions - 1) + n * regions * 2 * (degree + 1)


@dataclasses.dataclass(frozen=True)
class PlanRegions:
    """A plan in the law's terms: ``scale`` [t_mid, 1/h], ``bounds`` (R − 1: the start of
    regions 1 … R−1 in u) and ``coefficients`` (n, R, 2, N + 1) in u."""

    scale: np.ndarray
    bounds: np.ndarray
    coefficients: np.ndarray

    @property
    def regions(self) -> int:
        return self.coefficients.shape[1]

    @functools.cached_property
    def _lookup(self):
        """(t_mid, 1/h, bounds as a list): the Replanner looks a region up at every check,
        in plain floats (bisect) rather than numpy's per-call overhead on a few numbers."""
        return float(self.scale[0]), float(self.scale[1]), [float(b) for b in self.bounds]

    def region_of(self, gamma: float) -> int:
        """The region of virtual time γ."""
        t_mid, inv_h, bounds = self._lookup
        return bisect.bisect_right(bounds, (float(gamma) - t_mid) * inv_h)

    def window_start(self, gamma: float) -> int:
        """r₀ of the window around γ's region."""
        return min(max(self.region_of(gamma) - 1, 0), self.regions - WINDOW)

    def window(self, r0: int) -> np.ndarray:
        """The ``plan`` input holding regions r₀ … r₀ + 2."""
        b = np.full(WINDOW - 1, PAD)
        inner = self.bounds[r0:r0 + WINDOW - 1]
        b[:len(inner)] = inner
        return np.concatenate([[self.scale[1]], b,
                               self.coefficients[:, r0:r0 + WINDOW].reshape(-1)])


def _power_in_u(plan, k: int, t_mid: float, h: float) -> np.ndarray:
    """(n, 2, N + 1): segment k of ``plan`` as polynomials in u = (γ − t_mid)/h."""
    N = plan.degree
    breaks = np.asarray(plan.segment_breaks, float)
    M = bernstein.bernstein_to_monomial(N)
    m = np.arange(N + 1)
    h_k = breaks[k + 1] - breaks[k]
    alpha, beta = h / h_k, (t_mid - breaks[k]) / h_k  # τ = α u + β
    to_u = (comb(m[None, :], m[:, None]) * alpha ** m[:, None]
            * beta ** np.maximum(m[None, :] - m[:, None], 0) * (m[None, :] >= m[:, None]))
    tau_power = np.einsum("vw,iwd->idv", M, plan.control_points[:, k])  # in τ
    return np.einsum("uv,idv->idu", to_u, tau_power)


def plan_regions(plan, before=None) -> PlanRegions:
    """The regions of ``plan`` (a Plan on any [γ_0, γ_0 + H]), at least WINDOW of them (a
    one-segment plan repeats its end region).

    Args:
        plan: the plan (:class:`~drake_mon.planning.plan.Plan`).
        before: the plan in force when ``plan`` replaces it at γ_0, or None. Given, the
            region before ``plan`` is ``before``'s own segment at γ_0, so a vehicle whose
            virtual time is still short of the anchor γ_0 at the switch flies on along the
            plan it was flying (position, velocity and curvature continuous) until it
            reaches γ_0, where the new plan joins that one to second order. None (the first
            plan): the straight continuation of :meth:`Plan.virtual_target`.
    """
    N, S, n = plan.degree, plan.segments, plan.n
    R = max(S + 2, WINDOW)
    breaks = np.asarray(plan.segment_breaks, float)
    t_mid = 0.5 * (breaks[0] + breaks[-1])
    h = (breaks[-1] - breaks[0]) / S
    bounds = np.full(R - 1, PAD)
    bounds[:S + 1] = (breaks - t_mid) / h
    coeffs = np.zeros((n, R, 2, N + 1))
    for k in range(S):
        coeffs[:, k + 1] = _power_in_u(plan, k, t_mid, h)
    edges = ((True, range(S + 1, R)),)
    old = None if before is None else np.asarray(before.segment_breaks, float)
    if old is not None and before.degree == N and old[0] <= breaks[0] <= old[-1]:
        k = int(np.clip(np.searchsorted(old, breaks[0], side="right") - 1, 0, len(old) - 2))
        coeffs[:, 0] = _power_in_u(before, k, t_mid, h)
    else:
        edges = ((False, [0]),) + edges
    for at_end, rows in edges:
        t_edge = breaks[-1] if at_end else breaks[0]
        p = plan.evaluate([t_edge], 0)[:, 0]
        v = plan.evaluate([t_edge], 1)[:, 0]
        for r in rows:
            coeffs[:, r, :, 0] = p + v * (t_mid - t_edge)
            coeffs[:, r, :, 1] = v * h
    return PlanRegions(np.array([t_mid, 1.0 / h]), bounds, coeffs)


def scale_law(name: str, n: int) -> SymbolicLaw:
    """u_i = (γ_i − t_mid)/h. In ``gamma`` (n), ``plan_scale`` ([t_mid, 1/h]); out
    ``virtual_time`` (n)."""
    gamma = variables(name + "/gamma", n)
    scale = variables(name + "/plan_scale", 2)
    return SymbolicLaw(name, inputs={"gamma": gamma, "plan_scale": scale},
                       outputs={"virtual_time": [(g - scale[0]) * scale[1] for g in gamma]})


def switchable_reference_law(name: str, n: int, degree: int,
                             regions: int = WINDOW) -> SymbolicLaw:
    """p_i, p_i', p_i'' of every vehicle at u_i from the ``plan`` input (layout above).

    In ``virtual_time`` (n: u_i from :func:`scale_law`), ``plan``
    (:func:`plan_vector_size`); out ``reference`` (6n: [x, y, x', y', x'', y''] per
    vehicle, as the Tracker's fixed-plan law). Each polynomial by Horner's rule in u (the
    coefficients are variables here, so the power form of the fixed-plan law would cost a
    product per term). ``regions`` is how many regions the law holds: :data:`WINDOW` in the
    mission (more only in benchmarks/bench_replanning.py's whole-plan variant).
    """
    N, R = int(degree), int(regions)
    u = variables(name + "/u", n)
    plan = variables(name + "/plan", plan_vector_size(n, N, R))
    inv_h = plan[0]
    bounds = plan[1:R]
    coeffs = plan[R:].reshape(n, R, 2, N + 1)
    out = []
    for i in range(n):
        def region(r):
            res = []
            for d in range(2):
                a = coeffs[i, r, d]
                p = a[N]
                for j in range(N - 1, -1, -1):
                    p = p * u[i] + a[j]
                p1 = N * a[N]
                for j in range(N - 1, 0, -1):
                    p1 = p1 * u[i] + j * a[j]
                p2 = N * (N - 1) * a[N]
                for j in range(N - 1, 1, -1):
                    p2 = p2 * u[i] + j * (j - 1) * a[j]
                res.append([p, inv_h * p1, inv_h * inv_h * p2])
            return res

        regions = [region(r) for r in range(R)]

        def tree(lo, hi):
            if hi - lo == 1:
                return regions[lo]
            mid = (lo + hi) // 2
            left, right = tree(lo, mid), tree(mid, hi)
            below = u[i] < bounds[mid - 1]
            return [[if_then_else(below, left[d][k], right[d][k]) for k in range(3)]
                    for d in range(2)]

        (x, dx, ddx), (y, dy, ddy) = tree(0, R)
        out += [x, y, dx, dy, ddx, ddy]
    return SymbolicLaw(name, inputs={"virtual_time": u, "plan": plan},
                       outputs={"reference": out})


def window_table(window, n: int, degree: int) -> np.ndarray:
    """(N + 1, 3, 2, n·WINDOW): the Horner coefficients of p, p', p'' (before the factors
    1/h, 1/h²) of every vehicle's window regions, from the ``plan`` input: [j, chain, axis,
    i·WINDOW + w] = a_j, j a_j, j(j − 1) a_j of region w's polynomial in u (j a_j is the
    coefficient of u^(j−1) in p', so a chain's Horner step j multiplies by u and adds it)."""
    N = int(degree)
    a = np.asarray(window, float)[WINDOW:].reshape(n * WINDOW, 2, N + 1)
    j = np.arange(N + 1, dtype=float)
    factors = np.stack([np.ones(N + 1), j, j * (j - 1)])  # (3, N + 1)
    return np.ascontiguousarray(np.einsum("cj,rdj->jcdr", factors, a))


def reference_from_window(scale, window, gamma, n: int, degree: int,
                          table=None) -> np.ndarray:
    """(6, n): rows x, y, x', y', x'', y'' of every vehicle at its γ_i from the ``plan_scale``
    and ``plan`` inputs (layout in the module docstring), by the arithmetic of
    :func:`switchable_reference_law` operation for operation, so that the two agree bit for
    bit: u = (γ − t_mid)·(1/h); the region by u < b₀, then u < b₁; Horner's rule, whose
    first step is K·(u·a_N) + K'·a_(N−1) (K = 1, N, N(N − 1)); p' times 1/h, p'' times
    (1/h)²; degree N ≥ 3. ``table``: :func:`window_table` of ``window`` (computed here when None)."""
    N = int(degree)
    if N < 3:
        raise ValueError("the switchable reference needs a plan of degree ≥ 3")
    if table is None:
        table = window_table(window, n, N)
    u = (np.asarray(gamma, float) - scale[0]) * scale[1]
    inv_h, b0, b1 = window[0], window[1], window[2]
    region = np.where(u < b0, 0, np.where(u < b1, 1, 2)) + np.arange(n) * WINDOW
    c = table.take(region, axis=3)  # (N + 1, 3, 2, n)
    lead = np.array([1.0, N, N * (N - 1)])[:, None, None]
    acc = lead * (u * c[N, 0]) + c[N - 1]
    out = np.empty((3, 2, n))
    for j in range(N - 2, -1, -1):
        if j == 1:
            out[2] = acc[2]  # p'' ends at u⁰ after its j = 2 step
        if j == 0:
            out[1] = acc[1]
        acc *= u
        acc += c[j]
    out[0] = acc[0]
    out[1] *= inv_h
    out[2] *= inv_h * inv_h
    return out.reshape(6, n)


def scalar_table(window, n: int, degree: int) -> list:
    """The ``plan`` input as Python floats for :func:`reference_at`: per vehicle, per window
    region, per axis (a_N, [a_(N−1) … a_0], [j a_j for j = N−1 … 1], [j(j−1) a_j for
    j = N−1 … 2])."""
    N = int(degree)
    a = np.asarray(window, float)[WINDOW:].reshape(n, WINDOW, 2, N + 1).tolist()
    return [[[(c[N], [c[j] for j in range(N - 1, -1, -1)],
               [j * c[j] for j in range(N - 1, 0, -1)],
               [j * (j - 1) * c[j] for j in range(N - 1, 1, -1)]) for c in region]
             for region in vehicle] for vehicle in a]


def reference_at(table, head, scale, gamma, degree: int) -> list:
    """[x, y, x', y', x'', y''] per vehicle (6n floats) at the γ_i of ``gamma`` — the
    arithmetic of :func:`reference_from_window` in Python floats, vehicle by vehicle (a
    small fleet's evaluation costs less than numpy's per-call overhead). ``table``:
    :func:`scalar_table`; ``head``: [1/h, b₀, b₁] (the input's first three entries);
    ``scale``: [t_mid, 1/h]; degree N ≥ 3."""
    inv_h, b0, b1 = head
    t_mid, scale_inv_h = scale
    k1, k2 = float(degree), float(degree * (degree - 1))
    inv_h2 = inv_h * inv_h
    out = []
    for vehicle, g in zip(table, gamma):
        u = (g - t_mid) * scale_inv_h
        region = vehicle[0 if u < b0 else (1 if u < b1 else 2)]
        row = [0.0] * 6
        for d, (a_n, c0, c1, c2) in enumerate(region):
            ua = u * a_n
            p, p1, p2 = ua + c0[0], k1 * ua + c1[0], k2 * ua + c2[0]
            for c in c0[1:]:
                p = p * u + c
            for c in c1[1:]:
                p1 = p1 * u + c
            for c in c2[1:]:
                p2 = p2 * u + c
            row[d], row[2 + d], row[4 + d] = p, inv_h * p1, inv_h2 * p2
        out += row
    return out


class SwitchableReference(LeafSystem):
    """The switchable reference law as a Python LeafSystem (:func:`reference_at`).

    In ``gamma`` (n), ``plan_scale`` ([t_mid, 1/h]), ``plan`` (:func:`plan_vector_size`);
    out ``reference`` (6n: [x, y, x', y', x'', y''] per vehicle [m, m/s, m/s²]). The table
    of the ``plan`` input is kept between evaluations while the input is unchanged (it
    changes only at the Replanner's events)."""

    def __init__(self, n: int, degree: int):
        LeafSystem.__init__(self)
        self.n, self.degree = int(n), int(degree)
        if self.degree < 3:
            raise ValueError("the switchable reference needs a plan of degree ≥ 3")
        self.gamma = self.DeclareVectorInputPort("gamma", self.n)
        self.plan_scale = self.DeclareVectorInputPort("plan_scale", 2)
        self.plan = self.DeclareVectorInputPort("plan", plan_vector_size(self.n, self.degree))
        self._key = self._table = self._head = None
        self.DeclareVectorOutputPort("reference", 6 * self.n, self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    def _calc(self, context, output):
        window = self.plan.Eval(context)
        key = window.tobytes()
        if key != self._key:
            self._key, self._head = key, window[:WINDOW].tolist()
            self._table = scalar_table(window, self.n, self.degree)
        output.SetFromVector(reference_at(self._table, self._head,
                                          self.plan_scale.Eval(context).tolist(),
                                          self.gamma.Eval(context).tolist(), self.degree))
