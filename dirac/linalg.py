"""Sparse factorisations of the positive definite matrices of the package.

Every matrix that :mod:`dirac` factorises for a spectrum, a solve of the
Dirac equation, the Poisson solve for new positions or a baseline is
Hermitian positive definite. This module is the one place where they are
factorised, behind :func:`factorize`, by one of four backends (the order of
preference of ``DIRAC_SOLVER=auto``, the default):

* ``"cholmod"``: the supernodal Cholesky factorisation of CHOLMOD (Chen,
  Davis, Hager and Rajamanickam 2008) through scikit-sparse (conda, or
  SuiteSparse plus ``pip install -e .[fast]``); both its APIs, 0.4 and
  0.5, are supported.
* ``"pardiso"``: Intel MKL PARDISO (Cholesky of complex Hermitian positive
  definite matrices, type 4) from the ``mkl`` wheel, through ctypes
  (:mod:`dirac.pardiso`; ``pip install -e .[pardiso]``: x86-64 only, about
  700 MB installed).
* ``"cvxopt"``: CHOLMOD as bundled in the cvxopt wheel (``pip install -e
  .[cvxopt]``, about 20 MB, also for macOS arm64).
* ``"superlu"``: scipy's SuperLU without pivoting (a positive definite
  matrix needs none) in symmetric mode; what a plain ``pip install`` gets.

Each factorises the matrix in the same METIS nested-dissection order
(:mod:`dirac.ordering`), so that they agree to round-off; each is one
function of the permuted matrix that returns a solve and its factor's
entries (:data:`_FACTORISERS`). ``DIRAC_SOLVER`` (``auto``, unset, or a
backend's name) selects one; :func:`backend` says which is in use. The
ordering (the symbolic analysis, for CHOLMOD) of the last few sparsity
patterns is remembered, so that a sequence of matrices with one pattern (the
iterations of :func:`dirac.fair` and :func:`dirac.transfer_curvature_iterative`,
several shifts or rho on one mesh) orders it once. For the ordering a pattern
is taken by its 2x2 quaternion blocks (scalar entries for real matrices), as
entries that cancel exactly vary from one matrix of a mesh to the next;
CHOLMOD's symbolic analysis, cheap once the order is known, follows the exact
pattern.

Before factorising, :func:`factorize` estimates the memory the factor will
take and refuses with a :class:`MemoryError` naming the estimate and the
limit (``ulimit -v``, or the memory available) when it cannot fit.

Indefinite matrices (a shift inside the spectrum) are factorised by SuperLU
with threshold pivoting on the diagonal, whatever the backend.
"""

import hashlib
import importlib.util
import os
import resource
import threading
from collections import OrderedDict
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from . import pardiso
from .ordering import nested_dissection

try:
    from sksparse import cholmod as _cholmod
except ImportError:             # the pure-pip route: SuperLU
    _cholmod = None

__all__ = ["BACKENDS", "available_backends", "backend", "cholmod_available", "estimated_bytes",
           "Factor", "FactorCache", "factorize", "single_threaded"]

BACKENDS = ("cholmod", "pardiso", "cvxopt", "superlu")
"""The factorisation backends, in the order of preference of ``auto``."""

_INSTALL = {
    "cholmod": "install SuiteSparse (e.g. apt-get install libsuitesparse-dev) and then "
               "pip install -e .[fast], or conda install -c conda-forge scikit-sparse",
    "pardiso": "pip install -e .[pardiso] (the mkl wheel, x86-64 only)",
    "cvxopt": "pip install -e .[cvxopt]",
}

_ANALYSES = OrderedDict()       # (kind, pattern digest) -> analysis, most recent last
_KEEP_ANALYSES = 8


def cholmod_available():
    """True when scikit-sparse (CHOLMOD) can be imported."""
    return _cholmod is not None


def _importable(name):
    if name == "cholmod":
        return _cholmod is not None
    if name == "pardiso":
        return pardiso.available()
    if name == "cvxopt":
        return importlib.util.find_spec("cvxopt") is not None
    return True


