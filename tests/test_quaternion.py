"""Tests for dirac.quaternion: Hamilton algebra, matrix forms, rotations."""

import numpy as np
import pytest
import scipy.sparse as sp

from dirac import quaternion as Q

ONE = np.array([1.0, 0, 0, 0])
QI = np.array([0.0, 1, 0, 0])
QJ = np.array([0.0, 0, 1, 0])
QK = np.array([0.0, 0, 0, 1])


@pytest.fixture
def rng():
    return np.random.default_rng(20180708)


def random_hermitian(n, rng):
    """Random Hermitian quaternionic (n, n, 4) matrix: Q_ji = conj(Q_ij), real diagonal."""
    M = rng.standard_normal((n, n, 4))
    M = 0.5 * (M + Q.conj(M.transpose(1, 0, 2)))
    assert np.allclose(M[np.arange(n), np.arange(n), 1:], 0)
    return M


def dense_real(M):
    """Real form assembled block by block with left_matrix (the reference)."""
    n, m = M.shape[:2]
    return np.block([[Q.left_matrix(M[i, j]) for j in range(m)] for i in range(n)])


def complex_block(q):
    """The 2x2 complex block of q = z1 + z2 j, written out from the module docstring."""
    z1 = q[0] + 1j * q[1]
    z2 = q[2] + 1j * q[3]
    return np.array([[z1, -z2], [np.conj(z2), np.conj(z1)]])


def dense_complex(M):
    n, m = M.shape[:2]
    return np.block([[complex_block(M[i, j]) for j in range(m)] for i in range(n)])


# ----------------------------------------------------------------------
# Hamilton product
@pytest.mark.parametrize("p, q, pq", [
    (QI, QJ, QK), (QJ, QK, QI), (QK, QI, QJ),
    (QJ, QI, -QK), (QK, QJ, -QI), (QI, QK, -QJ),
    (QI, QI, -ONE), (QJ, QJ, -ONE), (QK, QK, -ONE),
    (ONE, QI, QI), (QK, ONE, QK),
])
def test_hamilton_table(p, q, pq):
    assert np.array_equal(Q.mul(p, q), pq)


def test_ijk_is_minus_one():
    assert np.array_equal(Q.mul(Q.mul(QI, QJ), QK), -ONE)


def test_associative_and_multiplicative_norm(rng):
    p, q, r = rng.standard_normal((3, 50, 4))
    assert np.allclose(Q.mul(Q.mul(p, q), r), Q.mul(p, Q.mul(q, r)), atol=1e-12)
    assert np.allclose(Q.norm(Q.mul(p, q)), Q.norm(p) * Q.norm(q), rtol=1e-12)


def test_mul_broadcasts(rng):
    p = rng.standard_normal((5, 1, 4))
    q = rng.standard_normal((1, 7, 4))
    pq = Q.mul(p, q)
    assert pq.shape == (5, 7, 4)
    assert np.allclose(pq[2, 3], Q.mul(p[2, 0], q[0, 3]))


def test_conj_reverses_products(rng):
    p, q = rng.standard_normal((2, 20, 4))
    assert np.allclose(Q.conj(Q.mul(p, q)), Q.mul(Q.conj(q), Q.conj(p)), atol=1e-12)
    # q conj(q) = |q|^2, real
    qq = Q.mul(q, Q.conj(q))
    assert np.allclose(qq[:, 0], Q.norm(q) ** 2)
    assert np.allclose(qq[:, 1:], 0, atol=1e-12)


def test_inverse(rng):
    q = rng.standard_normal((20, 4))
    assert np.allclose(Q.mul(q, Q.inverse(q)), ONE, atol=1e-12)
    assert np.allclose(Q.mul(Q.inverse(q), q), ONE, atol=1e-12)


def test_vectors_as_imaginary_quaternions(rng):
    """For imaginary u, v: u v = -<u, v> + u x v."""
    u, v = rng.standard_normal((2, 10, 3))
    uv = Q.mul(Q.from_vector(u), Q.from_vector(v))
    assert np.allclose(uv[:, 0], -np.sum(u * v, axis=1))
    assert np.allclose(Q.vector_part(uv), np.cross(u, v))
    assert np.array_equal(Q.from_vector(u, 2.0)[:, 0], np.full(10, 2.0))


# ----------------------------------------------------------------------
# left-multiplication matrices
def test_left_matrix_is_left_multiplication(rng):
    q, p = rng.standard_normal((2, 30, 4))
    L = Q.left_matrix(q)
    assert L.shape == (30, 4, 4)
    assert np.allclose(np.einsum("nij,nj->ni", L, p), Q.mul(q, p), atol=1e-12)


