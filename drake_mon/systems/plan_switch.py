"""Plans that switch at events: the Tracker's reference law with the plan as an input.

The Tracker of a single plan (:mod:`drake_mon.systems.tracker`) writes the plan's coefficients
into its symbolic expressions as constants, so the plan is fixed when the diagram is built.
For online replanning (:mod:`drake_mon.replanning`) the same law takes the plan as an input
vector instead, ``plan`` (:func:`plan_vector`), which the Replanner holds in its discrete state
and hands over through a state output port: Drake copies it in C++, so switching plans costs
nothing between replans, and a new plan takes effect at the Replanner's event.

The inputs, for n vehicles, degree N and room for S_L segments (R = S_L + 2 regions: before
the plan | segment 0 … S_L−1 | after the plan): ``plan_scale`` = [t_mid, 1/h] and

    ``plan`` = [1/h, bounds (R − 1), then per vehicle R × 2 × (N + 1) power coefficients]

with u = (γ − t_mid)/h the scaled virtual time, ``bounds`` the start of regions 1 … R−1 in u
(a plan of S < S_L segments pads them with 1e30: never reached), and region r of vehicle i
holding x(u) = Σ_j a_j u^j, then y(u). The derivatives in virtual time are
p' = (1/h) Σ_j j a_j u^(j−1), p'' = (1/h)² Σ_j j(j−1) a_j u^(j−2). Outside the plan the curve
continues straight at the end velocity, as :meth:`Plan.virtual_target` does.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import if_then_else, pow as sym_pow
from scipy.special import comb

from drake_mon import bernstein
from drake_mon.systems.block import SymbolicLaw, variables

PAD = 1e30
"""Region bound of unused segments (never reached by u)."""


def plan_vector_size(n: int, degree: int, segments: int) -> int:
    """Length of the ``plan`` input for n vehicles, degree N, room for ``segments``."""
    R = segments + 2
    return 1 + (R - 1) + n * R * 2 * (degree + 1)


def plan_vectors(plan, segments: int | None = None):
    """(``plan_scale``, ``plan``): the two inputs of :func:`switchable_reference_law` for
    ``plan`` (a Plan on any [γ_0, γ_0 + H]), with room for ``segments`` ≥ plan.segments
    (default: the plan's)."""
    N, S, n = plan.degree, plan.segments, plan.n
    S_L = S if segments is None else int(segments)
    if S_L < S:
        raise ValueError(f"the layout holds {S_L} segments, the plan has {S}")
    R = S_L + 2
    breaks = np.asarray(plan.segment_breaks, float)
    t_mid = 0.5 * (breaks[0] + breaks[-1])
    h = (breaks[-1] - breaks[0]) / S
    bounds = np.full(R - 1, PAD)
    bounds[:S + 1] = (breaks - t_mid) / h
    M = bernstein.bernstein_to_monomial(N)
    m = np.arange(N + 1)
    coeffs = np.zeros((n, R, 2, N + 1))
    for k in range(S):
        h_k = breaks[k + 1] - breaks[k]
        alpha, beta = h / h_k, (t_mid - breaks[k]) / h_k  # τ = α u + β
        to_u = (comb(m[None, :], m[:, None]) * alpha ** m[:, None]
                * beta ** np.maximum(m[None, :] - m[:, None], 0) * (m[None, :] >= m[:, None]))
        for i in range(n):
            for d in range(2):
                coeffs[i, k + 1, d] = to_u @ (M @ plan.control_points[i, k, :, d])
    for at_end, rows in ((False, [0]), (True, range(S + 1, R))):
        t_edge = breaks[-1] if at_end else breaks[0]
        p = plan.evaluate([t_edge], 0)[:, 0]
        v = plan.evaluate([t_edge], 1)[:, 0]
        for r in rows:
            coeffs[:, r, :, 0] = p + v * (t_mid - t_edge)
            coeffs[:, r, :, 1] = v * h
    return (np.array([t_mid, 1.0 / h]),
            np.concatenate([[1.0 / h], bounds, coeffs.reshape(-1)]))


def scale_law(name: str, n: int) -> SymbolicLaw:
    """u_i = (γ_i − t_mid)/h. In ``gamma`` (n), ``plan_scale`` ([t_mid, 1/h]); out
    ``virtual_time`` (n)."""
    gamma = variables(name + "/gamma", n)
    scale = variables(name + "/plan_scale", 2)
    return SymbolicLaw(name, inputs={"gamma": gamma, "plan_scale": scale},
                       outputs={"virtual_time": [(g - scale[0]) * scale[1] for g in gamma]})


def switchable_reference_law(name: str, n: int, degree: int, segments: int) -> SymbolicLaw:
    """p_i, p_i', p_i'' of every vehicle at u_i from the ``plan`` input (layout above).

    In ``virtual_time`` (n: u_i from :func:`scale_law`), ``plan``
    (:func:`plan_vector_size`); out ``reference`` (6n: [x, y, x', y', x'', y''] per
    vehicle, as the Tracker's fixed-plan law). Each polynomial by Horner's rule in u (the
    coefficients are variables here, so the power form of the fixed-plan law would cost
    a product per term and variable).
    """
    N, R = int(degree), int(segments) + 2
    u = variables(name + "/u", n)
    plan = variables(name + "/plan", plan_vector_size(n, N, segments))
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
