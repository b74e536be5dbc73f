"""The quaternionic block Lanczos against dense LAPACK."""

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

from dirac import quaternion as Q
from dirac.eigensolver import ConvergenceError, J, quaternionic_eigsh


def random_hermitian_quaternionic(n, rng, spectrum=None):
    """Complex form of a random Hermitian quaternionic n x n matrix, optionally
    with a prescribed quaternionic spectrum (via a random quaternionic unitary)."""
    X = rng.standard_normal((n, n, 4))
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    H = Q.sparse_complex(rows.ravel(), cols.ravel(), X.reshape(-1, 4), (n, n)).toarray()
    H = H + H.conj().T
    if spectrum is None:
        return H
    _, U = la.eigh(H)                 # complex form of a quaternionic unitary
    U = U[:, 0::2]                    # one vector of each Kramers pair
    U = np.stack([U, J(U)], axis=2).reshape(2 * n, 2 * n)
    return (U * np.repeat(spectrum, 2)) @ U.conj().T


def test_J_is_right_multiplication_by_j():
    rng = np.random.default_rng(0)
    q = rng.standard_normal((5, 4))
    u = Q.to_complex(q)
    assert np.allclose(Q.from_complex(J(u)), Q.mul(q, [0, 0, 1, 0]))
    assert np.allclose(J(J(u)), -u)


def test_matches_dense_spectrum_with_inner_product():
    rng = np.random.default_rng(1)
    n = 60
    H = random_hermitian_quaternionic(n, rng)
    Bq = random_hermitian_quaternionic(n, rng)
    B = Bq @ Bq.conj().T / n + 2 * np.eye(2 * n)     # Hermitian positive definite
    theta_ref = la.eigh(H, B, eigvals_only=True)
    ref = theta_ref[np.argsort(-np.abs(theta_ref))][:10]
    Binv = np.linalg.inv(B)
    theta, X, apps = quaternionic_eigsh(lambda U: Binv @ (H @ U), lambda U: B @ U,
                                        2 * n, 5, block=2)
    assert np.allclose(np.sort(theta), np.sort(ref), rtol=1e-8)
    assert np.allclose(X.conj().T @ B @ X, np.eye(10), atol=1e-8)
    assert np.allclose(H @ X, B @ X * theta, atol=1e-6)
    assert apps < 2 * n


def test_finds_degenerate_quaternionic_eigenvalues():
    rng = np.random.default_rng(2)
    n = 80
    values = np.concatenate([[5.0, 5.0, 5.0, -4.0, -4.0], rng.uniform(-1, 1, n - 5)])
    H = random_hermitian_quaternionic(n, rng, values)
    theta, _, _ = quaternionic_eigsh(lambda U: H @ U, lambda U: U, 2 * n, 5, block=4)
    assert np.allclose(np.sort(theta), np.repeat([-4, -4, 5, 5, 5], 2), atol=1e-8)


def test_reports_no_convergence_with_the_converged_part():
    # a gap after the three largest: those converge within the small basis,
    # the rest of the 20 wanted do not
    rng = np.random.default_rng(3)
    n = 200
    values = np.concatenate([[50.0, 40.0, -45.0], rng.uniform(-1, 1, n - 3)])
    H = random_hermitian_quaternionic(n, rng, values)
    with pytest.raises(ConvergenceError) as info:
        quaternionic_eigsh(lambda U: H @ U, lambda U: U, 2 * n, 20, max_dim=44)
    t, X = info.value.values, info.value.vectors
    assert 2 <= t.size < 40 and X.shape == (2 * n, t.size)
    assert np.allclose(H @ X, X * t, atol=1e-5 * np.abs(t).max())
    assert set(np.round(t, 8)) <= {50.0, 40.0, -45.0}


def test_progress_counts_up_to_k():
    rng = np.random.default_rng(4)
    n = 150
    H = random_hermitian_quaternionic(n, rng)
    calls = []
    quaternionic_eigsh(lambda U: H @ U, lambda U: U, 2 * n, 6,
                       progress=lambda done, k: calls.append((done, k)))
    assert calls and all(k == 6 and 0 <= done <= 6 for done, k in calls)
    assert calls[-1] == (6, 6)


@pytest.mark.parametrize("sigma", [None, 0.3])
def test_eigenpairs_of_a_mesh_pencil_in_the_given_numbering(sigma):
    # D phi = t M phi on the faces of icosphere(2) (spectrum symmetric: ask for
    # 2 quaternionic pairs, +-t of the largest |t|): 640 complex unknowns,
    # above the dense limit, so the pencil is renumbered by nested dissection
    # and factorised; the vectors must come back in the mesh's numbering
    import dirac
    from dirac.eigensolver import eigenpairs
    mesh = dirac.shapes.icosphere(2)
    D = dirac.intrinsic_dirac(mesh, form="complex").tocsr()
    M = dirac.mass_matrix(mesh, form="complex").tocsr()
    calls = []
    t, X = eigenpairs(D, M, 2, "a test pencil", sigma=sigma,
                      progress=lambda done, k: calls.append((done, k)))
    assert calls[-1] == (2, 2)
    dense = la.eigh(D.toarray(), M.toarray(), eigvals_only=True)
    key = -np.abs(dense) if sigma is None else np.abs(dense - sigma)
    assert np.allclose(np.sort(t), np.sort(dense[np.argsort(key)][:4]), rtol=1e-9)
    # the residual in the M^-1 norm, X being M-orthonormal: tol 1e-6 relative
    r = D @ X - (M @ X) * t
    assert np.all(np.sqrt(np.sum(np.abs(r) ** 2 / M.diagonal()[:, None], axis=0))
                  < 1e-5 * np.abs(t))
    assert np.allclose(X.conj().T @ (M @ X), np.eye(4), atol=1e-8)