def test_left_matrix_pattern():
    a, b, c, d = 1.0, 2.0, 3.0, 4.0
    expected = [[a, -b, -c, -d], [b, a, -d, c], [c, d, a, -b], [d, -c, b, a]]
    assert np.array_equal(Q.left_matrix([a, b, c, d]), expected)


def test_left_matrix_of_conjugate_is_transpose(rng):
    q = rng.standard_normal((10, 4))
    assert np.allclose(Q.left_matrix(Q.conj(q)), np.swapaxes(Q.left_matrix(q), -1, -2))


def test_left_matrix_is_a_homomorphism(rng):
    p, q = rng.standard_normal((2, 10, 4))
    assert np.allclose(Q.left_matrix(p) @ Q.left_matrix(q), Q.left_matrix(Q.mul(p, q)))


# ----------------------------------------------------------------------
# complex form
def test_complex_block_is_a_homomorphism(rng):
    p, q = rng.standard_normal((2, 10, 4))
    for a, b, ab in zip(p, q, Q.mul(p, q)):
        assert np.allclose(complex_block(a) @ complex_block(b), complex_block(ab))


def test_sparse_complex_block_matches_docstring(rng):
    q = rng.standard_normal(4)
    C = Q.sparse_complex([0], [0], q[None], (1, 1)).toarray()
    assert np.allclose(C, complex_block(q))


def test_to_complex_round_trip(rng):
    q = rng.standard_normal((3, 6, 4))
    u = Q.to_complex(q)
    assert u.shape == (3, 12) and np.iscomplexobj(u)
    assert np.allclose(Q.from_complex(u), q)
    # the layout stated in the module docstring: (w + x i, conj(y + z i))
    assert np.allclose(u[0, 0], q[0, 0, 0] + 1j * q[0, 0, 1])
    assert np.allclose(u[0, 1], q[0, 0, 2] - 1j * q[0, 0, 3])


def test_complex_form_acts_like_left_multiplication(rng):
    """Complex form of Q applied to to_complex(phi) is to_complex(Q phi)."""
    n = 5
    M = rng.standard_normal((n, n, 4))
    phi = rng.standard_normal((n, 4))
    Qphi = np.sum(Q.mul(M, phi[None, :, :]), axis=1)
    r, c = np.divmod(np.arange(n * n), n)
    C = Q.sparse_complex(r, c, M.reshape(-1, 4), (n, n))
    R = Q.sparse_real(r, c, M.reshape(-1, 4), (n, n))
    assert np.allclose(Q.from_complex(C @ Q.to_complex(phi)), Qphi, atol=1e-12)
    assert np.allclose((R @ phi.ravel()).reshape(n, 4), Qphi, atol=1e-12)


# ----------------------------------------------------------------------
# sparse assembly
def test_sparse_forms_agree_with_dense_assembly(rng):
    n, m = 4, 6
    M = rng.standard_normal((n, m, 4))
    M[rng.random((n, m)) < 0.4] = 0.0
    r, c = np.nonzero(np.any(M != 0, axis=-1))
    R = Q.sparse_real(r, c, M[r, c], (n, m))
    C = Q.sparse_complex(r, c, M[r, c], (n, m))
    assert sp.issparse(R) and R.shape == (4 * n, 4 * m)
    assert sp.issparse(C) and C.shape == (2 * n, 2 * m)
    assert np.allclose(R.toarray(), dense_real(M))
    assert np.allclose(C.toarray(), dense_complex(M))


def test_sparse_forms_sum_repeated_entries(rng):
    # unsorted positions, (1, 2) three times, (0, 0) twice
    rows = np.array([1, 0, 1, 2, 1, 0])
    cols = np.array([2, 0, 2, 1, 2, 0])
    vals = rng.standard_normal((6, 4))
    M = np.zeros((3, 3, 4))
    np.add.at(M, (rows, cols), vals)
    assert np.allclose(Q.sparse_real(rows, cols, vals, (3, 3)).toarray(), dense_real(M))
    assert np.allclose(Q.sparse_complex(rows, cols, vals, (3, 3)).toarray(),
                       dense_complex(M))


def test_sparse_cancelling_entries_leave_no_stored_zeros():
    q = np.array([1.0, 2.0, 3.0, 4.0])
    R = Q.sparse_real([0, 0, 1], [1, 1, 0], np.stack([q, -q, q]), (2, 2))
    assert np.allclose(R.toarray()[:4, 4:], 0)
    assert R.nnz == 16


