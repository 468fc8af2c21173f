"""A mission's log collected from its built diagram after a run
(:mod:`drake_mon.mission.diagram`): the sinks' arrays, the graph history reconstructed from
the network's sequence, the monitoring arrays, and the check that the state stayed finite.
Times in s.
"""

from __future__ import annotations

import numpy as np

from drake_mon.mission.log import MissionLog
from drake_mon.path import TargetModel
from drake_mon.scenario import scenario_to_dict
from drake_mon.systems.network import GraphProcess
from drake_mon.util.errors import StageError


def graph_history(network: GraphProcess | None, n: int, t_end: float):
    """(graph_times, graph_links, graph_pairs): the times at which the working links changed
    (the first 0), the pairs ever linked over [0, t_end] (L, 2), and which of them are linked
    from each change (M, L) bool (the mission log's graph history, :mod:`drake_mon.mission.log`).

    Reconstructed from the network's pure function of (seed, update index), so nothing is
    recorded during the simulation.
    """
    if network is None:
        return np.zeros(1), np.zeros((1, 0), bool), np.zeros((0, 2), np.int64)
    times = network.update_times(t_end)
    links = network.link_sequence(len(times))
    changed = np.ones(len(times), bool)
    changed[1:] = np.any(links[1:] != links[:-1], axis=1)
    used = np.flatnonzero(links.any(axis=0))
    pairs = np.stack([network.pairs[0][used], network.pairs[1][used]], axis=1)
    return times[changed], links[changed][:, used], pairs.astype(np.int64)


def _check_finite(log: MissionLog) -> None:
    """A run whose state left the reals (a step too large for the gains: the validated
    inputs are all finite) is an error, not a mission; raises StageError naming when."""
    bad = ~(np.isfinite(log.uav_state).all(axis=(1, 2)) & np.isfinite(log.gamma).all(axis=1))
    if bad.any():
        raise StageError("simulation", f"the state became NaN or infinite at t = "
                         f"{log.t[np.argmax(bad)]:.3g} s (most likely at fault: "
                         "simulator.max_step_size, simulator.integration_scheme, the "
                         "coordination and tracker gains)")


def collect_log(scenario, handles, context, seed, t_end, wall) -> MissionLog:
    """The MissionLog of a simulated mission from its sinks (and the network's sequence);
    ``t_end`` [s] is when the run ended (the graph history covers [0, t_end])."""
    n = scenario.n

    def data(name):  # a copy: the log's storage is the Context's, emptied for a reuse
        return np.array(handles.logs[name].FindLog(context).data().T)

    t = handles.logs["gamma"].FindLog(context).sample_times().copy()
    K = len(t)
    chi = np.full((K, n), np.nan)
    coordination = handles.coordinated
    if coordination and scenario.followers:
        chi[:, scenario.followers] = data("chi_I")
    if coordination:
        gamma_dot_d = data("gamma_dot_d").mean(axis=1)
        gamma_t = data("gamma_t_sample")[:, 0::3].mean(axis=1)
        saturation = data("saturated")
        pace_state = data("pace_state")
    else:
        model = TargetModel(scenario.target)
        gamma_dot_d = np.ones(K)
        s = model.true.distance(t)  # the truth, as a perfect sensor would see it
        gamma_t = model.eta_t(model.normalized_abscissa(s))
        saturation = pace_state = None
    graph_times, graph_links, graph_pairs = graph_history(handles.network, n, t_end)
    return MissionLog(
        t=t, gamma=data("gamma"), gamma_dot=data("gamma_dot"), chi_I=chi,
        gamma_dot_d=gamma_dot_d, gamma_t=gamma_t,
        uav_state=data("uav_state").reshape(K, n, 3),
        uav_command=data("uav_command").reshape(K, n, 2),
        target_position=data("target_position"), graph_times=graph_times,
        graph_links=graph_links, graph_pairs=graph_pairs, leaders=np.array(scenario.leaders, int),
        seed=seed, scenario=scenario_to_dict(scenario), coordination=coordination,
        saturation=saturation, pace_state=pace_state, wall_seconds=wall,
        **_monitoring_log(scenario, handles, data),
        **({} if handles.flight is None else {k: data(k) for k in handles.flight.logs}))


def _monitoring_log(scenario, handles, data) -> dict:
    """The monitoring arrays and the replans of a monitoring mission (nothing otherwise)."""
    if scenario.monitoring is None:
        return {}
    gamma = data("gamma")
    out = {"reference": data("reference")}
    if handles.replanner is not None:
        out.update(target_time=data("target_time"), warp=data("warp"),
                   replans=list(handles.replanner.records),
                   plans_flown=list(handles.replanner.plans),
                   faults=list(handles.replanner.faults))
    else:  # no replanning: the first plan's identity warp, τ_i = γ_i
        K = len(gamma)
        out.update(target_time=gamma.copy(), warp=np.tile([0.0, 0.0, 1.0], (K, 1)),
                   replans=[])
    return out
