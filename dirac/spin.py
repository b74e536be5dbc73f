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

The applications of this module prescribe rho: curvature painting and
transfer (Figs. 7, 10, Sec. 5.2) and the associated family of minimal
surfaces (Fig. 3, Appendix A).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from tqdm.auto import tqdm

from .checks import check_int, check_mesh, check_number, check_same_faces
from . import quaternion as Q
from .curvature import mean_curvature_half_density
from .mesh import Mesh
from .operators import hyperedges
from .spectra import solve_spin

__all__ = ["spin_edge_vectors", "integrate_edges", "spin_transform",
           "paint_curvature", "transfer_curvature", "transfer_curvature_iterative",
           "minimal_family"]

_SPIN_OPERATORS = ("intrinsic", "extrinsic")


# ----------------------------------------------------------------------
# validation
def _check_operator(operator):
    if not isinstance(operator, str) or operator not in _SPIN_OPERATORS:
        raise ValueError(f"operator must be one of {_SPIN_OPERATORS} (a spin "
                         f"transformation needs the hyperedges of Eq. 15 or 21), "
                         f"got {operator!r}")


def _check_phi(mesh, phi):
    phi = np.asarray(phi)
    if not np.issubdtype(phi.dtype, np.number) or np.iscomplexobj(phi):
        raise TypeError(f"phi must be a real (m, 4) array, got dtype {phi.dtype}")
    phi = phi.astype(float)
    if phi.shape != (mesh.n_faces, 4):
        raise ValueError(f"phi must hold one quaternion per face, shape "
                         f"({mesh.n_faces}, 4), got {phi.shape}")
    if not np.all(np.isfinite(phi)):
        raise ValueError("phi has non-finite values")
    size = Q.norm(phi)
    zero = np.flatnonzero(size <= 1e-12 * size.max())
    if zero.size:
        raise ValueError(f"phi vanishes on {zero.size} faces (e.g. {zero[:5].tolist()}); "
                         "a spin transformation would collapse them")
    return phi


# ----------------------------------------------------------------------
# edges and positions
def spin_edge_vectors(mesh, phi, operator="intrinsic"):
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
    boundary would not close (a relative least-squares residual of 0.6 for
    an exact eigenfunction of ``folded_plane(n=9)``). The correction vanishes on closed meshes and
    for phi = 1 (extrinsic), which gives back the input edges.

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
    _check_operator(operator)
    phi = _check_phi(mesh, phi)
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


def integrate_edges(mesh, edge_vectors, weights=None):
    """Vertex positions whose edges best fit the given edge vectors.

    Solves ``v_b - v_a = t_ab`` over all edges (a, b) of ``mesh.edges`` in
    the (weighted) least-squares sense, through the normal equations (the
    graph Laplacian) with one vertex of each connected component held fixed,
    factorised once (sparse LU without pivoting, COLAMD ordering: about a
    second for 80k faces) for the three coordinates. Each component is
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
    t = np.asarray(edge_vectors, dtype=float)
    if t.shape != (mesh.edges.shape[0], 3):
        raise ValueError(f"edge_vectors must have shape ({mesh.edges.shape[0]}, 3), "
                         f"one row per edge of mesh.edges, got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("edge_vectors has non-finite values")
    w = np.ones(t.shape[0]) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (t.shape[0],) or not np.all(np.isfinite(w)):
        raise ValueError(f"weights must be finite, one per edge, shape ({t.shape[0]},), "
                         f"got {w.shape}")
    G = _incidence(mesh)
    GtW = G.T @ sp.diags(w)
    component = mesh.vertex_components
    fixed = np.unique(component, return_index=True)[1]
    free = np.setdiff1d(np.arange(mesh.n_vertices), fixed)
    V = np.zeros((mesh.n_vertices, 3))
    if free.size:
        L = (GtW @ G).tocsc()[free][:, free].tocsc()
        lu = sla.splu(L, permc_spec="COLAMD", diag_pivot_thresh=0.0,
                      options=dict(SymmetricMode=True))
        V[free] = lu.solve(np.ascontiguousarray((GtW @ t)[free]))
    residual = np.linalg.norm(G @ V - t) / max(np.linalg.norm(t), 1e-300)
    count = np.bincount(component)[:, None]
    shift = np.zeros((count.size, 3))
    np.add.at(shift, component, mesh.vertices - V)
    return V + (shift / count)[component], float(residual)


def spin_transform(mesh, phi, operator="intrinsic", return_residual=False):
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
    return_residual : bool
        Also return the relative least-squares residual.

    Returns
    -------
    Mesh
        Same faces, new positions (units of length, area of the input).
    residual : float, only if ``return_residual``
        ``|G V - t| / |t|`` of :func:`integrate_edges`: how far the
        transformed edges are from closing up (0 for an exact solution of
        the Dirac equation on a simply connected mesh).

    Raises
    ------
    ValueError
        For phi of the wrong shape, non-finite or vanishing on a face, an
        unknown operator, or a result with degenerate faces.
    """
    V, residual = integrate_edges(mesh, spin_edge_vectors(mesh, phi, operator))
    V -= V.mean(axis=0)
    try:
        area = Mesh(V, mesh.faces).total_area
    except ValueError as err:
        raise ValueError(f"the spin transformation degenerates faces: {err}") from None
    out = Mesh(V * np.sqrt(mesh.total_area / area), mesh.faces)
    return (out, residual) if return_residual else out


