"""Tests for dirac.operators: the intrinsic and extrinsic Dirac operators (Sec. 4.2)."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from dirac import curvature as C
from dirac import load_mesh, shapes
from dirac import operators as O
from dirac import quaternion as Q
from helpers import euler_rotation

OPS = [O.intrinsic_dirac, O.extrinsic_dirac]
OP_IDS = ["intrinsic", "extrinsic"]


def blocks(D):
    """(rows, cols, (nb, 4, 4) blocks) of the stored 4x4 blocks of a real form."""
    B = sp.bsr_matrix(D, blocksize=(4, 4))
    rows = np.repeat(np.arange(B.shape[0] // 4), np.diff(B.indptr))
    return rows, B.indices, B.data


def block(D, i, j):
    return D[4 * i:4 * i + 4, 4 * j:4 * j + 4].toarray()


def normal_multiplication(mesh):
    """Real form of diag(n_i): left multiplication by the face normals."""
    f = np.arange(mesh.n_faces)
    return Q.sparse_real(f, f, Q.from_vector(mesh.face_normals), (mesh.n_faces,) * 2)


def normalised_spectrum(mesh, D):
    """Eigenvalues of M^-1/2 D M^-1/2 (dense), the spectrum of D phi = lambda M phi."""
    s = 1.0 / np.sqrt(np.repeat(mesh.face_areas, 4))
    return np.linalg.eigvalsh(s[:, None] * D.toarray() * s[None, :])


# meshes built once per module, all small
@pytest.fixture(scope="module")
def meshes():
    return {
        "icosphere": shapes.icosphere(2),
        "torus": shapes.torus(1.0, 0.4, 16, 8),
        "woody": load_mesh("woody"),              # open, and planar (z = 0)
        "catenoid": shapes.catenoid_patch(6, 9),  # open and curved
        "quad sphere": shapes.uv_sphere(6, 8, quads=True),
    }


MESH_NAMES = ["icosphere", "torus", "woody", "catenoid", "quad sphere"]


# ----------------------------------------------------------------------
# structure
@pytest.mark.parametrize("name", MESH_NAMES)
@pytest.mark.parametrize("op", OPS, ids=OP_IDS)
def test_real_form_symmetric_complex_form_hermitian(meshes, name, op):
    mesh = meshes[name]
    R, Cx = op(mesh, form="real"), op(mesh, form="complex")
    n = mesh.n_faces
    assert R.shape == (4 * n, 4 * n) and Cx.shape == (2 * n, 2 * n)
    assert not np.iscomplexobj(R.data) and np.iscomplexobj(Cx.data)
    scale = abs(R).max()
    assert abs(R - R.T).max() <= 1e-14 * scale
    assert abs(Cx - Cx.conj().T).max() <= 1e-14 * scale


@pytest.mark.parametrize("name", MESH_NAMES)
@pytest.mark.parametrize("op", OPS, ids=OP_IDS)
def test_real_and_complex_forms_act_alike(meshes, name, op):
    mesh = meshes[name]
    phi = np.random.default_rng(0).standard_normal((mesh.n_faces, 4))
    real = (op(mesh, form="real") @ phi.ravel()).reshape(-1, 4)
    cplx = Q.from_complex(op(mesh, form="complex") @ Q.to_complex(phi))
    assert np.allclose(real, cplx, atol=1e-12)


@pytest.mark.parametrize("name", MESH_NAMES)
@pytest.mark.parametrize("op", OPS, ids=OP_IDS)
def test_blocks_are_left_multiplications(meshes, name, op):
    rows, cols, data = blocks(op(meshes[name]))
    a, b, c, d = np.moveaxis(data[:, :, 0], -1, 0)
    pattern = np.stack([np.stack([a, -b, -c, -d], -1), np.stack([b, a, -d, c], -1),
                        np.stack([c, d, a, -b], -1), np.stack([d, -c, b, a], -1)], -2)
    assert np.array_equal(data, pattern)
    # block sparsity: the diagonal (extrinsic only) and the dual edges
    mesh = meshes[name]
    pairs = set(zip(rows.tolist(), cols.tolist()))
    expected = set(map(tuple, mesh.dual_faces.tolist())) | set(
        map(tuple, mesh.dual_faces[:, ::-1].tolist()))
    assert pairs - {(i, i) for i in range(mesh.n_faces)} == expected


def test_real_and_complex_spectra_agree():
    mesh = shapes.icosphere(1)
    for op in OPS:
        lam_r = np.linalg.eigvalsh(op(mesh, form="real").toarray())
        lam_c = np.linalg.eigvalsh(op(mesh, form="complex").toarray())
        n = mesh.n_faces
        assert np.allclose(lam_r.reshape(n, 4), lam_r[::4, None], atol=1e-10)
        assert np.allclose(lam_c.reshape(n, 2), lam_c[::2, None], atol=1e-10)
        assert np.allclose(lam_r[::4], lam_c[::2], atol=1e-10)


def test_operator_entries_are_the_hyperedges(meshes):
    mesh = meshes["torus"]
    E = O.hyperedges(mesh)
    Df, D = O.extrinsic_dirac(mesh), O.intrinsic_dirac(mesh)
    H = C.mean_curvature(mesh)
    c = np.cos(0.5 * mesh.bending_angles)
    for k in (0, 7, 40, len(E) - 1):
        i, j = mesh.dual_faces[k]
        assert np.allclose(block(Df, i, j), Q.left_matrix(0.5 * E[k]))
        assert np.allclose(block(Df, j, i), Q.left_matrix(0.5 * Q.conj(E[k])))
        assert np.allclose(block(D, i, j), Q.left_matrix(0.5 * c[k] * E[k]))
        assert np.allclose(block(Df, i, i), -H[i] * np.eye(4))
        assert np.allclose(block(D, i, i), 0)


def test_hyperedges():
    mesh = shapes.noisy_sphere(1, 0.1, seed=0)
    E = O.hyperedges(mesh)
    assert E.shape == (mesh.dual_faces.shape[0], 4)
    assert np.allclose(E[:, 0], 2 * C.edge_mean_curvature(mesh))
    assert np.array_equal(Q.vector_part(E), mesh.dual_edge_vectors)
    # E_ij = |e| tan(theta/2) + e_ij, so |E_ij| = |e_ij| / cos(theta/2)
    assert np.allclose(Q.norm(E), mesh.edge_lengths / np.cos(0.5 * mesh.bending_angles))


@pytest.mark.parametrize("name", ["torus", "catenoid", "quad sphere"])
def test_intrinsic_entries_have_the_edge_length_as_norm(meshes, name):
    mesh = meshes[name]
    D = O.intrinsic_dirac(mesh)
    i, j = mesh.dual_faces.T
    # the first column of block (i, j) is the quaternion 1/2 cos(theta/2) E_ij
    q = np.stack([np.asarray(D[4 * i + c, 4 * j]).ravel() for c in range(4)], -1)
    assert np.allclose(2 * Q.norm(q), mesh.edge_lengths, rtol=1e-12)
    theta = mesh.bending_angles
    assert np.max(np.abs(theta)) > 0.1
    assert np.allclose(2 * q[:, 0], mesh.edge_lengths * np.sin(0.5 * theta))
    assert np.allclose(2 * q[:, 1:], np.cos(0.5 * theta)[:, None] * mesh.dual_edge_vectors)


# ----------------------------------------------------------------------
# Eq. 13: constants
@pytest.mark.parametrize("name", ["icosphere", "torus", "quad sphere"])
def test_extrinsic_annihilates_constants_on_closed_meshes(meshes, name):
    mesh = meshes[name]
    Df = O.extrinsic_dirac(mesh)
    for q in ([1.0, 0, 0, 0], [0.3, -1.0, 2.0, 0.5]):
        phi = np.tile(q, mesh.n_faces)
        assert np.max(np.abs(Df @ phi)) < 1e-13
    # the intrinsic operator does not
    assert np.max(np.abs(O.intrinsic_dirac(mesh) @ np.tile([1.0, 0, 0, 0], mesh.n_faces))) > 1e-3


@pytest.mark.parametrize("name", ["woody", "catenoid"])
def test_extrinsic_on_constants_with_boundary(meshes, name):
    """(D_f 1)_i = 1/2 sum of the interior edges of face i = -1/2 sum of its
    boundary edges: zero on interior faces, not on boundary faces."""
    mesh = meshes[name]
    out = (O.extrinsic_dirac(mesh) @ np.tile([1.0, 0, 0, 0], mesh.n_faces)).reshape(-1, 4)
    V = mesh.vertices
    expected = np.zeros((mesh.n_faces, 3))
    a, b = mesh.boundary_edges.T
    np.add.at(expected, mesh.boundary_edge_faces, -0.5 * (V[b] - V[a]))
    assert np.allclose(out[:, 0], 0, atol=1e-13)
    assert np.allclose(out[:, 1:], expected, atol=1e-13)
    boundary = np.unique(mesh.boundary_edge_faces)
    interior = np.setdiff1d(np.arange(mesh.n_faces), boundary)
    assert np.max(np.abs(out[interior])) < 1e-13
    assert np.min(np.linalg.norm(out[boundary], axis=1)) > 1e-6


# ----------------------------------------------------------------------
# anticommutation with the normals, symmetric spectrum
@pytest.mark.parametrize("name", MESH_NAMES)
def test_intrinsic_anticommutes_with_normals(meshes, name):
    mesh = meshes[name]
    D, N = O.intrinsic_dirac(mesh), normal_multiplication(mesh)
    assert abs(N @ D + D @ N).max() < 1e-13 * abs(D).max()
    # the extrinsic operator does not (its diagonal -H_i commutes with n_i),
    # except on a planar mesh (woody), where H = 0 and both operators coincide
    Df = O.extrinsic_dirac(mesh)
    if name == "woody":
        assert abs(Df - D).max() == 0
    else:
        assert abs(N @ Df + Df @ N).max() > 1e-3 * abs(Df).max()


@pytest.mark.parametrize("mesh", [shapes.icosphere(1), shapes.uv_sphere(4, 6, quads=True),
                                  shapes.folded_plane(5, folds=1)],
                         ids=["icosphere", "quad sphere", "folded plane"])
def test_intrinsic_spectrum_is_symmetric(mesh):
    lam = normalised_spectrum(mesh, O.intrinsic_dirac(mesh))
    assert np.allclose(lam, -lam[::-1], atol=1e-10 * np.abs(lam).max())
    # the extrinsic one is not
    lam_f = normalised_spectrum(mesh, O.extrinsic_dirac(mesh))
    assert not np.allclose(lam_f, -lam_f[::-1], atol=1e-3)


def test_normals_map_eigenvectors_to_opposite_eigenvalues():
    mesh = shapes.icosphere(1)
    s = 1.0 / np.sqrt(np.repeat(mesh.face_areas, 4))
    A = s[:, None] * O.intrinsic_dirac(mesh).toarray() * s[None, :]
    lam, X = np.linalg.eigh(A)
    N = normal_multiplication(mesh).toarray()
    Y = N @ X[:, -1]
    assert np.allclose(A @ Y, -lam[-1] * Y, atol=1e-10)


# ----------------------------------------------------------------------
# invariances
def test_intrinsic_spectrum_invariant_under_folding():
    flat = shapes.folded_plane(6, folds=0)
    folded = shapes.folded_plane(6, folds=2, angle=(np.pi / 2, -np.pi / 3))
    assert np.allclose(flat.face_areas, folded.face_areas)
    lam0 = np.linalg.eigvalsh(O.intrinsic_dirac(flat).toarray())
    lam1 = np.linalg.eigvalsh(O.intrinsic_dirac(folded).toarray())
    assert np.max(np.abs(lam0 - lam1)) < 1e-10
    mu0 = np.linalg.eigvalsh(O.extrinsic_dirac(flat).toarray())
    mu1 = np.linalg.eigvalsh(O.extrinsic_dirac(folded).toarray())
    assert np.max(np.abs(mu0 - mu1)) > 1e-2
    # on the flat plane both operators coincide
    assert abs(O.intrinsic_dirac(flat) - O.extrinsic_dirac(flat)).max() < 1e-15


@pytest.mark.parametrize("op", OPS, ids=OP_IDS)
def test_spectrum_invariant_under_rigid_motion(op):
    mesh = shapes.noisy_sphere(1, 0.15, seed=4)
    R = euler_rotation("ZYZ", [0.3, 1.1, -2.0])
    moved = mesh.with_vertices(mesh.vertices @ R.T + [2.0, -1.0, 0.5])
    lam0 = np.linalg.eigvalsh(op(mesh).toarray())
    lam1 = np.linalg.eigvalsh(op(moved).toarray())
    assert np.max(np.abs(lam0 - lam1)) < 1e-10
    # the matrices themselves differ (the frames rotate)
    assert abs(op(mesh) - op(moved)).max() > 1e-3


def test_rigid_motion_conjugates_the_extrinsic_operator():
    """D_f(R x) = U D_f(x) U^T with U = blockdiag(left(r) right(conj r))."""
    mesh = shapes.noisy_sphere(1, 0.15, seed=4)
    r = np.array([0.4, -0.2, 0.7, 0.5])
    r /= Q.norm(r)
    Rm = np.array([Q.vector_part(Q.mul(Q.mul(r, Q.from_vector(e)), Q.conj(r)))
                   for e in np.eye(3)]).T
    moved = mesh.with_vertices(mesh.vertices @ Rm.T)
    # the 4x4 matrix of q -> r q conj(r), column by column
    U4 = np.array([Q.mul(Q.mul(r, e), Q.conj(r)) for e in np.eye(4)]).T
    U = sp.kron(sp.eye(mesh.n_faces), U4)
    assert abs(O.extrinsic_dirac(moved) - U @ O.extrinsic_dirac(mesh) @ U.T).max() < 1e-13


# ----------------------------------------------------------------------
# mass and averaging matrices
def test_mass_matrix():
    mesh = shapes.uv_sphere(4, 6, quads=True)
    M = O.mass_matrix(mesh)
    assert M.shape == (4 * mesh.n_faces,) * 2
    assert np.allclose(M.diagonal(), np.repeat(mesh.face_areas, 4))
    assert np.isclose(M.sum(), 4 * mesh.total_area)
    assert np.allclose(O.mass_matrix(mesh, form="complex").diagonal(),
                       np.repeat(mesh.face_areas, 2))
    with pytest.raises(ValueError, match="form"):
        O.mass_matrix(mesh, form="quaternion")


@pytest.mark.parametrize("covariant", [False, True])
def test_averaging_matrix_shapes_and_rows(covariant):
    mesh = shapes.uv_sphere(4, 6, quads=True)
    A = O.averaging_matrix(mesh, covariant=covariant)
    Ac = O.averaging_matrix(mesh, form="complex", covariant=covariant)
    assert A.shape == (4 * mesh.n_faces, 4 * mesh.n_vertices)
    assert Ac.shape == (2 * mesh.n_faces, 2 * mesh.n_vertices)
    phi = np.random.default_rng(1).standard_normal((mesh.n_vertices, 4))
    assert np.allclose((A @ phi.ravel()).reshape(-1, 4), Q.from_complex(Ac @ Q.to_complex(phi)))
    if not covariant:
        out = (A @ np.tile([1.0, 0, 0, 0], mesh.n_vertices)).reshape(-1, 4)
        assert np.allclose(out, [1.0, 0, 0, 0])
        # each face value is the mean of its corners: check one quad and one triangle
        for f in (0, mesh.n_faces - 1):
            loop = np.asarray(mesh.faces[f])
            assert np.allclose((A @ phi.ravel()).reshape(-1, 4)[f], phi[loop].mean(axis=0))


def test_covariant_averaging_rotates_vertex_normals_to_face_normals():
    mesh = shapes.noisy_sphere(1, 0.2, seed=6)
    A = O.averaging_matrix(mesh, covariant=True)
    k = mesh.face_sizes[mesh.corner_faces]
    for c in range(mesh.corners.size):
        f, v = mesh.corner_faces[c], mesh.corners[c]
        r = block(A, f, v)[:, 0] * k[c]
        assert np.isclose(Q.norm(r), 1.0)
        n = Q.vector_part(Q.mul(Q.mul(r, Q.from_vector(mesh.vertex_normals[v])), Q.conj(r)))
        assert np.allclose(n, mesh.face_normals[f], atol=1e-12)
    # applied to the constant 1: the mean of the corner rotations, close to 1 in norm
    out = (A @ np.tile([1.0, 0, 0, 0], mesh.n_vertices)).reshape(-1, 4)
    assert np.all(Q.norm(out) <= 1 + 1e-12) and np.all(Q.norm(out) > 0.9)


# ----------------------------------------------------------------------
# sizes and dispatch
def test_polygon_mesh_operators(meshes):
    mesh = meshes["quad sphere"]
    assert not mesh.is_triangle_mesh
    n = mesh.n_faces
    for op in OPS:
        assert op(mesh).shape == (4 * n, 4 * n)
        assert op(mesh, form="complex").shape == (2 * n, 2 * n)
    assert O.averaging_matrix(mesh).shape == (4 * n, 4 * mesh.n_vertices)


def test_large_mesh_assembles():
    mesh = shapes.icosphere(5)
    n, E = mesh.n_faces, mesh.dual_faces.shape[0]
    assert n == 20480
    D = O.intrinsic_dirac(mesh)
    assert D.shape == (4 * n, 4 * n) and blocks(D)[0].size == 2 * E
    Df = O.extrinsic_dirac(mesh)
    assert Df.shape == (4 * n, 4 * n) and blocks(Df)[0].size == 2 * E + n


def test_dirac_operator_dispatch():
    mesh = shapes.icosphere(0)
    assert abs(O.dirac_operator(mesh) - O.intrinsic_dirac(mesh)).max() == 0
    assert abs(O.dirac_operator(mesh, "extrinsic", form="complex")
               - O.extrinsic_dirac(mesh, form="complex")).max() == 0
    assert O.dirac_operator(mesh, lambda m, form: O.mass_matrix(m, form=form)).shape == (80, 80)
    with pytest.raises(ValueError, match="unknown operator"):
        O.dirac_operator(mesh, "laplace")
    with pytest.raises(ValueError, match="form"):
        O.intrinsic_dirac(mesh, form="dense")


# ----------------------------------------------------------------------
# property-based
@settings(max_examples=25, deadline=None)
@given(n=st.integers(8, 40), seed=st.integers(0, 2 ** 32 - 1),
       angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
       shift=st.tuples(*[st.floats(-10, 10)] * 3),
       scale=st.floats(0.1, 10.0))
def test_random_spheres_under_similarities(n, seed, angles, shift, scale):
    mesh = shapes.random_sphere(n, seed)
    moved = mesh.with_vertices(scale * mesh.vertices @ euler_rotation("ZYZ", angles).T
                               + np.array(shift))
    for m in (mesh, moved):
        assert m.is_closed and m.n_faces == 2 * n - 4 and np.all(m.bending_angles > 0)
        for op in OPS:
            R = op(m)
            assert abs(R - R.T).max() <= 1e-14 * abs(R).max()
            Cx = op(m, form="complex")
            assert abs(Cx - Cx.conj().T).max() <= 1e-14 * abs(R).max()
        Df = O.extrinsic_dirac(m)
        assert np.max(np.abs(Df @ np.tile([1.0, 0, 0, 0], m.n_faces))) < 1e-12 * abs(Df).max()
        D, N = O.intrinsic_dirac(m), normal_multiplication(m)
        assert abs(N @ D + D @ N).max() < 1e-12 * abs(D).max()
    W0, W1 = C.willmore_energy(mesh), C.willmore_energy(moved)
    assert W0 > 4 * np.pi      # convex and coarse: measured 1.27 x 4 pi or more
    assert abs(W1 / W0 - 1) < 1e-10
