"""The UAV block: a Dubins car (the paper's vehicle model, Section VI).

    ẋ = v cos ψ,   ẏ = v sin ψ,   ψ̇ = ω                                    [m/s, m/s, rad/s]

Input ``command`` = [v, ω] as applied (the tracker saturates it to v ∈ [v_min, v_max],
|ω| ≤ ω_max); output ``pose`` = [x, y, ψ] [m, m, rad]. Altitude is controlled separately and
not modelled (Section II.A).
"""

from __future__ import annotations

from pydrake.symbolic import cos, sin

from drake_mon.systems.block import SymbolicBlock, variables


def dubins_dynamics(pose, command):
    """[ẋ, ẏ, ψ̇] of the Dubins car, for any scalar type."""
    x, y, psi = pose
    v, omega = command
    return [v * cos(psi), v * sin(psi), omega]


class Uav(SymbolicBlock):
    """One fixed-wing UAV as a Dubins car. Ports: in ``command`` (2), out ``pose`` (3)."""

    def __init__(self, name: str):
        pose = variables(name + "/pose", 3)
        command = variables(name + "/command", 2)
        super().__init__(name, inputs={"command": command}, outputs={"pose": pose},
                         state=pose, dynamics=dubins_dynamics(pose, command))
