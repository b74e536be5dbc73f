"""The factorisation backends: the same answers, chosen by DIRAC_SOLVER."""

import json
import os
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_info

import dirac
from dirac import linalg, shapes


def _installed(name):
    return pytest.mark.skipif(name not in linalg.available_backends(),
                              reason=f"{name} is not installed: see docs/performance.md "
                                     "(Solver backends) for its extra")


BACKENDS = [pytest.param(name, marks=_installed(name)) for name in linalg.BACKENDS]
OPTIONAL = [pytest.param(name, marks=_installed(name)) for name in linalg.BACKENDS
            if name != "superlu"]


@pytest.fixture(params=BACKENDS)
def solver(request, monkeypatch):
    monkeypatch.setenv("DIRAC_SOLVER", request.param)
    return request.param


def quaternionic_spd(mesh):
    """Complex form of a Hermitian positive definite quaternionic matrix with
    the 2-ring pattern of Eq. 26."""
    D = dirac.intrinsic_dirac(mesh, form="complex")
    A = dirac.averaging_matrix(mesh, form="complex")
    B = (D @ A).tocsr()
    N = A.conj().T @ dirac.mass_matrix(mesh, form="complex") @ A
    return (B.conj().T @ B + 1e-3 * N).tocsr()


def test_backend_follows_the_environment(monkeypatch):
    monkeypatch.setenv("DIRAC_SOLVER", "superlu")
    assert linalg.backend() == "superlu"
    monkeypatch.setenv("DIRAC_SOLVER", " SuperLU ")
    assert linalg.backend() == "superlu"
    best = linalg.available_backends()[0]
    monkeypatch.setenv("DIRAC_SOLVER", "auto")
    assert linalg.backend() == best
    monkeypatch.delenv("DIRAC_SOLVER")
    assert linalg.backend() == best


def test_auto_prefers_in_the_stated_order(monkeypatch):
    # pip only: SuperLU; each optional backend outranks the ones after it
    monkeypatch.delenv("DIRAC_SOLVER", raising=False)
    for installed, best in [((), "superlu"), (("cvxopt",), "cvxopt"),
                            (("cvxopt", "pardiso"), "pardiso"),
                            (("cvxopt", "pardiso", "cholmod"), "cholmod")]:
        monkeypatch.setattr(linalg, "_importable",
                            lambda name, have=installed: name == "superlu" or name in have)
        assert linalg.backend() == best


def test_backend_rejects_unknown_names(monkeypatch):
    monkeypatch.setenv("DIRAC_SOLVER", "umfpack")
    with pytest.raises(ValueError, match="auto or one of cholmod, pardiso, cvxopt, superlu"):
        linalg.backend()


@pytest.mark.parametrize("name, extra", [("cholmod", r"\[fast\]"), ("pardiso", r"\[pardiso\]"),
                                         ("cvxopt", r"\[cvxopt\]")])
def test_backend_asked_for_but_missing(monkeypatch, name, extra):
    monkeypatch.setattr(linalg, "_importable", lambda n: n == "superlu")
    monkeypatch.setenv("DIRAC_SOLVER", name)
    with pytest.raises(ImportError, match=extra):
        linalg.backend()
    monkeypatch.delenv("DIRAC_SOLVER")
    assert linalg.backend() == "superlu"


def test_solves_complex_and_real_systems(solver):
    mesh = shapes.icosphere(2)
    rng = np.random.default_rng(0)
    for A in (quaternionic_spd(mesh), (sp.diags(np.full(40, 3.0)) + sp.eye(40, k=1)
                                        + sp.eye(40, k=-1)).tocsr()):
        b = rng.standard_normal((A.shape[0], 3))
        if A.dtype.kind == "c":
            b = b + 1j * rng.standard_normal(b.shape)
        f = linalg.factorize(A)
        assert f.backend == solver
        x = f.solve(b)
        # residual: a backward-stable factorisation of a matrix of condition
        # ~1e3 leaves ~1e-13 relative; 1e-10 of the right-hand side is far above
        assert np.allclose(A @ x, b, rtol=0, atol=1e-10 * np.abs(b).max())
        assert np.allclose(f.solve(b[:, 0]), x[:, 0], rtol=1e-13, atol=0)


