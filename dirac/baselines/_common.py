"""Helpers shared by the baselines: libigl primitives, normalisation."""

import igl
import numpy as np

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
