"""Tests for dirac.spin: Thms 4.1 and 4.2, the new positions."""

import numpy as np
import pytest
import scipy.linalg

from dirac import quaternion as Q
from dirac import shapes
from dirac.curvature import mean_curvature, net_mean_curvature
from dirac.mesh import Mesh
from dirac.operators import dirac_operator, mass_matrix
from dirac.spin import integrate_edges, spin_edge_vectors, spin_transform
from helpers import ellipsoid


# ----------------------------------------------------------------------
# independent helpers
def identity(mesh):
    return np.tile([1.0, 0.0, 0.0, 0.0], (mesh.n_faces, 1))


def exact_face_solution(mesh, operator):
    """phi with (D - diag(rho)) phi = 0 to round-off: an eigenvector of the
    face problem D phi = lambda M phi of the smallest positive lambda, by
    dense LAPACK on the real form, and rho_i = lambda A_i."""
    D = dirac_operator(mesh, operator).toarray()
    values, vectors = scipy.linalg.eigh(D, mass_matrix(mesh).toarray())
    p = int(np.flatnonzero(values > 1e-8)[0])
    return vectors[:, p].reshape(-1, 4), values[p] * mesh.face_areas




# ----------------------------------------------------------------------
# Thms 4.1 and 4.2
def test_net_curvature_helper_matches_library():
    m = ellipsoid(2)
    assert np.allclose(net_mean_curvature(m, m.vertices, m.face_normals),
                       mean_curvature(m), rtol=0, atol=1e-13)


@pytest.mark.parametrize("operator", ["intrinsic", "extrinsic"])
def test_exact_solution_closes_with_predicted_curvature(operator):
    """Thm 4.1 (Eq. 17) and Thm 4.2 (Eq. 23): the transformed edges close
    up, and the new net (normals phi^-1 n phi, Eqs. 16, 22) has integrated
    mean curvature (rho + H)|phi|^2 resp. rho |phi|^2."""
    m = ellipsoid(1)
    phi, rho = exact_face_solution(m, operator)
    V, residual = integrate_edges(m, spin_edge_vectors(m, phi, operator=operator))
    assert residual < 1e-12
    normals = Q.vector_part(Q.mul(Q.mul(Q.inverse(phi), Q.from_vector(m.face_normals)), phi))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    expected = rho + mean_curvature(m) if operator == "extrinsic" else rho
    expected = expected * np.sum(phi ** 2, axis=1)
    got = net_mean_curvature(m, V, normals)
    assert np.max(np.abs(got - expected)) < 1e-8 * np.max(np.abs(expected))


def test_inexact_solution_does_not_close():
    """The residual is a real measure: a random phi leaves the faces open."""
    m = ellipsoid(1)
    phi = np.random.default_rng(0).normal(size=(m.n_faces, 4))
    assert spin_transform(m, phi).closing_residual > 0.1


def test_boundary_faces_close_for_exact_solutions():
    """On an open mesh the boundary edges take up the closure defect of
    their face, so an exact solution of the face problem closes everywhere,
    including the faces along the boundary."""
    m = shapes.folded_plane(n=5, folds=1)
    phi, _ = exact_face_solution(m, "intrinsic")
    assert integrate_edges(m, spin_edge_vectors(m, phi))[1] < 1e-12


@pytest.mark.parametrize("mesh", [ellipsoid(2), shapes.folded_plane(n=6, folds=2),
                                  shapes.uv_sphere(6, 10, quads=True)],
                         ids=["closed", "open", "quads"])
def test_identity_extrinsic_returns_input(mesh):
    """phi = 1: E~ = E (Eq. 15), so the shape is the input, centred and
    with its area."""
    result = spin_transform(mesh, identity(mesh), operator="extrinsic")
    out = result.mesh
    assert result.closing_residual < 1e-12
    assert np.array_equal(result.phi, identity(mesh))
    V = mesh.vertices - mesh.vertices.mean(axis=0)
    assert np.allclose(out.vertices, V, rtol=0, atol=1e-10)
    assert np.array_equal(out.corners, mesh.corners)


def test_constant_unit_quaternion_is_a_rotation():
    m = ellipsoid(2)
    q = np.array([1.0, 2.0, -0.5, 0.7])
    q /= np.linalg.norm(q)
    out = spin_transform(m, np.tile(q, (m.n_faces, 1)), operator="extrinsic").mesh
    V = m.vertices - m.vertices.mean(axis=0)
    rotated = Q.vector_part(Q.mul(Q.mul(Q.conj(q), Q.from_vector(V)), q))
    assert np.allclose(out.vertices, rotated, rtol=0, atol=1e-10)


def test_scale_of_phi_does_not_matter():
    m = ellipsoid(1)
    phi, _ = exact_face_solution(m, "intrinsic")
    a, b = spin_transform(m, phi).mesh, spin_transform(m, 3.0 * phi).mesh
    assert np.allclose(a.vertices, b.vertices, rtol=0, atol=1e-12)
    assert a.total_area == pytest.approx(m.total_area, rel=1e-12)
    assert np.allclose(a.vertices.mean(axis=0), 0, atol=1e-14)


# ----------------------------------------------------------------------
# integrate_edges
def test_integrate_edges_recovers_positions_per_component():
    a = ellipsoid(1)
    b = shapes.folded_plane(n=4, folds=1)
    V = np.concatenate([a.vertices, b.vertices + [5.0, 0.0, 0.0]])
    F = [f for f in a.faces] + [f + a.n_vertices for f in b.faces]
    m = Mesh(V, F)
    assert m.n_components == 2
    e = m.edges
    W, residual = integrate_edges(m, V[e[:, 1]] - V[e[:, 0]])
    assert residual < 1e-14
    assert np.allclose(W, V, rtol=0, atol=1e-12)


