"""The mission log's graph history as the links in force per change ((M, L) bool over the
pairs ever linked): the same adjacencies, μ and replay frames as the dense (M, n, n) history
it replaced, and logs written in the dense format are still read."""

import numpy as np
import pytest

from conftest import ROOT
from drake_mon.analysis.graphs import mu, run_signal
from drake_mon.mission import graph_history, simulate
from drake_mon.mission.log import MissionLog, adjacency_of_links, links_of_adjacency
from drake_mon.planning.plan import Plan
from drake_mon.scenario import GraphEpoch, load_scenario
from drake_mon.systems.network import GraphProcess
from drake_mon.util.files import write_npz
from drake_mon.viz.scene import MissionFiles

FIXTURE = ROOT / "tests" / "fixtures" / "paper_mission_sampled.npz"


def test_links_rebuild_the_recorded_dense_history_and_its_mu():
    """The paper mission's dense graph history as recorded before (the fixture), through the
    links and back: the same matrices, and μ(T) (condition (9)) bit for bit."""
    with np.load(FIXTURE) as f:
        times, dense, t_end = f["graph_times"], f["graph_adjacency"], float(f["t"][-1])
    links, pairs = links_of_adjacency(dense)
    assert links.dtype == bool and links.shape == (len(times), 3)
    assert pairs.tolist() == [[0, 1], [0, 2], [1, 2]]
    np.testing.assert_array_equal(adjacency_of_links(links, pairs, 3), dense)
    for T in (0.3, 1.0, 2.5):
        assert mu(run_signal(times, adjacency_of_links(links, pairs, 3), t_end), T) == \
            mu(run_signal(times, dense, t_end), T)


def test_history_of_a_ring_lists_only_its_pairs_and_each_change():
    """A 12-vehicle ring with dropouts: the pairs are the ring's 12, the links per change
    are the graph process's links at those updates, and no two consecutive rows are equal."""
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    names = [f"uav{i + 1}" for i in range(12)]
    s.network.schedule = [GraphEpoch(duration=1.0,
                                     edges=[[names[i], names[(i + 1) % 12]] for i in range(12)])]
    s.network.dropout_probability = 0.3
    network = GraphProcess(s.network, names, 5)
    times, links, pairs = graph_history(network, 12, 30.0)
    assert sorted(map(tuple, pairs.tolist())) == sorted(
        tuple(sorted((i, (i + 1) % 12))) for i in range(12))
    assert np.all(np.any(links[1:] != links[:-1], axis=1))
    k = np.round(times / network.period).astype(int)
    dense = adjacency_of_links(links, pairs, 12)
    for row, update in enumerate(k):
        np.testing.assert_array_equal(dense[row], network.adjacency_at(update))
    # Between two changes the graph is the one of the change before.
    for update in range(int(k[-1])):
        row = np.searchsorted(k, update, side="right") - 1
        np.testing.assert_array_equal(dense[row], network.adjacency_at(update))


@pytest.fixture(scope="module")
def paper_log():
    s = load_scenario(ROOT / "diagrams" / "paper_3uav.yaml")
    s.t_final = 20.0
    plan = Plan.from_arrays(dict(np.load(ROOT / "tests" / "fixtures" / "paper_plan.npz")))
    return simulate(s, plan)


def test_a_log_in_the_dense_format_is_still_read(paper_log, tmp_path):
    """A mission.npz as written before (``graph_adjacency`` (M, n, n), no links) loads to the
    log of the links format: the same links, pairs, adjacency and μ."""
    arrays = paper_log.arrays()
    write_npz(tmp_path / "new.npz", arrays)
    old = {k: v for k, v in arrays.items() if k not in ("graph_links", "graph_pairs")}
    old["graph_adjacency"] = paper_log.graph_adjacency
    write_npz(tmp_path / "old.npz", old)
    new_log, old_log = MissionLog.load(tmp_path / "new.npz"), MissionLog.load(tmp_path / "old.npz")
    for log in (new_log, old_log):
        np.testing.assert_array_equal(log.graph_links, paper_log.graph_links)
        np.testing.assert_array_equal(log.graph_pairs, paper_log.graph_pairs)
        np.testing.assert_array_equal(log.graph_adjacency, paper_log.graph_adjacency)
        assert log.coordination
    signal = run_signal(old_log.graph_times, old_log.graph_adjacency, 20.0)
    assert mu(signal, 1.0) == mu(run_signal(paper_log.graph_times, paper_log.graph_adjacency,
                                            20.0), 1.0)


def test_replay_frames_see_the_graph_in_force(paper_log):
    """The replay's adjacency at any time is the dense history's row in force then."""
    files = MissionFiles(log=paper_log)
    dense = paper_log.graph_adjacency
    t = np.linspace(0.0, 20.0, 401)
    rows = np.clip(np.searchsorted(paper_log.graph_times, t, side="right") - 1, 0, None)
    np.testing.assert_array_equal(files.adjacency_at(t), dense[rows])
    for row in (0, len(dense) // 2, len(dense) - 1):
        np.testing.assert_array_equal(paper_log.adjacency_at(row), dense[row])
