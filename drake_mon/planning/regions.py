"""The plan as polynomials in the scaled virtual time u with its region tree.

A plan of S segments on [t_0, t_S] has R = S + 2 regions in virtual time γ [s]: before the
plan | segment 0 | … | segment S−1 | after the plan, where it continues straight at its end
velocity (p'' = 0). The scaled virtual time is

    u = (γ − t_mid)/h,     t_mid = (t_0 + t_S)/2,     h = (t_S − t_0)/S,

and segment k, a polynomial Σ_m a_m τ^m of its local time τ = (γ − t_k)/h_k = α u + β
(α = h/h_k, β = (t_mid − t_k)/h_k), is the polynomial Σ_j (Σ_m C(m, j) α^j β^(m−j) a_m) u^j.
Region r + 1 starts at bound r: (t_r − t_mid)/h in u, t_r in γ. A region is chosen by a
balanced tree of comparisons ``x < bound`` (log₂ R of them per evaluation, not R − 1).

:class:`PlanRegions` holds a plan's regions once in u — ``scale`` [t_mid, 1/h], ``bounds``,
power ``coefficients`` of every region — for the switchable reference law
(:mod:`drake_mon.systems.plan_switch`: the Replanner's windows, its Python-float and numpy
evaluations) and the vectorized tracker (:func:`drake_mon.systems.vectorized.reference_table`).
Two evaluators do not read those coefficients, because each must stay bit for bit equal to
a law whose arithmetic order differs: :meth:`Plan.virtual_target` evaluates segment k in τ
(the tests' oracle), and the fixed-plan Tracker writes p, p', p'' as constants in u obtained
by re-expanding the τ-polynomials of p and of its derivatives (derivative first, then
re-expansion), one vehicle at a time (a = M c as a matrix–vector product, which rounds
differently from the fleet-wide product of :func:`plan_regions`). They share the pieces here
instead, so the mechanism is written once:

* :func:`region_tree` — the region selection, for numpy arrays, Drake expressions or any
  type with a ``where``;
* :func:`plan_time_scale` — t_mid and h;
* :func:`segment_power` — segment k of one vehicle in the power basis of τ, with its
  derivatives in γ (:meth:`Plan.virtual_target` evaluates these by :func:`horner` in τ;
  the fixed-plan Tracker re-expands them in u by :func:`tau_to_u`);
* :func:`edge_motion`, :func:`straight_in_u` — the straight continuation beyond the plan;
* :func:`horner` — Σ c_j x^j for numpy (the vectorized tracker's table, Plan.virtual_target);
  the switchable law's Horner chains stay in :mod:`drake_mon.systems.plan_switch`, whose
  float and numpy evaluations follow the symbolic law's arithmetic as Drake evaluates it;
* :func:`plan_regions` — the :class:`PlanRegions` of a plan (segment k's coefficients in u
  as ``tau_to_u`` · M · control points, over the fleet at once).

Imports only the ground floor: a plan is any object with the fields of
:class:`~drake_mon.planning.plan.Plan`.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools

import numpy as np
from scipy.special import comb

from drake_mon import bernstein

WINDOW = 3
"""Regions of a plan the switchable reference law holds at a time
(:mod:`drake_mon.systems.plan_switch`); a plan of S ≥ 1 segments has S + 2 ≥ WINDOW."""


def plan_time_scale(plan) -> tuple:
    """(t_mid, h): the plan's midpoint and mean segment duration [s], which define the
    scaled virtual time u = (γ − t_mid)/h."""
    breaks = np.asarray(plan.segment_breaks, float)
    return 0.5 * (breaks[0] + breaks[-1]), (breaks[-1] - breaks[0]) / plan.segments


def tau_to_u(breaks, k: int, t_mid: float, h: float, degree: int) -> np.ndarray:
    """T ((N + 1) × (N + 1)): the power coefficients in u of segment k's polynomial are
    T @ a, a its power coefficients in τ = (γ − t_k)/h_k = α u + β;
    T[j, m] = C(m, j) α^j β^(m−j) for m ≥ j, else 0."""
    m = np.arange(int(degree) + 1)
    h_k = breaks[k + 1] - breaks[k]
    alpha, beta = h / h_k, (t_mid - breaks[k]) / h_k
    return (comb(m[None, :], m[:, None]) * alpha ** m[:, None]
            * beta ** np.maximum(m[None, :] - m[:, None], 0) * (m[None, :] >= m[:, None]))


def segment_power(plan, vehicle: int, k: int, axis: int) -> tuple:
    """(a, a', a''): the power coefficients in τ of segment k of ``vehicle``'s coordinate
    ``axis`` (0: x, 1: y) [m], and of its first and second derivatives in γ [m/s, m/s²]:
    a = M c (c the Bézier control points), a'_m = (m + 1) a_(m+1)/h_k,
    a''_m = (m + 1) a'_(m+1)/h_k."""
    N = plan.degree
    h_k = plan.segment_breaks[k + 1] - plan.segment_breaks[k]
    a = bernstein.bernstein_to_monomial(N) @ plan.control_points[vehicle, k, :, axis]
    a1 = np.arange(1, N + 1) * a[1:] / h_k
    a2 = np.arange(1, N) * a1[1:] / h_k
    return a, a1, a2


def horner(coefficients, x):
    """Σ_j c_j x^j by Horner's rule, ``coefficients`` c_0 … c_N (the first axis of an
    array, or a sequence), ``x`` an array or expression (the result broadcasts to it)."""
    acc = coefficients[-1] + 0.0 * x
    for c in coefficients[-2::-1]:
        acc = acc * x + c
    return acc


def edge_motion(plan, at_end: bool, vehicles=None) -> tuple:
    """(t_edge [s], p (m, 2) [m], v (m, 2) [m/s]): the plan's time, position and velocity at
    its start (``at_end`` False) or end, for ``vehicles`` (default all)."""
    breaks = plan.segment_breaks
    t_edge = breaks[-1] if at_end else breaks[0]
    p = plan.evaluate([t_edge], 0, vehicles=vehicles)[:, 0]
    v = plan.evaluate([t_edge], 1, vehicles=vehicles)[:, 0]
    return t_edge, p, v


def straight_in_u(p, v, t_edge: float, t_mid: float, h: float) -> tuple:
    """(c_0, c_1): the straight continuation p + v (γ − t_edge) as c_0 + c_1 u
    (c_0 = p + v (t_mid − t_edge) [m], c_1 = v h [m])."""
    return p + v * (t_mid - t_edge), v * h


def region_tree(regions: list, bounds, x, where) -> list:
    """The entries of the region that ``x`` is in, chosen by a balanced tree of comparisons.

    ``regions[r]`` is a list of lists of values (e.g. per axis: p, p', p''), region r + 1
    starting at ``bounds[r]`` (x < bounds[r] lies in region r or before); ``where(cond, a,
    b)`` selects elementwise (``numpy.where``, ``pydrake.symbolic.if_then_else``)."""
    def tree(lo, hi):
        if hi - lo == 1:
            return regions[lo]
        mid = (lo + hi) // 2
        left, right = tree(lo, mid), tree(mid, hi)
        below = x < bounds[mid - 1]
        return [[where(below, a, b) for a, b in zip(left_d, right_d)]
                for left_d, right_d in zip(left, right)]

    return tree(0, len(regions))


@dataclasses.dataclass(frozen=True)
class PlanRegions:
    """A plan's regions in u: ``scale`` [t_mid, 1/h], ``bounds`` (R − 1: the start of
    regions 1 … R−1 in u, (t_k − t_mid)/h) and ``coefficients`` (n, R, 2, N + 1):
    [i, r, axis, j] = coefficient of u^j of vehicle i's coordinate in region r [m]."""

    scale: np.ndarray
    bounds: np.ndarray
    coefficients: np.ndarray

    @property
    def regions(self) -> int:
        return self.coefficients.shape[1]

    @functools.cached_property
    def _lookup(self):
        """(t_mid, 1/h, bounds as a list): a region is looked up in plain floats (bisect),
        without numpy's per-call overhead on a few numbers."""
        return float(self.scale[0]), float(self.scale[1]), [float(b) for b in self.bounds]

    def region_of(self, gamma: float) -> int:
        """The region of virtual time γ [s]."""
        t_mid, inv_h, bounds = self._lookup
        return bisect.bisect_right(bounds, (float(gamma) - t_mid) * inv_h)

    def window_start(self, gamma: float) -> int:
        """r₀ of the :data:`WINDOW` regions around γ's region."""
        return min(max(self.region_of(gamma) - 1, 0), self.regions - WINDOW)

    def window(self, r0: int) -> np.ndarray:
        """Regions r₀ … r₀ + WINDOW − 1 (0 ≤ r₀ ≤ R − WINDOW) as one vector: [1/h, the
        WINDOW − 1 bounds inside the window, coefficients (n, WINDOW, 2, N + 1) flattened] —
        the ``plan`` input of :mod:`drake_mon.systems.plan_switch`."""
        return np.concatenate([[self.scale[1]], self.bounds[r0:r0 + WINDOW - 1],
                               self.coefficients[:, r0:r0 + WINDOW].reshape(-1)])


def _power_in_u(plan, k: int, t_mid: float, h: float) -> np.ndarray:
    """(n, 2, N + 1): segment k of ``plan`` as polynomials in u = (γ − t_mid)/h."""
    breaks = np.asarray(plan.segment_breaks, float)
    M = bernstein.bernstein_to_monomial(plan.degree)
    to_u = tau_to_u(breaks, k, t_mid, h, plan.degree)
    tau_power = np.einsum("vw,iwd->idv", M, plan.control_points[:, k])  # in τ
    return np.einsum("uv,idv->idu", to_u, tau_power)


def plan_regions(plan, before=None) -> PlanRegions:
    """The R = S + 2 regions of ``plan`` (a Plan of S segments on any [γ_0, γ_0 + H]).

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
    breaks = np.asarray(plan.segment_breaks, float)
    t_mid, h = plan_time_scale(plan)
    coeffs = np.zeros((n, S + 2, 2, N + 1))
    for k in range(S):
        coeffs[:, k + 1] = _power_in_u(plan, k, t_mid, h)
    edges = [(True, S + 1)]
    old = None if before is None else np.asarray(before.segment_breaks, float)
    if old is not None and before.degree == N and old[0] <= breaks[0] <= old[-1]:
        k = int(np.clip(np.searchsorted(old, breaks[0], side="right") - 1, 0, len(old) - 2))
        coeffs[:, 0] = _power_in_u(before, k, t_mid, h)
    else:
        edges.append((False, 0))
    for at_end, r in edges:
        t_edge, p, v = edge_motion(plan, at_end)
        coeffs[:, r, :, 0], coeffs[:, r, :, 1] = straight_in_u(p, v, t_edge, t_mid, h)
    return PlanRegions(np.array([t_mid, 1.0 / h]), (breaks - t_mid) / h, coeffs)
