"""Connected components and the connectivity percentage (Sec. 6.5).

The *connectivity percentage* of a graph is the share of its nodes in the largest connected
component. :class:`UnionFind` consumes edge chunks as a builder yields them, so a graph of half
a million nodes never needs its edge list in memory; :func:`component_labels_reference` is the
scipy.sparse.csgraph cross-check.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from . import _kernels as K

__all__ = [
    "ConnectivityResult",
    "UnionFind",
    "component_labels",
    "component_labels_reference",
    "connectivity",
    "largest_component_fraction",
]


class UnionFind:
    """Disjoint sets over ``m`` nodes (numba union by size + path halving)."""

    def __init__(self, m: int) -> None:
        self.m = int(m)
        self.parent = np.arange(self.m, dtype=np.int64)
        self.size = np.ones(self.m, dtype=np.int64)
        self.edges = 0

    def add(self, ei: np.ndarray, ej: np.ndarray) -> None:
        """Merge the endpoints of every edge ``(ei[k], ej[k])``."""
        ei = np.ascontiguousarray(ei, dtype=np.int64)
        ej = np.ascontiguousarray(ej, dtype=np.int64)
        K.union_edges(self.parent, self.size, ei, ej)
        self.edges += int(ei.shape[0])

    def labels(self) -> np.ndarray:
        """Component label of each node: ``0 .. k-1`` in order of first appearance."""
        roots = K.find_roots(self.parent)
        _, lab = np.unique(roots, return_inverse=True)
        return lab.astype(np.int64)

    def component_sizes(self) -> np.ndarray:
        """Sizes of all components, largest first."""
        roots = K.find_roots(self.parent)
        return np.sort(np.bincount(roots, minlength=self.m)[np.unique(roots)])[::-1]

    def largest_fraction(self) -> float:
        """Share of the nodes in the largest component."""
        if self.m == 0:
            return 0.0
        roots = K.find_roots(self.parent)
        return float(np.bincount(roots).max()) / self.m


def component_labels(m: int, edges: np.ndarray) -> np.ndarray:
    """Union–find labels of an ``(E, 2)`` edge array (labels equal iff same component)."""
    uf = UnionFind(m)
    if len(edges):
        uf.add(edges[:, 0], edges[:, 1])
    return uf.labels()


def component_labels_reference(m: int, edges: np.ndarray) -> np.ndarray:
    """The same through ``scipy.sparse.csgraph.connected_components`` (reference)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    a = coo_matrix((np.ones(len(e), dtype=np.int8), (e[:, 0], e[:, 1])), shape=(m, m)).tocsr()
    _, lab = connected_components(a, directed=False)
    return lab


def largest_component_fraction(m: int, edges: np.ndarray) -> float:
    """Connectivity percentage (as a fraction in [0, 1]) of the graph ``(m, edges)``.

    The metric of Sec. 6.5: the share of the nodes in the largest connected component
    (union-find; :func:`component_labels_reference` is the scipy reference).

    Parameters
    ----------
    m : int
        Number of nodes (0 .. m - 1).
    edges : ndarray, shape (E, 2)
        Undirected edges as pairs of node indices.

    Returns
    -------
    float
        Nodes of the largest component divided by m.

    Examples
    --------
    >>> largest_component_fraction(4, np.array([[0, 1], [1, 2]]))   # {0, 1, 2} and {3}
    0.75
    """
    uf = UnionFind(m)
    if len(edges):
        uf.add(edges[:, 0], edges[:, 1])
    return uf.largest_fraction()


@dataclass(frozen=True)
class ConnectivityResult:
    """Summary of one graph: nodes, edges, largest component share, components count."""

    nodes: int
    edges: int
    largest_component_fraction: float
    components: int
    isolated: int


def connectivity(m: int, chunks: Iterable[tuple[np.ndarray, np.ndarray]]) -> ConnectivityResult:
    """Stream edge chunks through a union–find and summarize the components."""
    uf = UnionFind(m)
    for ci, cj in chunks:
        uf.add(ci, cj)
    roots = K.find_roots(uf.parent)
    counts = np.bincount(roots, minlength=m)
    nz = counts[counts > 0]
    return ConnectivityResult(nodes=m, edges=uf.edges,
                              largest_component_fraction=float(nz.max()) / m if m else 0.0,
                              components=int(nz.size), isolated=int(np.sum(nz == 1)))
