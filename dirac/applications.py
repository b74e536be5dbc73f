"""Applications of the intrinsic Dirac operator (Sec. 5).

Dirac immersions and fast fairing (Sec. 5.3, Figs. 8, 9, 11, 15), the
rigid-motion invariants of eigenfunctions (Thm 5.2, Fig. 14), the
quasi-conformal error (Sec. 5.6, Figs. 13, 16), the close-to-conformal
spectral decomposition and its Laplace counterpart (Sec. 5.5, Fig. 16), and
the similarity alignment used by every comparison of shapes.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from tqdm.auto import tqdm

from .checks import check_int, check_mesh, check_same_faces
from . import quaternion as Q
from .mesh import Mesh
from .spectra import canonicalize, spectrum
from .spin import spin_transform

__all__ = ["dirac_immersion", "fair", "Invariants", "invariants",
           "quasi_conformal_error", "mean_quasi_conformal_error",
           "spectral_reconstruction", "laplace_reconstruction", "align"]


# ----------------------------------------------------------------------
# validation
def _check_immersable(mesh):
    """Dirac immersions need a simply connected mesh (Sec. 5.3)."""
    check_mesh(mesh)
    if mesh.n_components != 1:
        raise ValueError(
            f"the mesh has {mesh.n_components} connected components; a Dirac "
            "immersion is defined for a simply connected surface (one closed "
            "genus-0 component or one disk): transform each component separately")
    if not mesh.is_simply_connected:
        raise ValueError(
            f"the mesh is not simply connected (genus {mesh.genus}, "
            f"{mesh.n_boundary_loops} boundary loops): the spin transformation of "
            "a Dirac eigenfunction then only immerses its universal cover and "
            "does not close up; Dirac immersions need a closed genus-0 mesh or a disk")


# ----------------------------------------------------------------------
# Dirac immersions and fairing (Sec. 5.3)
def _positive_eigenfunction(mesh, k, method, averaging):
    """Face eigenfunction of the k-th smallest positive eigenvalue of the
    intrinsic operator, counted with multiplicity."""
    limit = (mesh.n_vertices if method == "vertex" else mesh.n_faces) // 2
    wanted = min(2 * k, limit)
    while True:
        s = spectrum(mesh, wanted, "intrinsic", method, averaging=averaging)
        positive = np.flatnonzero(s.values > 0)
        if positive.size >= k:
            return s.phi[positive[k - 1]]
        if wanted == limit:
            raise ValueError(f"the intrinsic operator has only {positive.size} positive "
                             f"eigenvalues on this mesh, k={k} requested")
        wanted = min(2 * wanted, limit)


def dirac_immersion(mesh, k=1, method="vertex", averaging="plain"):
    """The k-th Dirac immersion (Sec. 5.3, Figs. 8, 9, 11).

    The spin transformation (Eq. 21) by the eigenfunction of the k-th
    smallest positive eigenvalue lambda_k (counted with quaternionic
    multiplicity) of the intrinsic Dirac operator: a conformal immersion
    with integrated mean curvature ``lambda_k A_i |phi_i|^2`` (Eq. 23, as
    far as phi solves ``D phi = lambda_k M phi`` at the faces).

    Parameters
    ----------
    mesh : Mesh
        Simply connected: one closed genus-0 component, or one disk.
    k : int, >= 1
    method : {"vertex", "face"}
        Eq. 26 (default) or Eq. 25. Neither is satisfactory on a disk: the
        vertex problem has no boundary condition
        (:class:`dirac.spectra.IllPosedWarning`) and its immersions do not
        close up (least-squares residual ~0.2 on ``folded_plane``), while the
        face problem's eigenfunctions are not smooth (on the triangulated
        grid, whose faces form a bipartite graph, every one collapses the
        grid to a segment, and the spin transformation raises).
    averaging : {"plain", "covariant"}
        Vertex-to-face averaging of Eq. 26; "covariant" (the authors' code)
        keeps the immersions of the isometric folded grids of Fig. 11 equal
        up to a rigid motion (to round-off), "plain" does not (they differ
        by 2-5 %).

    Returns
    -------
    Mesh
        Same faces, centred, with the input's total area.

    Raises
    ------
    ValueError
        For meshes that are not simply connected (several components, a
        torus, an annulus), saying why, or if the transformation
        degenerates faces.
    """
    k = check_int("k", k, 1)
    _check_immersable(mesh)
    return spin_transform(mesh, _positive_eigenfunction(mesh, k, method, averaging),
                          "intrinsic")


def fair(mesh, iterations, progress=True, method="vertex", averaging="plain"):
    """Fast fairing (Sec. 5.3, Fig. 15): repeated first Dirac immersions.

    Each iteration replaces the mesh by its first Dirac immersion
    (:func:`dirac_immersion`, k = 1) and rebuilds the operator. By Thm 5.1
    the Willmore energy does not increase (in the smooth setting); it tends
    to 4 pi, the round sphere.

    Parameters
    ----------
    mesh : Mesh
        Simply connected.
    iterations : int, >= 1
    progress : bool
        Show a tqdm progress bar.
    method, averaging : str
        As in :func:`dirac_immersion`.

    Returns
    -------
    list of Mesh
        ``iterations + 1`` meshes: the input, then each iterate (centred,
        with the input's total area).
    """
    iterations = check_int("iterations", iterations, 1)
    _check_immersable(mesh)
    meshes = [mesh]
    for _ in tqdm(range(iterations), desc="fast fairing", disable=not progress):
        meshes.append(dirac_immersion(meshes[-1], 1, method, averaging))
    return meshes


# ----------------------------------------------------------------------
# invariants (Thm 5.2)
@dataclass(frozen=True)
class Invariants:
    """Per-face quantities of an eigenfunction phi (Thm 5.2, Fig. 14),
    written ``phi_i = |phi_i| (cos(t_i/2) + sin(t_i/2) u_i)``.

    Attributes
    ----------
    norm : (..., m) float array
        |phi_i|: invariant under isometries (Thm 4.3).
    cos_half_angle : (..., m) float array
        cos(t_i / 2) = Re(phi_i) / |phi_i|, in [-1, 1]: invariant under
        rigid motions.
    axis_normal : (..., m) float array
        <u_i, n_i>, in [-1, 1]: invariant under rigid motions. The axis u_i
        is taken with sin(t_i/2) >= 0; where sin(t_i/2) vanishes
        (|Im phi_i| <= 1e-12 |phi_i|) u_i is undefined and 0 is returned.
    """

    norm: np.ndarray
    cos_half_angle: np.ndarray
    axis_normal: np.ndarray


def invariants(phi, mesh):
    """The rigid-motion invariants of Dirac eigenfunctions (Thm 5.2).

    phi is first canonicalised (:func:`dirac.spectra.canonicalize`: right
    multiplication by the unit quaternion making sum_i A_i phi_i a positive
    real, as in Liu et al. 2017, Sec. 4.3), which removes the ambiguity
    phi -> phi q of eigenvectors.

    Parameters
    ----------
    phi : (m, 4) or (..., m, 4) float array
        Face quaternions, e.g. ``spectrum(mesh, k).phi``.
    mesh : Mesh

    Returns
    -------
    Invariants
        Arrays of shape ``phi.shape[:-1]``.
    """
    check_mesh(mesh)
    phi = np.asarray(phi, dtype=float)
    if phi.ndim < 2 or phi.shape[-2:] != (mesh.n_faces, 4):
        raise ValueError(f"phi must have shape (..., {mesh.n_faces}, 4), got {phi.shape}")
    if not np.all(np.isfinite(phi)):
        raise ValueError("phi has non-finite values")
    phi = canonicalize(phi, mesh.face_areas)
    size = Q.norm(phi)
    axis = Q.vector_part(phi)
    sine = np.linalg.norm(axis, axis=-1)
    defined = sine > 1e-12 * size
    along = np.einsum("...ic,ic->...i", axis, mesh.face_normals)
    axis_normal = np.where(defined, along / np.where(defined, sine, 1.0), 0.0)
    cos_half = np.divide(phi[..., 0], size, out=np.zeros_like(size), where=size > 0)
    return Invariants(norm=size, cos_half_angle=cos_half, axis_normal=axis_normal)


# ----------------------------------------------------------------------
# quasi-conformal error (Sec. 5.6)
def _face_coordinates(mesh):
    """(C, 2) coordinates of every corner relative to its face's centroid, in
    an orthonormal frame of the face's plane (first edge, normal x edge)."""
    start = np.concatenate([[0], np.cumsum(mesh.face_sizes)[:-1]])
    V, c = mesh.vertices, mesh.corners
    first = V[c[mesh.corner_next[start]]] - V[c[start]]
    n = mesh.face_normals
    t1 = first - np.sum(first * n, axis=1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    f = mesh.corner_faces
    x = V[c] - mesh.face_centroids[f]
    return np.stack([np.sum(x * t1[f], axis=1), np.sum(x * t2[f], axis=1)], axis=1)


def quasi_conformal_error(mesh_a, mesh_b):
    """Per-face quasi-conformal error of the map taking mesh_a to mesh_b.

    Q_i = sigma_max / sigma_min of the linear map between the faces
    (Sec. 5.6, after Sander et al. 2001): 1 for a rotation with uniform
    scaling. Each face is expressed in an orthonormal frame of its plane
    (the plane of its vector area); the 2x2 map J minimises
    ``sum_c |J p_c - q_c|^2`` over the corners' centroid-relative
    coordinates p_c (mesh_a) and q_c (mesh_b). For triangles J is exact;
    for polygons it is the least-squares affine fit (non-planar corners are
    projected to the face plane).

    Parameters
    ----------
    mesh_a, mesh_b : Mesh
        Same faces.

    Returns
    -------
    (m,) float array, >= 1 (dimensionless).
    """
    check_same_faces(mesh_a, mesh_b)
    p, q = _face_coordinates(mesh_a), _face_coordinates(mesh_b)
    f = mesh_a.corner_faces
    qp = np.zeros((mesh_a.n_faces, 2, 2))
    pp = np.zeros((mesh_a.n_faces, 2, 2))
    np.add.at(qp, f, q[:, :, None] * p[:, None, :])
    np.add.at(pp, f, p[:, :, None] * p[:, None, :])
    J = qp @ np.linalg.inv(pp)
    s = np.linalg.svd(J, compute_uv=False)
    return s[:, 0] / s[:, 1]


def mean_quasi_conformal_error(mesh_a, mesh_b):
    """Area-weighted mean of :func:`quasi_conformal_error`, weights the face
    areas of mesh_a (Sec. 5.6; the Q printed in Figs. 13, 16).

    Returns
    -------
    float, >= 1.
    """
    err = quasi_conformal_error(mesh_a, mesh_b)
    return float(np.sum(mesh_a.face_areas * err) / mesh_a.total_area)


# ----------------------------------------------------------------------
# spectral decompositions (Sec. 5.5)
def spectral_reconstruction(mesh, k, method="vertex", averaging="plain"):
    """Close-to-conformal low-pass filter with Dirac eigenfunctions (Fig. 16).

    The identity spinor phi = 1 is projected on the span of the k
    eigenfunctions phi_p of smallest |lambda| of the intrinsic operator
    (:func:`dirac.spectra.spectrum`, both signs, counted with quaternionic
    multiplicity) with quaternionic coefficients acting on the right,
    ``psi = sum_p phi_p c_p``, orthogonally for the face mass
    ``<a, b> = sum_i A_i conj(a_i) b_i``; psi is applied as a spin
    transformation (Eq. 21). For M-orthonormal phi_p this is
    ``c_p = sum_i A_i conj(phi_p,i)``; the eigenfunctions of Eq. 26 are
    orthonormal for its right-hand side rather than for M, so the
    projection solves the (4k x 4k real) least-squares problem instead.
    k = 1 gives a Dirac immersion.

    Parameters
    ----------
    mesh : Mesh
    k : int, >= 1
        Number of eigenfunctions (the paper's Fig. 16 uses 1, 20, 100, 200).
    method, averaging : str
        As in :func:`dirac.spectra.spectrum`.

    Returns
    -------
    Mesh
        Same faces, centred, with the input's total area.
    """
    check_mesh(mesh)
    k = check_int("k", k, 1)
    phi = spectrum(mesh, k, "intrinsic", method, averaging=averaging).phi
    units = np.eye(4)
    basis = Q.mul(phi[:, None], units[None, :, None, :])        # (k, 4, m, 4)
    weight = np.sqrt(mesh.face_areas)[:, None]
    X = (basis * weight).reshape(4 * k, -1).T                  # (4m, 4k)
    one = np.tile(units[0], (mesh.n_faces, 1))
    c = np.linalg.lstsq(X, (one * weight).ravel(), rcond=None)[0]
    psi = np.tensordot(c, basis.reshape(4 * k, mesh.n_faces, 4), axes=1)
    return spin_transform(mesh, psi, "intrinsic")


def laplace_reconstruction(mesh, k):
    """Laplace-Beltrami low-pass filter (Vallet and Levy 2008; Fig. 16).

    The vertex coordinates are projected on the first k eigenvectors of the
    cotangent Laplacian with Voronoi mass (libigl; a polygon mesh uses its
    fan triangulation), ``-L u = lambda M u``, M-orthonormal:
    ``V_k = U U^T M V``.

    Parameters
    ----------
    mesh : Mesh
    k : int, in [1, n - 1]

    Returns
    -------
    Mesh
        Same faces, projected positions (not rescaled).
    """
    from .baselines.laplace import laplace_spectrum, vertex_mass   # baselines import us
    check_mesh(mesh)
    k = check_int("k", k, 1)
    if k >= mesh.n_vertices:
        raise ValueError(f"k must be smaller than the number of vertices "
                         f"({mesh.n_vertices}), got {k}")
    _, U = laplace_spectrum(mesh, k, mass="voronoi")
    M = sp.diags(vertex_mass(mesh, "voronoi"))
    V = mesh.vertices
    try:
        return mesh.with_vertices(U @ (U.T @ (M @ V)))
    except ValueError as err:
        raise ValueError(f"the projection on {k} eigenvectors degenerates faces ({err}); "
                         "use a larger k (k <= 3 flattens any shape)") from None


# ----------------------------------------------------------------------
# comparison of shapes
def align(mesh_a, mesh_b):
    """Similarity (Procrustes) alignment of mesh_a onto mesh_b.

    The rotation (proper, no reflection), uniform scale and translation
    minimising ``sum_v |s R a_v + t - b_v|^2`` (Umeyama 1991), for meshes
    with corresponding vertices.

    Parameters
    ----------
    mesh_a, mesh_b : Mesh or (n, 3) array_like
        Vertex positions in correspondence (same n).

    Returns
    -------
    V : (n, 3) float array
        The aligned positions of mesh_a (``mesh_a.with_vertices(V)`` for a
        mesh).
    error : float
        RMS distance between V and mesh_b divided by the length of the
        diagonal of mesh_b's bounding box (dimensionless; multiply by that
        diagonal for a length).
    """
    A, B = (np.asarray(x.vertices if isinstance(x, Mesh) else x, dtype=float)
            for x in (mesh_a, mesh_b))
    if A.ndim != 2 or A.shape[1] != 3 or A.shape != B.shape:
        raise ValueError(f"mesh_a and mesh_b need the same number of vertices, (n, 3) "
                         f"each; got {A.shape} and {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ValueError("vertex positions must be finite")
    a, b = A - A.mean(axis=0), B - B.mean(axis=0)
    U, S, Wt = np.linalg.svd(b.T @ a)
    d = np.array([1.0, 1.0, np.sign(np.linalg.det(U @ Wt))])
    R = (U * d) @ Wt
    scale = np.sum(S * d) / np.sum(a * a)
    V = scale * a @ R.T + B.mean(axis=0)
    error = np.sqrt(np.mean(np.sum((V - B) ** 2, axis=1))) / np.linalg.norm(np.ptp(B, axis=0))
    return V, float(error)
