"""Spin transformations and the new positions they define (Thms 4.1, 4.2).

A spin transformation is a face quaternion function phi (one quaternion per
face). It maps the hyperedges of the net to

* extrinsic: ``E~_ij = conj(phi_i) E_ij phi_j``                  (Eq. 15),
* intrinsic: ``E~_ij = conj(phi_i) cos(theta_ij / 2) E_ij phi_j``  (Eq. 21),

whose imaginary parts are the new edge vectors. If phi solves the Dirac
equation ``D phi = rho phi`` (Eqs. 14, 20) the new edges close up around
every face and the new net has integrated mean curvature
``(rho_i + H_i) |phi_i|^2`` (Eq. 17) or ``rho_i |phi_i|^2`` (Eq. 23), with
the normals ``phi_i^-1 n_i phi_i`` (Eqs. 16, 22). New vertex positions are
the least-squares solution of ``v_b - v_a = e~_ab`` over all edges
(Sec. 4.3, "Deforming a surface with a spin transformation").

Where phi comes from is the business of the applications:
:mod:`dirac.painting` (prescribed curvature, Sec. 5.2),
:mod:`dirac.immersion` (eigenfunctions, Sec. 5.3) and :mod:`dirac.minimal`
(minimal surfaces, Appendix A).
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import quaternion as Q
from .checks import check_array, check_mesh, check_phi, check_spin_operator
from .linalg import factorize
from .mesh import Mesh
from .operators import hyperedges

__all__ = ["SpinTransformation", "spin_edge_vectors", "integrate_edges", "spin_transform"]


@dataclass(frozen=True)
class SpinTransformation:
    """The result of a spin transformation (:func:`spin_transform` and the
    applications built on it).

    Attributes
    ----------
    mesh : Mesh
        The new surface: same faces, new positions, centred, with the
        input's total area.
    phi : (m, 4) float array
        The face quaternions that were applied.
    closing_residual : float
        ``|G V - t| / |t|`` of :func:`integrate_edges`: how far the
        transformed edges are from closing up around the faces (0 for an
        exact solution of the Dirac equation on a simply connected mesh).
    eigenvalue : float or None
        The Dirac eigenvalue of phi, where phi is an eigenfunction
        (:func:`dirac.dirac_immersion`).
    solution : dirac.SpinSolution or None
        The solution of Eq. 27 phi came from, where it was prescribed
        curvature (:func:`dirac.paint_curvature`): its ``sigma`` and the
        ``residual`` of the Dirac equation.
    """

    mesh: Mesh
    phi: np.ndarray
    closing_residual: float
    eigenvalue: float | None = None
    solution: object = None


# ----------------------------------------------------------------------
# edges and positions
def spin_edge_vectors(mesh, phi, *, operator="intrinsic"):
    """New edge vectors of the spin transformation phi (Eqs. 15, 21).

    Interior edges: ``Im(conj(phi_i) E_ij phi_j)`` with the hyperedges of
    Eq. 12 (multiplied by cos(theta_ij / 2) for the intrinsic operator,
    Eq. 21), the edge directed as in face i. Boundary edges have a single
    face i and are not constrained by the Dirac equation (the operators have
    no boundary terms): each is ``conj(phi_i) e phi_i`` minus a share of its
    face's closure defect (the sum of all new edge vectors around face i),
    in proportion to its length. So a face closes exactly whenever the sum
    over its interior edges does, i.e. whenever phi solves the Dirac
    equation there (Appendix A); without the correction the faces along the
    boundary would not close even for an exact eigenfunction (a test shows
    it). The correction vanishes on closed meshes and for phi = 1
    (extrinsic), which gives back the input edges.

    Parameters
    ----------
    mesh : Mesh
    phi : (m, 4) float array
        Face quaternions (|phi_i|^2 is the local scale factor).
    operator : {"intrinsic", "extrinsic"}

    Returns
    -------
    (E + B, 3) float array
        One vector per edge, rows and directions as in ``mesh.edges``
        (interior edges first), units of length times |phi|^2.
    """
    check_mesh(mesh)
    check_spin_operator(operator)
    return _edge_vectors(mesh, check_phi(mesh, phi), operator)


def _edge_vectors(mesh, phi, operator):
    E = hyperedges(mesh, intrinsic=operator == "intrinsic")
    i, j = mesh.dual_faces.T
    interior = Q.vector_part(Q.mul(Q.mul(Q.conj(phi[i]), E), phi[j]))
    f = mesh.boundary_edge_faces
    if f.size == 0:
        return interior
    a, b = mesh.boundary_edges.T
    e = mesh.vertices[b] - mesh.vertices[a]
    boundary = Q.vector_part(Q.mul(Q.mul(Q.conj(phi[f]), Q.from_vector(e)), phi[f]))
    defect = np.zeros((mesh.n_faces, 3))
    np.add.at(defect, i, interior)
    np.add.at(defect, j, -interior)
    np.add.at(defect, f, boundary)
    length = np.linalg.norm(e, axis=1)
    share = length / np.bincount(f, length, minlength=mesh.n_faces)[f]
    return np.concatenate([interior, boundary - share[:, None] * defect[f]])


def _incidence(mesh):
    """(E + B, n) edge-vertex incidence: row e has -1 at a and +1 at b."""
    a, b = mesh.edges.T
    rows = np.arange(a.size)
    return sp.csr_matrix((np.repeat([-1.0, 1.0], a.size),
                          (np.concatenate([rows, rows]), np.concatenate([a, b]))),
                         shape=(a.size, mesh.n_vertices))


def integrate_edges(mesh, edge_vectors, *, weights=None):
    """Vertex positions whose edges best fit the given edge vectors.

    Solves ``v_b - v_a = t_ab`` over all edges (a, b) of ``mesh.edges`` in
    the (weighted) least-squares sense, through the normal equations (the
    graph Laplacian) with one vertex of each connected component held fixed,
    factorised once (:func:`dirac.linalg.factorize`: Cholesky or LU without
    pivoting, METIS ordering) for the three coordinates. Each component is
    then translated so that its vertex centroid is the input component's.

    Parameters
    ----------
    mesh : Mesh
        Supplies the connectivity (and the centroids).
    edge_vectors : (E + B, 3) array_like
        Target vector of each edge, as directed in ``mesh.edges``
        (e.g. :func:`spin_edge_vectors`).
    weights : (E + B,) array_like, optional
        Least-squares weight of each edge, default 1; e.g. the cotangent
        weights of CPS11 Sec. 5.6. The weighted graph Laplacian must be
        positive definite once a vertex per component is fixed (true for
        positive weights, and for cotangent weights, whose matrix is the
        cotangent Laplacian).

    Returns
    -------
    V : (n, 3) float array
        Positions, at the scale of the edge vectors (not rescaled).
    residual : float
        ``|G V - t| / |t|`` with G the incidence matrix: 0 when the edge
        vectors close up around every face of a simply connected mesh.
    """
    check_mesh(mesh)
    n_edges = mesh.edges.shape[0]
    t = check_array("edge_vectors", edge_vectors, (n_edges, 3),
                    what="one row per edge of mesh.edges")
    w = None if weights is None else check_array("weights", weights, (n_edges,),
                                                 what="one per edge")
    return _integrate(mesh, t, w)


def _integrate(mesh, t, w=None):
    w = np.ones(t.shape[0]) if w is None else w
    G = _incidence(mesh)
    GtW = G.T @ sp.diags(w)
    component = mesh.vertex_components
    fixed = np.unique(component, return_index=True)[1]
    free = np.setdiff1d(np.arange(mesh.n_vertices), fixed)
    V = np.zeros((mesh.n_vertices, 3))
    if free.size:
        L = (GtW @ G).tocsc()[free][:, free].tocsc()
        V[free] = factorize(L).solve((GtW @ t)[free])
    residual = np.linalg.norm(G @ V - t) / max(np.linalg.norm(t), 1e-300)
    count = np.bincount(component)[:, None]
    shift = np.zeros((count.size, 3))
    np.add.at(shift, component, mesh.vertices - V)
    return V + (shift / count)[component], float(residual)


def spin_transform(mesh, phi, *, operator="intrinsic"):
    """Apply a spin transformation and rebuild the vertex positions.

    The new edge vectors (:func:`spin_edge_vectors`, Eqs. 15, 21) are
    integrated by least squares (:func:`integrate_edges`); the result is
    centred (vertex centroid at the origin) and scaled uniformly to the
    input's total area, since phi fixes the shape only up to a similarity
    when it comes from an eigenproblem.

    Parameters
    ----------
    mesh : Mesh
    phi : (m, 4) float array
        Face quaternions, e.g. ``SpinSolution.phi`` or ``Spectrum.phi[p]``.
    operator : {"intrinsic", "extrinsic"}
        Which hyperedges are transformed: Eq. 21 (for solutions of
        ``D phi = rho phi`` with the intrinsic D, Eq. 20) or Eq. 15 (for
        the extrinsic D_f, Eq. 14).

    Returns
    -------
    SpinTransformation
        The new mesh (same faces, units of length, area of the input), phi
        and the closing residual.

    Raises
    ------
    ValueError
        For phi of the wrong shape, non-finite or vanishing on a face, an
        unknown operator, or a result with degenerate faces.
    """
    check_mesh(mesh)
    check_spin_operator(operator)
    return _transform(mesh, check_phi(mesh, phi), operator)


def _transform(mesh, phi, operator):
    """:func:`spin_transform` for arguments already validated (the
    applications' kernel)."""
    V, residual = _integrate(mesh, _edge_vectors(mesh, phi, operator))
    V -= V.mean(axis=0)
    try:
        area = Mesh(V, mesh.faces).total_area
    except ValueError as err:
        raise ValueError(f"the spin transformation degenerates faces: {err}") from None
    out = Mesh(V * np.sqrt(mesh.total_area / area), mesh.faces)
    return SpinTransformation(mesh=out, phi=phi, closing_residual=residual)
