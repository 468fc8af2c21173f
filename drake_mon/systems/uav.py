"""The UAV block: the fleet's fixed-wing UAVs, each a Dubins car (the paper's model, Section VI).

    ẋ_i = v_i cos ψ_i + w_x,i,   ẏ_i = v_i sin ψ_i + w_y,i,   ψ̇_i = ω_i       [m/s, m/s, rad/s]

with v_i the airspeed, ψ_i the heading (of the air-relative velocity) and w_i the wind the
vehicle is in (:mod:`drake_mon.systems.wind`); in still air (the paper, ``wind=False``: no
wind input at all) the ground velocity is the airspeed along the heading.

One system holds the n vehicles of a fleet (n = ``count``, 1 for a single UAV): input
``command`` = [v_1, ω_1, …, v_n, ω_n] as applied (the tracker saturates it to
v ∈ [v_min, v_max], |ω| ≤ ω_max), and with ``wind`` the input ``wind`` = [w_x,1, w_y,1, …]
[m/s]; output ``pose`` = [x_1, y_1, ψ_1, …] [m, m, rad], vehicle i at 3i … 3i+2, and with
``wind`` the outputs ``ground_velocity`` and ``air_velocity`` (2n each [m/s]: what the
vehicle's GPS and its airspeed sensor and heading measure; the wind estimator reads them).
The vehicles do not interact, so the fleet is n copies of the same law; it is
one system because Drake's cost per system and per evaluation grows with the size of a
Diagram (benchmarks/RESULTS.md, "Simulation"), while the cost of one SymbolicVectorSystem
grows with its expressions only. Altitude is controlled separately and not modelled
(Section II.A).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_mon.systems.block import Block, SymbolicBlock, SymbolicLaw, variables
from drake_mon.systems.scalar import cos, sin


def dubins_dynamics(pose, command, wind=None):
    """[ẋ, ẏ, ψ̇] of the Dubins car, for any scalar type (numpy arrays: the fleet at once);
    ``wind`` (w_x, w_y) [m/s] adds to the ground velocity (None: still air, the paper)."""
    x, y, psi = pose
    v, omega = command
    if wind is None:
        return [v * cos(psi), v * sin(psi), omega]
    return [v * cos(psi) + wind[0], v * sin(psi) + wind[1], omega]


def air_velocity(psi, airspeed):
    """[v_a cos ψ, v_a sin ψ]: the velocity relative to the air [m/s]."""
    return [airspeed * cos(psi), airspeed * sin(psi)]


def velocity_law(name: str, count: int, sizes: dict, heading_and_airspeed) -> SymbolicLaw:
    """The measured velocities of ``count`` vehicles as a stateless law: in the ports of
    ``sizes`` (name → entries per vehicle) and ``wind`` (2 per vehicle); out
    ``ground_velocity`` = air velocity + wind and ``air_velocity`` (2 per vehicle [m/s]).
    ``heading_and_airspeed({name: vehicle i's slice})`` gives (ψ_i, v_a,i)."""
    ports = {k: variables(f"{name}/{k}", m * count) for k, m in sizes.items()}
    wind = variables(name + "/wind", 2 * count)
    ground, air = [], []
    for i in range(count):
        a = air_velocity(*heading_and_airspeed(
            {k: ports[k][m * i:m * (i + 1)] for k, m in sizes.items()}))
        air += a
        ground += [a[0] + wind[2 * i], a[1] + wind[2 * i + 1]]
    return SymbolicLaw(name, inputs={**ports, "wind": wind},
                       outputs={"ground_velocity": ground, "air_velocity": air})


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


class UavInWind(Block):
    """``count`` Dubins cars in a wind. In ``command`` (2n), ``wind`` (2n); out ``pose``
    (3n), ``ground_velocity``, ``air_velocity`` (2n). Two laws in one Diagram level: the
    dynamics (state: the poses; its output has no feedthrough) and the measured velocities
    (feedthrough of command and wind, kept apart so that ``pose`` closes no algebraic loop)."""

    def __init__(self, name: str, count: int = 1):
        self.count = n = int(count)
        pose = variables(name + "/pose", 3 * n)
        command = variables(name + "/command", 2 * n)
        wind = variables(name + "/wind", 2 * n)
        dynamics = []
        for i in range(n):
            dynamics += dubins_dynamics(pose[3 * i:3 * i + 3], command[2 * i:2 * i + 2],
                                        wind[2 * i:2 * i + 2])
        self.dynamics_law = SymbolicLaw(name + "/dynamics",
                                        inputs={"command": command, "wind": wind},
                                        outputs={"pose": pose}, state=pose, dynamics=dynamics)
        self.velocity_law = velocity_law(name + "/velocity", n, {"pose": 3, "command": 2},
                                         lambda u: (u["pose"][2], u["command"][0]))
        builder = DiagramBuilder()
        d_in, d_out = self.dynamics_law.add_to(builder)
        v_in, v_out = self.velocity_law.add_to(builder)
        builder.Connect(d_out["pose"], v_in["pose"])
        for port in ("command", "wind"):
            builder.ExportInput(d_in[port], port)
            builder.ConnectInput(port, v_in[port])
        builder.ExportOutput(d_out["pose"], "pose")
        builder.ExportOutput(v_out["ground_velocity"], "ground_velocity")
        builder.ExportOutput(v_out["air_velocity"], "air_velocity")
        self.system = builder.Build()
        self.system.set_name(name)

    def set_poses(self, context, poses):
        """Sets the poses, an (n, 3) array of [x, y, ψ]."""
        law = self.system.GetMutableSubsystemContext(self.dynamics_law.system, context)
        law.SetContinuousState(np.asarray(poses, float).reshape(-1))
