"""The Target block: the ground target moving along its known path with its true speed profile.

State: arc length s [m]; ṡ = v(t), the true speed profile (nominal speed, then the scenario's
smoothstep ramps; unknown to the UAVs). Outputs ``target_position`` (2) [m],
``target_heading`` (1) [rad] and ``target_speed`` (1) [m/s]. The path and the profile are the
same functions the planner and the metrics use (``drake_mon.path``), written over the symbolic
backend and evaluated by Drake in C++.
"""

from __future__ import annotations

from pydrake.symbolic import Variable

from drake_mon.path import SYMBOLIC, TargetModel
from drake_mon.systems.block import SymbolicBlock, variables


class Target(SymbolicBlock):
    """The target of a scenario (``TargetModel``)."""

    def __init__(self, name: str, model: TargetModel):
        t = Variable(name + "/t")
        s = variables(name + "/s", 1)
        x, y, heading = model.path.pose(s[0], SYMBOLIC)
        speed = model.true.speed(t, SYMBOLIC)
        super().__init__(name, inputs={},
                         outputs={"target_position": [x, y], "target_heading": [heading],
                                  "target_speed": [speed]},
                         state=s, dynamics=[speed], time=t)
        self.model = model
