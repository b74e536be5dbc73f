"""Crane, Pinkall, Schroeder 2011, "Spin transformations of discrete surfaces".

The baseline of Figs. 7 and 17. Quaternions lambda live on *vertices*; the
discrete extrinsic Dirac operator maps them to *faces* (CPS11 Sec. 5.1):

    (D lambda)_f = -1 / (2 A_f) sum_{corners c of f} e_c lambda_c,

with e_c the edge of f opposite corner c, oriented counter-clockwise (from
the next corner to the one after it). D is pointwise (units 1/length) and
annihilates constant spinors on every triangle, since the three opposite
edges of a triangle sum to zero.

Units. CPS11 write the Dirac equation ``(D - rho) lambda = 0`` with rho a
pointwise curvature change (1/length): the new mean curvature half-density
is ``H~ |df~| = (H + rho) |df|``. This package's rho (``dirac.solve_spin``,
docs/conventions.md) is *integrated* per face (a length). The two are related by

    rho_ours_f = rho_CPS11_f * A_f.

For curvature painting from a sphere to a target with the same connectivity
(Fig. 7) the integrated change is rho_f = (h_f(target) - h_f(sphere))
sqrt(A_f(sphere)), h the mean curvature half-density (Eq. 10): then
rho_CPS11_f = (h_f(target) - h_f(sphere)) / sqrt(A_f(sphere)), which is
what CPS11's relation ``h~ = h + rho_CPS11 sqrt(A)`` asks for.

Everything here takes the integrated rho (units of length) by default and
converts; pass ``density=True`` to give CPS11's pointwise rho instead.
"""


from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .. import quaternion as Q
from ..checks import check_array, check_int, check_mesh
from ..curvature import mean_curvature
from ..eigensolver import eigenpairs
from ..immersion import _check_immersable
from ..mesh import Mesh
from ..operators import quaternionic
from ..spectra import DiracProblem, canonicalize, spectrum
from ..spin import integrate_edges
from ._common import corner_opposite_edges, normalized_like
from .laplace import cotan_laplacian, vertex_mass

__all__ = ["cps11_dirac", "cps11_intrinsic", "CPS11Transformation", "cps11_spin_transform",
           "cps11_immersion", "cps11_rho", "baseline_spectrum"]


@dataclass(frozen=True)
class CPS11Transformation:
    """The result of :func:`cps11_spin_transform` and :func:`cps11_immersion`.

    Attributes
    ----------
    mesh : Mesh
        The new surface: same faces, centred (area-weighted centroid at the
        origin), with the input's total area.
    quaternions : (n, 4) float array
        lambda, one quaternion per vertex, canonicalised, normalised to mean
        |lambda|^2 = 1.
    sigma : float or None
        The smallest eigenvalue s of CPS11's eigenproblem (0 for an exact
        solution of the Dirac equation); None for an immersion.
    closing_residual : float
        Relative residual of the weighted least-squares fit of the new edge
        vectors (:func:`dirac.integrate_edges`).
    eigenvalue : float or None
        The eigenvalue of CPS11 + H that lambda belongs to (units
        1/length), for an immersion (:func:`cps11_immersion`).
    """

    mesh: Mesh
    quaternions: np.ndarray
    sigma: float | None
    closing_residual: float
    eigenvalue: float | None = None


def cps11_dirac(mesh, *, form="real"):
    """The discrete Dirac operator of CPS11 (Sec. 5.1), faces <- vertices.

    ``(D lambda)_f = -1/(2 A_f) sum_c e_c lambda_c``, e_c the edge opposite
    corner c (counter-clockwise).

    Parameters
    ----------
    mesh : Mesh
        Triangle mesh.
    form : {"real", "complex"}
        Real form (4|F| x 4|V|) or complex form (2|F| x 2|V|) of
        :mod:`dirac.quaternion`.

    Returns
    -------
    scipy.sparse.csr_matrix
        Units 1/length (pointwise). ``D @ 1 = 0`` for constant spinors.
    """
    check_mesh(mesh, triangles_for="cps11_dirac")
    e = corner_opposite_edges(mesh)
    A = mesh.face_areas[mesh.corner_faces]
    return quaternionic(mesh.corner_faces, mesh.corners,
                        Q.from_vector(-e / (2.0 * A[:, None])),
                        (mesh.n_faces, mesh.n_vertices), form)


