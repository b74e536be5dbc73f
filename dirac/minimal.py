"""Discrete minimal surfaces and their associated family (Sec. 4.2, Appendix A, Fig. 3).

A net is minimal when its integrated mean curvature vanishes on every face.
By Eq. 17 the spin transformation of a solution of ``D_f phi = -H phi``
(Eq. 18), i.e. of ``sum_j E_ij phi_j = 0`` on every face (Eq. 31), is
minimal, and so is that of every member ``(cos lambda + sin lambda n_i)
phi_i`` of its associated family.

* :func:`minimal_surface`: a solution of Eq. 31 on a given net, and the
  minimal net it makes;
* :func:`minimal_family`: the associated family of a solution.

Both return :class:`dirac.SpinTransformation` objects whose ``solution`` is
a :class:`MinimalSolution`: the residual of Eq. 31, the faces where it is
imposed and the new normals.

On an open net, the faces with a boundary edge are left free: their H_i
(Eq. 9) is a sum over the interior edges only, a truncated sum rather than
a mean curvature (the faces along the boundary of a sampled catenoid have
|H_i| / perimeter hundreds of times that of its interior faces), and Eq. 31
there would ask the interior hyperedges alone to close up, which collapses
the boundary edge. Eq. 31 on the interior faces is underdetermined: its
solutions form a space of quaternionic dimension at least the number of
boundary faces (the boundary values of a minimal surface, as in Bjoerling's
problem); the smoothest one is taken (:func:`minimal_surface`).
"""

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from . import quaternion as Q
from .checks import check_int, check_mesh, check_phi
from .curvature import mean_curvature
from .linalg import factorize
from .operators import extrinsic_dirac, hyperedges
from .spectra import DiracProblem
from .spin import _transform

__all__ = ["MinimalSolution", "minimal_surface", "minimal_family"]

_EPS = 1e-8
_REFINEMENTS = 30
"""Most steps of iterative refinement of the saddle-point solve of
:func:`minimal_surface` (it stops when the residual stalls)."""


@dataclass(frozen=True)
class MinimalSolution:
    """How far a face quaternion function phi is from solving Eq. 31
    (the ``solution`` of the results of :func:`minimal_surface` and
    :func:`minimal_family`).

    Attributes
    ----------
    residual : float
        ``max_i |sum_j E_ij phi_j| / sum_j |E_ij| |phi_j|`` over the
        constrained faces: the residual of Eq. 31 relative to the size of
        its terms. 0 for an exact solution; round-off is about 1e-16.
    face_residual : (m,) float array
        The same per face; 0 on the faces that are not constrained.
    constrained : (m,) bool array
        The faces where Eq. 31 is imposed: those without a boundary edge
        (every face of a closed net).
    normals : (m, 3) float array
        The normals ``phi_i^-1 n_i phi_i`` of the new net (Eq. 16), with which
        :func:`dirac.net_mean_curvature` measures its mean curvature.
    singular_values : (k,) float array or None
        On a closed net, where Eq. 31 has no exact solution, the smallest
        singular values of ``D_f + H`` (units 1/length, ascending; the
        magnitudes of the eigenvalues of Eq. 26 with ``D~ = D_f + H``). None
        where an exact solution exists (open nets).
    """

    residual: float
    face_residual: np.ndarray
    constrained: np.ndarray
    normals: np.ndarray
    singular_values: np.ndarray | None = None


# ----------------------------------------------------------------------
def _constrained_faces(mesh):
    """Faces with no boundary edge, where Eq. 31 is imposed."""
    constrained = np.ones(mesh.n_faces, dtype=bool)
    constrained[mesh.boundary_edge_faces] = False
    return constrained


def _solution(mesh, phi, constrained, singular_values=None):
    """The :class:`MinimalSolution` of phi: Eq. 31 evaluated edge by edge."""
    E = hyperedges(mesh)
    i, j = mesh.dual_faces.T
    total = np.zeros((mesh.n_faces, 4))
    np.add.at(total, i, Q.mul(E, phi[j]))
    np.add.at(total, j, Q.mul(Q.conj(E), phi[i]))
    size = Q.norm(E)
    terms = (np.bincount(i, size * Q.norm(phi[j]), minlength=mesh.n_faces)
             + np.bincount(j, size * Q.norm(phi[i]), minlength=mesh.n_faces))
    face = np.where(constrained, Q.norm(total) / np.where(terms > 0, terms, 1.0), 0.0)
    normals = Q.vector_part(Q.mul(Q.mul(Q.inverse(phi), Q.from_vector(mesh.face_normals)), phi))
    return MinimalSolution(residual=float(face[constrained].max()), face_residual=face,
                           constrained=constrained, normals=normals,
                           singular_values=singular_values)


