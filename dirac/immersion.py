"""Dirac immersions, fast fairing and spectral reconstruction (Secs. 5.3, 5.5).

* :func:`dirac_immersion`: the spin transformation by an eigenfunction of
  the intrinsic operator (Sec. 5.3, Figs. 8, 9, 11).
* :func:`fair`: repeated first Dirac immersions (Sec. 5.3, Fig. 15).
* :func:`spectral_reconstruction`: the close-to-conformal low-pass filter
  with Dirac eigenfunctions (Sec. 5.5, Fig. 16); its Laplace counterpart is
  :func:`dirac.baselines.laplace_reconstruction`.
"""

from dataclasses import replace

import numpy as np
from tqdm.auto import tqdm

from . import quaternion as Q
from .checks import check_int, check_mesh
from .quality import check_surface
from .spectra import DiracProblem
from .spin import _transform

__all__ = ["dirac_immersion", "fair", "spectral_reconstruction"]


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
def _positive_eigenpair(problem, k, progress=False):
    """Eigenvalue and face eigenfunction of the k-th smallest positive
    eigenvalue of the intrinsic operator, counted with multiplicity."""
    limit = problem.max_k
    if k > limit:
        raise ValueError(f"k must be an integer in [1, {limit}] for this mesh (the k-th "
                         f"positive eigenvalue is among the {limit} of smallest magnitude "
                         f"at best), got {k}")
    wanted = min(2 * k, limit)
    while True:
        s = problem.spectrum(wanted, progress=progress)
        positive = np.flatnonzero(s.values > 0)
        if positive.size >= k:
            p = positive[k - 1]
            return float(s.values[p]), s.phi[p]
        if wanted == limit:
            raise ValueError(f"the intrinsic operator has only {positive.size} positive "
                             f"eigenvalues on this mesh, k={k} requested")
        wanted = min(2 * wanted, limit)


def _immersion(mesh, k, method, averaging, ill_posed, progress=False):
    problem = DiracProblem(mesh, operator="intrinsic", method=method, averaging=averaging,
                           ill_posed=ill_posed)
    value, phi = _positive_eigenpair(problem, k, progress)
    return replace(_transform(mesh, phi, "intrinsic"), eigenvalue=value)


def dirac_immersion(mesh, k=1, *, method="auto", averaging="auto", ill_posed="warn",
                    progress=False):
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
    method : {"auto", "vertex", "face"}
        Eq. 26 or Eq. 25 (default "auto": Eq. 26 on closed meshes, Eq. 25
        on disks). Neither is satisfactory on a disk: the vertex problem
        has no boundary condition (:class:`dirac.IllPosedWarning`) and its
        immersions do not close up, while the face problem's
        eigenfunctions need not be smooth (on a triangulated grid, whose
        faces form a bipartite graph, they alternate from face to face).
    averaging : {"auto", "covariant", "plain"}
        Vertex-to-face averaging of Eq. 26, as in :class:`dirac.DiracProblem`
        (default: covariant for the intrinsic operator, as in the authors'
        code, plain for the extrinsic one).
    ill_posed : {"warn", "ignore", "raise"}
        As in :class:`dirac.DiracProblem`.
    progress : bool
        Show the eigensolver's progress (:meth:`dirac.DiracProblem.spectrum`).

    Returns
    -------
    dirac.SpinTransformation
        The immersed mesh (same faces, centred, with the input's total
        area), phi, the closing residual and the eigenvalue lambda_k.

    Raises
    ------
    ValueError
        For meshes that are not simply connected (several components, a
        torus, an annulus), saying why, or if the transformation
        degenerates faces.

    Warns
    -----
    dirac.quality.DegenerateSurfaceWarning
        If the result is crumpled (:func:`dirac.quality.check_surface`).
    """
    k = check_int("k", k, 1)
    _check_immersable(mesh)
    result = _immersion(mesh, k, method, averaging, ill_posed, progress)
    check_surface(mesh, result).warn()
    return result


def fair(mesh, iterations, *, method="auto", averaging="auto", ill_posed="warn",
         progress=True):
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
    method, averaging, ill_posed : str
        As in :func:`dirac_immersion`.
    progress : bool
        Show a tqdm progress bar.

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
        meshes.append(_immersion(meshes[-1], 1, method, averaging, ill_posed).mesh)
    check_surface(mesh, meshes[-1]).warn()
    return meshes


# ----------------------------------------------------------------------
# spectral decompositions (Sec. 5.5)
def spectral_reconstruction(mesh, k, *, method="auto", averaging="auto", ill_posed="warn"):
    """Close-to-conformal low-pass filter with Dirac eigenfunctions (Fig. 16).

    The identity spinor phi = 1 is projected on the span of the k
    eigenfunctions phi_p of smallest |lambda| of the intrinsic operator
    (:func:`dirac.spectrum`, both signs, counted with quaternionic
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
    k : int >= 1, or a sequence of them
        Number of eigenfunctions (the paper's Fig. 16 uses 1, 20, 100, 200).
        For a sequence, one spectrum of the largest k serves every filter
        (its first k by |lambda| for each k): the cost of one.
    method, averaging, ill_posed : str
        As in :func:`dirac.spectrum`.

    Returns
    -------
    dirac.SpinTransformation, or a list of them (one per k of a sequence)
        The reconstructed mesh (same faces, centred, with the input's total
        area), psi and the closing residual.
    """
    check_mesh(mesh)
    many = not isinstance(k, (int, np.integer))
    ks = [check_int("k", value, 1) for value in (k if many else [k])]
    if not ks:
        raise ValueError("k must be a positive integer or a non-empty sequence of them")
    s = DiracProblem(mesh, operator="intrinsic", method=method, averaging=averaging,
                     ill_posed=ill_posed).spectrum(max(ks))
    by_magnitude = np.argsort(np.abs(s.values), kind="stable")
    out = [_project_identity(mesh, s.phi[np.sort(by_magnitude[:n])]) for n in ks]
    return out if many else out[0]


def _project_identity(mesh, phi):
    """The spin transformation by the face-mass projection of phi = 1 on
    the right quaternionic span of phi (k, m, 4)."""
    k = phi.shape[0]
    units = np.eye(4)
    basis = Q.mul(phi[:, None], units[None, :, None, :])        # (k, 4, m, 4)
    weight = np.sqrt(mesh.face_areas)[:, None]
    X = (basis * weight).reshape(4 * k, -1).T                  # (4m, 4k)
    one = np.tile(units[0], (mesh.n_faces, 1))
    c = np.linalg.lstsq(X, (one * weight).ravel(), rcond=None)[0]
    psi = np.tensordot(c, basis.reshape(4 * k, mesh.n_faces, 4), axes=1)
    return _transform(mesh, psi, "intrinsic")
