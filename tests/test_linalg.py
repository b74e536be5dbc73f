"""The factorisation backends: the same answers, chosen by DIRAC_SOLVER."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_info

import dirac
from dirac import linalg, shapes

BACKENDS = [pytest.param("superlu"),
            pytest.param("cholmod", marks=pytest.mark.skipif(
                not linalg.cholmod_available(),
                reason="scikit-sparse (CHOLMOD) is not importable: see the README, "
                       "Performance, for pip install -e .[fast]"))]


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
    monkeypatch.delenv("DIRAC_SOLVER")
    assert linalg.backend() == ("cholmod" if linalg.cholmod_available() else "superlu")


def test_backend_rejects_unknown_names(monkeypatch):
    monkeypatch.setenv("DIRAC_SOLVER", "umfpack")
    with pytest.raises(ValueError, match="cholmod, superlu"):
        linalg.backend()


def test_cholmod_asked_for_but_missing(monkeypatch):
    monkeypatch.setattr(linalg, "_cholmod", None)
    monkeypatch.setenv("DIRAC_SOLVER", "cholmod")
    with pytest.raises(ImportError, match=r"pip install -e \.\[fast\]"):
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
        assert np.allclose(A @ x, b, rtol=0, atol=1e-10 * np.abs(b).max())
        assert np.allclose(f.solve(b[:, 0]), x[:, 0], rtol=1e-13, atol=0)


def test_cholesky_stores_about_half_of_the_lu():
    if not linalg.cholmod_available():
        pytest.skip("scikit-sparse (CHOLMOD) is not importable")
    A = quaternionic_spd(shapes.icosphere(3))
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("DIRAC_SOLVER", "cholmod")
        chol = linalg.factorize(A).nnz
        mp.setenv("DIRAC_SOLVER", "superlu")
        lu = linalg.factorize(A).nnz
    assert 0.4 * lu < chol < 0.6 * lu


def test_indefinite_matrix_is_solved_with_pivoting(solver):
    mesh = shapes.icosphere(2)
    D = dirac.intrinsic_dirac(mesh, form="complex").tocsr()
    A = (D - 0.3 * dirac.mass_matrix(mesh, form="complex")).tocsr()
    b = np.ones(A.shape[0], dtype=complex)
    f = linalg.factorize(A, definite=False)
    assert f.backend == "superlu"
    assert np.allclose(f.solve(b), sla.spsolve(A.tocsc(), b), atol=1e-10)


def test_not_positive_definite_is_a_value_error(monkeypatch):
    if not linalg.cholmod_available():
        pytest.skip("scikit-sparse (CHOLMOD) is not importable")
    monkeypatch.setenv("DIRAC_SOLVER", "cholmod")
    with pytest.raises(ValueError, match="not positive definite"):
        linalg.factorize(sp.diags([1.0, -1.0, 2.0, 3.0]).tocsr())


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


def test_single_threaded_limits_every_blas():
    with linalg.single_threaded():
        assert all(lib["num_threads"] == 1 for lib in threadpool_info()
                   if lib["user_api"] == "blas")


def test_backends_agree_on_spectrum_and_spin(monkeypatch):
    # the same ordering for both: results agree to round-off
    if not linalg.cholmod_available():
        pytest.skip("scikit-sparse (CHOLMOD) is not importable")
    mesh = shapes.icosphere(3)
    rho = 0.1 * np.cos(3 * mesh.face_centroids[:, 2]) * np.sqrt(mesh.face_areas)
    out = {}
    for name in ("superlu", "cholmod"):
        monkeypatch.setenv("DIRAC_SOLVER", name)
        out[name] = (dirac.spectrum(mesh, 6), dirac.solve_spin(mesh, rho),
                     dirac.spin_transform(mesh, dirac.solve_spin(mesh, rho).phi).vertices)
    (s1, p1, v1), (s2, p2, v2) = out["superlu"], out["cholmod"]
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