def _integrated(mesh, potential, form):
    """``M_F D + diag(potential) A``: the integrated (length-valued) CPS11
    operator with a real per-face potential (a length) on the averaged spinor,
    entries ``-e_c / 2 + potential_f / 3`` per corner."""
    e = corner_opposite_edges(mesh)
    real = potential[mesh.corner_faces] / 3.0
    return quaternionic(mesh.corner_faces, mesh.corners, Q.from_vector(-0.5 * e, real),
                        (mesh.n_faces, mesh.n_vertices), form)


def cps11_intrinsic(mesh, *, form="real"):
    """CPS11's Dirac operator plus H: the "intrinsic" operator of Fig. 17.

    Sec. 5.3: "One can apply the formula D = D_f + H on the discretization
    in [CPS11] and obtain another discrete intrinsic Dirac operator." In
    integrated form (units of length), faces <- vertices:

        (B lambda)_f = A_f (D lambda)_f + H_f (A lambda)_f
                     = -1/2 sum_c e_c lambda_c + H_f / 3 sum_c lambda_c,

    with D :func:`cps11_dirac`, H_f the integrated face mean curvature of
    Eq. 9 (:func:`dirac.mean_curvature`) and A the vertex-to-face averaging.
    This is the analogue of ``D A`` for the package's face operators, and
    ``A^T B`` is Hermitian (the opposite-edge terms of two faces sharing an
    edge are conjugate, and cancel on the diagonal of a closed mesh), so B
    enters the signed vertex problem of Eq. 26 unchanged:
    ``B^* M^-1 B phi = lambda A^T B phi`` (:func:`baseline_spectrum`).

    The callable advertises ``cps11_intrinsic.domain == "vertex"``: it
    returns a face <- vertex operator, not the |F| x |F| operator that
    :func:`dirac.spectrum` expects.

    Parameters
    ----------
    mesh : Mesh
        Triangle mesh.
    form : {"real", "complex"}

    Returns
    -------
    scipy.sparse.csr_matrix, (4|F| x 4|V|) or (2|F| x 2|V|), units of length.
    """
    check_mesh(mesh, triangles_for="cps11_intrinsic")
    return _integrated(mesh, mean_curvature(mesh), form)


cps11_intrinsic.domain = "vertex"


def cps11_rho(mesh, rho, *, density=False):
    """Integrated per-face curvature change (a length) from user input.

    Parameters
    ----------
    mesh : Mesh
    rho : (m,) or (n,) array_like
        Per face: integrated (length, as :func:`dirac.solve_spin`) or, with
        ``density=True``, CPS11's pointwise density (1/length). Per vertex
        (only with ``density=True``): a pointwise density, averaged to the
        faces (mean of the three corners), as CPS11's R operator does.
    density : bool

    Returns
    -------
    (m,) float array, ``rho_f`` integrated (``= rho_CPS11_f * A_f``).
    """
    rho = check_array("rho", rho, (None,), what="one value per face or per vertex")
    if rho.shape[0] not in (mesh.n_faces, mesh.n_vertices):
        raise ValueError(f"rho must have one value per face ({mesh.n_faces},) or, with "
                         f"density=True, per vertex ({mesh.n_vertices},); got {rho.shape}")
    per_face = rho
    if rho.shape[0] != mesh.n_faces:
        if not density:
            raise ValueError("a per-vertex rho must be a pointwise density: pass "
                             "density=True (or give integrated values per face)")
        per_face = np.bincount(mesh.corner_faces, rho[mesh.corners],
                               minlength=mesh.n_faces) / mesh.face_sizes
    return per_face * mesh.face_areas if density else per_face


def _spin_vertex_quaternions(mesh, rho):
    """Smallest eigenvector of ``(D - R)^* M_F (D - R) lambda = s M_V lambda``
    (CPS11 Sec. 5.3), rho integrated per face. Returns (n, 4) and s."""
    B = _integrated(mesh, -rho, "complex")                 # M_F (D - R)
    L = B.conj().T @ sp.diags(1.0 / np.repeat(mesh.face_areas, 2)) @ B
    L = (0.5 * (L + L.conj().T)).tocsr()
    a = vertex_mass(mesh, "barycentric")
    N = sp.diags(np.repeat(a, 2)).tocsr()
    delta = 1e-8 * L.diagonal().real.sum() / (2 * a.sum())
    sig, X = eigenpairs(L, N, 1, "the CPS11 spin transformation (Sec. 5.3)",
                        sigma=-delta, definite_shift=True)
    lam = canonicalize(Q.from_complex(X[:, np.argmin(sig)]), a)
    return lam / np.sqrt(np.mean(np.sum(lam ** 2, axis=1))), float(max(sig.min(), 0.0))