@pytest.mark.parametrize("name", OPTIONAL)
def test_agrees_with_superlu(monkeypatch, name):
    # both factorise the same matrix in the same order: solutions agree to a
    # few units of round-off times the condition number (bunny's matrix, 4e3)
    A = quaternionic_spd(dirac.load_mesh("bunny"))
    b = np.random.default_rng(1).standard_normal((A.shape[0], 4)) + 0j
    monkeypatch.setenv("DIRAC_SOLVER", "superlu")
    reference = linalg.factorize(A).solve(b)
    monkeypatch.setenv("DIRAC_SOLVER", name)
    x = linalg.factorize(A).solve(b)
    assert np.abs(x - reference).max() <= 1e-12 * np.abs(reference).max()


def _factor_entries(name, A, monkeypatch):
    """Entries of the factor a backend made (for cvxopt, read from the factor)."""
    if name != "cvxopt":
        return linalg.factorize(A).nnz
    import cvxopt.cholmod as cholmod
    made = []
    numeric = cholmod.numeric
    monkeypatch.setattr(cholmod, "numeric", lambda M, F: made.append(F) or numeric(M, F))
    linalg.factorize(A)
    return len(cholmod.getfactor(made[0]))


@pytest.mark.parametrize("name", BACKENDS)
def test_factorises_in_our_order(monkeypatch, name):
    # the 5-point Laplacian of a 30 x 30 grid: in its own (banded) order its
    # factor holds ~30 entries a row, in a scrambled order about three times
    # as many, in an order of the backend's own choice (AMD, METIS) fewer.
    # Handed each order, a backend that honours it gives those counts.
    monkeypatch.setenv("DIRAC_SOLVER", name)
    k = 30
    T = sp.diags([-1.0, 4.0, -1.0], [-1, 0, 1], shape=(k, k))
    A = (sp.kron(sp.eye(k), T) + sp.kron(sp.diags([-1.0, -1.0], [-1, 1], shape=(k, k)),
                                         sp.eye(k))).tocsr()
    monkeypatch.setattr(linalg, "_ordering", lambda m: np.arange(m.shape[0]))
    banded = _factor_entries(name, A, monkeypatch)
    scramble = np.random.default_rng(2).permutation(k * k)
    monkeypatch.setattr(linalg, "_ordering", lambda m: scramble)
    scrambled = _factor_entries(name, A, monkeypatch)
    lu = 2 if name == "superlu" else 1
    assert banded >= lu * k * k * k * 0.9          # the band fills in: at least ~k a row
    assert scrambled > 2 * banded


@pytest.mark.parametrize("name", BACKENDS)
def test_thread_limits_hold_in_a_fresh_process(name):
    # threadpoolctl limits only the libraries loaded when the limit is set:
    # a backend loaded lazily inside the block would run on every core.
    # From a fresh process without thread variables: one thread inside the
    # eigensolver, the caller's counts afterwards.
    code = textwrap.dedent(f"""
        import json, os
        os.environ["DIRAC_SOLVER"] = "{name}"
        from threadpoolctl import threadpool_info
        import dirac
        from dirac import linalg
        before = {{lib["filepath"]: lib["num_threads"] for lib in threadpool_info()}}
        seen = []
        factorize = linalg.factorize
        def spy(*a, **kw):
            f = factorize(*a, **kw)
            seen.extend((lib["internal_api"], lib["num_threads"]) for lib in threadpool_info())
            return f
        linalg.factorize = spy
        dirac.spectrum(dirac.shapes.icosphere(3), 4)
        after = {{lib["filepath"]: lib["num_threads"] for lib in threadpool_info()
                 if lib["filepath"] in before}}
        print(json.dumps({{"seen": seen, "before": before, "after": after}}))
    """)
    env = {k: v for k, v in os.environ.items()
           if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          check=True)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["seen"] and all(threads == 1 for _, threads in out["seen"]), out["seen"]
    if name == "pardiso":
        assert ("mkl", 1) in [tuple(x) for x in out["seen"]]
    assert out["after"] == out["before"]