def available_backends():
    """The backends that can be used here, in the order of preference."""
    return tuple(name for name in BACKENDS if _importable(name))


def backend():
    """The name of the factorisation backend in use, one of :data:`BACKENDS`.

    ``DIRAC_SOLVER`` chooses; unset, empty or ``auto``, the first of
    :data:`BACKENDS` that is importable (SuperLU on a plain pip install).

    Raises
    ------
    ValueError
        If ``DIRAC_SOLVER`` names no backend.
    ImportError
        If ``DIRAC_SOLVER`` names a backend that is not installed.
    """
    choice = os.environ.get("DIRAC_SOLVER", "").strip().lower()
    if choice in ("", "auto"):
        return available_backends()[0]
    if choice not in BACKENDS:
        raise ValueError(f"DIRAC_SOLVER must be auto or one of {', '.join(BACKENDS)} (or "
                         f"unset), got {os.environ['DIRAC_SOLVER']!r}")
    if not _importable(choice):
        raise ImportError(f"DIRAC_SOLVER={choice}, but it is not installed: "
                          f"{_INSTALL[choice]}; or unset DIRAC_SOLVER")
    return choice


_LIMIT_LOCK = threading.Lock()
_CVXOPT_LOCK = threading.Lock()
_limit = {"depth": 0, "limiter": None}


def _load(name):
    """Load a backend's libraries, so that a thread limit reaches them."""
    if name == "pardiso":
        pardiso._library()
    elif name == "cvxopt":
        import cvxopt.cholmod  # noqa: F401