def _smoothest_solution(mesh, constrained):
    """The solution of Eq. 31 on the constrained faces of least Dirichlet
    energy with area-weighted mean 1.

    Minimises ``sum_ij w_ij |phi_i - phi_j|^2`` over the interior edges,
    ``w_ij = |e_ij| / |c_i - c_j|`` (edge length over the distance of the
    face centroids: the finite-volume Laplacian L of the dual graph), subject
    to ``E_C phi = 0`` (the rows of the constrained faces of the Hermitian
    ``E = 2 (D_f + H)``) and ``sum_i A_i phi_i = sum_i A_i``. With the
    multiplier q of the mean, ``[[L, E_C^*], [E_C, 0]] [phi; psi] = [M 1 q; 0]``:
    solved for q = 1 and right-multiplied by the quaternion that makes the
    mean 1 (the system is quaternionic). L vanishes on constants, so it is
    regularised by 1e-12 of its scale times M (which also favours constants),
    for the minimal nets whose constant phi = 1 solves Eq. 31 exactly; the
    saddle-point matrix is factorised with pivoting
    (:func:`dirac.linalg.factorize`, in its fill-reducing order).
    """
    m = mesh.n_faces
    i, j = mesh.dual_faces.T
    w = mesh.edge_lengths / np.linalg.norm(mesh.face_centroids[i] - mesh.face_centroids[j],
                                           axis=1)
    adjacency = sp.coo_matrix((w, (i, j)), shape=(m, m))
    adjacency = adjacency + adjacency.T
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    mass = np.repeat(mesh.face_areas, 2)
    L = (sp.kron(sp.diags(degree) - adjacency, sp.identity(2))
         + sp.diags(1e-12 * degree.sum() / mass.sum() * mass))
    E = (2 * (extrinsic_dirac(mesh, form="complex")
              + sp.diags(np.repeat(mean_curvature(mesh), 2)))).tocsr()
    rows = np.repeat(2 * np.flatnonzero(constrained), 2) + np.tile([0, 1], constrained.sum())
    EC = E[rows]
    K = sp.bmat([[L, EC.conj().T], [EC, None]], format="csr").astype(complex)
    rhs = np.concatenate([mass * np.tile([1.0, 0.0], m), np.zeros(rows.size)])
    # K with -eps on its zero block is quasi-definite (stable to factorise in
    # any symmetric order); iterative refinement then solves K itself
    eps = _EPS * abs(EC).power(2).sum() / rows.size / (degree.sum() / m)
    shift = sp.diags(np.concatenate([np.zeros(2 * m), np.full(rows.size, -eps)]))
    factor = factorize(K + shift, definite=False)
    x = np.zeros(K.shape[0], dtype=complex)
    r, previous = rhs, np.inf
    for _ in range(_REFINEMENTS):
        x += factor.solve(r)
        r = rhs - K @ x
        size = np.linalg.norm(r)
        if size <= 1e-15 * np.linalg.norm(rhs) or size >= previous:
            break
        previous = size
    phi = Q.from_complex(x[:2 * m])
    mean = np.einsum("i,ic->c", mesh.face_areas, phi)
    return Q.mul(phi, mesh.total_area * Q.inverse(mean))


def minimal_surface(mesh, *, k=4):
    """A discrete minimal surface from a net by Eq. 31 (Sec. 4.2, Appendix A).

    Solves ``sum_j E_ij phi_j = 0`` (Eq. 31, i.e. ``D_f phi = -H phi``,
    Eq. 18) and applies phi as a spin transformation (Eq. 15): by Eq. 17 the
    new net has integrated mean curvature ``(rho_i + H_i) |phi_i|^2 = 0`` on
    every face where phi solves it.

    * Open net: Eq. 31 is imposed on the faces without a boundary edge (the
      module docstring says why not on the others). There it always has
      exact solutions, at least one quaternionic dimension per boundary
      face; the one returned is the smoothest, of least Dirichlet energy
      ``sum_ij w_ij |phi_i - phi_j|^2`` over the interior edges (w_ij the
      edge length over the distance of the face centroids) among those with
      area-weighted mean ``sum_i A_i phi_i / sum_i A_i = 1``: a minimal net
      is its own answer (phi = 1, zero energy). The faces with a boundary
      edge are free: they close up (the
      boundary edges absorb each face's closure defect, see
      :func:`dirac.spin_edge_vectors`), and their H_i is whatever the
      solution gives them.
    * Closed net: Eq. 31 has no exact solution in general (a closed
      minimal surface does not exist in R^3); phi is the smallest singular
      vector of the Hermitian system ``D_f + H`` in the vertex-averaged
      form of the library's closed-mesh default, i.e. the eigenfunction of
      Eq. 26 with ``D~ = D_f + H`` of smallest |eigenvalue|, and the k
      smallest singular values are reported.

    Parameters
    ----------
    mesh : Mesh
        One surface or several, each with boundary (and at least one face
        without a boundary edge) or all closed. The associated family
        (:func:`minimal_family`) is exact on edge-constraint nets (triangle
        meshes, planar polygons: Eq. 29).
    k : int, >= 1
        Closed nets: how many singular values to report.

    Returns
    -------
    dirac.SpinTransformation
        The new net (same faces, centred, with the input's total area),
        phi and the closing residual; ``solution`` is the
        :class:`MinimalSolution` (residual of Eq. 31, constrained faces, new
        normals, singular values).

    Raises
    ------
    TypeError
        If mesh is not a :class:`dirac.Mesh`.
    ValueError
        For a mesh mixing closed and open components, an open component
        without a face off its boundary, a bad k, or a solution that
        vanishes on faces (the spin transformation would collapse them).
    """
    check_mesh(mesh)
    k = check_int("k", k, 1)
    if mesh.is_closed:
        problem = DiracProblem(mesh, operator="extrinsic")
        s = problem.spectrum(min(k, problem.max_k), rho=-mean_curvature(mesh))
        phi = s.phi[np.argmin(np.abs(s.values))]
        constrained = np.ones(mesh.n_faces, dtype=bool)
        singular = np.sort(np.abs(s.values))
    else:
        constrained = _constrained_faces(mesh)
        component = mesh.face_components
        has_boundary = np.bincount(component, ~constrained) > 0
        has_interior = np.bincount(component, constrained, minlength=has_boundary.size) > 0
        if not np.all(has_boundary):
            raise ValueError("the mesh mixes closed and open components; minimal_surface "
                             "treats them differently: pass them separately")
        if not np.all(has_interior):
            raise ValueError(f"components {np.flatnonzero(~has_interior).tolist()} have no "
                             "face without a boundary edge, where Eq. 31 could be imposed")
        phi = _smoothest_solution(mesh, constrained)
        singular = None
    phi = check_phi(mesh, phi)
    return replace(_transform(mesh, phi, "extrinsic"),
                   solution=_solution(mesh, phi, constrained, singular))