def test_cholesky_stores_about_half_of_the_lu(monkeypatch):
    counted = [n for n in ("cholmod", "pardiso") if n in linalg.available_backends()]
    if not counted:
        pytest.skip("no Cholesky backend that counts its entries (cholmod, pardiso) installed")
    A = quaternionic_spd(shapes.icosphere(3))
    monkeypatch.setenv("DIRAC_SOLVER", "superlu")
    lu = linalg.factorize(A).nnz
    for name in counted:
        monkeypatch.setenv("DIRAC_SOLVER", name)
        chol = linalg.factorize(A).nnz
        if chol is not None:            # scikit-sparse 0.4 does not count
            assert 0.4 * lu < chol < 0.6 * lu


def test_one_factor_solves_from_several_threads_at_once(solver):
    # a DiracProblem shared by threads shares its factor: PARDISO's handle,
    # solved with from two threads at once, crashed the process ("free():
    # invalid pointer") before its calls were serialised
    from concurrent.futures import ThreadPoolExecutor
    A = quaternionic_spd(shapes.icosphere(4))
    rng = np.random.default_rng(1)
    bs = [rng.standard_normal((A.shape[0], 2)) + 1j * rng.standard_normal((A.shape[0], 2))
          for _ in range(48)]
    f = linalg.factorize(A)
    serial = [f.solve(b) for b in bs]
    with ThreadPoolExecutor(4) as pool:
        parallel = list(pool.map(f.solve, bs))
    for x, y in zip(serial, parallel):
        assert np.array_equal(x, y)


def test_indefinite_matrix_is_solved_with_pivoting(solver):
    mesh = shapes.icosphere(2)
    D = dirac.intrinsic_dirac(mesh, form="complex").tocsr()
    A = (D - 0.3 * dirac.mass_matrix(mesh, form="complex")).tocsr()
    b = np.ones(A.shape[0], dtype=complex)
    f = linalg.factorize(A, definite=False)
    assert f.backend == "superlu"
    assert np.allclose(f.solve(b), sla.spsolve(A.tocsc(), b), atol=1e-10)


@pytest.mark.parametrize("name", OPTIONAL)
def test_not_positive_definite_is_a_value_error(monkeypatch, name):
    # the Cholesky backends see the negative pivot (SuperLU, an LU, does not)
    monkeypatch.setenv("DIRAC_SOLVER", name)
    for A in (sp.diags([1.0, -1.0, 2.0, 3.0]), sp.diags([1.0, -1.0, 2.0, 3.0]) + 0j):
        with pytest.raises(ValueError, match="not positive definite"):
            linalg.factorize(A.tocsr())


def test_factor_cache_keeps_the_last_matrix(solver):
    A = quaternionic_spd(shapes.icosphere(2))
    cache = linalg.FactorCache()
    first = cache.factor(A)
    assert cache.factor(A.copy()) is first
    assert cache.factor(2 * A) is not first
    # the pattern's ordering (and symbolic analysis) is remembered
    assert ("order", linalg._pattern_key(A, linalg._tiles(A, 2))) in linalg._ANALYSES
    if solver == "cholmod":
        assert any(key[0] == "cholmod" for key in linalg._ANALYSES)


