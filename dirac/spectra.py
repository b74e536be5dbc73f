"""The paper's three eigenproblems (Sec. 4.3), quaternion-aware and sparse.

* ``method="face"``: Eq. 25, ``D phi = lambda M phi`` on face quaternions.
* ``method="vertex"``: Eq. 26, the signed problem on vertex quaternions phi
  averaged to faces by A: ``A^T D~ M^-1 D~ A phi = lambda A^T D~ A phi``.
* :func:`solve_spin`: Eq. 27, the smallest sigma of
  ``A^T D~ D~ A phi = sigma A^T M A phi``, with ``D~ = D - diag(rho)``.

Everything is solved in the complex form of :mod:`dirac.quaternion`
(each quaternionic eigenvalue appears twice instead of four times in the real
form), with sparse LU factorisations ordered by nested dissection of the
*vertex* (or face) graph (:mod:`dirac.ordering`), expanded to the 2x2 blocks,
and the quaternionic block Lanczos of :mod:`dirac.eigensolver`.
Returned values are listed once per quaternionic multiplicity and returned
eigenvectors are quaternionic-orthonormal within each eigenspace and
canonicalised against the right-multiplication ambiguity phi -> phi q
(:func:`canonicalize`).
"""

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import quaternion as Q
from .checks import check_choice, check_mesh
from .eigensolver import ConvergenceError, J, eigenpairs, rayleigh_ritz
from .operators import averaging_matrix, dirac_operator, mass_matrix

__all__ = ["Spectrum", "SpinSolution", "spectrum", "solve_spin", "canonicalize", "resolve_method",
           "quaternionic_basis", "ConvergenceError", "IllPosedWarning"]

_METHODS = ("auto", "vertex", "face")
_AVERAGING = ("plain", "covariant")


class IllPosedWarning(UserWarning):
    """The vertex-averaged problem was asked for on a mesh with boundary."""


@dataclass(frozen=True)
class Spectrum:
    """Eigenpairs of a Dirac operator (:func:`spectrum`).

    Attributes
    ----------
    values : (k,) float array
        Eigenvalues (units 1/length), the k of smallest magnitude, ascending,
        each listed once per quaternionic multiplicity.
    phi : (k, m, 4) float array
        Face quaternions of each eigenfunction (for ``method="vertex"`` the
        face values A phi), mass-normalised (sum_i A_i |phi_i|^2 = 1) and
        canonicalised (:func:`canonicalize`).
    vertex_phi : (k, n, 4) float array or None
        The vertex quaternions, for ``method="vertex"``, scaled like phi.
    operator, method, averaging : str
    """

    values: np.ndarray
    phi: np.ndarray
    vertex_phi: np.ndarray | None
    operator: str
    method: str
    averaging: str | None


@dataclass(frozen=True)
class SpinSolution:
    """The solution of Eq. 27 (:func:`solve_spin`).

    Attributes
    ----------
    phi : (m, 4) float array
        Face quaternions (A times the vertex quaternions for
        ``method="vertex"``), mass-normalised and canonicalised.
    vertex_phi : (n, 4) float array or None
    sigma : float
        The smallest eigenvalue of Eq. 27 (units 1/area times length^2,
        i.e. dimensionless): 0 means ``D~ phi = 0`` holds exactly.
    residual : float
        ``|D~ phi|_{M^-1} / |phi|_M``, units 1/length: how far phi is from
        solving the Dirac equation ``D phi = rho phi``.
    """

    phi: np.ndarray
    vertex_phi: np.ndarray | None
    sigma: float
    residual: float


# ----------------------------------------------------------------------
# validation
def _check_rho(mesh, rho):
    if rho is None:
        return None
    rho = np.asarray(rho, dtype=float)
    if rho.shape != (mesh.n_faces,):
        raise ValueError(f"rho must have one value per face, shape ({mesh.n_faces},), "
                         f"got {rho.shape}")
    if not np.all(np.isfinite(rho)):
        raise ValueError("rho has non-finite values")
    return rho


def resolve_method(mesh, method):
    """``method``, with ``"auto"`` resolved: the vertex problem (Eq. 26) on a
    closed mesh, the face problem (Eq. 25) on a mesh with boundary, where
    the vertex problem is ill-posed."""
    check_choice("method", method, _METHODS)
    if method == "auto":
        return "vertex" if mesh.is_closed else "face"
    return method


