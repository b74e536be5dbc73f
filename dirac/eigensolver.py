"""Sparse eigensolvers for the quaternionic pencils of Dirac-type operators.

The operators of this package are quaternionic: in the complex form of
:mod:`dirac.quaternion` they commute with the antiunitary map J (right
multiplication by the quaternion j), ``J(u_1, u_2) = (-conj u_2, conj u_1)``,
so every eigenvalue is (at least) doubly degenerate. A complex Krylov method
such as ARPACK has to find both copies, the second only through rounding,
and spends most of its solves doing so.

* :func:`quaternionic_eigsh`, a block Lanczos whose Krylov basis is kept
  closed under J: each new vector u enters together with Ju, which costs no
  operator application, so each solve buys a whole quaternionic dimension.
  Blocks of several quaternionic vectors handle eigenvalues that are
  degenerate even as quaternionic ones (symmetric meshes), and full
  reorthogonalisation keeps the basis orthonormal.
* :func:`eigenpairs`, the driver used by :mod:`dirac.spectra` and the
  baselines: it renumbers the pencil by nested dissection of the mesh
  (:mod:`dirac.ordering`), factorises one Hermitian matrix with SuperLU and
  runs the Lanczos on the inverted pencil (dense LAPACK for small ones).
  A :class:`FactorCache` passed to it keeps the ordering and the
  factorisation for the next call on the same matrix.
"""

import hashlib

import numpy as np
import scipy.linalg as sla_dense
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from .ordering import nested_dissection

__all__ = ["ConvergenceError", "FactorCache", "J", "eigenpairs", "quaternionic_eigsh",
           "rayleigh_ritz"]

_DENSE_LIMIT = 600          # complex unknowns below which dense LAPACK is used


def J(X):
    """Right multiplication by j in the complex form, on (2n,) or (2n, c) arrays."""
    Y = np.empty_like(X)
    Y[0::2] = -np.conj(X[1::2])
    Y[1::2] = np.conj(X[0::2])
    return Y


def _partner_coefficients(C):
    """Coefficients of J w on a J-closed basis (v_0, J v_0, v_1, J v_1, ...),
    given those of w (rows in that order)."""
    out = np.empty_like(C)
    out[0::2] = -np.conj(C[1::2])
    out[1::2] = np.conj(C[0::2])
    return out


class ConvergenceError(RuntimeError):
    """An eigensolver did not converge; the message says what to try.

    Like scipy's ``ArpackNoConvergence``, it carries what did converge.

    Attributes
    ----------
    values : (p,) float array
        The eigenvalues that converged (possibly none).
    vectors : array or None
        Their eigenvectors, in the layout of the raising function
        (documented there), or None.
    """

    def __init__(self, message, values=None, vectors=None):
        super().__init__(message)
        self.values = np.zeros(0) if values is None else np.asarray(values)
        self.vectors = vectors


