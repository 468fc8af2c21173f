"""One connected-components routine (analysis.graphs.components, on scipy.sparse.csgraph) for
the PE analysis and the planner's clusters; the Laplacian on csgraph."""

import numpy as np

from drake_mon.analysis import graphs
from drake_mon.planning.clusters import _components


def _reach(A, s):
    seen, stack = {s}, [s]
    while stack:
        v = stack.pop()
        for w in np.flatnonzero(A[v]):
            if int(w) not in seen:
                seen.add(int(w))
                stack.append(int(w))
    return sorted(seen)


def test_components_are_the_reachable_sets_ordered_by_smallest_vertex():
    rng = np.random.default_rng(28)
    for _ in range(200):
        n = int(rng.integers(1, 12))
        A = np.triu(rng.uniform(size=(n, n)) < rng.uniform(0.05, 0.4), 1).astype(float)
        A = A + A.T
        A[np.diag_indices(n)] = rng.integers(0, 2, n)  # self-loops change nothing
        want = []
        for s in range(n):
            if not any(s in c for c in want):
                want.append(_reach(A - np.diag(np.diag(A)), s))
        assert graphs.components(A) == want
        edges = [(int(i), int(j)) for i, j in zip(*np.nonzero(np.triu(A, 1)))]
        assert _components(n, edges) == [tuple(c) for c in want]
        L = graphs.laplacian(A)
        assert np.array_equal(L, np.diag((A - np.diag(np.diag(A))).sum(1))
                              - (A - np.diag(np.diag(A))))
        assert not np.signbit(L[L == 0]).any()  # no −0 entries from csgraph


def test_weighted_adjacency_links_where_nonzero():
    A = np.array([[0, 0.3, 0], [0.3, 0, 0], [0, 0, 0]])
    assert graphs.components(A) == [[0, 1], [2]]
    assert _components(3, {(2, 0): {1, 2}}) == [(0, 2), (1,)]
