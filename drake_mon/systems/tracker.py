"""The Tracker block: virtual target tracking of p_i(γ_i(t)) (Problem 2).

Two laws, both evaluated by Drake in C++:

* ``reference`` — the virtual target from the plan: p_i(γ), p_i'(γ), p_i''(γ) (the plan's
  Bézier segments in the power basis, continued straight beyond [0, t_f]; see
  :meth:`Plan.virtual_target`).
* ``control`` — the Lyapunov tracking law of Kanayama, Kimura, Miyazaki and Noguchi (1990)
  for the unicycle. In clock time the reference moves with

      ṗ_r = p_i'(γ_i) γ̇_i,     p̈_r = p_i''(γ_i) γ̇_i² + p_i'(γ_i) γ̈_i,

  so v_r = ‖p_i'‖ γ̇_i, θ_r = atan2(y', x') and ω_r = (ẋ_r ÿ_r − ẏ_r ẍ_r)/v_r²
  = γ̇_i (x'y'' − y'x'')/‖p_i'‖². With the error in the body frame
  e_x = cos ψ Δx + sin ψ Δy, e_y = −sin ψ Δx + cos ψ Δy, e_θ = θ_r − ψ,

      v = v_r cos e_θ + K_x e_x,     ω = ω_r + v_r (K_y e_y + K_θ sin e_θ),

  then saturated to v ∈ [v_min, v_max], |ω| ≤ ω_max. cos e_θ and sin e_θ are formed from
  p_i' directly (no atan2), so the law is polynomial-rational and symbolic-friendly.

Ports: in ``pose`` (3: x, y, ψ), ``gamma``, ``gamma_dot`` (1 each);
out ``command`` (2: v [m/s], ω [rad/s], saturated) and ``reference`` (6: p_i(γ_i) [m],
p_i'(γ_i) [m/s], p_i''(γ_i) [m/s²]).
"""

from __future__ import annotations

from pydrake.symbolic import cos, max as sym_max, min as sym_min, sin, sqrt
from pydrake.systems.framework import DiagramBuilder

from drake_mon.path import SYMBOLIC
from drake_mon.systems.block import Block, SymbolicLaw, variables


def kanayama_law(pose, reference, gamma_dot, gains, limits, saturate=True):
    """(v, ω) of the tracking law above, for any scalar type.

    ``reference`` = [x, y, x', y', x'', y''] of the plan at γ_i; ``gains`` has k_x, k_y,
    k_theta; ``limits`` has v_min, v_max, omega_max. γ̈_i does not enter: ω_r only needs the
    cross product ẋ_r ÿ_r − ẏ_r ẍ_r, in which the p' γ̈ term of p̈_r cancels.
    """
    x, y, psi = pose
    xr, yr, dxr, dyr, ddxr, ddyr = reference
    speed_plan = sqrt(dxr * dxr + dyr * dyr)  # ‖p'‖ [m per virtual second]
    v_r = speed_plan * gamma_dot
    omega_r = gamma_dot * (dxr * ddyr - dyr * ddxr) / (speed_plan * speed_plan)
    c, s = cos(psi), sin(psi)
    ex = c * (xr - x) + s * (yr - y)
    ey = -s * (xr - x) + c * (yr - y)
    cos_e = (dxr * c + dyr * s) / speed_plan
    sin_e = (dyr * c - dxr * s) / speed_plan
    v = v_r * cos_e + gains.k_x * ex
    omega = omega_r + v_r * (gains.k_y * ey + gains.k_theta * sin_e)
    if saturate:
        v = sym_min(sym_max(v, limits.v_min), limits.v_max)
        omega = sym_min(sym_max(omega, -limits.omega_max), limits.omega_max)
    return v, omega


def reference_law(name: str, plan, vehicle: int) -> SymbolicLaw:
    """p_i(γ), p_i'(γ), p_i''(γ) from the plan. In ``gamma``; out ``reference`` (6)."""
    gamma = variables(name + "/gamma", 1)
    (x, y), (dx, dy), (ddx, ddy) = plan.virtual_target(vehicle, gamma[0], SYMBOLIC)
    return SymbolicLaw(name, inputs={"gamma": gamma},
                       outputs={"reference": [x, y, dx, dy, ddx, ddy]})


def control_law(name: str, gains, limits) -> SymbolicLaw:
    """The Kanayama law. In ``pose`` (3), ``reference`` (6), ``gamma_dot``; out ``command``."""
    pose = variables(name + "/pose", 3)
    ref = variables(name + "/reference", 6)
    gd = variables(name + "/gamma_dot", 1)
    v, omega = kanayama_law(pose, ref, gd[0], gains, limits)
    return SymbolicLaw(name, inputs={"pose": pose, "reference": ref, "gamma_dot": gd},
                       outputs={"command": [v, omega]})


class Tracker(Block):
    """Virtual target tracking of vehicle ``vehicle`` of ``plan`` (Problem 2).

    In ``pose``, ``gamma``, ``gamma_dot``; out ``command`` (v, ω) and ``reference``
    (p_i, p_i', p_i'' at γ_i: 6). Both laws sit in this one Diagram level.
    """

    def __init__(self, name: str, plan, vehicle: int, gains, limits):
        builder = DiagramBuilder()
        self.reference = reference_law(name + "/reference", plan, vehicle)
        self.control = control_law(name + "/control", gains, limits)
        ref_in, ref_out = self.reference.add_to(builder)
        ctrl_in, ctrl_out = self.control.add_to(builder)
        builder.Connect(ref_out["reference"], ctrl_in["reference"])
        builder.ExportInput(ctrl_in["pose"], "pose")
        builder.ExportInput(ref_in["gamma"], "gamma")
        builder.ExportInput(ctrl_in["gamma_dot"], "gamma_dot")
        builder.ExportOutput(ctrl_out["command"], "command")
        builder.ExportOutput(ref_out["reference"], "reference")
        self.system = builder.Build()
        self.system.set_name(name)
