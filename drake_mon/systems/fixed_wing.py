"""The fixed-wing UAV block: a vehicle that turns by banking, with its autopilot's inner loops.

Per vehicle the state is [x, y, ψ, φ, v_a] (position [m], heading of the air-relative velocity
[rad], bank angle [rad], airspeed [m/s]) and the autopilot's inputs are the airspeed command
v_c and the bank command φ_c:

    ẋ = v_a cos ψ + w_x,   ẏ = v_a sin ψ + w_y,   ψ̇ = g tan φ / v_a   (coordinated turn)
    φ̇ = (φ_c − φ) / τ_φ,   v̇_a = (v_c − v_a) / τ_v                   (first-order loops)

with the wind w of :mod:`drake_mon.systems.wind` (zero in still air). The commands are
saturated (|φ_c| ≤ φ_max, v_c ∈ [v_min, v_max]) by the tracker's mapping below, so a vehicle
that starts within the limits stays there: a first-order lag of a bounded command stays within
its bounds. Parameters: ``scenario.fixed_wing`` (:mod:`drake_mon.scenario.flight`).

**The tracker's mapping** (:func:`bank_command`): the tracking law gives the airspeed and
turn rate it wants (v, ω) — the Kanayama law, in the air mass when there is wind
(:func:`drake_mon.systems.wind.kanayama_in_wind`), saturated to v ∈ [v_min, v_max],
|ω| ≤ ω_max — and the model turns at g tan φ / v_a, so the bank that gives ω at the present
airspeed is

    φ_c = sat_{φ_max}(atan(ω v_a / g)),   v_c = v.

The loops' lags are not compensated: the model flies the command τ_φ (turn) and τ_v (speed)
late, which is what its tracking error against the Dubins car's measures
(benchmarks/RESULTS.md, "Issue 38").
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_mon.systems.block import Block, SymbolicLaw, variables
from drake_mon.systems.scalar import atan, cos, maximum, minimum, sin, tan
from drake_mon.systems.uav import velocity_law

STATE = 5
"""State entries per vehicle: x, y, ψ, φ, v_a."""


def fixed_wing_dynamics(state, autopilot_command, wind, params):
    """[ẋ, ẏ, ψ̇, φ̇, v̇_a] of one vehicle (module docstring) for any scalar type; ``params``
    has gravity, bank_time_constant, airspeed_time_constant; ``wind`` (w_x, w_y) [m/s]."""
    x, y, psi, phi, v = state
    v_c, phi_c = autopilot_command
    return [v * cos(psi) + wind[0], v * sin(psi) + wind[1],
            params.gravity * tan(phi) / v,
            (phi_c - phi) / params.bank_time_constant,
            (v_c - v) / params.airspeed_time_constant]


def turn_rate(bank, airspeed, params):
    """ψ̇ = g tan φ / v_a [rad/s] of the coordinated turn."""
    return params.gravity * tan(bank) / airspeed


def bank_command(command, airspeed, params, limits):
    """(v_c, φ_c) of the tracker's mapping (module docstring) for any scalar type:
    ``command`` = (v, ω) of the tracking law, ``airspeed`` the vehicle's v_a [m/s]."""
    v, omega = command
    phi = atan(omega * airspeed / params.gravity)
    phi = minimum(maximum(phi, -params.bank_max), params.bank_max)
    v = minimum(maximum(v, limits.v_min), limits.v_max)
    return v, phi


class FixedWingUav(Block):
    """``count`` fixed-wing UAVs. In ``autopilot_command`` (2n: v_c, φ_c), ``wind`` (2n);
    out ``pose`` (3n: x, y, ψ, the ports of the Dubins :class:`~drake_mon.systems.uav.Uav`),
    ``air_state`` (2n: φ, v_a), ``ground_velocity``, ``air_velocity`` (2n [m/s]).

    Two laws in one Diagram level: the dynamics (outputs from the state only) and the
    measured velocities (feedthrough of the wind)."""

    def __init__(self, name: str, count: int, params):
        self.count = n = int(count)
        self.params = params
        state = variables(name + "/state", STATE * n)
        command = variables(name + "/autopilot_command", 2 * n)
        wind = variables(name + "/wind", 2 * n)
        dynamics, pose, air = [], [], []
        for i in range(n):
            s = state[STATE * i:STATE * (i + 1)]
            dynamics += fixed_wing_dynamics(s, command[2 * i:2 * i + 2],
                                            wind[2 * i:2 * i + 2], params)
            pose += list(s[:3])
            air += list(s[3:])
        self.dynamics_law = SymbolicLaw(
            name + "/dynamics", inputs={"autopilot_command": command, "wind": wind},
            outputs={"pose": pose, "air_state": air}, state=state, dynamics=dynamics)
        self.velocity_law = velocity_law(name + "/velocity", n, {"pose": 3, "air_state": 2},
                                         lambda u: (u["pose"][2], u["air_state"][1]))
        builder = DiagramBuilder()
        d_in, d_out = self.dynamics_law.add_to(builder)
        v_in, v_out = self.velocity_law.add_to(builder)
        builder.Connect(d_out["pose"], v_in["pose"])
        builder.Connect(d_out["air_state"], v_in["air_state"])
        builder.ExportInput(d_in["autopilot_command"], "autopilot_command")
        builder.ExportInput(d_in["wind"], "wind")
        builder.ConnectInput("wind", v_in["wind"])
        for port in ("pose", "air_state"):
            builder.ExportOutput(d_out[port], port)
        builder.ExportOutput(v_out["ground_velocity"], "ground_velocity")
        builder.ExportOutput(v_out["air_velocity"], "air_velocity")
        self.system = builder.Build()
        self.system.set_name(name)

    def set_states(self, context, states):
        """Sets the states, an (n, 5) array of [x, y, ψ, φ, v_a]."""
        law = self.system.GetMutableSubsystemContext(self.dynamics_law.system, context)
        law.SetContinuousState(np.asarray(states, float).reshape(-1))


class BankMapping(SymbolicLaw):
    """The tracker's mapping of (v, ω) to the autopilot's (v_c, φ_c) for ``count`` vehicles:
    in ``command`` (2n), ``air_state`` (2n: φ, v_a); out ``autopilot_command`` (2n)."""

    def __init__(self, name: str, count: int, params, limits):
        command = variables(name + "/command", 2 * count)
        air = variables(name + "/air_state", 2 * count)
        out = []
        for i in range(count):
            out += bank_command(command[2 * i:2 * i + 2], air[2 * i + 1], params, limits)
        super().__init__(name, inputs={"command": command, "air_state": air},
                         outputs={"autopilot_command": out})