# ----------------------------------------------------------------------
# applications with prescribed curvature
def paint_curvature(mesh, rho, operator="intrinsic", method="vertex", averaging="plain"):
    """Spin transformation with prescribed curvature rho (Figs. 7, 10).

    Solves ``D phi = rho phi`` in the sense of Eq. 27
    (:func:`dirac.spectra.solve_spin`) and applies phi (:func:`spin_transform`).
    By Eqs. 23 and 17 the new integrated mean curvature is
    ``rho_i |phi_i|^2`` (intrinsic) or ``(rho_i + H_i) |phi_i|^2``
    (extrinsic), so rho prescribes the new mean curvature half-density
    (intrinsic) or its change (extrinsic), up to the solvability of the
    Dirac equation.

    Parameters
    ----------
    mesh : Mesh
    rho : (m,) float array
        Integrated curvature per face, units of length (a half-density times
        sqrt(A_i)).
    operator : {"intrinsic", "extrinsic"}
    method : {"vertex", "face"}
        As in :func:`dirac.spectra.solve_spin`; "face" on open meshes.
    averaging : {"plain", "covariant"}

    Returns
    -------
    Mesh
        Centred, with the input's total area.
    """
    _check_operator(operator)
    solution = solve_spin(mesh, rho, operator=operator, method=method, averaging=averaging)
    return spin_transform(mesh, solution.phi, operator)


def _transfer_rho(current, h_current, h_target, operator):
    """rho taking the half-density of current from h_current to h_target:
    Eq. 23 (intrinsic, h_target itself) or Eq. 17 (extrinsic, the change)."""
    change = h_target if operator == "intrinsic" else h_target - h_current
    return change * np.sqrt(current.face_areas)


def transfer_curvature(source, target, operator="intrinsic", method="vertex",
                       averaging="plain"):
    """Give ``source`` the mean curvature half-density of ``target`` (Fig. 7).

    One spin transformation of ``source`` with (Sec. 5.2)

    * intrinsic: ``rho_i = h_i(target) sqrt(A_i(source))``, so that the new
      half-density is h(target) (Eq. 23);
    * extrinsic (the route of Crane et al. 2011):
      ``rho_i = (h_i(target) - h_i(source)) sqrt(A_i(source))``, the change
      of half-density (Eq. 17).

    Parameters
    ----------
    source, target : Mesh
        Meshes with the same faces, e.g. ``load_mesh("spot_sphere")`` and
        ``load_mesh("spot")``.
    operator : {"intrinsic", "extrinsic"}
    method : {"vertex", "face"}
    averaging : {"plain", "covariant"}

    Returns
    -------
    Mesh
        The transformed source, centred, with the source's total area.
        Compare it with ``target`` after :func:`dirac.applications.align`.
    """
    check_same_faces(source, target, ("source", "target"))
    _check_operator(operator)
    rho = _transfer_rho(source, mean_curvature_half_density(source),
                        mean_curvature_half_density(target), operator)
    return paint_curvature(source, rho, operator, method, averaging)


