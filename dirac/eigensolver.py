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
  degenerate even as quaternionic ones (symmetric meshes). Only one vector
  of each pair is stored. Where the operator gives B OP U cheaply and
  accurately (the spectra's ``OP = L^-1 R``, ``B = L``: it is R U), the
  basis is kept semi-orthogonal by partial reorthogonalisation against a
  random sketch of the basis; otherwise the loss of orthogonality is
  measured on the whole basis in every block (see its Notes).
* :func:`eigenpairs`, the driver used by :mod:`dirac.spectra` and the
  baselines: it factorises one Hermitian matrix of the pencil
  (:func:`dirac.linalg.factorize`, METIS-ordered, with the backend of
  :func:`dirac.linalg.backend`) and runs the Lanczos on the inverted
  pencil (dense LAPACK for small ones), with one BLAS thread
  (:func:`dirac.linalg.single_threaded`). A :class:`FactorCache` passed to
  it keeps the factorisation for the next call on the same matrix.
"""

import numpy as np
import scipy.linalg as sla_dense
import scipy.sparse as sp

from .linalg import FactorCache, single_threaded

__all__ = ["ConvergenceError", "FactorCache", "J", "dense_route", "eigenpairs",
           "quaternionic_eigsh", "rayleigh_ritz"]

_DENSE_LIMIT = 600          # complex unknowns below which dense LAPACK is used
_BASIS_BYTES = 256 * 2**20  # memory for the stored Lanczos basis before restarts
_SEMI_ORTHOGONALITY = 1e-9  # largest estimated B-inner product of a new Lanczos vector
#                             (relative to its norm) with the older basis: below the
#                             semi-orthogonality (sqrt(eps) = 1.5e-8, Simon 1984) that keeps
#                             the Ritz values accurate to rounding, by a margin for the
#                             sketch's error
_SKETCH = 8                 # random combinations of the basis that estimate that loss
_ORTHOGONALITY = 1e-12      # the loss (measured) above which the whole basis is projected
#                             off where B U is not trusted
_CARRIED = 1e-11            # largest relative error of a B OP U given by apply_op that
#                             is used (bunny_fine: 4e-13)


def J(X):
    """Right multiplication by j in the complex form, on (2n,) or (2n, c) arrays."""
    Y = np.empty_like(X)
    Y[0::2] = -np.conj(X[1::2])
    Y[1::2] = np.conj(X[0::2])
    return Y


def _norms(U, BU):
    """Squared B-norms of the columns of U, from U and B U."""
    return np.real(np.sum(U.conj() * BU, axis=0))


def _partner_coefficients(C):
    """Coefficients of J w on a J-closed basis (v_0, J v_0, v_1, J v_1, ...),
    given those of w (rows in that order)."""
    out = np.empty_like(C)
    out[0::2] = -np.conj(C[1::2])
    out[1::2] = np.conj(C[0::2])
    return out


def _j_pairs(Y):
    """An orthonormal basis (y_1, J y_1, y_2, J y_2, ...) of the J-closure of
    the span of the orthonormal columns of Y (coefficients on a J-closed
    basis), by Gram-Schmidt in their order: a column is kept (with its
    partner) where at least half of its norm lies outside the pairs before
    it. Returns the indices of the kept columns and the basis."""
    kept, paired = [], []
    for i, y in enumerate(Y.T):
        if paired:
            P = np.array(paired).T
            y = y - P @ (P.conj().T @ y)
        if np.linalg.norm(y) > 0.5:
            y = y / np.linalg.norm(y)
            kept.append(i)
            paired += [y, _partner_coefficients(y)]
    return np.array(kept, dtype=int), np.array(paired).reshape(-1, Y.shape[0]).T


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


def quaternionic_eigsh(apply_op, apply_inner, n, k, *, block=4, tol=1e-6,
                       max_dim=None, max_restarts=20, seed=20180708, progress=None):
    """Eigenpairs of largest |theta| of a self-adjoint, J-commuting operator.

    Parameters
    ----------
    apply_op : callable
        ``apply_op(U)`` applies the operator OP to the columns of a complex
        (n, c) array. OP must be self-adjoint in the inner product
        ``<x, y> = x^H B y`` and commute with :func:`J`. It may return the
        pair ``(OP U, B OP U)`` where the second comes cheaply (``R U`` for
        ``OP = L^-1 R`` and ``B = L``).
    apply_inner : callable
        ``apply_inner(U)`` applies the Hermitian B, positive definite on the
        range of OP (the basis starts there).
    n : int
        Complex dimension (even: two complex unknowns per quaternion).
    k : int
        Number of quaternionic eigenpairs wanted (2 k complex ones).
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
        Largest basis (complex columns, each quaternionic one counting
        twice). Default: 8 times the wanted columns (at least 400 more than
        them), less where the stored basis would exceed 256 MiB, but never
        less than twice the wanted columns plus four blocks. A full basis is
        thick-restarted (Wu and Simon 2000): it keeps the wanted Ritz
        vectors and one block more, J-closed, and the last block. For
        k = 50 the Lanczos needs some 400 columns, whatever the mesh
        (bunny_fine: 400 of its 832), so only meshes of some 40,000
        vertices and more restart (icosphere(6): 408 columns).
    max_restarts : int
        Restarts before giving up (0: give up when the basis is full).
    seed : int
        Seed of the random start block and of the orthogonality sketch.
    progress : callable, optional
        ``progress(converged, k)`` with the number of converged quaternionic
        eigenpairs, whenever convergence is checked.

    Returns
    -------
    theta : (2 k,) float array
        Ritz values of largest magnitude, both copies of each.
    X : (n, 2 k) complex array
        B-orthonormal Ritz vectors (to the semi-orthogonality of the basis
        where it is kept semi-orthogonal: 1.4e-10 on bunny_fine), spanning a
        J-closed space.
    applications : int
        How many vectors OP was applied to (one per quaternionic dimension).

    Raises
    ------
    ConvergenceError
        If the wanted eigenpairs do not converge within ``max_restarts``
        restarts; its ``values`` and ``vectors`` (n, p) are the Ritz pairs
        that did.

    Notes
    -----
    The complex basis is (v_1, J v_1, v_2, J v_2, ...); only the v_i are
    stored, and products with the partners come from them (J is
    antiunitary: ``(J v)^H y = -conj(v^H J y)``), which halves the memory
    of the basis and the traffic of every product with it.

    Each new block is B-orthogonalised against the last two blocks, which
    carry the Lanczos recurrence (their B V is kept for it), twice where the
    first pass removed most of the norm (Daniel, Gragg, Kaufman and Stewart
    1976). Against the older basis:

    * where ``apply_op`` gives B OP U and it agrees with B applied to OP U
      on the start block to :data:`_CARRIED` ("trusted"), only where the
      basis would otherwise lose semi-orthogonality (partial
      reorthogonalisation, Simon 1984): the loss is estimated by a sketch,
      :data:`_SKETCH` Gaussian combinations of the older rows B v, whose
      inner products with a new vector estimate the norm of its
      coefficients on them; where the estimate exceeds
      :data:`_SEMI_ORTHOGONALITY`, this block and the next are projected off
      the whole basis, and the new block is orthonormalised by Cholesky QR.
      Measured on bunny_fine, k = 52: the whole basis projected in 12 of
      49 steps (before: measured in every step, projected in 23), the
      eigenvalues those of full reorthogonalisation to 6e-14, the Ritz
      vectors B-orthonormal to 1.4e-10.
    * otherwise (B applied afresh to a vector loses digits where B is
      ill-conditioned: the face problem of a flat mesh, eigenvalues over
      four decades), as before: B V is kept for the whole basis, the loss is
      measured on it in every block and removed where it exceeds
      :data:`_ORTHOGONALITY`, and the new block is orthonormalised one
      column at a time.
    """
    want = 2 * k
    b = int(block)
    if max_dim is None:
        fits = 2 * (_BASIS_BYTES // (16 * n))
        max_dim = max(min(max(8 * want, want + 400), fits), 2 * want + 8 * b)
    max_dim = int(min(max_dim, n - 2 * b)) // 2 * 2
    if want > max_dim:
        raise ValueError(f"{k} quaternionic eigenpairs do not fit in dimension {n}")
    rng = np.random.default_rng(seed)
    # start inside the range of OP, where B is definite even if singular;
    # a B OP U given by apply_op is used where it agrees with B applied to
    # OP U on this block to _CARRIED (it holds only up to the solve's
    # residual, which an ill-conditioned B, as in the face problem of a flat
    # mesh with eigenvalues over four decades, makes large)
    start = apply_op(rng.standard_normal((n, b)) + 1j * rng.standard_normal((n, b)))
    U, BU = start if isinstance(start, tuple) else (start, None)
    fresh = apply_inner(U)
    trusted = BU is not None and bool(np.all(
        np.linalg.norm(fresh - BU, axis=0) <= _CARRIED * np.linalg.norm(fresh, axis=0)))
    rows = max_dim // 2 + b
    try:                        # the v_i as rows: every slice of the basis is contiguous
        Q = np.empty((rows, n), dtype=complex)
        # where B OP U is not given or not trusted, B u is taken afresh and
        # can lose digits on an ill-conditioned B: inner products with the
        # whole basis are then taken as (B v)^H u, from B v kept for every v
        BQ = None if trusted else np.empty_like(Q)
    except MemoryError:
        raise MemoryError(f"the Lanczos basis of {rows} vectors of {n} complex unknowns "
                          f"needs {16 * n * rows * (1 if trusted else 2) / 2**30:.2f} GiB; "
                          "pass a smaller max_dim, or use a coarser mesh") from None
    H = np.zeros((2 * rows,) * 2, dtype=complex)
    # V and B V of the complex rows recent:m (the last two blocks: the
    # window), and the sketch G^T B V[:recent] of the rows before them
    VW, BV = np.empty((4 * b, n), dtype=complex), np.empty((4 * b, n), dtype=complex)
    sketch = np.zeros((_SKETCH, n), dtype=complex)
    window = {"recent": 0}

    def coefficients(rows_of, Y, lo, hi):
        """The inner products w^H y of the complex rows lo:hi (even) of a
        J-closed family (w_1, J w_1, ...) whose w_i are ``rows_of`` (Q: the
        basis; BQ: B times it) with the columns of Y (n, c): rows 2i are
        w_i^H y, rows 2i + 1 are (J w_i)^H y = -conj(w_i^H J y)."""
        c = Y.shape[1]
        P = (rows_of[lo // 2:hi // 2] @ np.concatenate([Y, J(Y)], axis=1).conj()).conj()
        out = np.empty((hi - lo, c), dtype=complex)
        out[0::2], out[1::2] = P[:, :c], -P[:, c:].conj()
        return out

    def combine(rows_of, C, lo, hi):
        """The combination of the complex rows lo:hi of that family with
        coefficients C (hi - lo, c): sum w_i c_2i + J(sum w_i conj(c_2i+1))."""
        c = C.shape[1]
        T = rows_of[lo // 2:hi // 2].T @ np.concatenate([C[0::2], C[1::2].conj()], axis=1)
        return T[:, :c] + J(T[:, c:])

    def project(U, BU, lo, hi):
        """B-orthogonal projection of the columns of U off the complex rows
        lo:hi of the recent window (B U alongside, unless None). Returns U,
        BU and the coefficients."""
        rows = slice(lo - window["recent"], hi - window["recent"])
        c = (BV[rows] @ U.conj()).conj()          # conjugate the small side
        return U - VW[rows].T @ c, None if BU is None else BU - BV[rows].T @ c, c

    def append(V, BV_new, m):
        """The complex rows m:m + 2q of the basis become (v, J v) for the q
        columns v of V (B V alongside); the window moves on to the last two
        blocks, and the rows leaving it join the sketch."""
        p = 2 * V.shape[1]
        recent = window["recent"]
        keep = max(m + p - 4 * b, recent)
        if keep > recent:
            if trusted:
                G = rng.standard_normal((keep - recent, _SKETCH))
                sketch[:] += G.T @ BV[:keep - recent]
            VW[:m - keep] = VW[keep - recent:m - recent]
            BV[:m - keep] = BV[keep - recent:m - recent]
            window["recent"] = keep
        Q[m // 2:(m + p) // 2] = V.T
        if BQ is not None:
            BQ[m // 2:(m + p) // 2] = BV_new.T
        first = m - keep
        VW[first:first + p:2], VW[first + 1:first + p:2] = V.T, J(V).T
        BV[first:first + p:2], BV[first + 1:first + p:2] = BV_new.T, J(BV_new).T
        return m + p

    def apply(U):
        """OP U, and B OP U where it is given and trusted (else None)."""
        out = apply_op(U)
        return out if trusted else (out[0] if isinstance(out, tuple) else out, None)

    def extend(U, BU, m):
        """Append a B-orthonormal basis of the J-closure of span(U) (U is
        B-orthogonal to V[:m]). Cholesky QR of [u_1, J u_1, u_2, J u_2,
        ...], whose Gram matrix is quaternionic (it comes from U and B U
        alone, :func:`_j_closed_gram`), and so is its Cholesky factor: the
        new vectors come in pairs (v, J v), and only the v are formed:
        ``V = U X_1 + J(U conj(X_2))``, X_1 and X_2 the even and odd rows of
        the even columns of the inverse factor.
        A second pass where the first could leave an error above 1e-13 (eps
        times the squared condition number; on bunny_fine the first left at
        most 1.4e-15, so it never ran). Returns the new basis size."""
        if not trusted:         # the Gram matrix needs an accurate B U
            return extend_by_columns(U, BU, m)
        c = U.shape[1]
        pairs = np.arange(2 * c).reshape(2, c).T.ravel()    # [U, J U] -> (u, J u) pairs
        V, BV_new = U, BU
        for _ in range(2):
            G = _j_closed_gram(V, BV_new)[np.ix_(pairs, pairs)]
            g = np.real(np.diag(G))
            try:
                Rc = np.linalg.cholesky(0.5 * (G + G.conj().T)).conj().T
            except np.linalg.LinAlgError:
                return extend_by_columns(U, BU, m)
            kept = np.real(np.diag(Rc))[0::2] / np.sqrt(g[0::2])
            if np.any(kept <= 1e-5):    # a column (nearly) in the span of the others
                return extend_by_columns(U, BU, m)
            inverse = sla_dense.solve_triangular(Rc, np.eye(2 * c))
            X1, X2 = inverse[0::2, 0::2], inverse[1::2, 0::2].conj()
            V, BV_new = V @ X1 + J(V @ X2), BV_new @ X1 + J(BV_new @ X2)
            if 2 * c * np.finfo(float).eps / kept.min() ** 2 <= 1e-13:
                break
        return append(V, BV_new, m)

    def extend_by_columns(U, BU, m):
        """:func:`extend` one column at a time: each is projected off the
        new rows before it (twice), B u is taken afresh for a column that
        lost more than half of its B-norm there, and a column left with
        less than 1e-10 of it (an invariant subspace) is replaced by a
        random direction projected off the whole basis. Robust where B is
        ill-conditioned."""
        first = m
        for u, bu in zip(U.T, BU.T):
            u, bu = u[:, None], bu[:, None]
            entry = np.sqrt(abs(np.vdot(u, bu))) + 1e-300
            for _ in range(2):
                u, bu, _ = project(u, bu, first, m)
            left = np.sqrt(abs(np.vdot(u, bu)))
            if left <= 1e-10 * entry:
                u = rng.standard_normal((n, 1)) + 1j * rng.standard_normal((n, 1))
                for _ in range(2):
                    c = (coefficients(Q, apply_inner(u), 0, m) if BQ is None
                         else coefficients(BQ, u, 0, m))
                    u = u - combine(Q, c, 0, m)
                bu = apply_inner(u)
            elif left <= 0.5 * entry:
                bu = apply_inner(u)
            nrm = np.sqrt(abs(np.vdot(u, bu)))
            m = append(u / nrm, bu / nrm, m)
        return m

    def ritz_vectors(theta, Y, m):
        """The Ritz pairs of the coefficients Y (columns, Ritz values theta),
        J-paired (:func:`_j_pairs`): their values, and the vectors
        (x_1, J x_1, x_2, ...) (n, p), of which only the x_i are combined
        from the basis. Formed in the first p rows of Q where they fit (with
        the default max_dim they do), and returned as a view."""
        kept, Yp = _j_pairs(Y)
        p = Yp.shape[1]
        out = Q if p <= Q.shape[0] else np.empty((p, n), dtype=complex)
        combine_into(Q, Yp[:, 0::2], m, out, partners=True)
        return np.repeat(theta[kept], 2), out[:p].T

    def combine_into(rows_of, Y, m, out, partners=False):
        """out[:p] = the combinations (as rows) of the complex rows :m of a
        family (see :func:`combine`) with the p columns of Y, a slab of
        unknowns at a time, so that ``out`` may be ``rows_of`` itself; with
        ``partners``, each combination x is followed by J x (2 p rows)."""
        p = Y.shape[1]
        Y2 = np.concatenate([Y[0::2], Y[1::2].conj()], axis=1)
        for lo_col in range(0, n, 8192):        # even: J acts within the slab
            cols = slice(lo_col, lo_col + 8192)
            T = Y2.T @ rows_of[:m // 2, cols]   # rows: sum y v and sum conj(y') v
            X = T[:p] + J(T[p:].T).T
            if partners:
                out[0:2 * p:2, cols], out[1:2 * p:2, cols] = X, J(X.T).T
            else:
                out[:p, cols] = X

    def restart(m, m_new):
        """Thick restart: the wanted Ritz vectors of V[:m] and one block more
        (whole clusters, in J-pairs) become the first rows, the residual block
        V[m:m_new] follows; returns the new m and m_new."""
        theta, Y = np.linalg.eigh(0.5 * (H[:m, :m] + H[:m, :m].conj().T))
        order = np.lexsort((theta, -np.abs(theta)))
        p = want + 2 * b
        while p < m and abs(theta[order[p]] - theta[order[p - 1]]) <= 1e-10 * abs(theta).max():
            p += 1                              # keep clusters whole
        Yp = _j_pairs(Y[:, order[:p]])[1]
        p = Yp.shape[1]
        r = m_new - m
        coupling = H[m:m_new, :m] @ Yp
        small = Yp.conj().T @ (0.5 * (H[:m, :m] + H[:m, :m].conj().T)) @ Yp
        # the new v_j are V[:m] y_2j, rotated in place
        for rows_of in (Q,) if BQ is None else (Q, BQ):
            combine_into(rows_of, Yp[:, 0::2], m, rows_of)
            rows_of[p // 2:(p + r) // 2] = rows_of[m // 2:m_new // 2]
        H[:m_new, :m_new] = 0.0
        H[:p, :p] = small
        H[p:p + r, :p] = coupling
        H[:p, p:p + r] = coupling.conj().T
        # the window keeps the residual block; the sketch is made afresh
        VW[:r] = VW[m - window["recent"]:m_new - window["recent"]]
        BV[:r] = BV[m - window["recent"]:m_new - window["recent"]]
        if trusted:
            G = rng.standard_normal((p, _SKETCH))
            sketch[:] = apply_inner(combine(Q, G, 0, p)).T
        window["recent"] = p
        return p, p + r

    def ritz(m, m_new, lo, hi):
        """Wanted Ritz values, their coefficients and whether they converged."""
        theta, Y = np.linalg.eigh(0.5 * (H[:m, :m] + H[:m, :m].conj().T))
        order = np.argsort(-np.abs(theta), kind="stable")[:want]
        resid = np.linalg.norm(H[m:m_new, lo:hi] @ Y[lo:hi, order], axis=0)
        return theta[order], Y[:, order], resid <= tol * np.abs(theta[order])

    m = extend(U, fresh, 0)
    lo, applications, restarts = 0, b, 0
    next_check = want + 2 * b
    whole = 0                 # blocks still to be projected off the whole basis
    while True:
        hi = m
        U, BU = apply(Q[lo // 2:hi // 2].T)
        applications += U.shape[1]
        C = np.zeros((m, b), dtype=complex)
        recent = window["recent"]
        U, BU, C[recent:] = project(U, BU, recent, m)
        if trusted:
            # the last two blocks: a second pass where the first left less
            # than 1 % of the norm, where its rounding (eps times the ratio)
            # could near 1e-14 (Daniel, Gragg, Kaufman and Stewart 1976, with
            # a smaller ratio: the sketch watches the loss); the older rows
            # where the sketch says so (partial reorthogonalisation)
            if np.any(_norms(U, BU) < 1e-4 * np.sum(abs(C[recent:]) ** 2, axis=0)):
                U, BU, c = project(U, BU, recent, m)
                C[recent:] += c
            if not whole and recent:
                loss = np.sum(np.abs(sketch @ U.conj()) ** 2, axis=0) / _SKETCH
                whole = 2 if np.any(loss > _SEMI_ORTHOGONALITY ** 2 * _norms(U, BU)) else 0
            c = coefficients(Q, BU, 0, m) if whole else None
            whole = max(whole - 1, 0)
        else:
            # B U afresh after the projection, which cancels digits; the
            # loss measured on the whole basis, and removed where it exceeds
            # _ORTHOGONALITY (robust where B is ill-conditioned)
            BU = apply_inner(U)
            c = coefficients(BQ, U, 0, m)
            if not np.any(np.sum(abs(c) ** 2, axis=0) > _ORTHOGONALITY ** 2 * _norms(U, BU)):
                c = None
        for _ in range(2):                       # off the whole basis, twice if need be
            if c is None:
                break
            U = U - combine(Q, c, 0, m)
            BU = apply_inner(U) if trusted else BU - combine(BQ, c, 0, m)
            C += c
            if np.all(_norms(U, BU) >= np.sum(abs(c) ** 2, axis=0)):
                break
            c = coefficients(Q, BU, 0, m) if trusted else coefficients(BQ, U, 0, m)
        H[:m, lo:hi:2] = C
        H[:m, lo + 1:hi:2] = _partner_coefficients(C)
        m_new = extend(U, BU, m)
        new = BV[m - window["recent"]:m_new - window["recent"]]
        c = (new @ U.conj()).conj()
        H[m:m_new, lo:hi:2] = c
        H[m:m_new, lo + 1:hi:2] = _partner_coefficients(c)
        # Rayleigh-Ritz on V[:m] (the residual lives in the new block) every
        # time the basis has grown by a tenth, and every block once most of
        # the wanted pairs have converged where that is cheap: its eigh
        # (m^3) against a block's products with the basis (m n); spot,
        # k = 200, checked every block, spent 25 s of 29 in eigh
        if m >= next_check:
            theta, Y, converged = ritz(m, m_new, lo, hi)
            if progress is not None:
                progress(int(converged.sum()) // 2, k)
            if np.all(converged):
                return (*ritz_vectors(theta, Y, m), applications)
            close = converged.sum() >= 0.8 * want and m * m <= 10 * n
            next_check = m + (2 * b if close else max(2 * b, m // 10))
        if m_new + 2 * b > 2 * rows:
            if restarts == max_restarts or want + 6 * b > max_dim:
                theta, Y, converged = ritz(m, m_new, lo, hi)
                values, X = ritz_vectors(theta[converged], Y[:, converged], m)
                raise ConvergenceError(f"no convergence of {k} quaternionic eigenpairs "
                                       f"within a basis of {m_new} complex vectors and "
                                       f"{restarts} restarts", values, X.copy())
            m, m_new = restart(m, m_new)
            restarts += 1
            next_check = m_new
            whole = 2                   # the first blocks couple to all kept vectors
        lo, m = m, m_new


def eigenpairs(Aop, Bop, k, what, sigma=None, definite_shift=False, regulariser=None,
               cache=None, progress=None, dense=False):
    """k quaternionic eigenpairs of the pencil ``Aop x = t Bop x``.

    Parameters
    ----------
    Aop, Bop : (n, n) sparse complex matrices
        Complex forms (:mod:`dirac.quaternion`) of quaternionic Hermitian
        matrices; Bop positive semi-definite. Vectors in their common kernel
        are never returned.
    k : int
        Quaternionic eigenpairs wanted (2 k complex ones).
    what : str
        What is being solved, for the error message.
    sigma : float, optional
        None: the t of largest magnitude (Bop, then definite, is
        factorised). s: the t nearest s, by shift-invert with ``Aop - s R``
        factorised.
    definite_shift : bool
        ``Aop - s R`` is positive definite: factorise it without pivoting
        (with the backend of :mod:`dirac.linalg`); otherwise SuperLU with
        diagonal pivoting.
    regulariser : (n, n) sparse matrix, optional
        R above (default Bop); a positive definite one where Bop is singular.
    cache : FactorCache, optional
        Keeps the factorisation for later calls with the same matrix.
    progress : callable, optional
        ``progress(converged, k)``, called with the number of converged
        quaternionic eigenpairs whenever convergence is checked.
    dense : bool
        Solve with dense LAPACK whatever the size (it is used anyway below
        600 complex unknowns); for a large share of the eigenpairs.

    Returns
    -------
    t : (2 k,) float array
        Both complex copies of each eigenvalue.
    X : (n, 2 k) complex array
        Bop-orthonormal eigenvectors.

    Raises
    ------
    ConvergenceError
        With the converged eigenvalues t and their vectors (n, p) as
        ``values`` and ``vectors``.
    """
    n = Aop.shape[0]
    with single_threaded():
        if not dense_route(n, dense):
            return _sparse_eigenpairs(Aop, Bop, k, what, sigma, definite_shift, regulariser,
                                      cache, progress)
        t, X = _dense_eigenpairs(Aop, Bop, k, sigma, regulariser)
    if progress is not None:
        progress(k, k)
    return t, X


def dense_route(n, dense=False):
    """Whether :func:`eigenpairs` solves a pencil of n complex unknowns by
    dense LAPACK (asked for, or below 600 unknowns) rather than by the
    Lanczos, whose eigenvectors span a J-closed space exactly."""
    return dense or n <= _DENSE_LIMIT


def _dense_eigenpairs(Aop, Bop, k, sigma, regulariser):
    """:func:`eigenpairs` by dense LAPACK, for small pencils."""
    if sigma is None:
        t, X = sla_dense.eigh(Aop.toarray(), Bop.toarray())
        keep = np.argsort(-np.abs(t), kind="stable")[:2 * k]
        return t[keep], X[:, keep]
    # dense shift-invert keeps semi-definite Bop out of LAPACK's way:
    # OP = (Aop - s R)^-1 Bop is Bop-self-adjoint, and Bop is definite on
    # its range
    R = Bop if regulariser is None else regulariser
    Bd = Bop.toarray()
    OP = np.linalg.solve((Aop - sigma * R).toarray(), Bd)
    theta, X = rayleigh_ritz(Bd @ OP, Bd, np.linalg.qr(OP)[0], cutoff=1e-12)
    keep = np.argsort(-np.abs(theta), kind="stable")[:2 * k]
    return sigma + 1.0 / theta[keep], X[:, keep]


def _sparse_eigenpairs(Aop, Bop, k, what, sigma, definite_shift, regulariser, cache,
                       progress):
    """:func:`eigenpairs` by the block Lanczos on a factorised pencil."""
    n = Aop.shape[0]
    Aop, Bop = (sp.csr_matrix(X, dtype=complex) for X in (Aop, Bop))
    if sigma is None:
        factored, definite = Bop, True
    else:
        R = Bop if regulariser is None else regulariser
        factored, definite = Aop - sigma * R, definite_shift
    factor = (FactorCache() if cache is None else cache).factor(factored, definite)
    if sigma is None:           # OP = Bop^-1 Aop, whose image Bop carries is Aop X
        def op(X):
            AX = Aop @ X
            return factor.solve(AX), AX
    else:
        def op(X):
            return factor.solve(Bop @ X)
    try:
        theta, X, _ = quaternionic_eigsh(op, Bop.__matmul__, n, k, progress=progress)
    except ConvergenceError as err:
        values = err.values if sigma is None else sigma + 1.0 / err.values
        raise ConvergenceError(
            f"the eigensolver did not converge for {what} ({n // 2} quaternion "
            f"unknowns, {k} eigenpairs): {err}. Try a smaller k, the other "
            "method, or a better-conditioned mesh.", values, err.vectors) from None
    return (theta if sigma is None else sigma + 1.0 / theta), X


def _j_closed_gram(X, AX):
    """The matrix of A on the columns of [X, J X], from X and A X alone, for
    an A that commutes with J: J is antiunitary, so (J X)^H A (J X) is the
    conjugate of X^H A X and X^H A (J X) = X^H J (A X)."""
    G11, G12 = X.conj().T @ AX, X.conj().T @ J(AX)
    return np.block([[G11, G12], [G12.conj().T, G11.conj()]])


def rayleigh_ritz(Aop, Bop, Z, cutoff=1e-10, j_closure=False):
    """Eigenpairs of the Hermitian pencil (Aop, Bop) on span(Z), or on
    span(Z, J Z).

    The basis is Bop-orthonormalised through the eigendecomposition of its
    Gram matrix, leaving out the directions whose Gram eigenvalue is below
    ``cutoff`` times the largest (dependent columns, or the kernel of a
    semi-definite Bop). With ``j_closure``, the space is the J-closure of
    span(Z) (exact Kramers pairs), for Aop and Bop that commute with
    :func:`J` (complex forms of quaternionic matrices): their matrices on
    [Z, J Z] come from ``Aop @ Z`` and ``Bop @ Z`` (:func:`_j_closed_gram`),
    so neither J Z nor the products on it are formed, and the Ritz vectors
    are ``Z W_1 + J(Z conj(W_2))``. Returns the Ritz values (ascending) and
    the Bop-orthonormal Ritz vectors (n, rank). One BLAS thread, as in
    :func:`eigenpairs`: with two, this step took 5.1 s instead of 0.9 s on
    bunny_fine (k = 50) on the project's busy 2-core machine.
    """
    with single_threaded():
        if j_closure:
            G, A = _j_closed_gram(Z, Bop @ Z), _j_closed_gram(Z, Aop @ Z)
        else:
            BZ = Bop @ Z
            G = Z.conj().T @ BZ
        g, U = np.linalg.eigh(0.5 * (G + G.conj().T))
        keep = g > cutoff * g.max()
        W = U[:, keep] / np.sqrt(g[keep])
        if j_closure:
            T = W.conj().T @ A @ W
        else:
            basis = Z @ W
            T = basis.conj().T @ (Aop @ basis)
        t, Y = np.linalg.eigh(0.5 * (T + T.conj().T))
        if not j_closure:
            return t, basis @ Y
        c, WY = Z.shape[1], W @ Y
        return t, Z @ WY[:c] + J(Z @ WY[c:].conj())
