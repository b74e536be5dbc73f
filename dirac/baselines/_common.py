"""Helpers shared by the baselines: libigl primitives, positions."""

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..mesh import Mesh

_MASS_TYPES = {"voronoi": igl.MASSMATRIX_TYPE_VORONOI,
               "barycentric": igl.MASSMATRIX_TYPE_BARYCENTRIC}


def cotan_laplacian(mesh):
    """(n, n) positive semi-definite cotangent Laplacian ``-igl.cotmatrix``
    (off-diagonal entries -(cot a + cot b)/2), on the fan triangulation."""
    return (-igl.cotmatrix(mesh.vertices, np.asarray(mesh.triangles, dtype=np.int64))).tocsr()


def vertex_mass(mesh, kind="barycentric"):
    """(n,) diagonal of ``igl.massmatrix`` (units of area)."""
    try:
        t = _MASS_TYPES[kind]
    except (KeyError, TypeError):
        raise ValueError(f"mass must be one of {sorted(_MASS_TYPES)}, got {kind!r}") from None
    M = igl.massmatrix(mesh.vertices, np.asarray(mesh.triangles, dtype=np.int64), t)
    return np.asarray(M.diagonal()).ravel()


def corner_opposite_edges(mesh):
    """(C, 3) edge vector opposite each corner of a triangle mesh, counter-
    clockwise: from the next corner's vertex to the one after it."""
    n1 = mesh.corner_next
    n2 = n1[n1]
    V = mesh.vertices
    return V[mesh.corners[n2]] - V[mesh.corners[n1]]


def positions_from_edges(mesh, new_edges, weights):
    """Vertex positions whose edges best match ``new_edges`` (weighted least
    squares, one vertex per component fixed at 0, i.e. the Poisson problem).

    Parameters
    ----------
    new_edges : (E, 3) array, one per row of ``mesh.edges`` (v_b - v_a).
    weights : (E,) array, the least-squares weight of each edge; the normal
        matrix must be positive definite once a vertex per component is fixed
        (true for cotangent weights, whose matrix is the cotan Laplacian).
    """
    a, b = mesh.edges.T
    n = mesh.n_vertices
    L = sp.coo_matrix((np.concatenate([weights, weights, -weights, -weights]),
                       (np.concatenate([a, b, a, b]), np.concatenate([a, b, b, a]))),
                      shape=(n, n)).tocsc()
    rhs = np.zeros((n, 3))
    np.add.at(rhs, b, weights[:, None] * new_edges)
    np.add.at(rhs, a, -weights[:, None] * new_edges)
    labels = mesh.vertex_components
    pinned = np.unique(labels, return_index=True)[1]
    free = np.setdiff1d(np.arange(n), pinned)
    X = np.zeros((n, 3))
    if free.size:
        X[free] = sla.splu(L[free][:, free].tocsc()).solve(rhs[free])
    return X


def normalized_like(X, mesh):
    """Mesh with positions X, centred at the origin (area-weighted centroid of
    the triangles) and scaled to the total area of ``mesh``."""
    T = np.asarray(mesh.triangles)
    P = X[T]
    area = 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    total = area.sum()
    if not np.isfinite(total) or total <= 0:
        raise FloatingPointError("the new positions are degenerate (zero total area)")
    c = np.sum(area[:, None] * P.mean(axis=1), axis=0) / total
    return Mesh((X - c) * np.sqrt(mesh.total_area / total), mesh.faces)