def test_hermitian_quaternionic_matrix_gives_symmetric_and_hermitian_forms(rng):
    n = 6
    M = random_hermitian(n, rng)
    r, c = np.divmod(np.arange(n * n), n)
    R = Q.sparse_real(r, c, M.reshape(-1, 4), (n, n)).toarray()
    C = Q.sparse_complex(r, c, M.reshape(-1, 4), (n, n)).toarray()
    assert np.allclose(R, R.T, atol=1e-14)
    assert np.allclose(C, C.conj().T, atol=1e-14)


def test_spectra_of_real_and_complex_forms_agree(rng):
    """The dense test of docs/conventions.md: each eigenvalue 4 times in the
    real form, 2 times in the complex form."""
    n = 7
    M = random_hermitian(n, rng)
    r, c = np.divmod(np.arange(n * n), n)
    R = Q.sparse_real(r, c, M.reshape(-1, 4), (n, n)).toarray()
    C = Q.sparse_complex(r, c, M.reshape(-1, 4), (n, n)).toarray()
    lam_r = np.linalg.eigvalsh(R)
    lam_c = np.linalg.eigvalsh(C)
    # multiplicities: real form in groups of 4, complex in groups of 2
    assert np.allclose(lam_r.reshape(n, 4), lam_r[::4, None], atol=1e-10)
    assert np.allclose(lam_c.reshape(n, 2), lam_c[::2, None], atol=1e-10)
    assert np.allclose(lam_r[::4], lam_c[::2], atol=1e-10)
    # the n quaternionic eigenvalues are generically distinct
    assert np.min(np.diff(lam_c[::2])) > 1e-6
    # the trace is 4 resp. 2 times the sum of the real diagonal entries
    assert np.isclose(lam_r.sum(), 4 * np.trace(M[..., 0]))
    assert np.isclose(lam_c.sum(), 2 * np.trace(M[..., 0]))


# ----------------------------------------------------------------------
# rotations
def rotate(r, v):
    return Q.vector_part(Q.mul(Q.mul(r, Q.from_vector(v)), Q.conj(r)))


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_rotation_between_random_pairs(rng):
    a, b = unit(rng.standard_normal((2, 100, 3)))
    r = Q.rotation_between(a, b)
    assert np.allclose(Q.norm(r), 1)
    assert np.allclose(rotate(r, a), b, atol=1e-12)
    # shortest arc: the axis is a x b, so a x b is fixed
    axis = np.cross(a, b)
    assert np.allclose(rotate(r, axis), axis, atol=1e-12)


def test_rotation_between_identical_vectors_is_identity(rng):
    a = unit(rng.standard_normal((10, 3)))
    assert np.allclose(Q.rotation_between(a, a), ONE)


def test_rotation_between_antipodal_vectors(rng):
    a = np.vstack([np.eye(3), -np.eye(3), unit(rng.standard_normal((10, 3)))])
    r = Q.rotation_between(a, -a)
    assert np.all(np.isfinite(r))
    assert np.allclose(Q.norm(r), 1)
    assert np.allclose(rotate(r, a), -a, atol=1e-12)


def test_rotation_between_mixed_batch():
    a = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, 1.0]])
    b = np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 1.0, 0]])
    r = Q.rotation_between(a, b)
    assert np.allclose(rotate(r, a), b, atol=1e-12)
    # 90 degrees about -x takes z to y
    assert np.allclose(r[2], [np.sqrt(0.5), -np.sqrt(0.5), 0, 0])


@pytest.mark.parametrize("b", [[0, 1.0, 0], [0, 0, 1.0], [0, 0, -1.0]])
def test_rotation_between_single_pair(b):
    """A single (3,) pair, antipodal included (used to raise TypeError)."""
    a = np.array([0, 0, 1.0])
    r = Q.rotation_between(a, np.array(b))
    assert r.shape == (4,)
    assert np.allclose(rotate(r, a), b, atol=1e-12)


def test_rotation_between_nd_batch(rng):
    a = unit(rng.standard_normal((2, 3, 3)))
    b = a.copy()
    b[0, 1] = -a[0, 1]
    b[1] = unit(rng.standard_normal((3, 3)))
    r = Q.rotation_between(a, b)
    assert r.shape == (2, 3, 4)
    assert np.allclose(rotate(r, a), b, atol=1e-12)
