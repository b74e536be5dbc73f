"""Tests for dirac.minimal: minimal surfaces from Eq. 31 and their associated family (Fig. 3)."""

import numpy as np
import pytest

import dirac
from dirac import quaternion as Q
from dirac import shapes
from dirac.curvature import net_mean_curvature
from dirac.metrics import align
from dirac.minimal import minimal_family, minimal_surface
from dirac.spin import spin_transform
from helpers import ellipsoid, relative_mean_curvature


# ----------------------------------------------------------------------
# minimal surfaces
def test_associated_family_of_catenoid():
    """Fig. 3: phi(lambda) = cos lambda + sin lambda n applied to the
    catenoid turns its edges by 2 lambda: lambda = -pi/4 is the helicoid,
    pi/2 the point-reflected catenoid. All members are minimal as nets
    (their normals are phi^-1 n phi = n, Eq. 16; the rebuilt triangles'
    own normals differ by up to 4.5 degrees) and isometric up to O(theta^2)
    in the edge lengths (|e~|^2 = |e|^2 + 4 H_ij^2 sin^2 2 lambda)."""
    cat, hel = shapes.catenoid_patch(), shapes.helicoid_patch()
    angles = [0.0, -np.pi / 8, -np.pi / 4, np.pi / 3, np.pi / 2]
    family = [member.mesh for member in minimal_family(cat, angles)]
    assert align(family[0], cat).error < 1e-12
    assert align(family[2], hel).error < 2e-4
    assert align(family[4].vertices, -cat.vertices).error < 1e-12
    assert align(family[1], hel).error > 0.1
    reference = relative_mean_curvature(cat, cat.vertices)
    for member in family:
        assert relative_mean_curvature(cat, member.vertices) < 1.5 * reference
        ratio = member.edge_lengths / cat.edge_lengths
        assert np.ptp(ratio) < 5e-3 * ratio.mean()


def test_associated_family_with_given_phi():
    """A given phi: the member at 0 is its spin transformation."""
    m = ellipsoid(1)
    phi = np.tile([0.6, 0.0, 0.8, 0.0], (m.n_faces, 1))
    out = minimal_family(m, 0.0, phi=phi)
    assert len(out) == 1
    alone = spin_transform(m, phi, operator="extrinsic").mesh
    assert np.allclose(out[0].mesh.vertices, alone.vertices, atol=1e-12)
    with pytest.raises(ValueError, match="finite"):
        minimal_family(m, [np.inf])


# ----------------------------------------------------------------------
# minimal_surface: Eq. 31 on a net that is not minimal
def new_net_curvature(out):
    """|H_i| / perimeter_i of the transformed net, measured on the net (Eq. 9
    with the new normals of Eq. 16)."""
    H = net_mean_curvature(out.mesh, out.mesh.vertices, out.solution.normals)
    return dirac.relative_mean_curvature(out.mesh, H)


@pytest.fixture(scope="module")
def cap():
    return shapes.spherical_cap(0.12, np.pi / 2, seed=0)