def _transformed_edges(mesh, lam):
    """CPS11 Sec. 5.6: for each edge (a, b) with vector e,
    e~ = 1/3 l_a* e l_a + 1/6 l_a* e l_b + 1/6 l_b* e l_a + 1/3 l_b* e l_b,
    the integral of conj(lambda) e lambda for lambda linear along the edge."""
    a, b = mesh.edges.T
    e = Q.from_vector(mesh.vertices[b] - mesh.vertices[a])
    la, lb = lam[a], lam[b]
    ca, cb = Q.conj(la), Q.conj(lb)
    et = (Q.mul(Q.mul(ca, e), la) + Q.mul(Q.mul(cb, e), lb)) / 3.0 \
        + (Q.mul(Q.mul(ca, e), lb) + Q.mul(Q.mul(cb, e), la)) / 6.0
    return Q.vector_part(et)


def cps11_spin_transform(mesh, rho=None, *, density=False):
    """Spin transformation of CPS11: solve for lambda, integrate new positions.

    1. lambda (one quaternion per vertex) is the eigenvector of the smallest
       eigenvalue s of ``(D - R)^* M_F (D - R) lambda = s M_V lambda``
       (CPS11 Sec. 5.3), with D :func:`cps11_dirac`, ``(R lambda)_f =
       rho_CPS11_f (A lambda)_f`` (rho per face times the mean of the corner
       values), M_F the face areas and M_V the barycentric vertex areas
       (``igl.massmatrix``, the inner product CPS11 use for the adjoint;
       their reference code drops M_V). Solved in complex form by shift-
       invert block Lanczos (:mod:`dirac.eigensolver`).
    2. New edge vectors (CPS11 Sec. 5.6), for every edge ab:
       ``e~ = 1/3 conj(l_a) e l_a + 1/6 conj(l_a) e l_b + 1/6 conj(l_b) e l_a
       + 1/3 conj(l_b) e l_b``.
    3. New positions: the Poisson problem ``L x = div e~`` of CPS11 Sec. 5.6,
       i.e. least squares on the edges with cotangent weights
       (``igl.cotmatrix``), one vertex per component fixed.
    4. lambda is defined up to a global scale and a right unit quaternion,
       the new shape up to a similarity: lambda is canonicalised
       (:func:`dirac.canonicalize` with the vertex areas, so that
       ``sum_i a_i lambda_i`` is a positive real and small rho leave the
       orientation alone), and the result is centred (area-weighted
       centroid at the origin) and scaled to the input's total area.

    Parameters
    ----------
    mesh : Mesh
        Triangle mesh.
    rho : (m,) or (n,) array_like, optional
        Curvature change; integrated per face (a length, as in
        :func:`dirac.solve_spin`) by default, ``rho_f = rho_CPS11_f A_f``;
        see :func:`cps11_rho` for ``density=True`` and per-vertex input.
        None means 0: the result is the input up to a similarity.
    density : bool
        Read rho as CPS11's pointwise density (1/length).

    Returns
    -------
    CPS11Transformation
        The new mesh, lambda (n, 4) normalised to mean |lambda|^2 = 1, the
        smallest eigenvalue s and the closing residual of the Poisson
        problem.
    """
    check_mesh(mesh, triangles_for="cps11_spin_transform")
    rho = np.zeros(mesh.n_faces) if rho is None else cps11_rho(mesh, rho, density=density)
    lam, s = _spin_vertex_quaternions(mesh, rho)
    new, residual = _new_surface(mesh, lam)
    return CPS11Transformation(mesh=new, quaternions=lam, sigma=s, closing_residual=residual)


def _new_surface(mesh, lam):
    """Steps 2 and 3 of :func:`cps11_spin_transform`: the transformed edges
    of vertex quaternions lam (n, 4), integrated with cotangent weights, and
    the result centred and scaled to the input's area. Returns the mesh and
    the closing residual."""
    et = _transformed_edges(mesh, lam)
    a, b = mesh.edges.T
    C = cotan_laplacian(mesh)
    w = -np.asarray(C[a, b]).ravel()
    X, residual = integrate_edges(mesh, et, weights=w)
    return normalized_like(X, mesh), residual


