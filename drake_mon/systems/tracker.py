"""The Tracker block: virtual target tracking of p_i(γ_i(t)) for every vehicle (Problem 2).

Two laws, both SymbolicVectorSystems evaluated by Drake in C++, in one Diagram level:

* ``reference`` — the virtual targets from the plan: p_i(γ_i), p_i'(γ_i), p_i''(γ_i) for each
  vehicle, the plan's Bézier segments in the power basis of the scaled virtual time
  u = (γ − t_mid)/h (formed by an AffineSystem in front), continued straight beyond
  [0, t_f] (the same curve as :meth:`Plan.virtual_target`, which the tests compare it with).
  Each polynomial is written as Σ_j c_j u^j of the input variable u: Drake's expression
  evaluator spends a ``pow`` per factor of a product and re-evaluates shared subexpressions,
  so this form costs less than Horner's rule in the segment's local time. The regions and
  their tree are those of :mod:`drake_mon.planning.regions`.
* ``control`` — the Lyapunov tracking law of Kanayama, Kimura, Miyazaki and Noguchi (1990)
  for the unicycle. In clock time the reference moves with

      ṗ_r = p_i'(γ_i) γ̇_i,     p̈_r = p_i''(γ_i) γ̇_i² + p_i'(γ_i) γ̈_i,

  so v_r = ‖p_i'‖ γ̇_i, θ_r = atan2(y', x') and ω_r = (ẋ_r ÿ_r − ẏ_r ẍ_r)/v_r²
  = γ̇_i (x'y'' − y'x'')/‖p_i'‖². With the error in the body frame
  e_x = cos ψ Δx + sin ψ Δy, e_y = −sin ψ Δx + cos ψ Δy, e_θ = θ_r − ψ,

      v = v_r cos e_θ + K_x e_x,     ω = ω_r + v_r (K_y e_y + K_θ sin e_θ),

  then saturated to v ∈ [v_min, v_max], |ω| ≤ ω_max. v_r cos e_θ = γ̇ (x' cos ψ + y' sin ψ)
  and v_r sin e_θ = γ̇ (y' cos ψ − x' sin ψ) are formed from p_i' directly (no atan2), so the
  law is polynomial-rational and symbolic-friendly.

Ports (n vehicles, vehicle i at the slices 3i…, i, 2i…, 6i…): in ``pose`` (3n: x, y, ψ),
``gamma``, ``gamma_dot`` (n each); out ``command`` (2n: v [m/s], ω [rad/s], saturated) and
``reference`` (6n: p_i(γ_i) [m], p_i'(γ_i) [m/s], p_i''(γ_i) [m/s²]).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import if_then_else, pow as sym_pow
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import AffineSystem

from drake_mon.planning import regions
from drake_mon.systems.block import Block, SymbolicLaw, variables
from drake_mon.systems.scalar import cos, maximum, minimum, sin, sqrt


def kanayama_law(pose, reference, gamma_dot, gains, limits, saturate=True):
    """(v, ω) of the tracking law above, for any scalar type: symbolic, AutoDiffXd, float,
    or numpy arrays with one entry per vehicle (:mod:`drake_mon.systems.scalar`).

    ``reference`` = [x, y, x', y', x'', y''] of the plan at γ_i; ``gains`` has k_x, k_y,
    k_theta; ``limits`` has v_min, v_max, omega_max. γ̈_i does not enter: ω_r only needs the
    cross product ẋ_r ÿ_r − ẏ_r ẍ_r, in which the p' γ̈ term of p̈_r cancels.
    """
    x, y, psi = pose
    xr, yr, dxr, dyr, ddxr, ddyr = reference
    speed_squared = dxr * dxr + dyr * dyr  # ‖p'‖² [(m per virtual second)²]
    c, s = cos(psi), sin(psi)
    dx, dy = xr - x, yr - y
    ex = c * dx + s * dy
    ey = c * dy - s * dx
    v = gamma_dot * (dxr * c + dyr * s) + gains.k_x * ex  # v_r cos e_θ + K_x e_x
    omega = gamma_dot * ((dxr * ddyr - dyr * ddxr) / speed_squared  # ω_r / γ̇
                         + gains.k_y * sqrt(speed_squared) * ey  # v_r K_y e_y / γ̇
                         + gains.k_theta * (dyr * c - dxr * s))  # v_r K_θ sin e_θ / γ̇
    if saturate:
        v = minimum(maximum(v, limits.v_min), limits.v_max)
        omega = minimum(maximum(omega, -limits.omega_max), limits.omega_max)
    return v, omega


def virtual_target_expressions(plan, vehicle: int, u):
    """[x, y, x', y', x'', y''] of the plan's vehicle at the symbolic scaled virtual time
    ``u`` = (γ − t_mid)/h (:func:`~drake_mon.planning.regions.plan_time_scale`).

    Segment k's polynomials in its local time τ = (γ − t_k)/h_k (p and its derivatives in
    γ, :func:`~drake_mon.planning.regions.segment_power`) are re-expanded in u
    (:func:`~drake_mon.planning.regions.tau_to_u`), which lies within ±(S/2 + 1) on the plan
    (rounding error ≲ 1e-16·(S/2+1)^N of the values: below 1e-9 m for the shipped plans,
    checked against :meth:`Plan.virtual_target` by the tests). The regions (before 0 |
    segment 0 | … | segment S−1 | after t_f) are chosen by
    :func:`~drake_mon.planning.regions.region_tree` (log₂(S+2) comparisons per evaluation).
    """
    N, S = plan.degree, plan.segments
    breaks = np.asarray(plan.segment_breaks, float)
    t_mid, h = regions.plan_time_scale(plan)
    powers = [1.0, u] + [sym_pow(u, j) for j in range(2, N + 1)]

    def polynomial(coefficients):
        return sum((c * powers[j] for j, c in enumerate(coefficients) if c != 0.0), 0.0 * u)

    def piece(k):
        to_u = regions.tau_to_u(breaks, k, t_mid, h, N)
        return [[polynomial(to_u @ np.pad(c, (0, N + 1 - len(c))))
                 for c in regions.segment_power(plan, vehicle, k, d)] for d in range(2)]

    def extension(at_end):
        t_edge, p, v = regions.edge_motion(plan, at_end, vehicles=[vehicle])
        c0, c1 = regions.straight_in_u(p[0], v[0], t_edge, t_mid, h)
        return [[c0[d] + c1[d] * u, v[0, d] + 0.0 * u, 0.0 * u] for d in range(2)]

    (x, dx, ddx), (y, dy, ddy) = regions.region_tree(
        [extension(False)] + [piece(k) for k in range(S)] + [extension(True)],
        (breaks - t_mid) / h, u, if_then_else)
    return [x, y, dx, dy, ddx, ddy]


def reference_law(name: str, plan, vehicles) -> SymbolicLaw:
    """p_i, p_i', p_i'' for ``vehicles`` of the plan. In ``virtual_time`` (n: u_i, the scaled
    γ_i of :func:`~drake_mon.planning.regions.plan_time_scale`); out ``reference`` (6n)."""
    u = variables(name + "/u", len(vehicles))
    out = []
    for j, i in enumerate(vehicles):
        out += virtual_target_expressions(plan, i, u[j])
    return SymbolicLaw(name, inputs={"virtual_time": u}, outputs={"reference": out})


def control_law(name: str, gains, limits, count: int = 1) -> SymbolicLaw:
    """The Kanayama law for ``count`` vehicles. In ``pose`` (3n), ``reference`` (6n),
    ``gamma_dot`` (n); out ``command`` (2n)."""
    pose = variables(name + "/pose", 3 * count)
    ref = variables(name + "/reference", 6 * count)
    gd = variables(name + "/gamma_dot", count)
    command = []
    for i in range(count):
        command += kanayama_law(pose[3 * i:3 * i + 3], ref[6 * i:6 * i + 6], gd[i], gains,
                                limits)
    return SymbolicLaw(name, inputs={"pose": pose, "reference": ref, "gamma_dot": gd},
                       outputs={"command": command})


class Tracker(Block):
    """Virtual target tracking of ``vehicles`` (default: all) of ``plan`` (Problem 2).

    In ``pose``, ``gamma``, ``gamma_dot``; out ``command`` (v, ω per vehicle) and
    ``reference`` (p_i, p_i', p_i'' at γ_i: 6 per vehicle). Both laws sit in this one
    Diagram level. With ``switchable`` the plan is not built in: the tracker has inputs
    ``plan_scale`` and ``plan`` (:mod:`drake_mon.systems.plan_switch`; ``plan`` only gives
    the degree), so that a Replanner can switch plans at its events; its reference is then
    the numpy :class:`~drake_mon.systems.plan_switch.SwitchableReference` (the symbolic
    environment of a plan as ~150 inputs cost more than the law).
    """

    def __init__(self, name: str, plan, gains, limits, vehicles=None,
                 switchable: bool = False):
        self.vehicles = list(range(plan.n)) if vehicles is None else [int(i) for i in vehicles]
        builder = DiagramBuilder()
        n = len(self.vehicles)
        self.control = control_law(name + "/control", gains, limits, len(self.vehicles))
        if switchable:
            # The plan is an input (``plan``, drake_mon.systems.plan_switch): it can switch.
            # (numpy, one Python call per evaluation: no symbolic environment of the plan's
            # ~150 inputs to fill at every step)
            from drake_mon.systems.plan_switch import SwitchableReference
            self.reference = builder.AddSystem(SwitchableReference(n, plan.degree))
            self.reference.set_name(name + "/reference")
            ref_out = {"reference": self.reference.GetOutputPort("reference")}
            gamma_in = self.reference.GetInputPort("gamma")
            builder.ExportInput(self.reference.GetInputPort("plan_scale"), "plan_scale")
            builder.ExportInput(self.reference.GetInputPort("plan"), "plan")
        else:
            self.reference = reference_law(name + "/reference", plan, self.vehicles)
            ref_in, ref_out = self.reference.add_to(builder)
            t_mid, h = regions.plan_time_scale(plan)
            scale = builder.AddSystem(AffineSystem(D=np.eye(n) / h,
                                                   y0=np.full(n, -t_mid / h)))
            scale.set_name(name + "/virtual_time")  # u = (γ − t_mid)/h, in C++
            builder.Connect(scale.get_output_port(), ref_in["virtual_time"])
            gamma_in = scale.get_input_port()
        ctrl_in, ctrl_out = self.control.add_to(builder)
        builder.Connect(ref_out["reference"], ctrl_in["reference"])
        builder.ExportInput(ctrl_in["pose"], "pose")
        builder.ExportInput(gamma_in, "gamma")
        builder.ExportInput(ctrl_in["gamma_dot"], "gamma_dot")
        builder.ExportOutput(ctrl_out["command"], "command")
        builder.ExportOutput(ref_out["reference"], "reference")
        self.system = builder.Build()
        self.system.set_name(name)