def quaternionic_eigsh(apply_op, apply_inner, n, nev, *, block=4, tol=1e-6,
                       max_dim=None, seed=20180708):
    """Eigenpairs of largest |theta| of a self-adjoint, J-commuting operator.

    Parameters
    ----------
    apply_op : callable
        ``apply_op(U)`` applies the operator OP to the columns of a complex
        (n, c) array. OP must be self-adjoint in the inner product
        ``<x, y> = x^H B y`` and commute with :func:`J`.
    apply_inner : callable
        ``apply_inner(U)`` applies the Hermitian B, positive definite on the
        range of OP (the basis starts there).
    n : int
        Complex dimension (even: two complex unknowns per quaternion).
    nev : int
        Number of quaternionic eigenpairs wanted (2 nev complex ones).
    block : int
        Quaternionic vectors per Lanczos block; eigenvalues of a larger
        quaternionic multiplicity than ``block`` may be missed.
    tol : float
        Convergence: the residual norm ``|OP x - theta x|_B`` of every wanted
        Ritz pair is below ``tol * |theta|`` (relative to its own value, so
        that small wanted eigenvalues are as accurate as large ones). The
        eigenvalue error is of the order of the squared residual over the
        gap to the rest of the spectrum, so 1e-6 gives eigenvalues to about
        1e-12 relative where that gap is of the order of the value.
    max_dim : int, optional
        Largest basis (complex columns) before giving up.

    Returns
    -------
    theta : (2 nev,) float array
        Ritz values of largest magnitude, both copies of each.
    X : (n, 2 nev) complex array
        B-orthonormal Ritz vectors.
    applications : int
        How many vectors OP was applied to (one per quaternionic dimension).

    Raises
    ------
    ConvergenceError
        If the wanted eigenpairs do not converge within ``max_dim``.
    """
    want = 2 * nev
    if max_dim is None:
        max_dim = max(8 * want, want + 400)
    b = int(block)
    max_dim = int(min(max_dim, n - 2 * b))
    if want > max_dim:
        raise ValueError(f"{nev} quaternionic eigenpairs do not fit in dimension {n}")
    rng = np.random.default_rng(seed)
    # basis vectors are rows, so that every slice of the basis is contiguous
    V = np.empty((max_dim + 2 * b, n), dtype=complex)
    BV = np.empty_like(V)            # B V, so that projections need no B
    H = np.zeros((max_dim + 2 * b,) * 2, dtype=complex)

    def project(U, BU, lo, hi):
        """B-orthogonal projection of U (columns, or one vector) off the rows
        lo:hi of V by classical Gram-Schmidt; BU = B U is updated alongside
        unless None. Returns U, BU and the coefficients."""
        c = (BV[lo:hi] @ U.conj()).conj()         # conjugate the small side
        U = U - V[lo:hi].T @ c
        if BU is not None:
            BU = BU - BV[lo:hi].T @ c
        return U, BU, c

    def extend(U, BU, m):
        """Append the J-closure of U's columns (already orthogonal to V[:m])
        as B-orthonormal rows; returns the new basis size."""
        cols = m
        U, BU = np.asfortranarray(U), np.asfortranarray(BU)
        for u, bu in zip(U.T, BU.T):
            size = np.sqrt(abs(np.vdot(u, bu))) + 1e-300
            for _ in range(2):
                u, bu, _ = project(u, bu, m, cols)
            if np.sqrt(abs(np.vdot(u, bu))) <= 1e-10 * size:
                # an invariant subspace: continue with a random direction
                u = rng.standard_normal(n) + 1j * rng.standard_normal(n)
                for _ in range(2):
                    u, _, _ = project(u, None, 0, cols)
                bu = apply_inner(u[:, None])[:, 0]
            nrm = np.sqrt(abs(np.vdot(u, bu)))
            V[cols], BV[cols] = u / nrm, bu / nrm
            V[cols + 1], BV[cols + 1] = J(V[cols]), J(BV[cols])
            cols += 2
        # B of the new rows, afresh (B commutes with J)
        BV[m:cols:2] = apply_inner(V[m:cols:2].T).T
        BV[m + 1:cols:2] = J(BV[m:cols:2].T).T
        return cols

    # start inside the range of OP, where B is definite even if singular
    start = apply_op(rng.standard_normal((n, b)) + 1j * rng.standard_normal((n, b)))
    m = extend(start, apply_inner(start), 0)
    lo, applications = 0, b
    next_check = want + 2 * b
    while True:
        hi = m
        U = apply_op(V[lo:hi:2].T)
        applications += U.shape[1]
        # The last two blocks carry the Lanczos coefficients and remove most
        # of U; one pass over the whole basis then restores orthogonality to
        # rounding, and a second one runs where that pass still removed more
        # than half of the norm (the criterion of Daniel, Gragg, Kaufman and
        # Stewart, 1976).
        C = np.zeros((m, b), dtype=complex)
        recent = max(lo - 2 * b, 0)
        U, _, C[recent:] = project(U, None, recent, m)
        U, _, c = project(U, None, 0, m)
        C += c
        BU = apply_inner(U)
        if np.any(np.real(np.sum(U.conj() * BU, axis=0)) < np.sum(abs(c) ** 2, axis=0)):
            U, BU, c = project(U, BU, 0, m)
            C += c
        H[:m, lo:hi:2] = C
        H[:m, lo + 1:hi:2] = _partner_coefficients(C)
        m_new = extend(U, BU, m)
        c = (BV[m:m_new] @ U.conj()).conj()
        H[m:m_new, lo:hi:2] = c
        H[m:m_new, lo + 1:hi:2] = _partner_coefficients(c)
        # Rayleigh-Ritz on V[:m] (the residual lives in the new block),
        # every time the basis has grown by a tenth
        if m >= next_check:
            theta, Y = np.linalg.eigh(0.5 * (H[:m, :m] + H[:m, :m].conj().T))
            order = np.argsort(-np.abs(theta), kind="stable")[:want]
            resid = np.linalg.norm(H[m:m_new, lo:hi] @ Y[lo:hi, order], axis=0)
            if np.all(resid <= tol * np.abs(theta[order])):
                return theta[order], V[:m].T @ Y[:, order], applications
            next_check = m + max(2 * b, m // 10)
        if m_new + 2 * b > V.shape[0]:
            raise ConvergenceError(f"no convergence of {nev} quaternionic eigenpairs "
                                   f"within a basis of {m_new} complex vectors")
        lo, m = m, m_new


def _quaternion_graph(matrix):
    """The (n/2, n/2) pattern of the quaternion blocks of a complex-form matrix
    (canonical CSR: sorted, no duplicates)."""
    coo = matrix.tocoo()
    n = matrix.shape[0] // 2
    return sp.coo_matrix((np.ones(coo.nnz), (coo.row // 2, coo.col // 2)),
                         shape=(n, n)).tocsr()


def _digest(*arrays):
    """A key for the exact content of some arrays."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(np.ascontiguousarray(a).view(np.uint8))
        h.update(str(a.shape).encode())
    return h.hexdigest()


class FactorCache:
    """Orderings and factorisations kept between calls of :func:`eigenpairs`.

    A matrix with the sparsity pattern of an earlier one reuses its
    nested-dissection ordering; the very same matrix (same pattern, same
    values) reuses its factorisation, so that repeated solves with one
    operator (several k, several right-hand sides) factorise it once. Only
    the most recent factorisation is kept (they are large).
    """

    def __init__(self):
        self._orderings = {}
        self._factor = (None, None)

    def ordering(self, matrix, points):
        """The nested-dissection order of the quaternion graph of a
        complex-form ``matrix``, expanded to its 2x2 blocks (which it keeps
        together, so that J commutes with the permutation). Keyed on that
        graph, which exact cancellations in a block do not change."""
        graph = _quaternion_graph(matrix)
        key = _digest(graph.indptr, graph.indices)
        if key not in self._orderings:
            order = nested_dissection(graph, points)
            self._orderings[key] = (2 * order[:, None] + np.arange(2)).ravel()
        return self._orderings[key]

    def factor(self, matrix, definite):
        """A SuperLU factorisation of the (already renumbered) CSR ``matrix``."""
        key = (_digest(matrix.indptr, matrix.indices, matrix.data), definite)
        if self._factor[0] != key:
            self._factor = (key, sla.splu(matrix.tocsc(), permc_spec="NATURAL",
                                          diag_pivot_thresh=0.0 if definite else 0.1,
                                          options=dict(SymmetricMode=True)))
        return self._factor[1]


def eigenpairs(Aop, Bop, nev, what, points, sigma=None, definite_shift=False,
               regulariser=None, cache=None, dense=False):
    """nev quaternionic eigenpairs of the pencil ``Aop x = t Bop x``.

    Parameters
    ----------
    Aop, Bop : (n, n) sparse complex matrices
        Complex forms (:mod:`dirac.quaternion`) of quaternionic Hermitian
        matrices; Bop positive semi-definite. Vectors in their common kernel
        are never returned.
    nev : int
        Quaternionic eigenpairs wanted (2 nev complex ones).
    what : str
        What is being solved, for the error message.
    points : (n/2, d) float array
        Positions of the quaternion unknowns (vertices or face centroids),
        for the nested-dissection ordering of the factorisation.
    sigma : float, optional
        None: the t of largest magnitude (Bop, then definite, is
        factorised). s: the t nearest s, by shift-invert with ``Aop - s R``
        factorised.
    definite_shift : bool
        ``Aop - s R`` is positive definite: factorise it without pivoting.
    regulariser : (n, n) sparse matrix, optional
        R above (default Bop); a positive definite one where Bop is singular.
    cache : FactorCache, optional
        Keeps the ordering and the factorisation for later calls.
    dense : bool
        Solve with dense LAPACK whatever the size (it is used anyway below
        600 complex unknowns); for a large share of the eigenpairs.

    Returns
    -------
    t : (2 nev,) float array
        Both complex copies of each eigenvalue.
    X : (n, 2 nev) complex array
        Bop-orthonormal eigenvectors.

    Raises
    ------
    ConvergenceError
    """
    n = Aop.shape[0]
    if dense or n <= _DENSE_LIMIT:
        if sigma is None:
            t, X = sla_dense.eigh(Aop.toarray(), Bop.toarray())
            keep = np.argsort(-np.abs(t), kind="stable")[:2 * nev]
            return t[keep], X[:, keep]
        # dense shift-invert keeps semi-definite Bop out of LAPACK's way:
        # OP = (Aop - s R)^-1 Bop is Bop-self-adjoint, and Bop is definite on
        # its range
        R = Bop if regulariser is None else regulariser
        Bd = Bop.toarray()
        OP = np.linalg.solve((Aop - sigma * R).toarray(), Bd)
        theta, X = rayleigh_ritz(Bd @ OP, Bd, np.linalg.qr(OP)[0], cutoff=1e-12)
        keep = np.argsort(-np.abs(theta), kind="stable")[:2 * nev]
        return sigma + 1.0 / theta[keep], X[:, keep]
    if sigma is None:
        factored, definite = Bop, True
    else:
        R = Bop if regulariser is None else regulariser
        factored, definite = Aop - sigma * R, definite_shift
    # the whole problem is renumbered once, so that the solves need no
    # permutation; symmetric, so that no pivoting is needed where definite
    cache = FactorCache() if cache is None else cache
    p = cache.ordering(factored, points)
    Aop, Bop, factored = (X.tocsr()[p][:, p].astype(complex) for X in (Aop, Bop, factored))
    lu = cache.factor(factored, definite)
    right = Aop if sigma is None else Bop
    op = lambda X: lu.solve(right @ X)         # noqa: E731
    try:
        theta, X, _ = quaternionic_eigsh(op, Bop.__matmul__, n, nev)
    except ConvergenceError as err:
        raise ConvergenceError(
            f"the eigensolver did not converge for {what} ({n // 2} quaternion "
            f"unknowns, {nev} eigenpairs): {err}. Try a smaller k, the other "
            "method, or a better-conditioned mesh.") from None
    X = X[np.argsort(p)]                        # back to the given numbering
    return (theta if sigma is None else sigma + 1.0 / theta), X


def rayleigh_ritz(Aop, Bop, Z, cutoff=1e-10):
    """Eigenpairs of the Hermitian pencil (Aop, Bop) on span(Z).

    Z (n, c) is Bop-orthonormalised through the eigendecomposition of its
    Gram matrix, leaving out the directions whose Gram eigenvalue is below
    ``cutoff`` times the largest (dependent columns, or the kernel of a
    semi-definite Bop). Returns the Ritz values (ascending) and the
    Bop-orthonormal Ritz vectors (n, rank).
    """
    G = Z.conj().T @ (Bop @ Z)
    g, U = np.linalg.eigh(0.5 * (G + G.conj().T))
    keep = g > cutoff * g.max()
    basis = Z @ (U[:, keep] / np.sqrt(g[keep]))
    T = basis.conj().T @ (Aop @ basis)
    t, Y = np.linalg.eigh(0.5 * (T + T.conj().T))
    return t, basis @ Y
