"""The intrinsic and extrinsic discrete Dirac operators (Sec. 4.2).

Both act on face quaternions phi (one quaternion per face) and are
|F| x |F| quaternionic Hermitian matrices, assembled here in their real
(4|F| x 4|F| symmetric) or complex (2|F| x 2|F| Hermitian) form; the
quaternion layout and block conventions are those of :mod:`dirac.quaternion`.
Row block i is face i in the input order.

Units: the operators are *integrated* (lengths); the mass matrix M holds the
face areas, so the eigenvalues of D phi = lambda M phi have units 1/length.
"""

import numpy as np
import scipy.sparse as sp

from . import quaternion as Q
from .curvature import mean_curvature

__all__ = ["hyperedges", "intrinsic_dirac", "extrinsic_dirac", "dirac_operator",
           "mass_matrix", "averaging_matrix", "OPERATORS"]

_FORMS = ("real", "complex")


def _check_form(form):
    if form not in _FORMS:
        raise ValueError(f"form must be one of {_FORMS}, got {form!r}")


def quaternionic(rows, cols, values, shape, form):
    """Sparse real or complex form of the quaternionic matrix given by entries."""
    _check_form(form)
    build = Q.sparse_real if form == "real" else Q.sparse_complex
    return build(rows, cols, values, shape)


def hyperedges(mesh, *, intrinsic=False):
    """Hyperedges ``E_ij = |e_ij| tan(theta_ij / 2) + e_ij`` (Eq. 12).

    Parameters
    ----------
    mesh : Mesh
    intrinsic : bool
        Return ``cos(theta_ij / 2) E_ij`` instead, the hyperedges of the
        intrinsic operator (Eq. 19), which depend on the metric only.

    Returns
    -------
    (E, 4) float array
        One quaternion per interior edge, as seen from face i of
        ``mesh.dual_faces[:, 0]``; ``E_ji = conj(E_ij)``. Units of length:
        the real part is twice the edge mean curvature H_ij.
    """
    real = mesh.edge_lengths * np.tan(0.5 * mesh.bending_angles)
    E = Q.from_vector(mesh.dual_edge_vectors, real)
    return np.cos(0.5 * mesh.bending_angles)[:, None] * E if intrinsic else E


def _off_diagonal(mesh, Eij):
    """Entries (i, j, 1/2 E_ij) and (j, i, 1/2 conj(E_ij)) of a Hermitian operator."""
    i, j = mesh.dual_faces.T
    half = 0.5 * Eij
    return (np.concatenate([i, j]), np.concatenate([j, i]),
            np.concatenate([half, Q.conj(half)]))


def extrinsic_dirac(mesh, *, form="real"):
    """Extrinsic Dirac operator D_f (Eq. 13).

    ``(D_f phi)_i = 1/2 sum_j E_ij phi_j - H_i phi_i``, the sum over the
    faces j sharing an interior edge with face i. On closed meshes this is
    ``1/2 sum_j E_ij (phi_j - phi_i)``, so D_f annihilates constant spinors
    (the identity and rigid motions). Faces at a boundary have fewer terms.

    Parameters
    ----------
    mesh : Mesh
    form : {"real", "complex"}
        Real form (4|F| x 4|F|, symmetric) or complex form (2|F| x 2|F|,
        Hermitian).

    Returns
    -------
    scipy.sparse.csr_matrix, units of length.
    """
    r, c, v = _off_diagonal(mesh, hyperedges(mesh))
    f = np.arange(mesh.n_faces)
    diag = Q.from_vector(np.zeros((mesh.n_faces, 3)), -mean_curvature(mesh))
    return quaternionic(np.concatenate([r, f]), np.concatenate([c, f]),
                        np.concatenate([v, diag]), (mesh.n_faces,) * 2, form)


def intrinsic_dirac(mesh, *, form="real"):
    """Intrinsic Dirac operator D (Eq. 19).

    ``(D phi)_i = 1/2 sum_j cos(theta_ij / 2) E_ij phi_j``, no diagonal. Each
    entry ``cos(theta/2) E_ij = |e| sin(theta/2) + cos(theta/2) e_ij`` has
    norm |e_ij|. D depends only on edge lengths up to a per-face change of
    frame (Thm 4.3), and on classical nets it anticommutes with left
    multiplication by the face normals, so its spectrum is symmetric.

    Parameters
    ----------
    mesh : Mesh
    form : {"real", "complex"}

    Returns
    -------
    scipy.sparse.csr_matrix, units of length.
    """
    r, c, v = _off_diagonal(mesh, hyperedges(mesh, intrinsic=True))
    return quaternionic(r, c, v, (mesh.n_faces,) * 2, form)


OPERATORS = {"intrinsic": intrinsic_dirac, "extrinsic": extrinsic_dirac}


def dirac_operator(mesh, operator="intrinsic", *, form="real"):
    """The operator named ``operator`` (a key of ``OPERATORS`` or a callable
    ``f(mesh, form)``) in the given form."""
    if callable(operator):
        return operator(mesh, form=form)
    try:
        build = OPERATORS[operator]
    except (KeyError, TypeError):
        raise ValueError(f"unknown operator {operator!r}; choose one of "
                         f"{sorted(OPERATORS)} or pass a callable") from None
    return build(mesh, form=form)


def mass_matrix(mesh, *, form="real"):
    """Mass matrix M = diag(A_i) (x I_4 real, x I_2 complex); units of area.

    Returns
    -------
    scipy.sparse.dia_matrix, (4|F|, 4|F|) or (2|F|, 2|F|).
    """
    _check_form(form)
    copies = 4 if form == "real" else 2
    return sp.diags(np.repeat(mesh.face_areas, copies)).tocsr()


def averaging_matrix(mesh, *, form="real", covariant=False):
    """Vertex-to-face averaging A (Sec. 4.3): each face value is the mean of
    its corner values, 1/k per corner of a k-gon.

    Parameters
    ----------
    mesh : Mesh
    form : {"real", "complex"}
    covariant : bool
        If True, each corner value is first rotated into the face's frame:
        left-multiplied by the unit quaternion r with ``r n_v r^-1 = n_f``
        (the shortest rotation taking the vertex normal to the face normal),
        as in the paper authors' code. Otherwise plain averaging (the
        paper's text).

    Returns
    -------
    scipy.sparse.csr_matrix, (4|F|, 4|V|) real or (2|F|, 2|V|) complex.
    """
    f = mesh.corner_faces
    v = mesh.corners
    w = 1.0 / mesh.face_sizes[f]
    if covariant:
        r = Q.rotation_between(mesh.vertex_normals[v], mesh.face_normals[f])
    else:
        r = np.tile([1.0, 0.0, 0.0, 0.0], (f.size, 1))
    return quaternionic(f, v, w[:, None] * r, (mesh.n_faces, mesh.n_vertices), form)
