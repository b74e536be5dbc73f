"""Fill-reducing orderings for the sparse factorisations of :mod:`dirac.linalg`.

The matrices of Eqs. 25-27 couple each vertex (or face) with its 2-ring.
Minimum-degree orderings of such mesh graphs leave long chains of dependent
columns that factorise slowly (on ``icosphere(6)``, SuperLU's minimum degree
gives 64M nonzeros in 87 s). Nested dissection (George 1973) splits the graph
by a small separator, orders both halves recursively and the separator last;
METIS (Karypis and Kumar 1998, through ``pymetis``) finds the separators
from the graph alone. Measured against the geometric dissection this module
used before (planes through the median of the node positions): on
``bunny_fine`` 18 % less fill and a 1.6x faster SuperLU factorisation, on
``icosphere(6)`` 9 % less fill and 1.1-1.3x faster, so that one is gone.

METIS runs in a child Python process of its own. It draws its random choices
from the C library's ``rand()``, one stream for the whole process, which it
reseeds with ``srand(4321)`` at the start of each call: its order is a
function of the graph only if no other thread calls ``rand()`` while it
runs. libzmq's I/O threads do, twice for each reconnect attempt (the random
part of the delay), and each socket of a Jupyter client whose kernel has
gone retries every 0.1-0.2 s; the test process has such clients
(``tests/test_figures.py`` runs notebooks with
:func:`dirac.repro.figures.run_notebook` in it), and there two orders of one
graph differed in about 1 test-suite run of 14. A seed in METIS's options
cannot help, the stream is shared; a child process, without other threads,
can. One child serves the process: about 0.1 s to start it, once (orders
are also reused, :mod:`dirac.linalg`).
"""

import atexit
import os
import subprocess
import sys
import threading

import numpy as np
import scipy.sparse as sp

__all__ = ["nested_dissection"]


def nested_dissection(graph, block=1):
    """A METIS nested-dissection elimination order of a sparse matrix's graph.

    Parameters
    ----------
    graph : (N, N) sparse matrix
        Its nonzero pattern, symmetrised, is the graph; values are ignored.
    block : int
        Unknowns per node: rows ``block*i ... block*i + block - 1`` form
        node i (e.g. 2 for the complex form of a quaternionic matrix, whose
        2x2 blocks are then kept together, so that right multiplication by
        j commutes with the permutation). N must be a multiple of block.

    Returns
    -------
    order : (N,) int array
        A permutation: ``order[i]`` is the unknown eliminated i-th, so that
        ``matrix[order][:, order]`` is the reordered matrix. A function of
        the pattern and block alone, whatever else runs in the process.
    """
    graph = sp.csr_matrix(graph)
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise ValueError(f"block must be a positive integer, got {block!r}")
    N = graph.shape[0]
    if graph.shape != (N, N) or N % block:
        raise ValueError(f"need a square matrix whose size is a multiple of block={block}, "
                         f"got shape {graph.shape}")
    n = N // block
    coo = graph.tocoo()
    rows, cols = coo.row // block, coo.col // block
    off = rows != cols
    nodes = sp.coo_matrix((np.ones(2 * off.sum(), dtype=np.int8),
                           (np.r_[rows[off], cols[off]], np.r_[cols[off], rows[off]])),
                          shape=(n, n)).tocsr()
    nodes.sum_duplicates()
    if nodes.nnz == 0:                      # no edges: any order is fill-free
        order = np.arange(n)
    else:
        order = _metis_order(nodes.indptr, nodes.indices)
    return (block * order[:, None] + np.arange(block)).ravel()


# the child: reads graphs (a length, then n, xadj (n + 1) and adjncy, as
# int64) from stdin until it closes, and writes each one's order. It ignores
# SIGINT, which is the parent's to handle: Jupyter interrupts (and, shutting
# down, signals) the kernel's whole process group, which killed the child
# with a KeyboardInterrupt traceback on the kernel's stderr
_CHILD = """
import array, signal, struct, sys
signal.signal(signal.SIGINT, signal.SIG_IGN)
import pymetis
read, write = sys.stdin.buffer.read, sys.stdout.buffer.write
while len(head := read(8)) == 8:
    graph = array.array("q", read(8 * struct.unpack("q", head)[0]))
    n = graph[0]
    order = pymetis.nested_dissection(pymetis.CSRAdjacency(graph[1:n + 2], graph[n + 2:]))[0]
    write(array.array("q", order).tobytes())
    sys.stdout.buffer.flush()
"""
_WORKER = {"process": None, "pid": None}
_WORKER_LOCK = threading.Lock()


def _worker():
    """The child process of this process (started on first use, and again
    after a fork or if it died); it ends when this process closes its stdin."""
    process = _WORKER["process"]
    if process is None or _WORKER["pid"] != os.getpid() or process.poll() is not None:
        process = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE,
                                   stdout=subprocess.PIPE)
        _WORKER.update(process=process, pid=os.getpid())
    return process


@atexit.register
def _end_worker(kill=False):
    """End the child: close its pipes (it ends with its stdin) and wait for
    it. With ``kill``, kill it first and forget it: after an exchange that
    did not finish, its pipe may still bring that exchange's answer."""
    process = _WORKER["process"]
    if kill:
        _WORKER["process"] = None
    if process is not None and _WORKER["pid"] == os.getpid():
        if kill:
            process.kill()
        for stream in (process.stdin, process.stdout):
            try:
                stream.close()
            except OSError:
                pass
        process.wait()


def _metis_order(xadj, adjncy):
    """METIS_NodeND's order of the graph (xadj, adjncy), computed in a child
    process, where no other thread draws from the ``rand()`` that METIS
    draws from (see the module docstring). One child serves every call of
    the process: about 0.1 s to start, then the call's own time."""
    n = len(xadj) - 1
    graph = np.concatenate([[n], xadj, adjncy]).astype(np.int64)
    message = np.int64(graph.size).tobytes() + graph.tobytes()
    with _WORKER_LOCK:
        for _ in range(2):                      # a dead child is replaced once
            try:
                process = _worker()
                process.stdin.write(message)
                process.stdin.flush()
                order = np.frombuffer(process.stdout.read(8 * n), dtype=np.int64)
            except OSError:                     # no interpreter to start, or a broken pipe
                order = None
            except BaseException:               # interrupted (Ctrl-C) in the exchange: the
                _end_worker(kill=True)          # next call would read this one's answer
                raise
            if order is not None and order.size == n:
                return order.copy()
            _end_worker(kill=True)
    # no child could do it (an embedded Python without an interpreter to
    # start): here, then
    import pymetis
    adjacency = pymetis.CSRAdjacency(np.asarray(xadj, dtype=np.int32),
                                     np.asarray(adjncy, dtype=np.int32))
    return np.asarray(pymetis.nested_dissection(adjacency)[0], dtype=np.int64)