def _operator_name(operator):
    return operator if isinstance(operator, str) else getattr(operator, "__name__", "custom")


# ----------------------------------------------------------------------
# quaternionic post-processing
def _qinner(a, b, weights):
    """Quaternionic inner products sum_i w_i conj(a_i) b_i of (..., n, 4) arrays."""
    return np.einsum("i,...ic->...c", weights, Q.mul(Q.conj(a), b))


def _canonical_rotation(phi, areas):
    """Unit quaternions q (..., 4) of :func:`canonicalize` for (..., m, 4) phi."""
    s = np.einsum("i,...ic->...c", areas, phi)
    size = np.einsum("i,...i->...", areas, Q.norm(phi))
    weak = Q.norm(s) <= 1e-8 * size
    if np.any(weak):
        mag = Q.norm(phi)
        pick = np.argmax(np.round(mag / mag.max(axis=-1, keepdims=True), 10), axis=-1)
        s_alt = np.take_along_axis(phi, pick[..., None, None], axis=-2)[..., 0, :]
        s = np.where(weak[..., None], s_alt, s)
    return Q.conj(s) / Q.norm(s)[..., None]


def canonicalize(phi, areas):
    """Fix the right-multiplication ambiguity phi -> phi q of eigenvectors.

    Each eigenvector is right-multiplied by the unit quaternion
    q = conj(s) / |s| with s = sum_i A_i phi_i, so that its area-weighted sum
    becomes a positive real number (the choice of the paper's proof of
    Thm 5.2, after Liu et al. 2017). This also fixes the sign phi vs -phi.
    Where s vanishes (to 1e-8 of the vector's weighted l1-size, as happens by
    symmetry), the face of largest |phi_i| (lowest index among equals to
    10 digits) takes the role of s.

    Parameters
    ----------
    phi : (..., m, 4) float array
    areas : (m,) float array

    Returns
    -------
    (..., m, 4) float array
    """
    phi = np.asarray(phi, dtype=float)
    return Q.mul(phi, _canonical_rotation(phi, areas)[..., None, :])


def quaternionic_basis(values, vectors, to_face, areas, tol=1e-6):
    """Turn complex eigenpairs (each value twice) into quaternionic ones.

    Within each cluster of equal values (to ``tol`` relative to the largest
    |value|), quaternionic Gram-Schmidt in the face mass gives orthonormal
    quaternion eigenvectors, one per quaternionic multiplicity.

    Parameters
    ----------
    values : (2p,) float array
        Sorted ascending, each quaternionic eigenvalue twice.
    vectors : (N, 2p) complex array
        Complex form of the unknowns (:mod:`dirac.quaternion`).
    to_face : callable
        Maps (N, c) arrays to the complex face values (2m, c); the identity
        where the unknowns live on the faces.
    areas : (m,) float array
        Face (or unknown) areas of the mass inner product.

    Returns
    -------
    values : (p,) float array
    unknowns : (p, N/2, 4) float array
    faces : (p, m, 4) float array

    Raises
    ------
    ConvergenceError
        If a cluster's copies do not span a quaternionic eigenspace.
    """
    x = Q.from_complex(vectors.T)                      # (2p, N/2, 4)
    f = Q.from_complex(to_face(vectors).T)             # (2p, m, 4)
    scale = np.max(np.abs(values)) if values.size else 1.0
    cut = np.flatnonzero(np.diff(values) > tol * max(scale, 1e-300)) + 1
    out_vals, out_x, out_f = [], [], []
    for group in np.split(np.arange(values.size), cut):
        basis_x, basis_f = [], []
        want = group.size // 2
        if want == 0:        # a lone copy at the edge of the computed range
            continue
        for g in group:
            px, pf = x[g], f[g]
            for bx, bf in zip(basis_x, basis_f):
                c = _qinner(bf, pf, areas)
                px = px - Q.mul(bx, c)
                pf = pf - Q.mul(bf, c)
            nrm = np.sqrt(np.sum(areas * np.sum(pf * pf, axis=-1)))
            if nrm > 1e-3 * np.sqrt(np.sum(areas * np.sum(f[g] * f[g], axis=-1))):
                basis_x.append(px / nrm)
                basis_f.append(pf / nrm)
            if len(basis_x) == want:
                break
        if len(basis_x) != want:
            raise ConvergenceError(
                f"eigenvalue {values[group].mean():.6g} has {group.size} complex copies "
                "that do not form a quaternionic eigenspace; the eigensolver's "
                "accuracy is insufficient for this mesh")
        out_vals += [values[group].mean()] * want
        out_x += basis_x
        out_f += basis_f
    return np.array(out_vals), np.array(out_x), np.array(out_f)


