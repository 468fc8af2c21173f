"""Connected components of an undirected graph: the one routine the planner's clusters and
the network analysis share."""

from __future__ import annotations

import numpy as np
import scipy.sparse
from scipy.sparse import csgraph


def components(adjacency) -> list[list[int]]:
    """The connected components of an undirected graph (dense or scipy.sparse adjacency,
    nonzero = linked): 0-based vertex lists, each sorted, ordered by their smallest vertex
    (``scipy.sparse.csgraph.connected_components``)."""
    if not scipy.sparse.issparse(adjacency):
        adjacency = np.asarray(adjacency) != 0
    count, labels = csgraph.connected_components(adjacency, directed=False)
    order = np.argsort(labels, kind="stable")
    split = np.split(order, np.cumsum(np.bincount(labels, minlength=count))[:-1])
    return sorted((c.tolist() for c in split), key=lambda c: c[0])
