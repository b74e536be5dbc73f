"""The paper's three eigenproblems (Sec. 4.3), quaternion-aware and sparse.

* ``method="face"``: Eq. 25, ``D phi = lambda M phi`` on face quaternions.
* ``method="vertex"``: Eq. 26, the signed problem on vertex quaternions phi
  averaged to faces by A: ``A^T D~ M^-1 D~ A phi = lambda A^T D~ A phi``.
* :meth:`DiracProblem.solve_spin`: Eq. 27, the smallest sigma of
  ``A^T D~ D~ A phi = sigma A^T M A phi``, with ``D~ = D - diag(rho)``.

A :class:`DiracProblem` holds the matrices of one operator on one mesh and
the factorisations it has made, so that several spectra, several solves
and several paintings factorise (or order) each matrix once;
:func:`spectrum`, :func:`solve_spin` and :func:`dirac.paint_curvature` are
its one-off forms.

Everything is solved in the complex form of :mod:`dirac.quaternion`
(each quaternionic eigenvalue appears twice instead of four times in the real
form), with sparse LU factorisations ordered by nested dissection of the
*vertex* (or face) graph (:mod:`dirac.ordering`), expanded to the 2x2 blocks,
and the quaternionic block Lanczos of :mod:`dirac.eigensolver`.
Returned values are listed once per quaternionic multiplicity and returned
eigenvectors are quaternionic-orthonormal within each eigenspace and
canonicalised against the right-multiplication ambiguity phi -> phi q
(:func:`canonicalize`). Eigenvectors are indexed first: ``phi[p]`` is the
p-th eigenfunction, shape (m, 4).
"""

import warnings
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from tqdm.auto import tqdm

from . import quaternion as Q
from .checks import (
    check_choice,
    check_mesh,
    check_rho,
    check_spin_operator,
    outside_stacklevel,
)
from .eigensolver import ConvergenceError, dense_route, eigenpairs, rayleigh_ritz
from .linalg import FactorCache
from .operators import averaging_matrix, dirac_operator, intrinsic_dirac, mass_matrix
from .spin import _transform as _spin_transform

__all__ = ["DiracProblem", "Spectrum", "SpinSolution", "spectrum", "solve_spin",
           "canonicalize", "quaternionic_basis", "eigenspaces", "smallest_magnitude",
           "resolve_method",
           "resolve_averaging",
           "IllPosedWarning"]

METHODS = ("auto", "vertex", "face")
DENSE_MAX = 6000
"""Complex unknowns up to which a spectrum asking for a large share of the
eigenpairs (a quarter or more) is solved densely (LAPACK) instead of
iteratively."""
KEEP_FACTOR_BYTES = 512 * 2**20
"""Factors estimated above this size (bytes; icosphere(6): 0.9 GiB) are not
kept for the next call on a :class:`DiracProblem`."""
AVERAGING = ("auto", "covariant", "plain")
ILL_POSED = ("warn", "ignore", "raise")


class IllPosedWarning(UserWarning):
    """The vertex-averaged problem was asked for on a mesh with boundary."""


TIE_TOLERANCE = 1e-6
"""Eigenvalues whose magnitudes differ by less than this times the largest
magnitude computed tie (as in :func:`eigenspaces`): far above the solver's
relative accuracy (1e-10 and better), far below the gaps of a spectrum."""


def smallest_magnitude(values, k, tol=TIE_TOLERANCE):
    """Indices of the k values of smallest magnitude, in ascending order of value.

    Where k cuts through a tie, magnitudes within ``tol`` times the largest
    one (a +-lambda pair, or an eigenspace), the positive values are taken
    first: the choice depends on no rounding, so it is the same at any
    scale, with any BLAS, in any thread. Within a tie of equal signs the
    order of the basis is kept.

    Parameters
    ----------
    values : (p,) float array
    k : int, at most p

    Returns
    -------
    (k,) int array
    """
    values = np.asarray(values, dtype=float)
    order = np.argsort(np.abs(values), kind="stable")
    magnitude = np.abs(values[order])
    scale = max(magnitude[-1], 1e-300) if magnitude.size else 1.0
    tie = np.concatenate([[0], np.cumsum(np.diff(magnitude) > tol * scale)])
    order = order[np.lexsort((values[order] <= 0, tie))]     # in a tie, positives first
    keep = order[:k]
    return keep[np.argsort(values[keep], kind="stable")]