@pytest.mark.parametrize("block", [1, 2])
def test_tiles_are_the_sorted_occupied_blocks(block):
    # the key of remembered orders: every block x block tile holding an
    # entry, once, row-major (the plain definition, a sort of all entries)
    A = sp.random(60, 60, density=0.1, random_state=3, format="csr")
    A = (A + A.T + sp.eye(60)).tocsr()
    coo, nodes = A.tocoo(), 60 // block
    plain = np.unique((coo.row // block).astype(np.int64) * nodes + coo.col // block)
    tiles = linalg._tiles(A, block)
    assert tiles.dtype == np.int64 and np.array_equal(tiles, plain)


def test_single_threaded_limits_every_blas():
    with linalg.single_threaded():
        assert all(lib["num_threads"] == 1 for lib in threadpool_info()
                   if lib["user_api"] == "blas")


def test_spectra_in_threads_leave_no_limit_and_give_the_serial_results():
    # threadpoolctl's limits hold for the whole process: blocks that overlap
    # in threads restored each other's limit of 1 and left it behind. In a
    # fresh process without thread variables (else OpenBLAS starts with one
    # thread and nothing can be seen), four spectra in four threads (on
    # icosphere(2): dense, so that they overlap without fighting for the GIL;
    # main's code fails this every time)
    code = textwrap.dedent("""
        import json, threading
        import numpy as np
        from threadpoolctl import threadpool_info
        import dirac
        mesh = dirac.shapes.icosphere(2)
        before = {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()}
        serial = dirac.spectrum(mesh, 6).values
        results = [None] * 4
        def run(i):
            results[i] = dirac.spectrum(mesh, 6).values
        threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        after = {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()
                 if lib["filepath"] in before}   # a backend's MKL loads on the way
        # one BLAS thread in each: the same operations in the same order, so
        # the serial values to round-off (1e-12 relative; not bit-equality)
        same = all(np.allclose(r, serial, rtol=1e-12, atol=0) for r in results)
        print(json.dumps({"before": before, "after": after, "same": same}))
    """)
    env = {k: v for k, v in os.environ.items()
           if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          check=True)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["same"]
    assert out["after"] == out["before"]


def _run_limited(code, headroom_mib):
    """Run Python ``code`` in a fresh process whose address space may grow
    by ``headroom_mib`` MiB beyond what it maps after importing dirac."""
    prelude = textwrap.dedent(f"""
        import resource
        import dirac, dirac.cli
        with open("/proc/self/status") as f:
            size = next(int(l.split()[1]) for l in f if l.startswith("VmSize:"))
        limit = 1024 * size + {headroom_mib} * 2**20
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    """)
    env = dict(os.environ, DIRAC_SOLVER="superlu")
    return subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)],
                          capture_output=True, text=True, env=env)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_a_factor_that_cannot_fit_is_refused_before_factorising():
    # icosphere(5)'s pencil: the estimate of its SuperLU factor is ~210 MiB,
    # the process may grow by 120 MiB: refused up front, with both numbers
    done = _run_limited("""
        from dirac import linalg, shapes
        import sys; sys.path.insert(0, "tests")
        from test_linalg import quaternionic_spd
        A = quaternionic_spd(shapes.icosphere(5))
        calls = []
        linalg.nested_dissection = lambda *a, **k: calls.append(1)
        try:
            linalg.factorize(A)
        except MemoryError as err:
            print("refused", not calls, err)
    """, 120)
    assert "refused True" in done.stdout, done.stderr[-2000:]
    line = done.stdout.strip().splitlines()[-1]
    assert "GiB (estimate)" in line and "ulimit -v" in line


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_cli_reports_memory_in_one_line():
    done = _run_limited("""
        import sys
        sys.exit(dirac.cli.main(["spectrum", "bunny_fine", "-k", "2"]))
    """, 150)
    assert done.returncode == 2, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if "error" in line]
    # the estimate refuses the factor, or numpy's own one-line reason earlier
    assert len(lines) == 1 and "iB" in lines[0], done.stderr[-2000:]


def test_memory_estimate_bounds_the_measured_factors():
    # the estimate is an upper bound of SuperLU's entries on these meshes,
    # and not a wild one (within 3x)
    for mesh in (shapes.icosphere(3), dirac.load_mesh("bunny")):
        A = quaternionic_spd(mesh)
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("DIRAC_SOLVER", "superlu")
            nnz = linalg.factorize(A).nnz
        assert nnz * 20 <= linalg.estimated_bytes(A, "superlu") <= 3 * nnz * 20