def transfer_curvature_iterative(source, target, iterations=40, step=0.3,
                                 operator="extrinsic", method="vertex",
                                 averaging="plain", progress=True):
    """Curvature transfer in partial steps, rebuilding the operator each time.

    Each iteration spin-transforms the current mesh X towards the target
    half-density h* by a fraction ``step`` of the remaining change:

    * intrinsic: ``rho_i = (h_i(X) + step (h*_i - h_i(X))) sqrt(A_i(X))``,
      the new half-density wanted after the step (Eq. 23);
    * extrinsic: ``rho_i = step (h*_i - h_i(X)) sqrt(A_i(X))``, the change
      wanted in the step (Eq. 17; the paper authors' ``curvature_transfer_iter``,
      without their removal of the mean of rho).

    With ``step=1`` the first iteration is :func:`transfer_curvature`.
    Small steps keep each Dirac equation close to solvable, which the
    one-shot transfer is not. The extrinsic route (default) prescribes only
    the change, and converges: spot_sphere -> spot with step 0.3 goes from
    10.5 % to below 3 % in 7 iterations and to 1.0 % in about 20 (RMS
    vertex error after :func:`dirac.applications.align`, relative to the
    bounding-box diagonal), then creeps up to 1.2 % at 40. The intrinsic
    route prescribes the whole half-density each time and does not
    converge: it stays between 4 % and 8 % for 30 steps, then jumps to
    12-14 %.

    Parameters
    ----------
    source, target : Mesh
        Same faces.
    iterations : int, >= 1
    step : float, in (0, 1]
        Fraction of the remaining half-density change per iteration.
    operator : {"intrinsic", "extrinsic"}
    method : {"vertex", "face"}
    averaging : {"plain", "covariant"}
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    list of Mesh
        ``iterations + 1`` meshes: the source, then each iterate (centred,
        with the source's total area).
    """
    check_same_faces(source, target, ("source", "target"))
    _check_operator(operator)
    iterations = check_int("iterations", iterations, 1)
    step = check_number("step", step, 0, 1, closed=(False, True))
    h_target = mean_curvature_half_density(target)
    meshes = [source]
    for _ in tqdm(range(iterations), desc="curvature transfer", disable=not progress):
        current = meshes[-1]
        h = mean_curvature_half_density(current)
        h_step = h + step * (h_target - h)
        meshes.append(paint_curvature(current, _transfer_rho(current, h, h_step, operator),
                                      operator, method, averaging))
    return meshes


# ----------------------------------------------------------------------
# minimal surfaces
def minimal_family(mesh, angles, phi=None):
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
        ``solve_spin(mesh, -mean_curvature(mesh), "extrinsic", method="face").phi``.
        Default: the constant 1, i.e. the input itself is the minimal
        surface (e.g. :func:`dirac.shapes.catenoid_patch`).

    Returns
    -------
    list of Mesh
        One member per angle, each centred and scaled to the input's total
        area (they are only defined up to a similarity).
    """
    check_mesh(mesh)
    angles = np.atleast_1d(np.asarray(angles, dtype=float))
    if angles.ndim != 1 or not np.all(np.isfinite(angles)):
        raise ValueError(f"angles must be finite numbers, got {angles!r}")
    if phi is None:
        phi = np.tile([1.0, 0.0, 0.0, 0.0], (mesh.n_faces, 1))
    phi = _check_phi(mesh, phi)
    return [spin_transform(mesh, Q.mul(Q.from_vector(np.sin(t) * mesh.face_normals,
                                                     np.cos(t)), phi), "extrinsic")
            for t in angles]