def _squared_norms(N, X, chunk=16):
    """``x^H N x`` for the columns x of X, a few columns at a time (their
    temporaries, not X's size: the peak memory of large spectra)."""
    return np.concatenate([np.real(np.sum(X[:, j:j + chunk].conj() * (N @ X[:, j:j + chunk]),
                                          axis=0)) for j in range(0, X.shape[1], chunk)]
                          or [np.zeros(0)])


def eigenspaces(values, tol=1e-6):
    """Index groups of equal eigenvalues (the eigenspaces) of sorted values.

    Neighbours closer than ``tol`` times the largest |value| share a group.

    Parameters
    ----------
    values : (k,) float array, ascending
    tol : float

    Returns
    -------
    list of int arrays, in order, together covering ``range(k)``.
    """
    values = np.asarray(values, dtype=float)
    scale = np.max(np.abs(values)) if values.size else 1.0
    cut = np.flatnonzero(np.diff(values) > tol * max(scale, 1e-300)) + 1
    return np.split(np.arange(values.size), cut)


@dataclass(frozen=True, repr=False)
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
        ``method`` as solved ("auto" resolved); ``averaging`` None for the
        face problem.
    """

    values: np.ndarray
    phi: np.ndarray
    vertex_phi: np.ndarray | None
    operator: str
    method: str
    averaging: str | None

    def __len__(self):
        return self.values.size

    def __repr__(self):
        setting = f"method {self.method}" + (f", {self.averaging} averaging"
                                             if self.averaging else "")
        values = np.array2string(self.values, precision=4, threshold=8, edgeitems=3,
                                 separator=", ")
        return (f"Spectrum({self.values.size} eigenpairs of the {self.operator} operator, "
                f"{setting}, {self.phi.shape[1]} faces; values {values})")

    def select(self, which):
        """The eigenpairs picked by ``which``.

        Parameters
        ----------
        which : (k,) bool array, int array or slice
            E.g. ``s.select(s.values > 0)`` (the positive part) or
            ``s.select(slice(0, 4))``.

        Returns
        -------
        Spectrum
        """
        try:
            index = np.arange(self.values.size)[which]
        except (IndexError, TypeError):
            index = None
        if index is None or index.ndim != 1:
            raise ValueError(f"which must select a 1-d set of the {self.values.size} "
                             f"eigenpairs (a mask, indices or a slice), got {which!r}")
        return replace(self, values=self.values[index], phi=self.phi[index],
                       vertex_phi=None if self.vertex_phi is None else self.vertex_phi[index])

    def eigenspaces(self, tol=1e-6):
        """Index groups of equal eigenvalues, see :func:`eigenspaces`.

        Returns
        -------
        list of int arrays
        """
        return eigenspaces(self.values, tol)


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
def resolve_method(mesh, method):
    """``method``, with ``"auto"`` resolved: the vertex problem (Eq. 26) on a
    closed mesh, the face problem (Eq. 25) on a mesh with boundary, where
    the vertex problem is ill-posed."""
    check_choice("method", method, METHODS)
    if method == "auto":
        return "vertex" if mesh.is_closed else "face"
    return method


def resolve_averaging(operator, averaging):
    """``averaging``, with ``"auto"`` resolved: covariant for the intrinsic
    operator (Eq. 19), plain for the others (see :class:`DiracProblem`)."""
    check_choice("averaging", averaging, AVERAGING)
    if averaging == "auto":
        intrinsic = operator == "intrinsic" or operator is intrinsic_dirac
        return "covariant" if intrinsic else "plain"
    return averaging


def _operator_name(operator):
    return operator if isinstance(operator, str) else getattr(operator, "__name__", "custom")


# ----------------------------------------------------------------------
# quaternionic post-processing
def _qinner(a, b, weights):
    """Quaternionic inner products sum_i w_i conj(a_i) b_i of (..., n, 4) arrays."""
    return np.einsum("i,...ic->...c", weights, Q.mul(Q.conj(a), b))


_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def _generic_weights(m):
    """Weights 1/2 + frac((i + 1) g), g = (sqrt 5 - 1) / 2, of the m faces
    (a Weyl sequence: spread over [1/2, 3/2), shared by no symmetry of a
    mesh, and the same on every CPU, IEEE products being exactly rounded)."""
    return 0.5 + np.mod(np.arange(1, m + 1) * _GOLDEN, 1.0)


def _canonical_rotation(phi, areas):
    """Unit quaternions q (..., 4) of :func:`canonicalize` for (..., m, 4) phi."""
    s = np.einsum("i,...ic->...c", areas, phi)
    size = np.einsum("i,...i->...", areas, Q.norm(phi))
    weak = Q.norm(s) <= 1e-8 * size
    if np.any(weak):
        s_alt = np.einsum("i,...ic->...c", areas * _generic_weights(phi.shape[-2]), phi)
        s = np.where(weak[..., None], s_alt, s)
    norm = Q.norm(s)
    return np.where(norm[..., None] > 0, Q.conj(s) / np.where(norm > 0, norm, 1.0)[..., None],
                    [1.0, 0.0, 0.0, 0.0])


def canonicalize(phi, areas):
    """Fix the right-multiplication ambiguity phi -> phi q of eigenvectors.

    Each eigenvector is right-multiplied by the unit quaternion
    q = conj(s) / |s| with s = sum_i A_i phi_i, so that its area-weighted sum
    becomes a positive real number (the choice of the paper's proof of
    Thm 5.2, after Liu et al. 2017). This also fixes the sign phi vs -phi.
    Where s vanishes (to 1e-8 of the vector's weighted l1-size, as happens by
    symmetry), s = sum_i A_i w_i phi_i takes its place, with fixed generic
    weights w_i = 1/2 + frac((i + 1) g) of the faces by index (g the golden
    ratio less one): a choice that no symmetry can cancel, and that moves by
    about the error of phi over |s| (icosphere(3), lambda = -1: SuperLU and
    PARDISO agree to 6e-11). The face of largest |phi_i| took this role
    before, but symmetric meshes have many such faces, equal to rounding, and
    which one won differed between two factorisations of one matrix.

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

    Within each cluster of equal values (:func:`eigenspaces` with ``tol``),
    quaternionic Gram-Schmidt in the face mass gives orthonormal quaternion
    eigenvectors, one per quaternionic multiplicity.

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
    def copy(g):
        """Copy g as quaternions, on the unknowns (N/2, 4) and on the faces
        (m, 4): one at a time, since Gram-Schmidt keeps about half of them
        (all at once, they doubled the peak memory of large spectra)."""
        return (Q.from_complex(vectors[:, g]),
                Q.from_complex(to_face(vectors[:, g:g + 1])[:, 0]))

    out_vals, out_x, out_f = [], [], []
    for group in eigenspaces(values, tol):
        basis_x, basis_f = [], []
        want = group.size // 2
        if want == 0:        # a lone copy at the edge of the computed range
            continue
        for g in group:
            px, pf = copy(g)
            before = np.sqrt(np.sum(areas * np.sum(pf * pf, axis=-1)))
            for bx, bf in zip(basis_x, basis_f):
                c = _qinner(bf, pf, areas)
                px = px - Q.mul(bx, c)
                pf = pf - Q.mul(bf, c)
            nrm = np.sqrt(np.sum(areas * np.sum(pf * pf, axis=-1)))
            if nrm > 1e-3 * before:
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


