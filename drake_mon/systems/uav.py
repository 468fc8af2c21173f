"""The UAV block: the fleet's fixed-wing UAVs, each a Dubins car (the paper's model, Section VI).

    ẋ_i = v_i cos ψ_i,   ẏ_i = v_i sin ψ_i,   ψ̇_i = ω_i                  [m/s, m/s, rad/s]

One system holds the n vehicles of a fleet (n = ``count``, 1 for a single UAV): input
``command`` = [v_1, ω_1, …, v_n, ω_n] as applied (the tracker saturates it to
v ∈ [v_min, v_max], |ω| ≤ ω_max); output ``pose`` = [x_1, y_1, ψ_1, …] [m, m, rad], vehicle
i at 3i … 3i+2. The vehicles do not interact, so the fleet is n copies of the same law; it is
one system because Drake's cost per system and per evaluation grows with the size of a
Diagram (benchmarks/RESULTS.md, "Simulation"), while the cost of one SymbolicVectorSystem
grows with its expressions only. Altitude is controlled separately and not modelled
(Section II.A).
"""

from __future__ import annotations

import numpy as np
from drake_mon.systems.block import SymbolicBlock, variables
from drake_mon.systems.scalar import cos, sin


def dubins_dynamics(pose, command):
    """[ẋ, ẏ, ψ̇] of the Dubins car, for any scalar type (numpy arrays: the fleet at once)."""
    x, y, psi = pose
    v, omega = command
    return [v * cos(psi), v * sin(psi), omega]


class Uav(SymbolicBlock):
    """``count`` UAVs as Dubins cars. Ports: in ``command`` (2n), out ``pose`` (3n)."""

    def __init__(self, name: str, count: int = 1):
        self.count = int(count)
        pose = variables(name + "/pose", 3 * self.count)
        command = variables(name + "/command", 2 * self.count)
        dynamics = []
        for i in range(self.count):
            dynamics += dubins_dynamics(pose[3 * i:3 * i + 3], command[2 * i:2 * i + 2])
        super().__init__(name, inputs={"command": command}, outputs={"pose": pose},
                         state=pose, dynamics=dynamics)

    def set_poses(self, context, poses):
        """Sets the poses, an (n, 3) array of [x, y, ψ]."""
        self.set_state(context, np.asarray(poses, float).reshape(-1))
