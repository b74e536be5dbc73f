"""METIS nested dissection: a valid permutation, blocks kept, less fill."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from dirac import shapes
from dirac.ordering import nested_dissection


def grid_graph(k):
    """5-point k x k grid pattern, with diagonal."""
    path = sp.diags([1.0, 1.0, 1.0], [-1, 0, 1], shape=(k, k))
    eye = sp.identity(k)
    return (sp.kron(path, eye) + sp.kron(eye, path)).tocsr()


def two_ring_graph(mesh):
    """Vertex 2-ring pattern, the pattern of the matrices of Eqs. 26/27."""
    a, b = mesh.edges.T
    n = mesh.n_vertices
    one = sp.coo_matrix((np.ones(2 * a.size), (np.r_[a, b], np.r_[b, a])), shape=(n, n))
    one = (one + sp.identity(n)).tocsr()
    return (one @ one).tocsr()


def fill(pattern, order):
    """Nonzeros of L + U of an unpivoted LU of a diagonally dominant matrix
    with this pattern, eliminated in this order."""
    n = pattern.shape[0]
    A = (abs(pattern).astype(float) + n * sp.identity(n)).tocsr()[order][:, order].tocsc()
    lu = sla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                  options=dict(SymmetricMode=True))
    return lu.L.nnz + lu.U.nnz


def test_is_a_deterministic_permutation():
    graph = grid_graph(30)
    order = nested_dissection(graph)
    assert np.array_equal(np.sort(order), np.arange(900))
    assert np.array_equal(order, nested_dissection(graph))


def test_the_order_ignores_other_threads_drawing_from_rand():
    # METIS draws from the C library's rand(), one stream for the process;
    # libzmq's I/O thread draws from it at every reconnect attempt, here every
    # 1 ms to a port nobody listens on (in the test process: Jupyter clients
    # left by notebook runs). In-process, about 19 of 20 orders differed.
    zmq = pytest.importorskip("zmq")
    graph = grid_graph(30)
    quiet = nested_dissection(graph)
    context = zmq.Context()
    try:
        closed = context.socket(zmq.ROUTER)
        port = closed.bind_to_random_port("tcp://127.0.0.1")
        closed.close(linger=0)
        for _ in range(2):
            socket = context.socket(zmq.DEALER)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.RECONNECT_IVL, 1)
            socket.connect(f"tcp://127.0.0.1:{port}")
        orders = [nested_dissection(graph) for _ in range(5)]
    finally:
        context.destroy(linger=0)
    assert all(np.array_equal(order, quiet) for order in orders)


def test_keeps_blocks_together():
    # the complex form of a quaternionic matrix: unknowns 2i, 2i + 1 stay adjacent
    graph = sp.kron(grid_graph(12), np.ones((2, 2))).tocsr()
    order = nested_dissection(graph, block=2)
    assert np.array_equal(np.sort(order), np.arange(288))
    assert np.all(order[0::2] % 2 == 0) and np.array_equal(order[1::2], order[0::2] + 1)


def test_reduces_fill_against_the_natural_order():
    # banded elimination of a k x k grid fills ~k^3; dissection ~k^2 log k
    graph = grid_graph(60)
    assert fill(graph, nested_dissection(graph)) < 0.5 * fill(graph, np.arange(3600))


def test_beats_minimum_degree_on_the_sphere_two_ring():
    # the 2-ring graph of icosphere(4): SuperLU's minimum degree of A^T + A
    # gives 2.05M nonzeros
    mesh = shapes.icosphere(4)
    graph = two_ring_graph(mesh)
    n = mesh.n_vertices
    mmd = sla.splu((graph + n * sp.identity(n)).tocsc(), permc_spec="MMD_AT_PLUS_A",
                   diag_pivot_thresh=0.0, options=dict(SymmetricMode=True)).perm_c
    assert fill(graph, nested_dissection(graph)) < fill(graph, np.argsort(mmd))


def test_graph_without_edges():
    assert np.array_equal(nested_dissection(sp.identity(6), block=2), np.arange(6))


@pytest.mark.parametrize("graph, block", [
    (sp.csr_matrix((4, 3)), 1),
    (sp.identity(5), 2),
    (sp.identity(4), 0),
    (sp.identity(4), True),
])
def test_rejects_bad_input(graph, block):
    with pytest.raises(ValueError):
        nested_dissection(graph, block=block)


def test_the_order_is_computed_here_where_no_child_can_start(monkeypatch):
    # an embedded Python without an interpreter to start: METIS runs in this
    # process instead, with the same order
    import subprocess

    from dirac import ordering
    graph = sp.random(40, 40, density=0.1, random_state=1) + sp.eye(40)
    expected = ordering.nested_dissection(graph + graph.T)

    def refuse(*args, **kwargs):
        raise FileNotFoundError("no interpreter")

    monkeypatch.setattr(subprocess, "Popen", refuse)
    monkeypatch.setitem(ordering._WORKER, "process", None)
    assert np.array_equal(ordering.nested_dissection(graph + graph.T), expected)


def test_a_dead_child_is_replaced_with_the_same_order():
    # one child serves every call of a process; killed, it is started again
    from dirac import ordering
    graph = sp.random(60, 60, density=0.08, random_state=2) + sp.eye(60)
    graph = graph + graph.T
    expected = ordering.nested_dissection(graph)
    child = ordering._WORKER["process"]
    assert child is not None and child.poll() is None
    assert np.array_equal(ordering.nested_dissection(graph), expected)
    assert ordering._WORKER["process"] is child            # the same child again
    child.kill()
    child.wait()
    assert np.array_equal(ordering.nested_dissection(graph), expected)
    assert ordering._WORKER["process"] is not child


def test_the_child_outlives_an_interrupt_and_an_interrupted_call_drops_it(monkeypatch):
    # Jupyter sends SIGINT to the kernel's whole process group (to interrupt,
    # and before a shutdown): the child ignores it. A Ctrl-C in the parent
    # while the child computes leaves that graph's answer in the pipe: the
    # child is dropped, so that the next call (here a graph of the same size)
    # does not read it as its own
    import signal
    import time
    from types import SimpleNamespace

    from dirac import ordering
    first = sp.random(50, 50, density=0.1, random_state=4) + sp.eye(50)
    second = sp.random(50, 50, density=0.1, random_state=5) + sp.eye(50)
    first, second = first + first.T, second + second.T
    expected = ordering.nested_dissection(first), ordering.nested_dissection(second)
    assert not np.array_equal(*expected)
    child = ordering._WORKER["process"]
    child.send_signal(signal.SIGINT)
    time.sleep(0.3)
    assert child.poll() is None
    assert np.array_equal(ordering.nested_dissection(first), expected[0])
    assert ordering._WORKER["process"] is child

    def interrupted():
        process = worker()

        def read(size):
            raise KeyboardInterrupt
        return SimpleNamespace(stdin=process.stdin, stdout=SimpleNamespace(read=read))

    worker = ordering._worker
    monkeypatch.setattr(ordering, "_worker", interrupted)
    with pytest.raises(KeyboardInterrupt):
        ordering.nested_dissection(first)
    monkeypatch.setattr(ordering, "_worker", worker)
    assert np.array_equal(ordering.nested_dissection(second), expected[1])
    assert child.poll() is not None
