"""Fill-reducing orderings for the sparse factorisations of :mod:`dirac.spectra`.

The matrices of Eqs. 25-27 couple each vertex (or face) with its 2-ring, and
minimum-degree orderings of such mesh graphs leave long chains of dependent
columns that SuperLU factorises slowly (the README's performance section
gives the times). Geometric nested dissection (George 1973; Miller, Teng, Thurston and
Vavasis 1997 for meshes) uses where the unknowns sit instead: split them by
a plane through their median along their principal direction, take the
nodes on one side that touch the other as the separator, order both halves
recursively and the separator last.
"""

import numpy as np
import scipy.sparse as sp

__all__ = ["nested_dissection"]


def nested_dissection(graph, points, leaf=16):
    """A nested-dissection elimination order of a graph embedded in space.

    Parameters
    ----------
    graph : (n, n) sparse matrix
        Its nonzero pattern, symmetrised, is the graph; values are ignored.
    points : (n, d) float array
        Positions of the nodes (e.g. vertex positions or face centroids).
    leaf : int
        Subgraphs of at most this many nodes are kept in their given order.

    Returns
    -------
    order : (n,) int array
        A permutation: ``order[i]`` is the node eliminated i-th, so that
        ``matrix[order][:, order]`` is the reordered matrix.
    """
    graph = sp.csr_matrix(graph)
    n = graph.shape[0]
    points = np.asarray(points, dtype=float)
    if graph.shape != (n, n) or points.ndim != 2 or points.shape[0] != n:
        raise ValueError(f"need a square graph and one point per node, got graph "
                         f"{graph.shape} and points {points.shape}")
    if int(leaf) < 1:
        raise ValueError(f"leaf must be a positive integer, got {leaf!r}")
    pattern = (graph != 0).astype(np.float32)
    pattern = (pattern + pattern.T).tocsr()
    side = np.zeros(n, dtype=np.int8)          # scratch: which half a node is in
    order = []

    def touching(nodes, label):
        """The entries of nodes with a neighbour whose side is label."""
        return nodes[pattern[nodes] @ (side == label).astype(np.float32) > 0]

    def dissect(nodes):
        if nodes.size <= leaf:
            order.append(nodes)
            return
        x = points[nodes] - points[nodes].mean(axis=0)
        direction = np.linalg.eigh(x.T @ x)[1][:, -1]
        by_axis = np.argsort(x @ direction, kind="stable")
        halves = nodes[by_axis[:nodes.size // 2]], nodes[by_axis[nodes.size // 2:]]
        side[halves[0]], side[halves[1]] = 1, 2
        separators = touching(halves[0], 2), touching(halves[1], 1)
        side[nodes] = 0
        separator = min(separators, key=len)
        rest = [h[~np.isin(h, separator)] for h in halves]
        if min(r.size for r in rest) == 0:      # nothing left to separate
            order.append(nodes)
            return
        dissect(rest[0])
        dissect(rest[1])
        order.append(separator)

    dissect(np.arange(n))
    return np.concatenate(order)
