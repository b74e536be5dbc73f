"""The associated family of discrete minimal surfaces (Sec. 4.2, Appendix A, Fig. 3).

A net is minimal when its integrated mean curvature vanishes on every face;
by Eqs. 17 and 18 the spin transformation of a solution of
``D_f phi = -H phi`` is minimal, and so is that of every member
``(cos lambda + sin lambda n_i) phi_i`` of its associated family.
"""

import numpy as np

from . import quaternion as Q
from .checks import check_mesh, check_phi
from .spin import _transform

__all__ = ["minimal_family"]


def minimal_family(mesh, angles, *, phi=None):
    """The associated family of a discrete minimal surface (Fig. 3, Appendix A).

    If phi solves ``D_f phi = -H phi`` (Eq. 18, i.e. ``sum_j E_ij phi_j = 0``,
    Eq. 31), its spin transformation (Eq. 15) is minimal, and so is that of
    ``phi(lambda)_i = (cos lambda + sin lambda n_i) phi_i`` for every lambda.

    For phi = 1 (a minimal input) the new hyperedges are
    ``(cos 2 lambda - sin 2 lambda n_i) E_ij`` (by Eq. 29), so the new edges
    are ``cos 2 lambda e_ij - sin 2 lambda (n_i x e_ij + 2 H_ij n_i)``: the
    members are ``cos(2 lambda) X - sin(2 lambda) X*`` with X* the conjugate
    surface (dX* = n x dX), up to the normal term 2 H_ij. Thus lambda = -pi/4
    gives the conjugate surface (:func:`dirac.shapes.helicoid_patch` from
    :func:`dirac.shapes.catenoid_patch`) and lambda = pi/2 the point
    reflection -X. The new nets keep the normals n_i (Eq. 16) and have
    integrated mean curvature ``cos(2 lambda) H_i``; the hyperedge lengths
    ``|E_ij| = |e_ij| / cos(theta_ij / 2)`` are kept, the edge lengths up to
    O(theta^2): ``|e~|^2 = |e|^2 + 4 H_ij^2 sin^2 2 lambda``. The faces close
    up to ``2 H_i sin 2 lambda`` (Appendix A assumes H_i = 0 exactly).

    Parameters
    ----------
    mesh : Mesh
    angles : float or (p,) array_like of float
        The family parameter lambda (radians; period pi).
    phi : (m, 4) float array, optional
        A solution of Eq. 18, e.g.
        ``solve_spin(mesh, -mean_curvature(mesh), operator="extrinsic",
        method="face").phi``.
        Default: the constant 1, i.e. the input itself is the minimal
        surface (e.g. :func:`dirac.shapes.catenoid_patch`).

    Returns
    -------
    list of dirac.SpinTransformation
        One member per angle: its mesh centred and scaled to the input's
        total area (the members are only defined up to a similarity), its
        phi(lambda) and closing residual.
    """
    check_mesh(mesh)
    angles = np.atleast_1d(np.asarray(angles, dtype=float))
    if angles.ndim != 1 or not np.all(np.isfinite(angles)):
        raise ValueError(f"angles must be finite numbers, got {angles!r}")
    if phi is None:
        phi = np.tile([1.0, 0.0, 0.0, 0.0], (mesh.n_faces, 1))
    phi = check_phi(mesh, phi)
    return [_transform(mesh, Q.mul(Q.from_vector(np.sin(t) * mesh.face_normals, np.cos(t)),
                                   phi), "extrinsic")
            for t in angles]
