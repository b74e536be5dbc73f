"""Intel MKL PARDISO for complex Hermitian positive definite matrices, by ctypes.

The ``mkl`` wheel on PyPI ships MKL's single dynamic library (``mkl_rt``)
but no Python binding; ``pypardiso`` binds only real matrices. This module
calls PARDISO (Schenk and Gaertner 2004) through ctypes with matrix type 4
(complex Hermitian positive definite: a Cholesky factorisation; type 2 for
real symmetric positive definite matrices) on a matrix
already put in the caller's elimination order, which PARDISO is told to keep
(``iparm[4] = 1`` with the identity permutation), so that it factorises in
the METIS order of :mod:`dirac.ordering` like the other backends.

MKL runs on one thread: the sequential threading layer is selected when the
library is loaded, before any other MKL call (afterwards MKL ignores the
request), and every call also sets MKL's thread-local count to 1 and restores
it, so a process whose MKL was loaded by someone else is neither threaded by
us nor left limited.
"""

import ctypes
import importlib.metadata
import os
import threading
import weakref

import numpy as np
import scipy.sparse as sp

__all__ = ["PardisoFactor", "available", "library_path"]

_LOCK = threading.Lock()
_LIB = None
_SEQUENTIAL, _LP64 = 1, 0           # MKL_THREADING_SEQUENTIAL, MKL_INTERFACE_LP64
_MTYPE = {"f": 2, "c": 4}           # PARDISO: real symmetric / complex Hermitian, definite


def library_path():
    """The path of ``mkl_rt`` from the installed ``mkl`` distribution, or None."""
    try:
        files = importlib.metadata.files("mkl") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in files:
        name = os.path.basename(str(f))
        if name.startswith(("libmkl_rt.so", "mkl_rt.")) and not name.endswith(".lib"):
            path = f.locate()
            if os.path.exists(path):
                return str(path)
    return None


def available():
    """True when the ``mkl`` wheel's ``mkl_rt`` library is installed."""
    return library_path() is not None


def _library():
    """``mkl_rt``, loaded once with the sequential threading layer."""
    global _LIB
    with _LOCK:
        if _LIB is None:
            path = library_path()
            if path is None:
                raise ImportError("MKL PARDISO needs the mkl wheel: pip install -e .[pardiso]")
            lib = ctypes.CDLL(path)
            # both must precede every other MKL call to take effect
            lib.MKL_Set_Threading_Layer(ctypes.c_int(_SEQUENTIAL))
            lib.MKL_Set_Interface_Layer(ctypes.c_int(_LP64))
            lib.MKL_Set_Num_Threads_Local.restype = ctypes.c_int
            lib.pardiso.restype = None
            _LIB = lib
    return _LIB


def _pointer(array):
    return array.ctypes.data_as(ctypes.c_void_p)


class PardisoFactor:
    """The PARDISO Cholesky factorisation of a complex Hermitian positive
    definite matrix, in its given order.

    Parameters
    ----------
    matrix : (N, N) sparse matrix
        Hermitian (complex) or symmetric (real) positive definite; only its
        upper triangle is read.

    Attributes
    ----------
    nnz : int
        Nonzeros of the factor, as PARDISO reports them.

    Raises
    ------
    ValueError
        If the matrix is not positive definite (PARDISO error -4).
    MemoryError
        If PARDISO runs out of memory (error -2).
    """

    def __init__(self, matrix):
        kind = "c" if matrix.dtype.kind == "c" else "f"
        self._dtype = np.complex128 if kind == "c" else np.float64
        upper = sp.triu(sp.csr_matrix(matrix, dtype=self._dtype), format="csr")
        upper.sort_indices()
        self._n = upper.shape[0]
        self._handle = _Handle(upper, _MTYPE[kind])
        dummies = np.zeros(1, self._dtype), np.zeros(1, self._dtype), 1
        # weakref.finalize frees PARDISO's memory when the factor goes, and
        # at exit while numpy and ctypes still work (a __del__ met
        # "sys.meta_path is None" there)
        self._free = weakref.finalize(self, self._handle.call, -1, *dummies)
        try:
            self._handle.call(12, *dummies)                 # analyse + factorise
        except Exception:
            self._free()
            raise
        self.nnz = int(self._handle.iparm[17])

    def solve(self, b):
        """``A^{-1} b`` for b of shape (N,) or (N, c)."""
        b = np.asarray(b)
        if b.dtype.kind == "c" and self._dtype is np.float64:    # a real factor
            return self.solve(b.real) + 1j * self.solve(b.imag)
        rhs = np.asfortranarray(b.reshape(self._n, -1), dtype=self._dtype)
        x = np.empty_like(rhs, order="F")
        self._handle.call(33, rhs, x, rhs.shape[1])
        return x.reshape(b.shape)

    def release(self):
        """Free PARDISO's memory of this factor (phase -1) now; otherwise it
        is freed when the factor is garbage-collected, or at exit."""
        self._free()


class _Handle:
    """PARDISO's handle of one factorisation and the arrays it reads again in
    every solve (kept alive here). One call at a time: two threads solving
    with one handle at once crashed the process ("free(): invalid
    pointer")."""

    def __init__(self, upper, mtype):
        self.lock = threading.Lock()
        self.lib, self.mtype, self.n = _library(), mtype, upper.shape[0]
        self.a = np.ascontiguousarray(upper.data)
        self.ia = np.ascontiguousarray(upper.indptr, dtype=np.int32)
        self.ja = np.ascontiguousarray(upper.indices, dtype=np.int32)
        self.perm = np.arange(self.n, dtype=np.int32)
        self.pt = np.zeros(64, dtype=np.int64)          # the solver's handle
        self.iparm = np.zeros(64, dtype=np.int32)
        self.iparm[[0, 4, 17, 34]] = (1, 1, -1, 1)     # own iparm, given order,
        #                                                 report nnz, 0-based

    def call(self, phase, b, x, nrhs):
        error = ctypes.c_int32(0)
        with self.lock:
            self._call(phase, b, x, nrhs, error)
        if error.value == -4:
            raise ValueError("the matrix is not positive definite (PARDISO error -4)")
        if error.value == -2:
            raise MemoryError("PARDISO ran out of memory while factorising")
        if error.value != 0:
            raise RuntimeError(f"PARDISO failed with error {error.value} in phase {phase}")

    def _call(self, phase, b, x, nrhs, error):
        c = ctypes.c_int32
        previous = self.lib.MKL_Set_Num_Threads_Local(ctypes.c_int(1))
        try:
            self.lib.pardiso(_pointer(self.pt), ctypes.byref(c(1)), ctypes.byref(c(1)),
                             ctypes.byref(c(self.mtype)), ctypes.byref(c(phase)),
                             ctypes.byref(c(self.n)), _pointer(self.a), _pointer(self.ia),
                             _pointer(self.ja), _pointer(self.perm), ctypes.byref(c(nrhs)),
                             _pointer(self.iparm), ctypes.byref(c(0)), _pointer(b),
                             _pointer(x), ctypes.byref(error))
        finally:
            self.lib.MKL_Set_Num_Threads_Local(ctypes.c_int(previous))
