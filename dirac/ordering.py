"""Fill-reducing orderings for the sparse factorisations of :mod:`dirac.linalg`.

The matrices of Eqs. 25-27 couple each vertex (or face) with its 2-ring.
Minimum-degree orderings of such mesh graphs leave long chains of dependent
columns that factorise slowly (on ``icosphere(6)``, SuperLU's minimum degree
gives 64M nonzeros in 87 s). Nested dissection (George 1973) splits the graph
by a small separator, orders both halves recursively and the separator last;
METIS (Karypis and Kumar 1998, through ``pymetis``) finds the separators
from the graph alone. Measured against the geometric dissection this module
used before (planes through the median of the node positions): on
``bunny_fine`` 18 % less fill and a 1.6x faster SuperLU factorisation, on
``icosphere(6)`` 9 % less fill and 1.1-1.3x faster, so that one is gone.
"""

import numpy as np
import pymetis
import scipy.sparse as sp

__all__ = ["nested_dissection"]


def nested_dissection(graph, block=1):
    """A METIS nested-dissection elimination order of a sparse matrix's graph.

    Parameters
    ----------
    graph : (N, N) sparse matrix
        Its nonzero pattern, symmetrised, is the graph; values are ignored.
    block : int
        Unknowns per node: rows ``block*i ... block*i + block - 1`` form
        node i (e.g. 2 for the complex form of a quaternionic matrix, whose
        2x2 blocks are then kept together, so that right multiplication by
        j commutes with the permutation). N must be a multiple of block.

    Returns
    -------
    order : (N,) int array
        A permutation: ``order[i]`` is the unknown eliminated i-th, so that
        ``matrix[order][:, order]`` is the reordered matrix. Deterministic.
    """
    graph = sp.csr_matrix(graph)
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise ValueError(f"block must be a positive integer, got {block!r}")
    N = graph.shape[0]
    if graph.shape != (N, N) or N % block:
        raise ValueError(f"need a square matrix whose size is a multiple of block={block}, "
                         f"got shape {graph.shape}")
    n = N // block
    coo = graph.tocoo()
    rows, cols = coo.row // block, coo.col // block
    off = rows != cols
    nodes = sp.coo_matrix((np.ones(2 * off.sum(), dtype=np.int8),
                           (np.r_[rows[off], cols[off]], np.r_[cols[off], rows[off]])),
                          shape=(n, n)).tocsr()
    nodes.sum_duplicates()
    if nodes.nnz == 0:                      # no edges: any order is fill-free
        order = np.arange(n)
    else:
        adjacency = pymetis.CSRAdjacency(nodes.indptr.astype(np.int32),
                                         nodes.indices.astype(np.int32))
        order = np.asarray(pymetis.nested_dissection(adjacency)[0], dtype=np.int64)
    return (block * order[:, None] + np.arange(block)).ravel()
