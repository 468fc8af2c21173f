"""The initial state of a built mission diagram (:mod:`drake_mon.mission.diagram`): the
UAVs' start poses, the fleet's γ(0), and the held samples and messages as if their updates at
t = 0 had just happened. Positions in m, headings in rad.
"""

from __future__ import annotations

import numpy as np

from drake_mon.mission.flight import set_initial as set_flight_initial
from drake_mon.scenario import Scenario


def initial_poses(scenario: Scenario, plan) -> np.ndarray:
    """(n, 3): each UAV's planned start pose plus the scenario's offset."""
    p0 = plan.evaluate([0.0], 0)[:, 0]
    d0 = plan.evaluate([0.0], 1)[:, 0]
    offsets = np.array([v.initial_pose_offset for v in scenario.vehicles], float)
    return np.column_stack([p0[:, 0], p0[:, 1], np.arctan2(d0[:, 1], d0[:, 0])]) + offsets


def set_initial_conditions(scenario: Scenario, plan, diagram, handles, context):
    """γ_i(0), γ̇_i(0) = 1, χ_I(0) = 1; UAV poses = planned start + offsets; target at s = 0;
    the held sensor samples and messages as if their updates at t = 0 had just happened."""

    def sub(block):
        return diagram.GetMutableSubsystemContext(block.system, context)

    gamma0 = np.array([v.initial_gamma for v in scenario.vehicles], float)
    handles.coordination.set_state(sub(handles.coordination),
                                   handles.coordination.initial_state(gamma0))
    if handles.flight is None:
        handles.uav.set_poses(sub(handles.uav), initial_poses(scenario, plan))
    else:
        set_flight_initial(scenario, plan, handles.flight, sub)
    handles.target.set_state(sub(handles.target), [0.0])
    if handles.pace is not None:
        handles.pace.set_state(sub(handles.pace), handles.pace.initial_state())
    if handles.sensors is not None:
        handles.sensors.set_initial(sub(handles.sensors), np.concatenate(
            [timer.initial_sample(0.0)[0] for timer in handles.timers]))
    if handles.delivery is not None:
        handles.delivery.set_initial(sub(handles.delivery), gamma0, np.ones(scenario.n))
    if handles.roles is not None:
        handles.roles.set_initial(sub(handles.roles), np.zeros(handles.roles.size))