@contextmanager
def single_threaded():
    """Run the block inside with one BLAS thread in every loaded BLAS.

    The sparse solves (a few right-hand sides) and the tall, thin products of
    the eigensolver are too small to share among threads: on the project's
    2-core machine, two OpenBLAS threads made them 1.6x slower. Limiting the
    threads here gives a notebook opened by hand (no ``OMP_NUM_THREADS``)
    the speed of ``make``.

    The BLAS limits of threadpoolctl hold for the whole process, so blocks
    running at once in several threads share one limit: the first to enter
    sets it, the last to leave restores the caller's, and nothing is left
    limited afterwards. The selected backend's libraries are loaded first (a
    limit only reaches libraries already loaded); MKL runs sequentially in
    any case (:mod:`dirac.pardiso`).
    """
    with _LIMIT_LOCK:
        if _limit["depth"] == 0:
            try:
                _load(backend())
            except (ImportError, ValueError):
                pass                            # reported where the factor is made
            _limit["limiter"] = threadpool_limits(limits=1, user_api="blas")
        _limit["depth"] += 1
    try:
        yield
    finally:
        with _LIMIT_LOCK:
            _limit["depth"] -= 1
            if _limit["depth"] == 0:
                _limit["limiter"].restore_original_limits()
                _limit["limiter"] = None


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
        One of :data:`BACKENDS`.
    nnz : int or None
        Stored nonzeros of the factors (L for a Cholesky factorisation,
        L + U for SuperLU); None where the backend cannot count them without
        copying the factor (cvxopt, scikit-sparse 0.4).
    """

    def __init__(self, solver, order, backend, nnz):
        self._solver, self._order = solver, order
        self._inverse = np.argsort(order)
        self.backend, self.nnz = backend, None if nnz is None else int(nnz)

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
    tiles = sp.csr_matrix((np.ones(coo.nnz, dtype=np.int8), (coo.row // block, coo.col // block)),
                          shape=(nodes, nodes))
    tiles.sum_duplicates()              # sorted and unique in each row (no sort of all)
    starts = np.arange(nodes, dtype=np.int64) * nodes
    return np.repeat(starts, np.diff(tiles.indptr)) + tiles.indices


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


def _cholmod_factor(permuted):
    """CHOLMOD through scikit-sparse, in the given order: 0.5 (``CholeskyFactor``,
    the API of conda-forge today) or 0.4 (``analyze``). The symbolic analysis,
    cheap once the order is known, is remembered for the exact pattern."""
    key = ("cholmod", _digest(permuted.indptr, permuted.indices, np.array(permuted.dtype.kind)))
    try:
        if hasattr(_cholmod, "CholeskyFactor"):                       # 0.5
            analysis = _remember(key, lambda: _cholmod.CholeskyFactor(
                permuted, order="natural", supernodal_mode="supernodal"))
            factor = analysis.copy().factorize(permuted)
            return factor.solve, factor.nnz
        analysis = _remember(key, lambda: _cholmod.analyze(permuted, mode="supernodal",
                                                           ordering_method="natural"))
        factor = analysis.cholesky(permuted)                          # 0.4
        return factor.solve_A, None
    except _cholmod.CholmodNotPositiveDefiniteError as err:
        raise ValueError(f"the matrix is not positive definite: {err}") from None


def _pardiso_factor(permuted):
    factor = pardiso.PardisoFactor(permuted)
    return factor.solve, factor.nnz


def _cvxopt_factor(permuted):
    """CHOLMOD as bundled with cvxopt, in the given order (the identity
    permutation on the permuted matrix)."""
    import cvxopt
    import cvxopt.cholmod as cholmod
    lower = sp.tril(permuted, format="coo")
    n, kind = permuted.shape[0], "z" if permuted.dtype.kind == "c" else "d"
    A = cvxopt.spmatrix(cvxopt.matrix(lower.data.astype(complex if kind == "z" else float)),
                        cvxopt.matrix(lower.row.astype(np.int64)),
                        cvxopt.matrix(lower.col.astype(np.int64)), (n, n), kind)
    # supernodal L L^H, and only the given order (by default CHOLMOD also
    # tries AMD and keeps the better of the two); the caller's options back after
    with _CVXOPT_LOCK:                                  # the options are module-global
        saved = dict(cholmod.options)
        cholmod.options.update(supernodal=2, nmethods=1)
        try:
            F = cholmod.symbolic(A, p=cvxopt.matrix(np.arange(n, dtype=np.int64)), uplo="L")
        finally:
            cholmod.options.clear()
            cholmod.options.update(saved)
    try:
        cholmod.numeric(A, F)
    except ArithmeticError as err:
        raise ValueError(f"the matrix is not positive definite: {err}") from None

    def solve(b):
        if b.dtype.kind == "c" and kind == "d":
            return solve(b.real) + 1j * solve(b.imag)
        x = cvxopt.matrix(np.asfortranarray(b.reshape(n, -1), dtype=complex if kind == "z"
                                            else float))
        cholmod.solve(F, x)                             # in place
        return np.array(x).reshape(b.shape)

    return solve, None


def _superlu_factor(permuted, definite=True):
    try:
        lu = sla.splu(permuted, permc_spec="NATURAL",
                      diag_pivot_thresh=0.0 if definite else 0.1,
                      options=dict(SymmetricMode=True))
    except RuntimeError as err:                 # "Factor is exactly singular"
        raise ValueError(f"the matrix could not be factorised: {err}") from None
    return lu.solve, lu.nnz


_FACTORISERS = {"cholmod": _cholmod_factor, "pardiso": _pardiso_factor,
                "cvxopt": _cvxopt_factor, "superlu": _superlu_factor}
"""Each backend: the permuted (CSC, canonical) matrix -> (solve, nnz or None)."""

_FILL = 36
"""Entries of L + U per unknown and per bit of the size, ``nnz <= _FILL N log2 N``
for the METIS-ordered 2-ring matrices of meshes: measured 20-31 from
icosphere(3) to icosphere(5), spot, bunny and bunny_fine, and 32 for
icosphere(6) (819 MiB with SuperLU); a Cholesky factor holds half."""


def _headroom():
    """Bytes this process may still allocate, and what limits them: the
    address-space limit (``ulimit -v``) less what is mapped, else the memory
    the system has available (Linux); (None, None) where neither is known."""
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    try:
        if soft != resource.RLIM_INFINITY:
            with open("/proc/self/status") as f:
                size = next(int(line.split()[1]) for line in f if line.startswith("VmSize:"))
            return soft - 1024 * size, ("the address-space limit (ulimit -v) of "
                                        f"{soft / 2**30:.2f} GiB")
        with open("/proc/meminfo") as f:
            info = {line.split(":")[0]: int(line.split()[1]) for line in f}
        free = 1024 * (info["MemAvailable"] + info.get("SwapFree", 0))
        return free, "the memory available"
    except (OSError, StopIteration, KeyError, ValueError):
        return None, None


def estimated_bytes(matrix, name):
    """An estimate of the memory of the factor of ``matrix`` (N, N) by backend
    ``name``: :data:`_FILL` entries per unknown and bit of N (half of them for
    a Cholesky factor), each a value and an index (bytes)."""
    N = matrix.shape[0]
    entries = _FILL * N * np.log2(max(N, 2)) * (1.0 if name == "superlu" else 0.5)
    return entries * (matrix.dtype.itemsize + 4)


def _check_memory(matrix, name):
    """Refuse, before factorising, a factor that cannot fit."""
    need = estimated_bytes(matrix, name)
    room, limit = _headroom()
    if room is not None and need > room:
        raise MemoryError(f"factorising a {matrix.shape[0]} x {matrix.shape[0]} matrix with "
                          f"{name} needs about {need / 2**30:.2f} GiB (estimate), but "
                          f"{limit} leaves {max(room, 0) / 2**30:.2f} GiB: use a coarser "
                          "mesh or a machine with more memory")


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
        True: a Cholesky-type factorisation without pivoting (CHOLMOD,
        PARDISO, cvxopt's CHOLMOD, or SuperLU in symmetric mode). False:
        SuperLU with threshold pivoting on the diagonal (0.1), for shifts
        inside the spectrum.

    Returns
    -------
    Factor

    Raises
    ------
    ValueError
        If a definite factorisation meets a non-positive pivot (the matrix
        is not positive definite to working precision).
    MemoryError
        If the factor would not fit (estimated before factorising: the
        message names the estimate and the limit), or did not.
    """
    name = backend() if definite else "superlu"
    matrix = sp.csr_matrix(matrix)
    matrix.sum_duplicates()
    matrix.sort_indices()
    _check_memory(matrix, name)
    order = _ordering(matrix)
    permuted = matrix[order][:, order].tocsc()
    try:
        if name == "superlu":
            solve, nnz = _superlu_factor(permuted, definite)
        else:
            solve, nnz = _FACTORISERS[name](permuted)
    except MemoryError:
        raise MemoryError(f"out of memory factorising a {matrix.shape[0]} x "
                          f"{matrix.shape[0]} matrix with {name} (estimated "
                          f"{estimated_bytes(matrix, name) / 2**30:.2f} GiB): use a coarser "
                          "mesh or a machine with more memory") from None
    return Factor(solve, order, name, nnz)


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
        self._key, self._factor, self._bytes = None, None, 0

    def factor(self, matrix, definite=True):
        """:func:`factorize` ``matrix``, unless it is the matrix of the last call."""
        matrix = sp.csr_matrix(matrix)
        name = backend() if definite else "superlu"
        key = (_digest(matrix.indptr, matrix.indices, matrix.data), definite, name)
        if self._key != key:
            self.release()                                # free the old one first
            self._factor = factorize(matrix, definite)
            self._key, self._bytes = key, estimated_bytes(matrix, name)
        return self._factor

    def release(self, larger_than=0):
        """Forget the factorisation if its estimated size (bytes,
        :func:`estimated_bytes`) exceeds ``larger_than``; the ordering stays
        remembered, so that the next one costs only the numeric part."""
        if self._bytes > larger_than:
            self._key, self._factor, self._bytes = None, None, 0