@pytest.mark.parametrize("carried", [False, True])
def test_thick_restart_matches_dense_spectrum(carried):
    # a basis of 40 columns cannot hold the Krylov space this needs: more than
    # 20 applications (40 / 2 per quaternionic column) means it restarted;
    # with B OP U given (carried), the restart also rebuilds the sketch
    rng = np.random.default_rng(5)
    n = 300
    values = np.concatenate([np.linspace(3.0, 5.0, 6) * np.array([1, -1] * 3),
                             rng.uniform(-2.5, 2.5, n - 6)])
    H = random_hermitian_quaternionic(n, rng, values)
    ref = values[np.argsort(-np.abs(values))][:6]
    op = (lambda U: (H @ U, H @ U)) if carried else (lambda U: H @ U)   # noqa: E731
    theta, X, apps = quaternionic_eigsh(op, lambda U: U, 2 * n, 6, block=2, max_dim=40)
    assert apps > 20
    assert np.allclose(np.sort(theta), np.sort(np.repeat(ref, 2)), rtol=1e-10)
    assert np.allclose(X.conj().T @ X, np.eye(12), atol=1e-8)
    assert np.allclose(H @ X, X * theta, atol=1e-5)


def test_thick_restart_on_a_mesh_pencil_agrees_with_no_restart():
    # the face problem of icosphere(3): the 8 wanted quaternionic pairs are
    # whole clusters (+-0.196 three times each, the spurious face modes, and
    # +-1.004), so their span is well defined; a basis of 60 columns holds
    # at most 30 applications: more means restarts
    import dirac
    from dirac.linalg import factorize
    mesh = dirac.shapes.icosphere(3)
    D = dirac.intrinsic_dirac(mesh, form="complex").tocsr()
    M = dirac.mass_matrix(mesh, form="complex").tocsr()
    L = (D @ sp.diags(1.0 / M.diagonal()) @ D + 1e-3 * M).tocsr()
    f = factorize(L)
    run = lambda **kw: quaternionic_eigsh(lambda U: f.solve(D @ U), L.__matmul__,  # noqa: E731
                                          D.shape[0], 8, **kw)
    t_full, X_full, _ = run()
    t_rest, X_rest, apps = run(max_dim=60)
    assert apps > 30
    assert np.allclose(np.sort(t_rest), np.sort(t_full), rtol=1e-10)
    # the same eigenspace: the L-orthogonal projector on one keeps the other
    assert np.allclose(X_rest @ (X_rest.conj().T @ (L @ X_full)), X_full, atol=1e-6)


@pytest.mark.parametrize("carried", [False, True])
def test_skipped_projections_keep_the_basis_orthogonal(monkeypatch, carried):
    # the projection off the whole basis runs only where the new block's loss
    # of orthogonality on it exceeds a threshold: measured (_ORTHOGONALITY)
    # where B OP U is not given, estimated by the sketch (_SEMI_ORTHOGONALITY)
    # where it is given and trusted. A long run (12 wanted pairs spread over
    # [1, 3] above a bulk in [-0.9, 0.9]: some 140 applications): the default
    # finds the known eigenvalues to 1e-10 with a basis orthonormal to
    # semi-orthogonality, like projecting always (threshold 0); never
    # projecting (threshold 1) loses orthogonality altogether (Gram error
    # near 1) and the eigenvalues with it, so the criterion is what keeps them
    from dirac import eigensolver
    rng = np.random.default_rng(7)
    n = 500
    values = np.concatenate([np.linspace(1.0, 3.0, 12), rng.uniform(-0.9, 0.9, n - 12)])
    H = random_hermitian_quaternionic(n, rng, values)
    wanted = np.sort(np.repeat(values[:12], 2))
    name = "_SEMI_ORTHOGONALITY" if carried else "_ORTHOGONALITY"
    op = (lambda U: (H @ U, H @ U)) if carried else (lambda U: H @ U)   # noqa: E731
    out = {}
    for threshold in (0.0, getattr(eigensolver, name), 1.0):
        monkeypatch.setattr(eigensolver, name, threshold)
        theta, X, _ = quaternionic_eigsh(op, lambda U: U, 2 * n, 12)
        out[threshold] = (np.abs(np.sort(theta) - wanted).max(),
                          np.abs(X.conj().T @ X - np.eye(24)).max())
    (err_always, gram_always), (err_default, gram_default), (err_never, gram_never) = \
        out.values()
    assert err_always < 1e-10 and err_default < 1e-10
    assert gram_always < 1e-10 and gram_default < 1e-8
    assert gram_never > 0.1 and err_never > 0.1