def _constant_kernel(prob):
    """Constant spinors, per component, that B = D~ A maps to zero, as the
    extrinsic operator does on closed components: exact lambda = 0
    eigenvectors, on which both sides of Eqs. 25/26 vanish. Returns (2n, q)."""
    labels = prob.labels
    n, c = labels.size, int(labels.max()) + 1
    K = np.zeros((2 * n, 2 * c), dtype=complex)
    for slot in (0, 1):
        K[2 * np.arange(n) + slot, 2 * labels + slot] = 1.0
    scale = abs(prob.B).sum(axis=1).max()
    res = np.linalg.norm(prob.B @ K, axis=0) / np.linalg.norm(K, axis=0)
    return K[:, res <= 1e-10 * scale]


class _Problem:
    """The complex-form matrices shared by Eqs. 25-27 for one mesh:
    D~ = D - diag(rho), the face mass M, and the averaging A (identity for
    the face method), with B = D~ A."""

    def __init__(self, mesh, operator, method, rho, averaging):
        check_mesh(mesh, interior_edges=True)
        method = resolve_method(mesh, method)
        check_choice("averaging", averaging, _AVERAGING)
        rho = _check_rho(mesh, rho)
        # operators advertising domain == "vertex" (e.g. the CPS11 baseline)
        # map vertex quaternions to faces: they are B = D A themselves
        on_vertices = getattr(operator, "domain", "face") == "vertex"
        if on_vertices and method != "vertex":
            raise ValueError(f"operator {_operator_name(operator)!r} acts on vertex "
                             "quaternions: use method='vertex'")
        op = dirac_operator(mesh, operator, form="complex").tocsr()
        P = sp.diags(np.repeat(rho, 2)) if rho is not None else None
        self.mesh, self.method = mesh, method
        self.M = mass_matrix(mesh, form="complex")
        if method == "vertex":
            self.A = averaging_matrix(mesh, form="complex",
                                      covariant=averaging == "covariant")
            if on_vertices:
                if op.shape != self.A.shape:
                    raise ValueError(f"a vertex operator must be face <- vertex, complex "
                                     f"shape {self.A.shape}, got {op.shape}")
                self.B = op if P is None else op - P @ self.A
            else:
                self.B = op @ self.A if P is None else (op - P) @ self.A
            self.B = self.B.tocsr()
            self.N = (self.A.conj().T @ self.M @ self.A).tocsr()
            # N is singular where A is (checkerboard modes of quad meshes);
            # its lumped form is positive definite and regularises safely
            self.N_lumped = sp.diags(np.asarray(abs(self.N).sum(axis=1)).ravel()).tocsr()
            self.labels = mesh.vertex_components
            self.points = mesh.vertices
        else:
            self.A = sp.identity(2 * mesh.n_faces, format="csr")
            self.B = (op if P is None else op - P).tocsr()
            self.N = self.N_lumped = self.M.tocsr()
            self.labels = mesh.face_components
            self.points = mesh.face_centroids

    def quaternions(self, X):
        """Unknown and face quaternions of complex-form columns X."""
        return Q.from_complex(X.T), Q.from_complex((self.A @ X).T)


