"""Plans that switch at events: the Tracker's reference law with the plan as an input.

The Tracker of a single plan (:mod:`drake_mon.systems.tracker`) writes the plan's coefficients
into its symbolic expressions as constants, so the plan is fixed when the diagram is built.
For online replanning (:mod:`drake_mon.replanning`) the same law takes the plan as input
vectors instead, which the Replanner holds in its discrete state and hands over through state
output ports: Drake copies them in C++, so a plan switch costs nothing between the
Replanner's events and takes effect at one.

A plan of S segments has R = S + 2 regions (before the plan | segment 0 … S−1 | after the
plan, where it continues straight at its end velocity, as :meth:`Plan.virtual_target` does),
held in the scaled virtual time u by :class:`~drake_mon.planning.regions.PlanRegions`
(:func:`~drake_mon.planning.regions.plan_regions`). The law holds a window of ``WINDOW`` = 3
consecutive regions r₀ … r₀+2 — the one the fleet's virtual time is in and its neighbours —
and the Replanner slides the window (:meth:`PlanRegions.window`) at its periodic check when
the fleet moves on: a SymbolicVectorSystem fills an environment entry per input variable at
every evaluation, so the law's inputs are the window's coefficients, not the whole plan's.

Inputs, for n vehicles and degree N: ``plan_scale`` = [t_mid, 1/h] (u = (γ − t_mid)/h, the
scaled virtual time, formed by :func:`scale_law`) and

    ``plan`` = [1/h, b₀, b₁, then per vehicle WINDOW × 2 × (N + 1) power coefficients]

with b₀, b₁ the starts (in u) of the window's 2nd and 3rd regions and region w of vehicle i
holding x(u) = Σ_j a_j u^j, then y(u). The derivatives in virtual time are p' = (1/h) Σ_j j a_j u^(j−1) and
p'' = (1/h)² Σ_j j(j−1) a_j u^(j−2).

The mission flies the law as :class:`SwitchableReference`, a Python LeafSystem
(:func:`reference_at`, in Python floats: one call per evaluation, no symbolic environment);
the vectorized engine's tracker evaluates it for a large fleet in numpy
(:func:`reference_from_window`). Both do the arithmetic of :func:`switchable_reference_law`,
the same law as symbolic expressions, operation for operation: the tests compare the three
bit for bit.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import if_then_else
from pydrake.systems.framework import LeafSystem

from drake_mon.planning.regions import WINDOW, region_tree
from drake_mon.systems.block import SymbolicLaw, variables


def plan_vector_size(n: int, degree: int, regions: int = WINDOW) -> int:
    """Length of the ``plan`` input for n vehicles of degree N holding ``regions`` regions."""
    return 1 + (regions - 1) + n * regions * 2 * (degree + 1)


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

        (x, dx, ddx), (y, dy, ddy) = region_tree([region(r) for r in range(R)], bounds, u[i],
                                                 if_then_else)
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