def test_minimal_surface_of_a_cap_solves_eq31_and_is_minimal(cap):
    out = minimal_surface(cap)
    sol = out.solution
    inner = sol.constrained
    np.testing.assert_array_equal(~inner, np.isin(np.arange(cap.n_faces),
                                                  cap.boundary_edge_faces))
    assert sol.singular_values is None
    assert sol.residual < 1e-12                      # round-off: an exact solution
    assert np.all(sol.face_residual[~inner] == 0)
    assert out.closing_residual < 1e-12              # every face closes (Thm 4.1)
    before = dirac.relative_mean_curvature(cap)
    after = new_net_curvature(out)
    assert np.median(before[inner]) > 1e-2           # the cap is far from minimal
    assert after[inner].max() < 1e-12                # Eq. 17: H~_i = (rho_i + H_i)|phi_i|^2 = 0
    # the input's own residual (phi = 1) is that of its curvature
    assert minimal_family(cap, 0.0)[0].solution.residual > 1e-2
    # Eq. 16: the normals stay unit and the new net is an edge-constraint net
    np.testing.assert_allclose(np.linalg.norm(sol.normals, axis=1), 1.0, atol=1e-12)
    # the smoothest solution with mean 1: the area-weighted mean of phi is 1
    mean = np.einsum("i,ic->c", cap.face_areas, out.phi) / cap.total_area
    np.testing.assert_allclose(mean, [1.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_minimal_surface_of_minimal_nets_is_the_net(cap):
    """A known minimal net: the flat disk exactly (phi = 1), the sampled
    catenoid up to its sampling."""
    flat = shapes.poisson_patch(0.15, seed=4)
    out = minimal_surface(flat)
    # phi = 1 to the conditioning of the solve, whose Dirichlet energy is
    # regularised at 1e-12 of its scale for the constants
    np.testing.assert_allclose(out.phi, np.tile([1.0, 0, 0, 0], (flat.n_faces, 1)), atol=1e-7)
    assert out.solution.residual < 1e-14
    assert align(out.mesh, flat).error < 1e-7
    cat = shapes.catenoid_patch()
    out = minimal_surface(cat)
    assert np.abs(out.phi - [1.0, 0, 0, 0]).max() < 1e-3
    # moved only by the catenoid's sampling error; the cap, not minimal, moves
    assert align(out.mesh, cat).error < 1e-3
    assert align(minimal_surface(cap).mesh, cap).error > 3e-2
    assert out.solution.residual < 1e-12
    # the catenoid's faces along the boundary: a truncated sum, not minimal
    own = dirac.relative_mean_curvature(cat)
    inner = out.solution.constrained
    assert own[~inner].max() > 100 * own[inner].max()


def test_family_members_have_the_residual_of_their_solution(cap):
    out = minimal_surface(cap)
    angles = [-np.pi / 8, -np.pi / 4, np.pi / 3]
    family = minimal_family(cap, angles, phi=out.phi)
    for t, member in zip(angles, family):
        # (cos t - sin t n_i) sum_j E_ij phi_j: the same residual face by face
        np.testing.assert_allclose(member.solution.face_residual, out.solution.face_residual,
                                   atol=1e-14)
        np.testing.assert_allclose(member.solution.normals, out.solution.normals, atol=1e-12)
        assert member.closing_residual < 1e-12
        assert new_net_curvature(member)[member.solution.constrained].max() < 1e-12
    # members of a minimal surface that is not flat are not rigid copies of it
    bumpy = minimal_surface(shapes.bumpy_plane(17))
    members = minimal_family(shapes.bumpy_plane(17), [0.0, -np.pi / 4], phi=bumpy.phi)
    assert align(members[0].mesh, bumpy.mesh).error < 1e-12
    assert align(members[1].mesh, bumpy.mesh).error > 1e-3
    # an approximate phi keeps its (non-zero) residual along the family
    rough = minimal_family(cap, [0.0, 0.7])
    np.testing.assert_allclose(rough[1].solution.face_residual, rough[0].solution.face_residual,
                               atol=1e-14)
    assert rough[0].solution.residual > 1e-2


def test_smoothest_solution_agrees_with_a_dense_solve():
    """Two routes: the refined quasi-definite factorisation against dense
    least squares on the full saddle-point system of the same problem."""
    m = shapes.bumpy_plane(9)
    inner = np.ones(m.n_faces, dtype=bool)
    inner[m.boundary_edge_faces] = False
    i, j = m.dual_faces.T
    w = m.edge_lengths / np.linalg.norm(m.face_centroids[i] - m.face_centroids[j], axis=1)
    W = np.zeros((m.n_faces,) * 2)
    np.add.at(W, (i, j), w)
    W = W + W.T
    L = np.kron(np.diag(W.sum(axis=1)) - W, np.eye(2))
    E = 2 * (dirac.extrinsic_dirac(m, form="complex").toarray()
             + np.diag(np.repeat(dirac.mean_curvature(m), 2)))
    rows = np.repeat(2 * np.flatnonzero(inner), 2) + np.tile([0, 1], inner.sum())
    C = np.vstack([E[rows], np.kron(m.face_areas[None, :], np.eye(2))])
    K = np.block([[L, C.conj().T], [C, np.zeros((C.shape[0],) * 2)]])
    rhs = np.zeros(K.shape[0], dtype=complex)
    rhs[-2] = m.total_area
    x = np.linalg.lstsq(K, rhs, rcond=None)[0]
    np.testing.assert_allclose(minimal_surface(m).phi, Q.from_complex(x[:2 * m.n_faces]),
                               atol=1e-10)


def test_closed_net_has_no_minimal_surface():
    """On the sphere the smallest singular values of D_f + H are those of
    the round sphere, +-1 (units 1/R), not 0: no exact solution."""
    sphere = shapes.icosphere(2)
    out = minimal_surface(sphere, k=4)
    sol = out.solution
    assert np.all(sol.constrained)
    np.testing.assert_allclose(sol.singular_values, [1, 1, 2, 2], rtol=0.03)
    assert np.all(np.diff(sol.singular_values) >= 0)
    assert sol.residual > 1e-2


def test_minimal_surface_rejects_bad_input():
    with pytest.raises(TypeError, match="Mesh"):
        minimal_surface(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="k must"):
        minimal_surface(shapes.icosphere(1), k=0)
    strip = dirac.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]], float),
                       [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(ValueError, match="no face without a boundary edge"):
        minimal_surface(strip)
    both = shapes.icosphere(1)
    disk = shapes.poisson_patch(0.3, seed=0)
    mixed = dirac.Mesh(np.vstack([both.vertices + 3.0, disk.vertices]),
                       np.vstack([both.faces, disk.faces + both.n_vertices]))
    with pytest.raises(ValueError, match="closed and open"):
        minimal_surface(mixed)