def minimal_family(mesh, angles, *, phi=None):
    """The associated family of a discrete minimal surface (Fig. 3, Appendix A).

    If phi solves ``D_f phi = -H phi`` (Eq. 18, i.e. ``sum_j E_ij phi_j = 0``,
    Eq. 31), its spin transformation (Eq. 15) is minimal, and so is that of
    ``phi(lambda)_i = (cos lambda + sin lambda n_i) phi_i`` for every lambda:
    since ``E_ij n_j = -n_i E_ij`` (Eq. 29), ``sum_j E_ij phi(lambda)_j =
    (cos lambda - sin lambda n_i) sum_j E_ij phi_j``, so every member has the
    same residual of Eq. 31 as phi, face by face.

    For phi = 1 (a minimal input) the new hyperedges are
    ``(cos 2 lambda - sin 2 lambda n_i) E_ij`` (by Eq. 29), so the new edges
    are ``cos 2 lambda e_ij - sin 2 lambda (n_i x e_ij + 2 H_ij n_i)``: the
    members are ``cos(2 lambda) X - sin(2 lambda) X*`` with X* the conjugate
    surface (dX* = n x dX), up to the normal term 2 H_ij. Thus lambda = -pi/4
    gives the conjugate surface (:func:`dirac.shapes.helicoid_patch` from
    :func:`dirac.shapes.catenoid_patch`) and lambda = pi/2 the point
    reflection -X. The new nets keep the normals of phi's net (Eq. 16:
    ``phi(lambda)^-1 n phi(lambda) = phi^-1 n phi``); the hyperedge lengths
    are kept, the edge lengths up to O(theta^2):
    ``|e~|^2 = |e|^2 + 4 H_ij^2 sin^2 2 lambda`` for phi = 1.

    Parameters
    ----------
    mesh : Mesh
    angles : float or (p,) array_like of float
        The family parameter lambda (radians; period pi).
    phi : (m, 4) float array, optional
        A solution of Eq. 31, e.g. ``minimal_surface(mesh).phi``. Default:
        the constant 1, i.e. the input itself is the minimal surface (e.g.
        :func:`dirac.shapes.catenoid_patch`).

    Returns
    -------
    list of dirac.SpinTransformation
        One member per angle: its mesh centred and scaled to the input's
        total area (the members are only defined up to a similarity), its
        phi(lambda), closing residual and ``solution``, the
        :class:`MinimalSolution` of phi(lambda) (constrained faces as in
        :func:`minimal_surface`).
    """
    check_mesh(mesh)
    angles = np.atleast_1d(np.asarray(angles, dtype=float))
    if angles.ndim != 1 or not np.all(np.isfinite(angles)):
        raise ValueError(f"angles must be finite numbers, got {angles!r}")
    if phi is None:
        phi = np.tile([1.0, 0.0, 0.0, 0.0], (mesh.n_faces, 1))
    phi = check_phi(mesh, phi)
    constrained = _constrained_faces(mesh)
    members = []
    for t in angles:
        member = Q.mul(Q.from_vector(np.sin(t) * mesh.face_normals, np.cos(t)), phi)
        members.append(replace(_transform(mesh, member, "extrinsic"),
                               solution=_solution(mesh, member, constrained)))
    return members