def spectrum(mesh, k, operator="intrinsic", method="vertex", rho=None,
             averaging="plain"):
    """The k eigenvalues of smallest magnitude of a Dirac operator.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Number of quaternionic eigenpairs (each eigenvalue counted once per
        quaternionic multiplicity).
    operator : {"intrinsic", "extrinsic"} or callable
        ``dirac.intrinsic_dirac`` (Eq. 19), ``dirac.extrinsic_dirac``
        (Eq. 13), or any callable ``f(mesh, form)`` returning a quaternionic
        Hermitian |F| x |F| operator in the given form. A callable with the
        attribute ``domain = "vertex"`` returns instead a face <- vertex
        operator B that takes the place of D A (e.g.
        ``dirac.baselines.cps11_intrinsic``); it needs ``method="vertex"``.
    method : {"vertex", "face", "auto"}
        ``"auto"``: "vertex" on closed meshes, "face" on meshes with
        boundary. ``"vertex"`` (default): the signed problem of Eq. 26 on vertex
        quaternions averaged to faces; smooth eigenfunctions on closed
        meshes. ``"face"``: Eq. 25, ``D phi = lambda M phi`` on faces. On
        closed meshes the face problem has spurious, non-smooth near-zero
        modes (+-0.21 on ``icosphere(4)``, whose true first eigenvalue is 1);
        use it on open meshes: there the vertex problem has no boundary
        condition, D A acquires a kernel of discrete holomorphic spinors on
        which both sides of Eq. 26 vanish (they are left out, and an
        :class:`IllPosedWarning` is issued), and its remaining eigenvalues
        change under isometric folding, while the face problem keeps the
        isometry invariance exactly (SPEC.md, "Open meshes").
    rho : (m,) float array, optional
        Integrated curvature (units of length): ``D~ = D - diag(rho)``.
    averaging : {"plain", "covariant"}
        Vertex-to-face averaging for ``method="vertex"``
        (:func:`dirac.averaging_matrix`): plain (the paper's text) or
        covariant (the authors' code; needed on thin tubes such as the
        figure-eight torus, where plain averaging mixes frames that differ
        by large rotations).

    Returns
    -------
    Spectrum

    Raises
    ------
    ValueError
        For k out of range, unknown names, rho of the wrong shape.
    ConvergenceError
        If the eigensolver does not converge.

    Notes
    -----
    Solver: quaternionic block Lanczos (:mod:`dirac.eigensolver`) on the
    complex form, with a sparse LU ordered by nested dissection of the
    mesh. It iterates on ``(A^T D~ M^-1 D~ A)^-1 (A^T D~ A)`` (A = I for
    the face problem), whose eigenvalues of largest magnitude are the
    reciprocals of the wanted ones; only a positive definite matrix is
    factorised.
    On closed components the extrinsic operator maps constant spinors to
    exactly zero, so both sides vanish on them; they are found explicitly
    and reported as lambda = 0.
    """
    prob = _Problem(mesh, operator, method, rho, averaging)
    method = prob.method
    if method == "vertex" and not mesh.is_closed:
        warnings.warn(
            "the vertex-averaged problem (Eq. 26) is ill-posed on a mesh with "
            "boundary: without a boundary condition D A has a kernel of discrete "
            "holomorphic spinors, on which both sides vanish, and the remaining "
            "eigenvalues lose the invariance under isometries; use method='face'",
            IllPosedWarning, stacklevel=2)
    n_unknowns = prob.A.shape[1] // 2
    if (isinstance(k, bool) or not isinstance(k, (int, np.integer))
            or not 1 <= k <= n_unknowns // 2):
        raise ValueError(f"k must be an integer in [1, {n_unknowns // 2}] for this mesh "
                         f"({n_unknowns} {method} quaternions), got {k!r}")
    k = int(k)
    areas = mesh.face_areas
    # Eq. 26, and Eq. 25 as its case A = I (then it reads D M^-1 D phi =
    # lambda D phi): iterate on the positive definite left-hand side.
    L = (prob.B.conj().T @ sp.diags(1.0 / prob.M.diagonal()) @ prob.B).tocsr()
    R = prob.A.conj().T @ prob.B
    R = (0.5 * (R + R.conj().T)).tocsr()
    # L is singular on exact kernels of B (found below): regularise far below
    # any eigenvalue of interest.
    delta = 1e-14 * L.diagonal().real.sum() / prob.N.diagonal().real.sum()
    kernel = _constant_kernel(prob)
    need = k - kernel.shape[1] // 2
    Lreg = (L + delta * prob.N_lumped).tocsr()
    lam, X = np.zeros(0), np.zeros((L.shape[0], 0), dtype=complex)
    nev = need + 2       # a margin, so that no cluster is cut at the boundary
    while need > 0:
        mu, X = eigenpairs(R, Lreg, min(nev, L.shape[0] // 2 - 1),
                           f"the {method} problem (Eq. {26 if method == 'vertex' else 25})",
                           prob.points)
        # drop vectors whose face values vanish (A x ~ 0, e.g. the
        # checkerboard modes of quad meshes): both sides of Eq. 26 vanish
        # there and their "eigenvalues" only reflect the regularisation
        face_part = np.real(np.sum(X.conj() * (prob.N @ X), axis=0))
        full = np.real(np.sum(X.conj() * (prob.N_lumped @ X), axis=0))
        good = face_part > 0.05 * full
        if good.sum() >= 2 * need or nev >= L.shape[0] // 2 - 1:
            X = X[:, good]
            if kernel.shape[1]:          # keep the refinement off the kernel
                BK = prob.N_lumped @ kernel
                X = X - kernel @ np.linalg.solve(kernel.conj().T @ BK, BK.conj().T @ X)
            # Rayleigh-Ritz on the J-closure of span(X): exact Kramers pairs
            # whatever the accuracy of X (the dense solver's copies differ by
            # up to 1e-5 on ill-conditioned pencils); on faces, with D itself,
            # which undoes the squared condition number of D M^-1 D and
            # restores the small eigenvalues
            Z = np.concatenate([X, J(X)], axis=1)
            if method == "face":
                lam, X = rayleigh_ritz(prob.B, prob.M, Z)
            else:
                mu, X = rayleigh_ritz(R, Lreg, Z)
                lam = 1.0 / mu
            break
        nev += need + (~good).sum() // 2
    lam = np.concatenate([np.zeros(kernel.shape[1]), lam])
    X = np.concatenate([kernel, X], axis=1)
    order = np.argsort(lam, kind="stable")
    values, x, f = quaternionic_basis(lam[order], X[:, order], prob.A.__matmul__, areas)
    if values.size < k:
        raise ConvergenceError(
            f"only {values.size} of {k} quaternionic eigenpairs could be resolved "
            f"for this mesh ({n_unknowns} {method} quaternions); try a smaller k "
            "or the other method")
    keep = np.argsort(np.abs(values), kind="stable")[:k]
    keep = keep[np.argsort(values[keep], kind="stable")]
    values, x, f = values[keep], x[keep], f[keep]
    q = _canonical_rotation(f, areas)[:, None, :]
    return Spectrum(values=values, phi=Q.mul(f, q),
                    vertex_phi=Q.mul(x, q) if method == "vertex" else None,
                    operator=_operator_name(operator), method=method,
                    averaging=averaging if method == "vertex" else None)


def solve_spin(mesh, rho, operator="intrinsic", method="vertex", averaging="plain"):
    """Solve the Dirac equation ``D phi = rho phi`` in the least-squares
    sense of Eq. 27 (the building block of spin transformations, Eq. 24).

    Finds the smallest sigma >= 0 of ``A^T D~^* D~ A phi = sigma A^T M A phi``
    with ``D~ = D - diag(rho)`` (A = identity for ``method="face"``).

    Parameters
    ----------
    mesh : Mesh
    rho : (m,) float array or None
        Integrated curvature per face (units of length); None for the
        operator itself.
    operator : {"intrinsic", "extrinsic"} or callable
    method : {"vertex", "face", "auto"}
        As in :func:`spectrum`; use "face" on open meshes.
    averaging : {"plain", "covariant"}

    Returns
    -------
    SpinSolution
    """
    prob = _Problem(mesh, operator, method, rho, averaging)
    method = prob.method
    areas = mesh.face_areas
    L = (prob.B.conj().T @ prob.B).tocsr()
    delta = 1e-8 * L.diagonal().real.sum() / prob.N.diagonal().real.sum()
    sig, X = eigenpairs(L, prob.N, 1, "the singular problem (Eq. 27)", prob.points,
                        sigma=-delta, definite_shift=True, regulariser=prob.N_lumped)
    x = X[:, np.argmin(sig)][:, None]
    phi_x, phi_f = prob.quaternions(x)
    nrm = np.sqrt(np.sum(areas * np.sum(phi_f[0] ** 2, axis=-1)))
    q = _canonical_rotation(phi_f[0], areas)
    r = prob.B @ x[:, 0] / nrm
    residual = np.sqrt(np.sum(np.abs(r) ** 2 / prob.M.diagonal()))
    return SpinSolution(phi=Q.mul(phi_f[0] / nrm, q),
                        vertex_phi=Q.mul(phi_x[0] / nrm, q) if method == "vertex" else None,
                        sigma=float(max(sig.min(), 0.0)), residual=float(residual))
