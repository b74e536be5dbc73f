"""Sparse factorisations of the positive definite matrices of the package.

Every matrix that :mod:`dirac` factorises for a spectrum, a solve of the
Dirac equation, the Poisson solve for new positions or a baseline is
Hermitian positive definite. This module is the one place where they are
factorised, behind :func:`factorize`, with one of two backends:

* ``"cholmod"``: the supernodal Cholesky factorisation of CHOLMOD (Chen,
  Davis, Hager and Rajamanickam 2008) through scikit-sparse, when it is
  importable. It stores one triangular factor instead of two; measured on
  this project's 2-core machine, it factorises the complex Eq. 26 matrix
  of ``icosphere(6)`` 4-5x faster than SuperLU, with half the entries.
* ``"superlu"``: scipy's SuperLU without pivoting (a positive definite
  matrix needs none) in symmetric mode; what a plain ``pip install`` gets.

Both use the same METIS nested-dissection order (:mod:`dirac.ordering`), so
that they agree to round-off. The environment variable ``DIRAC_SOLVER``
(``cholmod`` or ``superlu``) selects one; :func:`backend` says which is in
use. The ordering (the symbolic analysis, for CHOLMOD) of the last few
sparsity patterns is remembered, so that a sequence of matrices with one
pattern (the iterations of :func:`dirac.fair` and
:func:`dirac.transfer_curvature_iterative`, several shifts or rho on one
mesh) orders it once. For the ordering a pattern is taken by its 2x2
quaternion blocks (scalar entries for real matrices), as entries that
cancel exactly vary from one matrix of a mesh to the next; CHOLMOD's
symbolic analysis, cheap once the order is known, follows the exact
pattern.

Indefinite matrices (a shift inside the spectrum) are factorised by SuperLU
with threshold pivoting on the diagonal, whatever the backend.
"""

import hashlib
import os
from collections import OrderedDict
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from .ordering import nested_dissection

try:
    from sksparse import cholmod as _cholmod
except ImportError:             # the pure-pip route: SuperLU
    _cholmod = None

__all__ = ["BACKENDS", "backend", "cholmod_available", "Factor", "FactorCache", "factorize",
           "single_threaded"]

BACKENDS = ("cholmod", "superlu")
"""The factorisation backends, in order of preference."""

_ANALYSES = OrderedDict()       # (kind, pattern digest) -> analysis, most recent last
_KEEP_ANALYSES = 8


def cholmod_available():
    """True when scikit-sparse (CHOLMOD) can be imported."""
    return _cholmod is not None


def backend():
    """The name of the factorisation backend in use, ``"cholmod"`` or ``"superlu"``.

    ``DIRAC_SOLVER`` chooses; unset or empty, CHOLMOD when scikit-sparse is
    importable, else SuperLU.

    Raises
    ------
    ValueError
        If ``DIRAC_SOLVER`` names no backend.
    ImportError
        If ``DIRAC_SOLVER=cholmod`` but scikit-sparse is not importable.
    """
    choice = os.environ.get("DIRAC_SOLVER", "").strip().lower()
    if not choice:
        return "cholmod" if _cholmod is not None else "superlu"
    if choice not in BACKENDS:
        raise ValueError(f"DIRAC_SOLVER must be one of {', '.join(BACKENDS)} (or unset), "
                         f"got {os.environ['DIRAC_SOLVER']!r}")
    if choice == "cholmod" and _cholmod is None:
        raise ImportError("DIRAC_SOLVER=cholmod, but scikit-sparse is not importable: "
                          "install SuiteSparse (e.g. apt-get install libsuitesparse-dev) "
                          "and then pip install -e .[fast], or unset DIRAC_SOLVER")
    return choice