def cps11_immersion(mesh, k=1):
    """The k-th Dirac immersion of CPS11 + H: the baseline of Fig. 17's
    quasi-conformal errors (Sec. 5.6).

    The analogue of :func:`dirac.dirac_immersion` for the operator
    :func:`cps11_intrinsic`:

    1. lambda (one quaternion per vertex) is the eigenvector of the k-th
       smallest positive eigenvalue lambda_k (counted with quaternionic
       multiplicity) of the signed vertex problem of Eq. 26 with
       ``B = M_F D + H A`` (:func:`baseline_spectrum`, plain averaging).
       Since ``(D + H) lambda = lambda_k lambda`` is CPS11's Dirac equation
       ``(D - rho) lambda = 0`` with ``rho = lambda_k - H`` (pointwise), its
       spin transformation has the mean curvature half-density
       ``lambda_k |df|`` (CPS11 Sec. 5.3), as Eq. 23 gives ours.
    2. New positions as in :func:`cps11_spin_transform` (CPS11 Sec. 5.6:
       the transformed edge vectors, integrated with cotangent weights),
       lambda canonicalised with the vertex areas and normalised to mean
       |lambda|^2 = 1, the result centred and scaled to the input's area.

    Parameters
    ----------
    mesh : Mesh
        Triangle mesh, simply connected: one closed genus-0 component, or
        one disk (where the vertex problem has no boundary condition: an
        :class:`dirac.IllPosedWarning` says so).
    k : int, >= 1

    Returns
    -------
    CPS11Transformation
        ``eigenvalue`` lambda_k (1/length), ``sigma`` None.

    Raises
    ------
    ValueError
        For meshes that are not simply connected, k out of range, or fewer
        than k positive eigenvalues among the smallest 2k + 2 in magnitude.
    """
    k = check_int("k", k, 1)
    _check_immersable(mesh)
    check_mesh(mesh, triangles_for="cps11_immersion")
    problem = DiracProblem(mesh, operator=cps11_intrinsic, method="vertex")
    if k > problem.max_k:
        raise ValueError(f"k must be an integer in [1, {problem.max_k}] for this mesh, "
                         f"got {k}")
    # the spectrum is nearly symmetric: k positive values among 2k + 2
    s = problem.spectrum(min(2 * k + 2, problem.max_k))
    positive = np.flatnonzero(s.values > 0)
    if positive.size < k:
        raise ValueError(f"CPS11 + H has only {positive.size} positive eigenvalues among "
                         f"the {s.values.size} of smallest magnitude on this mesh, k={k} "
                         "requested")
    p = positive[k - 1]
    lam = canonicalize(s.vertex_phi[p], vertex_mass(mesh, "barycentric"))
    lam = lam / np.sqrt(np.mean(np.sum(lam ** 2, axis=1)))
    new, residual = _new_surface(mesh, lam)
    return CPS11Transformation(mesh=new, quaternions=lam, sigma=None,
                               closing_residual=residual, eigenvalue=float(s.values[p]))


def baseline_spectrum(mesh, k, *, rho=None, operator=cps11_intrinsic):
    """Signed vertex spectrum (Eq. 26) of a face <- vertex Dirac operator.

    The analogue of ``dirac.spectrum(mesh, k, operator=..., method="vertex")``
    for operators B that already act on vertex quaternions (``domain ==
    "vertex"``, such as :func:`cps11_intrinsic`): solves

        B~^* M^-1 B~ phi = lambda A^T B~ phi,   B~ = B - diag(rho) A,

    where for the package's face operators B = D A. Same solver, kernel
    handling, quaternionic Gram-Schmidt and canonicalisation as
    :func:`dirac.spectrum`, so the two are directly comparable.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Number of quaternionic eigenpairs.
    operator : callable ``f(mesh, form)``
        Returning the integrated face <- vertex operator (|F| x |V|
        quaternionic) in the given form.
    rho : (m,) array_like, optional
        Integrated curvature per face (units of length).

    Returns
    -------
    dirac.Spectrum
        ``method="vertex"``; phi are the face values A phi.
    """
    check_mesh(mesh)
    return spectrum(mesh, k, operator=operator, method="vertex", rho=rho)