# ----------------------------------------------------------------------
# the problems
class DiracProblem:
    """A Dirac operator on a mesh, set up once for several solves.

    Holds the complex forms of the operator D, the face mass M and the
    vertex-to-face averaging A (the identity for the face problem), and the
    orderings and factorisations of the solves made so far: a second
    :meth:`spectrum` of the same matrices reuses the factorisation, and
    :meth:`solve_spin` or :meth:`paint` with another rho reuse the ordering
    (the sparsity pattern does not change with rho). In the spirit of
    potpourri3d's solver objects; :func:`spectrum`, :func:`solve_spin` and
    :func:`dirac.paint_curvature` are the one-off forms.

    Parameters
    ----------
    mesh : Mesh
    operator : {"intrinsic", "extrinsic"} or callable
        ``dirac.intrinsic_dirac`` (Eq. 19), ``dirac.extrinsic_dirac``
        (Eq. 13), or any callable ``f(mesh, form)`` returning a quaternionic
        Hermitian |F| x |F| operator in the given form. A callable with the
        attribute ``domain = "vertex"`` returns instead a face <- vertex
        operator B that takes the place of D A (e.g.
        ``dirac.baselines.cps11_intrinsic``); it needs ``method="vertex"``.
    method : {"auto", "vertex", "face"}
        ``"vertex"``: the signed problem of Eq. 26 on vertex quaternions
        averaged to faces; smooth eigenfunctions on closed meshes.
        ``"face"``: Eq. 25, ``D phi = lambda M phi`` on faces. ``"auto"``
        (default): vertex on closed meshes, face on meshes with boundary.
        On closed meshes the face problem has spurious, non-smooth
        near-zero modes (fermion doubling); on a mesh with boundary the
        vertex problem has no boundary condition: D A acquires a kernel of
        discrete holomorphic spinors on which both sides of Eq. 26 vanish
        (they are left out) and the remaining eigenvalues change under
        isometric folding, while the face problem keeps the isometry
        invariance exactly (docs/conventions.md, "Open meshes").
    averaging : {"auto", "covariant", "plain"}
        Vertex-to-face averaging of the vertex problem
        (:func:`dirac.averaging_matrix`): covariant (the authors' released
        code: each corner value is rotated into the face's frame before it
        is averaged) or plain (the paper's text). "auto" (default) takes
        covariant for the intrinsic operator, whose spinors live in the
        faces' frames: plain averaging mixes frames that differ by large
        rotations, which breaks the figure-eight torus (Fig. 5), random
        sphere meshings (Fig. 4) and the monotone fairing of Thm 5.1
        (Fig. 15). It takes plain for every other operator: the extrinsic
        operator's spinors live in the ambient frame, and covariant
        averaging would turn the constant spinor (the identity, Eq. 15)
        into a non-constant one and lose the rigid-motion kernel.
    ill_posed : {"warn", "ignore", "raise"}
        What to do when the vertex problem is asked for on a mesh with
        boundary: an :class:`IllPosedWarning` (default), nothing (for
        those who want that problem on purpose), or a ValueError.

    Raises
    ------
    TypeError, ValueError
        For a mesh that is not a :class:`dirac.Mesh`, unknown names, a vertex
        operator with the face method.
    """

    def __init__(self, mesh, *, operator="intrinsic", method="auto", averaging="auto",
                 ill_posed="warn"):
        check_mesh(mesh, interior_edges=True)
        method = resolve_method(mesh, method)
        averaging = resolve_averaging(operator, averaging)
        check_choice("ill_posed", ill_posed, ILL_POSED)
        # operators advertising domain == "vertex" (e.g. the CPS11 baseline)
        # map vertex quaternions to faces: they are B = D A themselves
        self._on_vertices = getattr(operator, "domain", "face") == "vertex"
        if self._on_vertices and method != "vertex":
            raise ValueError(f"operator {_operator_name(operator)!r} acts on vertex "
                             "quaternions: use method='vertex'")
        if method == "vertex" and not mesh.is_closed and ill_posed != "ignore":
            message = ("the vertex-averaged problem (Eq. 26) is ill-posed on a mesh with "
                       "boundary: without a boundary condition D A has a kernel of discrete "
                       "holomorphic spinors, on which both sides vanish, and the remaining "
                       "eigenvalues lose the invariance under isometries; use method='face' "
                       "(or ill_posed='ignore' to ask for it on purpose)")
            if ill_posed == "raise":
                raise ValueError(message)
            warnings.warn(message, IllPosedWarning, stacklevel=outside_stacklevel())
        self.mesh, self.operator, self.method = mesh, operator, method
        self.averaging = averaging if method == "vertex" else None
        self._D = dirac_operator(mesh, operator, form="complex").tocsr()
        self._M = mass_matrix(mesh, form="complex")
        if method == "vertex":
            self._A = averaging_matrix(mesh, form="complex",
                                       covariant=averaging == "covariant")
            if self._on_vertices and self._D.shape != self._A.shape:
                raise ValueError(f"a vertex operator must be face <- vertex, complex "
                                 f"shape {self._A.shape}, got {self._D.shape}")
            self._N = (self._A.conj().T @ self._M @ self._A).tocsr()
            # N is singular where A is (checkerboard modes of quad meshes);
            # its lumped form is positive definite and regularises safely
            self._N_lumped = sp.diags(np.asarray(abs(self._N).sum(axis=1)).ravel()).tocsr()
            self._labels = mesh.vertex_components
        else:
            self._A = sp.identity(2 * mesh.n_faces, format="csr")
            self._N = self._N_lumped = self._M.tocsr()
            self._labels = mesh.face_components
        self._cache = FactorCache()

    def __repr__(self):
        setting = f"method {self.method}" + (f", {self.averaging} averaging"
                                             if self.averaging else "")
        return f"DiracProblem({_operator_name(self.operator)} operator, {setting}, {self.mesh!r})"

    @property
    def n_unknowns(self):
        """Quaternionic unknowns: vertices (vertex problem) or faces (face problem)."""
        return self._A.shape[1] // 2

    @property
    def max_k(self):
        """The largest k :meth:`spectrum` accepts: half the unknowns where the
        dense route can take over (up to ``DENSE_MAX`` complex unknowns), an
        eighth of them beyond, where the iterative solver's basis would
        otherwise grow to the size of the whole space."""
        n = self.n_unknowns
        return n // 2 if 2 * n <= DENSE_MAX else n // 8

    # ------------------------------------------------------------------
    def _check_rho(self, rho):
        if rho is None:
            return None
        return check_rho(self.mesh, rho)

    def _B(self, rho):
        """B = D~ A with D~ = D - diag(rho) (complex form, CSR)."""
        op, A = self._D, self._A
        P = sp.diags(np.repeat(rho, 2)) if rho is not None else None
        if self.method == "face":
            return (op if P is None else op - P).tocsr()
        if self._on_vertices:
            B = op if P is None else op - P @ A
        else:
            B = op @ A if P is None else (op - P) @ A
        return B.tocsr()

    def _constant_kernel(self, B):
        """Constant spinors, per component, that B = D~ A maps to zero, as the
        extrinsic operator does on closed components: exact lambda = 0
        eigenvectors, on which both sides of Eqs. 25/26 vanish. Returns (2n, q)."""
        labels = self._labels
        n, c = labels.size, int(labels.max()) + 1
        K = np.zeros((2 * n, 2 * c), dtype=complex)
        for slot in (0, 1):
            K[2 * np.arange(n) + slot, 2 * labels + slot] = 1.0
        scale = abs(B).sum(axis=1).max()
        res = np.linalg.norm(B @ K, axis=0) / np.linalg.norm(K, axis=0)
        return K[:, res <= 1e-10 * scale]

    def _face_kernel(self, L, kernel):
        """Complex columns (2m, c) spanning the kernel of D~ on faces, other
        than the constant ``kernel``: the eigenvectors x of ``L x = s M x``
        (L = D~ M^-1 D~, so s = lambda^2) with s below ``1e-12`` times the
        mean of ``L_ii / M_ii`` (the scale of the largest s), searched for in
        growing batches by shift-invert about 1e-10 times that mean. Small
        genuine eigenvalues may come along: the Rayleigh-Ritz step that
        follows gives them their values."""
        scale = L.diagonal().real.sum() / self._M.diagonal().real.sum()
        shift = 1e-10 * scale
        batch, limit = 2, L.shape[0] // 2 - 1
        while True:
            batch = min(batch, limit)
            s, Y = eigenpairs(L, self._M, batch, "the kernel of the face problem",
                              sigma=-shift, definite_shift=True, cache=self._cache)
            Y = Y[:, s <= 1e-12 * scale]
            if Y.shape[1] < 2 * batch or batch == limit:
                break
            batch *= 2
        if kernel.shape[1] and Y.shape[1]:
            BK = self._N_lumped @ kernel
            rest = Y - kernel @ np.linalg.solve(kernel.conj().T @ BK, BK.conj().T @ Y)
            kept = np.linalg.norm(rest, axis=0) > 1e-3 * np.linalg.norm(Y, axis=0)
            Y = rest[:, kept]
        return Y

    def quaternions(self, X):
        """Unknown and face quaternions of complex-form columns X."""
        return Q.from_complex(X.T), Q.from_complex((self._A @ X).T)

    # ------------------------------------------------------------------
    def spectrum(self, k, *, rho=None, progress=False):
        """The k eigenvalues of smallest magnitude (Eq. 26 or Eq. 25).

        Parameters
        ----------
        k : int
            Number of quaternionic eigenpairs (each eigenvalue counted once per
            quaternionic multiplicity).
        rho : (m,) float array, optional
            Integrated curvature (units of length): ``D~ = D - diag(rho)``.
        progress : bool
            Show a tqdm bar of the converged eigenpairs while the eigensolver
            runs (the long part on large meshes).

        Returns
        -------
        Spectrum

        Raises
        ------
        ValueError
            For k out of range, rho of the wrong shape.
        ConvergenceError
            If the eigensolver does not converge.

        Notes
        -----
        Solver: quaternionic block Lanczos (:mod:`dirac.eigensolver`) on the
        complex form, with a sparse LU ordered by nested dissection of the
        mesh. It iterates on ``(A^T D~ M^-1 D~ A)^-1 (A^T D~ A)`` (A = I for
        the face problem), whose eigenvalues of largest magnitude are the
        reciprocals of the wanted ones; only a positive definite matrix is
        factorised. On closed components the extrinsic operator maps constant
        spinors to exactly zero, so both sides vanish on them; they are found
        explicitly and reported as lambda = 0.

        Where k cuts through a tie of magnitudes (a +-lambda pair, or an
        eigenspace), the positive eigenvalues are taken first, decided by a
        relative tolerance (:func:`smallest_magnitude`), so that the choice is
        the same at any scale and in any thread.
        """
        rho = self._check_rho(rho)
        method, mesh = self.method, self.mesh
        n_unknowns = self.n_unknowns
        if (isinstance(k, bool) or not isinstance(k, (int, np.integer))
                or not 1 <= k <= self.max_k):
            raise ValueError(f"k must be an integer in [1, {self.max_k}] for this mesh "
                             f"({n_unknowns} {method} quaternions), got {k!r}")
        k = int(k)
        areas = mesh.face_areas
        B = self._B(rho)
        # Eq. 26, and Eq. 25 as its case A = I (then it reads D M^-1 D phi =
        # lambda D phi): iterate on the positive definite left-hand side.
        L = (B.conj().T @ sp.diags(1.0 / self._M.diagonal()) @ B).tocsr()
        R = self._A.conj().T @ B
        R = (0.5 * (R + R.conj().T)).tocsr()
        # L is singular on exact kernels of B (found below): regularise far below
        # any eigenvalue of interest.
        delta = 1e-14 * L.diagonal().real.sum() / self._N.diagonal().real.sum()
        kernel = self._constant_kernel(B)
        Lreg = (L + delta * self._N_lumped).tocsr()
        # on faces, the kernel of D~ is a lambda = 0 eigenspace of Eq. 25 that
        # the iteration on (R, L) cannot see (R vanishes there too): found
        # apart and added to the subspace of the final Rayleigh-Ritz step
        harmonic = self._face_kernel(L, kernel) if method == "face" else kernel[:, :0]
        size = L.shape[0]
        del L                   # Lreg is the pencil's matrix from here on,
        if method == "vertex":  # and B is needed again only on faces
            B = None
        need = k - kernel.shape[1] // 2
        X = np.zeros((size, 0), dtype=complex)
        count = need + 2       # a margin, so that no cluster is cut at the boundary
        bar = tqdm(total=need, desc="eigenpairs", unit="pair", disable=not progress or need <= 0,
                   leave=False)

        def report(converged, wanted):
            if bar.total != wanted:
                bar.total = wanted
                bar.refresh()          # shown now, not at tqdm's next interval
            bar.update(max(min(converged, wanted) - bar.n, 0))

        while need > 0:
            count = min(count, size // 2 - 1)
            dense = 8 * count >= size and size <= DENSE_MAX
            mu, X = eigenpairs(R, Lreg, count,
                               f"the {method} problem (Eq. {26 if method == 'vertex' else 25})",
                               cache=self._cache, progress=report, dense=dense)
            # drop vectors whose face values vanish (A x ~ 0, e.g. the
            # checkerboard modes of quad meshes): both sides of Eq. 26 vanish
            # there and their "eigenvalues" only reflect the regularisation
            good = _squared_norms(self._N, X) > 0.05 * _squared_norms(self._N_lumped, X)
            if good.sum() >= 2 * need or count >= size // 2 - 1:
                X = X if good.all() else X[:, good]
                break
            count += need + (~good).sum() // 2
        bar.close()
        # a large factor gives its memory to what follows (a later call on
        # this problem then refactorises, in the remembered order)
        self._cache.release(larger_than=KEEP_FACTOR_BYTES)
        if harmonic.shape[1]:
            X = np.concatenate([X, harmonic], axis=1)
        lam = np.zeros(0)
        if X.shape[1]:
            if kernel.shape[1]:          # keep the refinement off the kernel
                BK = self._N_lumped @ kernel
                X = X - kernel @ np.linalg.solve(kernel.conj().T @ BK, BK.conj().T @ X)
            # Rayleigh-Ritz on the J-closure of span(X): on faces with D itself,
            # which undoes the squared condition number of D M^-1 D and
            # restores the small eigenvalues; on vertices after the dense
            # solver, whose copies of an eigenvalue differ by up to 1e-5 on
            # ill-conditioned pencils (the Lanczos's span is J-closed already,
            # and its Ritz values are those of this step)
            if method == "face":
                lam, X = rayleigh_ritz(B, self._M, X, j_closure=True)
            else:
                if dense_route(size, dense):
                    mu, X = rayleigh_ritz(R, Lreg, X, j_closure=True)
                else:
                    mu = mu[good]
                lam = 1.0 / mu
        lam = np.concatenate([np.zeros(kernel.shape[1]), lam])
        if kernel.shape[1]:
            X = np.concatenate([kernel, X], axis=1)
        order = np.argsort(lam, kind="stable")
        X = X[:, order]         # a copy: the Lanczos basis it was a view of goes
        values, x, f = quaternionic_basis(lam[order], X, self._A.__matmul__, areas)
        del X
        if values.size < k:
            raise ConvergenceError(
                f"only {values.size} of {k} quaternionic eigenpairs could be resolved "
                f"for this mesh ({n_unknowns} {method} quaternions); try a smaller k "
                "or the other method", values=values, vectors=f)
        keep = smallest_magnitude(values, k)
        values, x, f = values[keep], x[keep], f[keep]
        q = _canonical_rotation(f, areas)[:, None, :]
        return Spectrum(values=values, phi=Q.mul(f, q),
                        vertex_phi=Q.mul(x, q) if method == "vertex" else None,
                        operator=_operator_name(self.operator), method=method,
                        averaging=self.averaging)

    def solve_spin(self, rho=None):
        """Solve the Dirac equation ``D phi = rho phi`` in the least-squares
        sense of Eq. 27 (the building block of spin transformations, Eq. 24).

        Finds the smallest sigma >= 0 of ``A^T D~^* D~ A phi = sigma A^T M A phi``
        with ``D~ = D - diag(rho)`` (A = identity for the face problem).

        Parameters
        ----------
        rho : (m,) float array or None
            Integrated curvature per face (units of length); None for the
            operator itself.

        Returns
        -------
        SpinSolution
        """
        rho = self._check_rho(rho)
        areas = self.mesh.face_areas
        B = self._B(rho)
        L = (B.conj().T @ B).tocsr()
        delta = 1e-8 * L.diagonal().real.sum() / self._N.diagonal().real.sum()
        sig, X = eigenpairs(L, self._N, 1, "the singular problem (Eq. 27)", sigma=-delta,
                            definite_shift=True, regulariser=self._N_lumped,
                            cache=self._cache)
        x = X[:, np.argmin(sig)][:, None]
        phi_x, phi_f = self.quaternions(x)
        nrm = np.sqrt(np.sum(areas * np.sum(phi_f[0] ** 2, axis=-1)))
        q = _canonical_rotation(phi_f[0], areas)
        r = B @ x[:, 0] / nrm
        residual = np.sqrt(np.sum(np.abs(r) ** 2 / self._M.diagonal()))
        return SpinSolution(phi=Q.mul(phi_f[0] / nrm, q),
                            vertex_phi=Q.mul(phi_x[0] / nrm, q) if self.method == "vertex"
                            else None,
                            sigma=float(max(sig.min(), 0.0)), residual=float(residual))

    def paint(self, rho):
        """Spin transformation with prescribed curvature rho (Figs. 7, 10).

        :meth:`solve_spin` and the spin transformation of its phi
        (:func:`dirac.spin_transform`); see :func:`dirac.paint_curvature`.

        Parameters
        ----------
        rho : (m,) float array
            Integrated curvature per face, units of length.

        Returns
        -------
        dirac.SpinTransformation
            With ``solution`` the :class:`SpinSolution` (its sigma and the
            residual of the Dirac equation).
        """
        check_spin_operator(self.operator)
        solution = self.solve_spin(rho)
        return replace(_spin_transform(self.mesh, solution.phi, self.operator),
                       solution=solution)


def spectrum(mesh, k, *, rho=None, operator="intrinsic", method="auto", averaging="auto",
             ill_posed="warn", progress=False):
    """The k eigenvalues of smallest magnitude of a Dirac operator.

    ``DiracProblem(mesh, operator=..., method=..., averaging=...,
    ill_posed=...).spectrum(k, rho=rho, progress=progress)``: see
    :class:`DiracProblem` for the options and :meth:`DiracProblem.spectrum`
    for the solve.

    Returns
    -------
    Spectrum
    """
    return DiracProblem(mesh, operator=operator, method=method, averaging=averaging,
                        ill_posed=ill_posed).spectrum(k, rho=rho, progress=progress)


def solve_spin(mesh, rho, *, operator="intrinsic", method="auto", averaging="auto",
               ill_posed="warn"):
    """Solve the Dirac equation ``D phi = rho phi`` in the least-squares
    sense of Eq. 27 (the building block of spin transformations, Eq. 24).

    ``DiracProblem(mesh, ...).solve_spin(rho)``: see :class:`DiracProblem`
    and :meth:`DiracProblem.solve_spin`.

    Returns
    -------
    SpinSolution
    """
    return DiracProblem(mesh, operator=operator, method=method, averaging=averaging,
                        ill_posed=ill_posed).solve_spin(rho)
