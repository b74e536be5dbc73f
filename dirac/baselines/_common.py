"""Helpers shared by the baselines: opposite edges, normalisation."""

import numpy as np

from ..mesh import Mesh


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
