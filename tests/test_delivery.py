"""Message delivery under packet dropouts, message by message.

Each vehicle j sends γ_j = 2^j and γ̇_j = 2^j/64, so the sums a vehicle receives, S_i = Σ_j
a_ij γ_j and R_i = Σ_j a_ij γ̇_j, spell in binary the set of vehicles it heard from. The set
decoded from the messages of the mission's network (NetworkDelivery, C++ primitives) and of
the Python Network block must be, at every update, the neighbour set N_i(t_k) that the Network
reports on its ``adjacency`` port and that the mission log records — and under dropouts it
must be a strict subset of the scheduled graph's neighbours at some updates, with links lost at
the configured rate: a network that delivered every scheduled link while its adjacency showed
the dropouts fails here.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_mon.scenario import GraphEpoch, NetworkConfig
from drake_mon.systems.delivery import NetworkDelivery
from drake_mon.systems.network import Network

NAMES = ["a", "b", "c", "d", "e"]
N = len(NAMES)
RATE = 10.0
T_END = 60.0
GAMMA = 2.0 ** np.arange(N)
GAMMA_DOT = GAMMA / 64.0
SCHEDULE = [GraphEpoch(duration=2.0, edges=[["a", "b"], ["b", "c"], ["c", "d"], ["d", "e"],
                                             ["a", "e"]]),
            GraphEpoch(duration=1.0, edges=[["a", "c"], ["a", "d"], ["b", "e"]]),
            GraphEpoch(duration=1.0, edges=[])]
SCHEDULED = {  # the neighbour sets of each epoch, written out by hand
    0: [{1, 4}, {0, 2}, {1, 3}, {2, 4}, {3, 0}],
    1: [{2, 3}, {4}, {0}, {0}, {1}],
    2: [set()] * N,
}


def _epoch(t):
    tau = math.fmod(t + 1e-9, 4.0)
    return 0 if tau < 2.0 else (1 if tau < 3.0 else 2)


def _decode(value, scale=1.0):
    bits = int(round(value / scale))
    return {j for j in range(N) if bits >> j & 1}


# Function scope: mutmut (benchmarks/mutation.py) credits the code a fixture runs only to
# the tests it runs for, so a module-scoped fixture would leave every test but the first
# out of the mutants' test selection. The fixture is cheap enough to run per test.
@pytest.fixture(params=[0.0, 0.3], ids=["no_dropouts", "dropouts_0.3"])
def delivered(request):
    """Both networks fed the same senders, logged at every update."""
    cfg = NetworkConfig(rate=RATE, dropout_probability=request.param, schedule=SCHEDULE)
    builder = DiagramBuilder()
    python = builder.AddSystem(Network(cfg, NAMES, seed=11))
    mission = NetworkDelivery("net", Network(cfg, NAMES, seed=11), T_END, "sampled")
    builder.AddSystem(mission.system)
    g = builder.AddSystem(ConstantVectorSource(GAMMA))
    gd = builder.AddSystem(ConstantVectorSource(GAMMA_DOT))
    sinks = {}
    for system in (python, mission.system):
        builder.Connect(g.get_output_port(), system.GetInputPort("gamma"))
        builder.Connect(gd.get_output_port(), system.GetInputPort("gamma_dot"))
    for key, system, port in [("python", python, "messages"), ("adjacency", python, "adjacency"),
                              ("mission", mission.system, "messages")]:
        out = system.GetOutputPort(port)
        sinks[key] = builder.AddSystem(VectorLogSink(out.size(), 1.0 / RATE))
        builder.Connect(out, sinks[key].get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(T_END)
    logs = {k: s.FindLog(sim.get_context()) for k, s in sinks.items()}
    times = logs["python"].sample_times()
    data = {k: log.data().T for k, log in logs.items()}
    return request.param, python, times, data


def test_delivered_messages_are_the_reported_neighbours(delivered):
    p, network, times, data = delivered
    assert len(times) == int(T_END * RATE) + 1
    # Logged at t_k before update k: row r holds update r − 1 (row 0: the initial state).
    for r in range(1, len(times)):
        A = data["adjacency"][r].reshape(N, N)
        np.testing.assert_array_equal(A, A.T)
        for key in ("python", "mission"):
            m = data[key][r]
            for i in range(N):
                heard = _decode(m[i])
                assert heard == _decode(m[N + i], 1.0 / 64.0), (key, r, i)
                assert heard == set(np.flatnonzero(A[i])), (key, r, i)
                assert m[2 * N + i] == len(heard)
            assert m[3 * N] == pytest.approx((r - 1) / RATE, abs=1e-12)
    # The adjacency reported is the one the graph process gives for that update.
    for r in range(1, len(times), 13):
        np.testing.assert_array_equal(data["adjacency"][r].reshape(N, N),
                                      network.adjacency_at(r - 1))


def test_only_scheduled_links_are_delivered_and_dropouts_lose_them(delivered):
    p, _, times, data = delivered
    scheduled = lost = 0
    for r in range(1, len(times)):
        t_k = (r - 1) / RATE
        expected = SCHEDULED[_epoch(t_k)]
        m = data["mission"][r]
        for i in range(N):
            heard = _decode(m[i])
            assert heard <= expected[i], (t_k, i, heard, expected[i])
            scheduled += len(expected[i])
            lost += len(expected[i] - heard)
    if p == 0.0:
        assert lost == 0
    else:
        # Each link is lost with probability p at each update (both ends lose it together):
        # the lost fraction of scheduled (directed) deliveries is within 4σ of p.
        links = scheduled // 2
        sigma = math.sqrt(p * (1 - p) / links)
        assert abs(lost / scheduled - p) < 4 * sigma, (lost, scheduled)
        assert lost > 0


def test_the_mission_log_records_the_graphs_that_were_delivered():
    """The mission's NetworkDelivery and the mission log's graph sequence (graph_times,
    graph_adjacency) agree with the messages at the message level, for the paper scenario's
    network (complete graph, 20 % dropouts) over 20 s."""
    from drake_mon.scenario import load_scenario
    from drake_mon.systems.network import GraphProcess

    scenario = load_scenario("diagrams/paper_3uav.yaml")
    names = [v.name for v in scenario.vehicles]
    graphs = GraphProcess(scenario.network, names, scenario.random_seed)
    block = NetworkDelivery("net", graphs, 20.0, "sampled")
    builder = DiagramBuilder()
    builder.AddSystem(block.system)
    n = len(names)
    g = builder.AddSystem(ConstantVectorSource(2.0 ** np.arange(n)))
    gd = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
    builder.Connect(g.get_output_port(), block.system.GetInputPort("gamma"))
    builder.Connect(gd.get_output_port(), block.system.GetInputPort("gamma_dot"))
    sink = builder.AddSystem(VectorLogSink(3 * n + 1, 0.1))
    builder.Connect(block.system.GetOutputPort("messages"), sink.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(20.0)
    data = sink.FindLog(sim.get_context()).data().T
    # The log's graph sequence: the adjacency in force from each change, expanded to updates.
    from drake_mon.mission import graph_history
    from drake_mon.mission.log import adjacency_of_links
    graph_times, graph_links, graph_pairs = graph_history(graphs, n, 20.0)
    graph_adjacency = adjacency_of_links(graph_links, graph_pairs, n)
    update_times = np.arange(len(data)) / scenario.network.rate
    index = np.searchsorted(graph_times, update_times + 1e-9, side="right") - 1
    A = graph_adjacency[index]
    complete = n * (n - 1)
    lost = 0
    for r in range(1, len(data)):
        for i in range(n):
            heard = {j for j in range(n) if int(round(data[r, i])) >> j & 1}
            assert heard == set(np.flatnonzero(A[r - 1, i]))
        lost += complete - int(A[r - 1].sum())
    # 20 % of the 3 links lost at 200 updates: within 4σ.
    frac = lost / (complete * (len(data) - 1))
    assert abs(frac - 0.2) < 4 * math.sqrt(0.2 * 0.8 / (3 * (len(data) - 1)))


@pytest.mark.parametrize("which", ["python", "sampled", "continuous"])
def test_set_initial_is_update_0_having_just_happened(which):
    """After set_initial, the messages at t = 0 are those of update 0 with the initial
    virtual times (the continuous delivery forms S from the γ it is fed, R = 0)."""
    cfg = NetworkConfig(rate=RATE, dropout_probability=0.3, schedule=SCHEDULE)
    network = Network(cfg, NAMES, seed=11)
    block = None if which == "python" else NetworkDelivery("net", network, 5.0, which)
    system = network if block is None else block.system
    context = system.CreateDefaultContext()
    gamma0 = GAMMA + 0.0
    (network if block is None else block).set_initial(context, gamma0, GAMMA_DOT)
    system.GetInputPort("gamma").FixValue(context, gamma0)
    system.GetInputPort("gamma_dot").FixValue(context, GAMMA_DOT)
    m = system.GetOutputPort("messages").Eval(context)
    A = network.adjacency_at(0)
    assert A.sum() > 0
    R = np.zeros(N) if which == "continuous" else A @ GAMMA_DOT
    np.testing.assert_allclose(m, np.r_[A @ gamma0, R, A.sum(1), 0.0], atol=1e-12)
    if block is None:
        np.testing.assert_array_equal(system.GetOutputPort("adjacency").Eval(context),
                                      A.ravel())