def test_a_wrong_image_under_B_is_not_trusted():
    # apply_op may give B OP U; it is used only if it agrees with B applied to
    # OP U on the start block. Given wrong by 1e-6 (as a solve on an
    # ill-conditioned B gives it), it must be ignored: the eigenpairs stay
    # those of the dense solver and the vectors B-orthonormal
    rng = np.random.default_rng(8)
    n = 200
    H = random_hermitian_quaternionic(n, rng)
    Bq = random_hermitian_quaternionic(n, rng)
    B = Bq @ Bq.conj().T / n + np.eye(2 * n)
    Binv = np.linalg.inv(B)
    OP = Binv @ H                                   # B-self-adjoint, commutes with J
    dense = la.eigh(H, B, eigvals_only=True)
    wanted = np.sort(dense[np.argsort(-np.abs(dense))][:12])
    for scale in (1.0, 1.0 + 1e-6):
        theta, X, _ = quaternionic_eigsh(lambda U: (OP @ U, scale * (H @ U)),  # noqa: B023
                                         lambda U: B @ U, 2 * n, 6)
        assert np.abs(np.sort(theta) - wanted).max() < 1e-10
        assert np.abs(X.conj().T @ B @ X - np.eye(12)).max() < 1e-8


@pytest.mark.parametrize("carried", [False, True])
def test_eigenvectors_span_a_J_closed_space(carried):
    # each quaternionic eigenvalue's two copies span {x, J x}: J X lies in
    # span(X), so that the spectrum's quaternionic basis is exact
    rng = np.random.default_rng(9)
    n = 150
    H = random_hermitian_quaternionic(n, rng)
    op = (lambda U: (H @ U, H @ U)) if carried else (lambda U: H @ U)   # noqa: E731
    _, X, _ = quaternionic_eigsh(op, lambda U: U, 2 * n, 6)
    JX = J(X)
    assert np.linalg.norm(JX - X @ (X.conj().T @ JX)) < 1e-8 * np.linalg.norm(JX)


@pytest.mark.parametrize("carried", [False, True])
def test_ritz_vectors_come_in_exact_pairs(carried):
    # (x, J x) with one Ritz value for both, whatever order eigh gave the two
    # copies in, and on a spectrum with quaternionic multiplicity 2 (four
    # complex copies), where a copy may lie in the span of the pairs before it
    rng = np.random.default_rng(11)
    n = 120
    values = np.concatenate([[5.0, 5.0, -4.5, 4.0, 4.0, 3.5], rng.uniform(-2, 2, n - 6)])
    H = random_hermitian_quaternionic(n, rng, values)
    op = (lambda U: (H @ U, H @ U)) if carried else (lambda U: H @ U)   # noqa: E731
    theta, X, _ = quaternionic_eigsh(op, lambda U: U, 2 * n, 6)
    assert np.array_equal(X[:, 1::2], J(X[:, 0::2]))
    assert np.array_equal(theta[0::2], theta[1::2])
    assert np.abs(np.sort(theta) - np.repeat([-4.5, 3.5, 4, 4, 5, 5], 2)).max() < 1e-10
    assert np.abs(X.conj().T @ X - np.eye(12)).max() < 1e-8
    assert np.linalg.norm(H @ X - X * theta) < 1e-5 * np.abs(theta).max()


def test_convergence_checks_stay_few_where_the_basis_is_large():
    # each check is a dense eigh of the basis's matrix (m^3): once most
    # pairs have converged, a check every block pays only where m^2 is
    # small against n; with 60 wanted pairs in a space of 600, every
    # block's check made the checks the whole cost (spot, k = 200: 25 s of
    # 29). Here (the last wanted pairs near the bulk, a slow tail) the checks
    # grow the basis by a tenth each: 12 of them; a check every block in the
    # tail made 19
    import dirac.eigensolver as eigensolver
    rng = np.random.default_rng(10)
    n = 300
    values = np.concatenate([np.linspace(1.6, 4.0, 60) * np.resize([1, -1], 60),
                             rng.uniform(-1.5, 1.5, n - 60)])
    H = random_hermitian_quaternionic(n, rng, values)
    calls = []
    eigh = eigensolver.np.linalg.eigh

    def counted(*args, **kwargs):
        calls.append(args[0].shape[0])
        return eigh(*args, **kwargs)

    eigensolver.np.linalg.eigh = counted
    try:
        theta, _, _ = quaternionic_eigsh(lambda U: (H @ U, H @ U), lambda U: U, 2 * n, 60)
    finally:
        eigensolver.np.linalg.eigh = eigh
    ref = values[np.argsort(-np.abs(values))][:60]
    assert np.allclose(np.sort(theta), np.sort(np.repeat(ref, 2)), rtol=1e-9)
    assert len(calls) <= 15, calls