def test_integrate_edges_is_a_least_squares_fit():
    """With noisy targets the normal equations hold: G^T (G V - t) = 0."""
    m = ellipsoid(1)
    e = m.edges
    t = m.vertices[e[:, 1]] - m.vertices[e[:, 0]]
    t = t + 0.01 * np.random.default_rng(1).normal(size=t.shape)
    V, residual = integrate_edges(m, t)
    r = V[e[:, 1]] - V[e[:, 0]] - t
    grad = np.zeros_like(V)
    np.add.at(grad, e[:, 1], r)
    np.add.at(grad, e[:, 0], -r)
    assert np.abs(grad).max() < 1e-12
    assert residual == pytest.approx(np.linalg.norm(r) / np.linalg.norm(t), rel=1e-10)
    assert 0 < residual < 0.1


def test_integrate_edges_weighted_normal_equations():
    """With weights w the weighted normal equations hold: G^T W (G V - t) = 0,
    and they differ from the unweighted fit."""
    m = ellipsoid(1)
    e = m.edges
    rng = np.random.default_rng(2)
    t = m.vertices[e[:, 1]] - m.vertices[e[:, 0]] + 0.01 * rng.normal(size=(e.shape[0], 3))
    w = rng.uniform(0.5, 2.0, e.shape[0])
    V, _ = integrate_edges(m, t, weights=w)
    r = w[:, None] * (V[e[:, 1]] - V[e[:, 0]] - t)
    grad = np.zeros_like(V)
    np.add.at(grad, e[:, 1], r)
    np.add.at(grad, e[:, 0], -r)
    assert np.abs(grad).max() < 1e-12
    assert np.abs(V - integrate_edges(m, t)[0]).max() > 1e-4


# ----------------------------------------------------------------------
# validation
def test_validation():
    m = ellipsoid(1)
    phi = identity(m)
    with pytest.raises(ValueError, match=r"shape \(80, 4\)"):
        spin_transform(m, phi[:-1])
    with pytest.raises(ValueError, match="non-finite"):
        spin_transform(m, np.where(np.arange(80)[:, None] == 3, np.nan, phi))
    with pytest.raises(ValueError, match="vanishes on 1 faces"):
        spin_transform(m, np.where(np.arange(80)[:, None] == 3, 0.0, phi))
    with pytest.raises(TypeError, match="real"):
        spin_transform(m, phi + 0j)
    with pytest.raises(ValueError, match="operator"):
        spin_transform(m, phi, operator="laplace")
    with pytest.raises(ValueError, match="operator"):
        spin_edge_vectors(m, phi, operator=lambda mesh, form: None)
    with pytest.raises(TypeError, match="dirac.Mesh"):
        spin_transform(m.vertices, phi)
    with pytest.raises(ValueError, match=r"\(120, 3\)"):
        integrate_edges(m, np.zeros((119, 3)))
    with pytest.raises(ValueError, match=r"weights.*\(120,\)"):
        integrate_edges(m, np.zeros((120, 3)), weights=np.ones(119))


def test_degenerate_result_is_reported():
    """The faces of the triangulated grid form a bipartite graph, and every
    eigenvector of its face problem maps all edges to the normal direction:
    the result is a segment, which spin_transform refuses."""
    m = shapes.folded_plane(n=5, folds=0)
    phi, _ = exact_face_solution(m, "intrinsic")
    with pytest.raises(ValueError, match="degenerates faces"):
        spin_transform(m, phi)


def strip(n=12):
    """A planar strip of 2n triangles without interior vertices: its faces
    form a path, so the transformed edges of any phi close up exactly (each
    face's boundary edge takes up its defect, and there is no vertex for a
    defect to go round)."""
    bottom = np.column_stack([np.arange(n + 1.0), np.zeros(n + 1), np.zeros(n + 1)])
    i = np.arange(n)
    F = np.stack([np.column_stack([i, i + 1, n + 1 + i]),
                  np.column_stack([i + 1, n + 2 + i, n + 1 + i])], axis=1).reshape(-1, 3)
    return Mesh(np.vstack([bottom, bottom + [0.5, 1.0, 0.0]]), F)


def test_tiny_output_faces_are_accepted_zero_areas_are_not():
    """An exact spin transformation whose |phi| falls by 0.6 per face shrinks
    the strip's last faces to 1e-21 of its extent squared: a valid surface
    (as a Dirac eigenfunction that decays along a thin limb gives), which
    Mesh(V, F) would refuse as an input. A result with faces of zero area
    (the segment of test_degenerate_result_is_reported) is refused."""
    m = strip()
    phi = np.zeros((m.n_faces, 4))
    phi[:, 0] = 0.6 ** np.arange(m.n_faces)
    result = spin_transform(m, phi)
    out = result.mesh
    assert result.closing_residual < 1e-12
    extent = np.ptp(out.vertices, axis=0).max()
    assert 0 < out.face_areas.min() < 1e-20 * extent ** 2
    assert out.total_area == pytest.approx(m.total_area)
    with pytest.raises(ValueError, match="zero area"):
        Mesh(out.vertices, out.faces)                 # the strict check of inputs
    # real phi scales edges by phi_i phi_j: two faces on, the same triangle
    # (the strip has period two) scaled by 0.6^4, its area by 0.6^8
    ratio = out.face_areas[-3:-1] / out.face_areas[-5:-3]
    assert np.allclose(ratio, 0.6 ** 8, rtol=1e-3)
    grid = shapes.folded_plane(n=5, folds=0)
    with pytest.raises(ValueError, match="degenerates faces.*zero area"):
        spin_transform(grid, exact_face_solution(grid, "intrinsic")[0])
