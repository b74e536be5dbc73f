"""Nested dissection: a valid permutation, separators that separate, less fill."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from dirac import shapes
from dirac.ordering import nested_dissection


def grid_graph(k):
    """5-point k x k grid: the pattern (with diagonal) and the node positions."""
    path = sp.diags([1.0, 1.0, 1.0], [-1, 0, 1], shape=(k, k))
    eye = sp.identity(k)
    graph = (sp.kron(path, eye) + sp.kron(eye, path)).tocsr()
    y, x = np.divmod(np.arange(k * k), k)
    return graph, np.column_stack([x, y, np.zeros(k * k)]).astype(float)


def two_ring_graph(mesh):
    """Vertex 2-ring pattern, the pattern of the matrices of Eqs. 26/27."""
    one = (mesh_adjacency(mesh) + sp.identity(mesh.n_vertices)).tocsr()
    return (one @ one).tocsr()


def mesh_adjacency(mesh):
    a, b = mesh.edges.T
    n = mesh.n_vertices
    return sp.coo_matrix((np.ones(2 * a.size), (np.r_[a, b], np.r_[b, a])), shape=(n, n))


def fill(pattern, order):
    """Nonzeros of L + U of an unpivoted LU of a diagonally dominant matrix
    with this pattern, eliminated in this order."""
    n = pattern.shape[0]
    A = (abs(pattern).astype(float) + n * sp.identity(n)).tocsr()[order][:, order].tocsc()
    lu = sla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                  options=dict(SymmetricMode=True))
    return lu.L.nnz + lu.U.nnz


def test_is_a_deterministic_permutation():
    graph, points = grid_graph(30)
    order = nested_dissection(graph, points)
    assert np.array_equal(np.sort(order), np.arange(900))
    assert np.array_equal(order, nested_dissection(graph, points))


def test_last_nodes_separate_the_grid():
    # the top-level separator of a 30 x 30 grid split along x is one column
    # of 30 nodes, eliminated last; without it the graph has two components
    k = 30
    graph, points = grid_graph(k)
    points[:, 0] *= 2.0                     # make x the principal direction
    order = nested_dissection(graph, points)
    separator = order[-k:]
    assert np.unique(points[separator, 0]).size == 1
    keep = np.setdiff1d(np.arange(k * k), separator)
    n_parts, _ = sp.csgraph.connected_components(graph[keep][:, keep])
    assert n_parts == 2


def test_reduces_fill_against_the_natural_order():
    # banded elimination of a k x k grid fills ~k^3; dissection ~k^2 log k
    graph, points = grid_graph(60)
    natural = fill(graph, np.arange(3600))
    dissected = fill(graph, nested_dissection(graph, points))
    assert dissected < 0.5 * natural


def test_beats_minimum_degree_on_the_sphere_two_ring():
    # the 2-ring graph of icosphere(4); measured 1.84M against 2.05M for
    # SuperLU's minimum degree of A^T + A
    mesh = shapes.icosphere(4)
    graph = two_ring_graph(mesh)
    n = mesh.n_vertices
    mmd = sla.splu((graph + n * sp.identity(n)).tocsc(), permc_spec="MMD_AT_PLUS_A",
                   diag_pivot_thresh=0.0, options=dict(SymmetricMode=True)).perm_c
    ours = fill(graph, nested_dissection(graph, mesh.vertices))
    assert ours < fill(graph, np.argsort(mmd))


@pytest.mark.parametrize("graph, points, leaf", [
    (sp.identity(4), np.zeros((3, 3)), 16),
    (sp.identity(4), np.zeros(4), 16),
    (sp.identity(4), np.zeros((4, 3)), 0),
])
def test_rejects_bad_input(graph, points, leaf):
    with pytest.raises(ValueError):
        nested_dissection(graph, points, leaf=leaf)