@pytest.mark.parametrize("name", OPTIONAL)
def test_backends_agree_on_spectrum_and_spin(monkeypatch, name):
    # the same ordering for both: results agree to round-off
    mesh = shapes.icosphere(3)
    rho = 0.1 * np.cos(3 * mesh.face_centroids[:, 2]) * np.sqrt(mesh.face_areas)
    out = {}
    for backend in ("superlu", name):
        monkeypatch.setenv("DIRAC_SOLVER", backend)
        out[backend] = (dirac.spectrum(mesh, 6), dirac.solve_spin(mesh, rho),
                     dirac.spin_transform(mesh, dirac.solve_spin(mesh, rho).phi).mesh.vertices)
    (s1, p1, v1), (s2, p2, v2) = out["superlu"], out[name]
    assert np.allclose(s1.values, s2.values, rtol=1e-10, atol=0)
    # -2, -2, -1, 1, 2, 2: lambda = +-1 are simple quaternionic eigenvalues,
    # so their canonicalised eigenvectors are unique
    assert np.allclose(s1.values, [-2, -2, -1, 1, 2, 2], atol=0.05)
    assert np.allclose(s1.phi[2:4], s2.phi[2:4], atol=1e-8)
    assert np.allclose(p1.phi, p2.phi, atol=1e-8)
    assert np.allclose(v1, v2, atol=1e-8)


def test_fairing_orders_each_pattern_once(solver, monkeypatch):
    # every iteration of fair builds new matrices with the same patterns (the
    # Eq. 26 pencil, the Poisson matrix): each pattern is ordered only once
    calls = []
    order = linalg.nested_dissection
    monkeypatch.setattr(linalg, "nested_dissection",
                        lambda *a, **kw: calls.append(a[0].shape) or order(*a, **kw))
    linalg._ANALYSES.clear()
    dirac.fair(shapes.icosphere(3), 3, progress=False)
    assert len(calls) == len(set(calls)) == 2


class _Splu:
    """A stand-in for a scikit-sparse factor (SuperLU inside), recording how
    it was asked to order."""

    def __init__(self, A, **options):
        self.options, self.A = options, A

    def copy(self):
        return _Splu(self.A, **self.options)

    def factorize(self, A):                     # 0.5: numeric factorisation
        self._lu = sla.splu(A.tocsc(), permc_spec="NATURAL")
        return self

    def cholesky(self, A):                      # 0.4: returns the numeric factor
        return self.copy().factorize(A)

    def solve(self, b):
        return self._lu.solve(b)

    solve_A = solve
    nnz = 7


@pytest.mark.parametrize("api", ["0.4", "0.5"])
def test_both_scikit_sparse_apis_are_driven_in_our_order(monkeypatch, api):
    # conda-forge ships scikit-sparse 0.5 (CholeskyFactor; analyze is gone),
    # a pip build against SuiteSparse 5 gives 0.4: the adapter speaks both,
    # and asks either for the natural order of the already permuted matrix
    made = []
    fake = SimpleNamespace(CholmodNotPositiveDefiniteError=type("E", (Exception,), {}))
    if api == "0.5":
        fake.CholeskyFactor = lambda A, **kw: made.append(_Splu(A, **kw)) or made[-1]
    else:
        fake.analyze = lambda A, **kw: made.append(_Splu(A, **kw)) or made[-1]
    monkeypatch.setattr(linalg, "_cholmod", fake)
    monkeypatch.setenv("DIRAC_SOLVER", "cholmod")
    linalg._ANALYSES.clear()
    A = quaternionic_spd(shapes.icosphere(2))
    b = np.ones(A.shape[0], dtype=complex)
    f = linalg.factorize(A)
    assert f.backend == "cholmod" and f.nnz == (7 if api == "0.5" else None)
    assert np.allclose(A @ f.solve(b), b, atol=1e-10)
    order = made[0].options.get("order", made[0].options.get("ordering_method"))
    assert order == "natural" and made[0].options.get("supernodal_mode", made[0].options.get(
        "mode")) == "supernodal"