@contextmanager
def single_threaded():
    """Run the block inside with one BLAS thread in every loaded BLAS.

    The sparse solves (a few right-hand sides) and the tall, thin products of
    the eigensolver are too small to share among threads: on the project's
    2-core machine, two OpenBLAS threads made them 1.6x slower. Limiting the
    threads here gives a notebook opened by hand (no ``OMP_NUM_THREADS``)
    the speed of ``make``.
    """
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _digest(*arrays):
    """A key for the exact content of some arrays."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(a.view(np.uint8))
        h.update(f"{a.shape}{a.dtype}".encode())
    return h.hexdigest()


class Factor:
    """A factorisation of a sparse Hermitian matrix, ready to solve with.

    Made by :func:`factorize`. ``factor.solve(b)`` returns ``A^{-1} b`` for
    an (N,) or (N, c) array b (complex if A is).

    Attributes
    ----------
    backend : str
        ``"cholmod"`` or ``"superlu"``.
    nnz : int
        Stored nonzeros of the factors (L for CHOLMOD, L + U for SuperLU).
    """

    def __init__(self, solver, order, backend, nnz):
        self._solver, self._order = solver, order
        self._inverse = np.argsort(order)
        self.backend, self.nnz = backend, int(nnz)

    def solve(self, b):
        """``A^{-1} b`` for b of shape (N,) or (N, c)."""
        x = self._solver(np.ascontiguousarray(b[self._order]))
        return x[self._inverse]


def _block(matrix):
    """Unknowns per node: 2 for the complex form of a quaternionic matrix."""
    return 2 if matrix.dtype.kind == "c" and matrix.shape[0] % 2 == 0 else 1


def _tiles(matrix, block):
    """The block x block tiles of ``matrix`` that hold an entry, as sorted
    flat indices: the pattern up to entries that cancelled exactly in the
    sparse products that built the matrix (scipy drops those), so that the
    matrices of one mesh share it."""
    coo = matrix.tocoo()
    nodes = matrix.shape[0] // block
    return np.unique((coo.row // block).astype(np.int64) * nodes + coo.col // block)


def _pattern_key(matrix, tiles):
    return _digest(tiles, np.array([_block(matrix), matrix.shape[0]]),
                   np.array(matrix.dtype.kind))


def _remember(key, make):
    """The analysis under ``key``, made by ``make()`` unless remembered."""
    if key in _ANALYSES:
        _ANALYSES.move_to_end(key)
    else:
        _ANALYSES[key] = make()
        while len(_ANALYSES) > _KEEP_ANALYSES:
            _ANALYSES.popitem(last=False)
    return _ANALYSES[key]


def _ordering(matrix):
    """The METIS order of ``matrix`` (CSR, canonical), remembered for the
    pattern of its tiles."""
    block = _block(matrix)
    key = ("order", _pattern_key(matrix, _tiles(matrix, block)))
    return _remember(key, lambda: nested_dissection(matrix, block=block))


def _symbolic(permuted):
    """CHOLMOD's symbolic factorisation of the (permuted, CSC) matrix,
    remembered for its exact pattern: cheap once the order is known."""
    key = ("cholmod", _digest(permuted.indptr, permuted.indices, np.array(permuted.dtype.kind)))
    return _remember(key, lambda: _cholmod.analyze(permuted, mode="supernodal",
                                                   ordering_method="natural"))


def factorize(matrix, definite=True):
    """Factorise a sparse Hermitian matrix with the selected backend.

    Parameters
    ----------
    matrix : (N, N) sparse matrix
        Hermitian (real symmetric or complex Hermitian); positive definite
        unless ``definite`` is False. A complex matrix of even size is taken
        as the complex form of a quaternionic one: the ordering keeps the
        unknowns 2i, 2i + 1 of each quaternion together.
    definite : bool
        True: a Cholesky-type factorisation without pivoting (CHOLMOD, or
        SuperLU in symmetric mode). False: SuperLU with threshold pivoting
        on the diagonal (0.1), for shifts inside the spectrum.

    Returns
    -------
    Factor

    Raises
    ------
    ValueError
        If a definite factorisation meets a non-positive pivot (the matrix
        is not positive definite to working precision).
    """
    name = backend() if definite else "superlu"
    matrix = sp.csr_matrix(matrix)
    matrix.sum_duplicates()
    matrix.sort_indices()
    order = _ordering(matrix)
    permuted = matrix[order][:, order].tocsc()
    if name == "cholmod":
        try:
            factor = _symbolic(permuted).cholesky(permuted)
        except _cholmod.CholmodNotPositiveDefiniteError as err:
            raise ValueError(f"the matrix is not positive definite: {err}") from None
        return Factor(factor.solve_A, order, name, factor.L().nnz)
    try:
        lu = sla.splu(permuted, permc_spec="NATURAL",
                      diag_pivot_thresh=0.0 if definite else 0.1,
                      options=dict(SymmetricMode=True))
    except RuntimeError as err:                 # "Factor is exactly singular"
        raise ValueError(f"the matrix could not be factorised: {err}") from None
    return Factor(lu.solve, order, name, lu.nnz)


class FactorCache:
    """The factorisation kept between calls of :func:`dirac.eigensolver.eigenpairs`.

    The very same matrix (same pattern, same values, same backend) reuses
    its factorisation, so that repeated solves with one operator (several
    k, several right-hand sides) factorise it once; a matrix with the
    pattern of a recent one reuses its ordering (and CHOLMOD's symbolic
    analysis) in any case. Only the most recent factorisation is kept (they
    are large).
    """

    def __init__(self):
        self._key, self._factor = None, None

    def factor(self, matrix, definite=True):
        """:func:`factorize` ``matrix``, unless it is the matrix of the last call."""
        matrix = sp.csr_matrix(matrix)
        key = (_digest(matrix.indptr, matrix.indices, matrix.data), definite,
               backend() if definite else "superlu")
        if self._key != key:
            self._key, self._factor = None, None          # free the old one first
            self._factor = factorize(matrix, definite)
            self._key = key
        return self._factor
