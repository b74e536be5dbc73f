"""Tests for dirac.shapes: topology, orientation, metric and curvature facts."""

import igl
import numpy as np
import pytest
from scipy.sparse.linalg import eigsh

from dirac import shapes
from dirac.mesh import Mesh


# ----------------------------------------------------------------------
# independent helpers (no use of the library's curvature module)
def signed_volume(mesh):
    """Divergence theorem: sum over triangles of det(a, b, c) / 6."""
    V, T = mesh.vertices, mesh.triangles
    return np.einsum("ij,ij->", V[T[:, 0]], np.cross(V[T[:, 1]], V[T[:, 2]])) / 6


def face_mean_curvature(mesh):
    """H_i = sum over the face's interior edges of 1/2 |e| tan(theta / 2) (Eq. 9)."""
    Hij = 0.5 * mesh.edge_lengths * np.tan(0.5 * mesh.bending_angles)
    return np.bincount(mesh.dual_faces.ravel(), np.repeat(Hij, 2), mesh.n_faces)


def all_edge_lengths(mesh):
    a, b = mesh.edges.T
    return np.linalg.norm(mesh.vertices[b] - mesh.vertices[a], axis=1)


def relative_mean_curvature(mesh):
    """max |H_i| / perimeter_i over the faces with no boundary edge."""
    F = mesh.faces
    V = mesh.vertices
    perimeter = np.linalg.norm(V[np.roll(F, -1, axis=1)] - V[F], axis=2).sum(axis=1)
    inner = np.setdiff1d(np.arange(mesh.n_faces), mesh.boundary_edge_faces)
    return np.max(np.abs(face_mean_curvature(mesh) / perimeter)[inner])


def laplace_spectrum(mesh, k=20):
    """First k eigenvalues of the cotangent Laplacian with Voronoi mass."""
    V, F = mesh.vertices, mesh.faces
    L = igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    return np.sort(eigsh(-L, k=k, M=M, sigma=-1e-3, return_eigenvectors=False))


def rotation_index(points):
    """Turning number of the closed planar polygon (k, 2) / 2 pi."""
    d = np.roll(points, -1, axis=0) - points
    dn = np.roll(d, -1, axis=0)
    turn = np.arctan2(d[:, 0] * dn[:, 1] - d[:, 1] * dn[:, 0], np.sum(d * dn, axis=1))
    return turn.sum() / (2 * np.pi)


def assert_closed_sphere(mesh):
    assert mesh.is_closed and mesh.n_components == 1 and mesh.genus == 0
    assert np.mean(mesh.bending_angles) > 0
    assert signed_volume(mesh) > 0


# ----------------------------------------------------------------------
# spheres
@pytest.mark.parametrize("level", [0, 1, 2, 3])
def test_icosphere_counts_unit_sphere_outward(level):
    m = shapes.icosphere(level)
    assert m.n_faces == 20 * 4 ** level
    assert m.n_vertices == 10 * 4 ** level + 2
    np.testing.assert_allclose(np.linalg.norm(m.vertices, axis=1), 1.0, atol=1e-14)
    assert_closed_sphere(m)
    assert np.all(m.bending_angles > 0)      # inscribed convex polyhedron


def test_icosphere_volume_and_area_approach_the_ball():
    m = shapes.icosphere(4)
    assert abs(signed_volume(m) / (4 * np.pi / 3) - 1) < 5e-3
    assert abs(m.total_area / (4 * np.pi) - 1) < 5e-3


@pytest.mark.parametrize("n_lat, n_lon", [(2, 3), (3, 5), (12, 24)])
def test_uv_sphere_quads_planar_and_same_surface_as_triangles(n_lat, n_lon):
    q = shapes.uv_sphere(n_lat, n_lon, quads=True)
    t = shapes.uv_sphere(n_lat, n_lon, quads=False)
    n_quads = (n_lat - 2) * n_lon
    assert np.sum(q.face_sizes == 4) == n_quads
    assert np.sum(q.face_sizes == 3) == 2 * n_lon
    assert t.is_triangle_mesh and t.n_faces == 2 * n_lon + 2 * n_quads
    assert q.n_vertices == t.n_vertices == (n_lat - 1) * n_lon + 2
    np.testing.assert_array_equal(q.vertices, t.vertices)
    np.testing.assert_allclose(np.linalg.norm(q.vertices, axis=1), 1.0, atol=1e-14)
    assert q.net_violation < 1e-12
    # splitting planar quads changes neither area nor volume
    assert abs(q.total_area - t.total_area) < 1e-12
    assert abs(signed_volume(q) - signed_volume(t)) < 1e-12
    assert_closed_sphere(q)
    assert_closed_sphere(t)
    assert np.all(q.bending_angles > 0)


def test_random_sphere_is_outward_convex_hull():
    m = shapes.random_sphere(300, seed=1)
    assert m.n_vertices == 300 and m.n_faces == 2 * 300 - 4
    np.testing.assert_allclose(np.linalg.norm(m.vertices, axis=1), 1.0, atol=1e-14)
    assert_closed_sphere(m)
    assert np.all(m.bending_angles > 0)


def test_noisy_sphere_moves_vertices_radially_within_noise():
    noise = 0.1
    m = shapes.noisy_sphere(2, noise, seed=3)
    base = shapes.icosphere(2)
    radius = np.linalg.norm(m.vertices, axis=1)
    np.testing.assert_allclose(m.vertices / radius[:, None], base.vertices, atol=1e-14)
    np.testing.assert_array_equal(m.faces, base.faces)
    assert np.all(np.abs(radius - 1) <= noise) and np.std(radius) > noise / 4
    assert_closed_sphere(m)


@pytest.mark.parametrize("level, seed", [(0, 0), (1, 1), (3, 2), (3, 5)])
def test_flipped_icosphere_is_a_valid_inscribed_retriangulation(level, seed):
    fraction = 0.2
    m = shapes.flipped_icosphere(level, fraction, seed=seed)
    base = shapes.icosphere(level)
    np.testing.assert_array_equal(m.vertices, base.vertices)
    assert m.n_faces == base.n_faces
    n_edges = base.edges.shape[0]
    n_flips = round(fraction * n_edges)
    changed = np.any(m.faces != base.faces, axis=1)
    assert changed.sum() == 2 * n_flips
    old = {tuple(e) for e in np.sort(base.edges, axis=1)}
    new = {tuple(e) for e in np.sort(m.edges, axis=1)}
    assert len(new - old) == n_flips and len(old - new) == n_flips
    assert_closed_sphere(m)
    # each flipped edge of a polyhedron inscribed in a sphere is reflex
    assert np.sum(m.bending_angles < 0) == n_flips


@pytest.mark.parametrize("fraction, message", [(0.32, "could be flipped"),
                                               (0.34, "must be in")])
def test_flipped_icosphere_rejects_impossible_fraction(fraction, message):
    with pytest.raises(ValueError, match=message):
        shapes.flipped_icosphere(2, fraction, seed=0)


# ----------------------------------------------------------------------
# tori
def test_round_torus_topology_orientation_area_volume():
    R, r = 2.0, 1.0
    m = shapes.torus(R, r, 48, 24)
    assert m.is_closed and m.genus == 1 and m.n_components == 1
    assert m.n_vertices == 48 * 24 and m.n_faces == 2 * 48 * 24
    assert np.mean(m.bending_angles) > 0
    assert abs(signed_volume(m) / (2 * np.pi ** 2 * R * r ** 2) - 1) < 2e-2
    radial = np.hypot(m.vertices[:, 0], m.vertices[:, 1])
    np.testing.assert_allclose(np.hypot(radial - R, m.vertices[:, 2]), r, atol=1e-12)


@pytest.mark.parametrize("cross_section", ["circle", "figure8"])
def test_torus_area_converges_to_pappus(cross_section):
    R, r = 10.0, 1.0
    exact = 4 * np.pi ** 2 * R * r

    def error(n):
        return abs(shapes.torus(R, r, 4 * n, n, cross_section=cross_section).total_area
                   / exact - 1)
    assert error(24) < 2e-2
    assert error(48) < error(24) / 3        # second order


@pytest.mark.parametrize("cross_section, index", [("circle", 1), ("figure8", 0)])
def test_torus_cross_section_rotation_index(cross_section, index):
    R, n_major, n_minor = 3.0, 12, 160
    m = shapes.torus(R, 1.0, n_major, n_minor, cross_section=cross_section)
    ring = m.vertices[np.arange(n_minor) * n_major]       # the section at u = 0
    np.testing.assert_allclose(ring[:, 1], 0.0, atol=1e-15)
    assert abs(abs(rotation_index(ring[:, [0, 2]])) - index) < 1e-9
    chords = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
    assert abs(chords.sum() / (2 * np.pi) - 1) < 1e-3    # perimeter 2 pi r
    assert chords.max() / chords.min() < 1.005            # equal arc length


def test_figure8_torus_is_a_valid_immersed_torus():
    m = shapes.torus(10.0, 1.0, 64, 16, cross_section="figure8")
    assert m.is_closed and m.genus == 1 and m.n_components == 1
    assert np.unique(np.round(m.vertices, 9), axis=0).shape[0] == m.n_vertices


def test_figure8_and_round_torus_have_the_same_laplace_spectrum():
    R, r, n_major, n_minor = 1.0, 0.1, 96, 16
    round_ = laplace_spectrum(shapes.torus(R, r, n_major, n_minor))
    eight = laplace_spectrum(shapes.torus(R, r, n_major, n_minor, cross_section="figure8"))
    assert abs(round_[0]) < 1e-8 and abs(eight[0]) < 1e-8
    np.testing.assert_allclose(eight[1:], round_[1:], rtol=3e-2)
    # the first modes run along the big circle: k^2 / R^2, k = 1, 1, 2, 2, ...
    np.testing.assert_allclose(round_[1:5], [1, 1, 4, 4], rtol=2e-2)


def test_twisted_torus_is_the_same_surface():
    R, r = 1.0, 0.1
    plain = shapes.torus(R, r, 96, 16)
    twisted = shapes.torus(R, r, 96, 16, twist=1)
    assert twisted.is_closed and twisted.genus == 1
    assert np.mean(twisted.bending_angles) > 0 and signed_volume(twisted) > 0
    radial = np.hypot(twisted.vertices[:, 0], twisted.vertices[:, 1])
    np.testing.assert_allclose(np.hypot(radial - R, twisted.vertices[:, 2]), r, atol=1e-12)
    assert not np.allclose(twisted.vertices, plain.vertices)
    np.testing.assert_allclose(laplace_spectrum(twisted)[1:],
                               laplace_spectrum(plain)[1:], rtol=2e-3)


@pytest.mark.parametrize("kwargs", [
    dict(R=1.0, r=1.0), dict(R=1.0, r=-0.5), dict(n_minor=2), dict(twist=0.5),
    dict(cross_section="square")])
def test_torus_rejects_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        shapes.torus(**kwargs)


# ----------------------------------------------------------------------
# isometric folding
def test_folded_plane_is_an_isometric_non_planar_deformation():
    n = 17
    angles = (np.pi / 2, -np.pi / 3)
    flat = shapes.folded_plane(n, folds=0)
    folded = shapes.folded_plane(n, folds=2, angle=angles)
    np.testing.assert_array_equal(folded.faces, flat.faces)
    np.testing.assert_allclose(all_edge_lengths(folded), all_edge_lengths(flat),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(folded.face_areas, flat.face_areas, rtol=0, atol=1e-14)
    assert np.all(flat.vertices[:, 2] == 0)
    assert flat.n_boundary_loops == 1 and flat.genus == 0
    np.testing.assert_allclose(np.ptp(flat.vertices[:, :2], axis=0), 1.0)
    # genuinely 3D: centred vertices span three dimensions
    s = np.linalg.svd(folded.vertices - folded.vertices.mean(axis=0), compute_uv=False)
    assert s[2] > 0.1 * s[0]
    # folds only along their grid lines, each by its angle (sign: the signed
    # bending angle of docs/conventions.md)
    theta = folded.bending_angles
    bent = np.abs(theta) > 1e-12
    assert bent.sum() == 2 * (n - 1)
    np.testing.assert_allclose(np.sort(np.unique(np.round(theta[bent], 12))),
                               np.sort([-angles[0], -angles[1]]), atol=1e-12)


def test_folded_plane_defaults_and_flat_cases():
    default = shapes.folded_plane()
    assert np.ptp(default.vertices[:, 2]) > 0.1
    for m in (shapes.folded_plane(9, folds=0), shapes.folded_plane(9, folds=3, angle=0.0)):
        assert np.all(m.vertices[:, 2] == 0)
        assert np.all(m.face_normals[:, 2] > 0)


LINES = [(0.6, 0.2), (0.6, 2.3), (0.6, 4.4)]


def interior_valence(mesh):
    """Number of faces around each vertex that is not on the boundary."""
    count = np.bincount(mesh.triangles.ravel(), minlength=mesh.n_vertices)
    inner = np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_edges.ravel())
    return count[inner]


def test_poisson_patch_is_a_spaced_delaunay_disk_with_chords_of_edges():
    spacing = 0.1
    m = shapes.poisson_patch(spacing, LINES, seed=3)
    assert m.n_boundary_loops == 1 and m.genus == 0 and m.is_simply_connected
    assert np.all(m.vertices[:, 2] == 0) and np.all(m.face_normals[:, 2] > 0)
    np.testing.assert_allclose(m.total_area, np.pi, rtol=0.05)     # inscribed in the disk
    a, b = m.boundary_edges.T
    np.testing.assert_allclose(np.linalg.norm(m.vertices[np.unique(a), :2], axis=1), 1.0)
    # the dart throwing keeps every vertex spacing apart, except along the
    # chords and the circle, whose points are at most 1.2 spacing apart
    assert all_edge_lengths(m).min() > 0.5 * spacing
    assert 1.8 / spacing ** 2 < m.n_vertices < 2.6 / spacing ** 2
    # not bipartite: an interior vertex of odd valence closes an odd cycle of faces
    assert np.any(interior_valence(m) % 2 == 1)
    assert np.all(interior_valence(shapes.folded_plane(9, folds=0)) % 2 == 0)
    # Delaunay: no vertex inside the circumcircle of a face
    P = m.vertices[:, :2]
    T = m.triangles
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    d = 2 * (A[:, 0] * (B[:, 1] - C[:, 1]) + B[:, 0] * (C[:, 1] - A[:, 1])
             + C[:, 0] * (A[:, 1] - B[:, 1]))
    ux = (np.sum(A ** 2, 1) * (B[:, 1] - C[:, 1]) + np.sum(B ** 2, 1) * (C[:, 1] - A[:, 1])
          + np.sum(C ** 2, 1) * (A[:, 1] - B[:, 1])) / d
    uy = (np.sum(A ** 2, 1) * (C[:, 0] - B[:, 0]) + np.sum(B ** 2, 1) * (A[:, 0] - C[:, 0])
          + np.sum(C ** 2, 1) * (B[:, 0] - A[:, 0])) / d
    centre = np.stack([ux, uy], axis=1)
    radius = np.linalg.norm(A - centre, axis=1)
    inside = np.linalg.norm(P[None, :, :] - centre[:, None, :], axis=2) < radius[:, None] - 1e-9
    assert not inside.any()
    # each chord is a chain of edges: no face has vertices on both sides
    for c, angle in LINES:
        side = P @ [np.cos(angle), np.sin(angle)] - c
        s = np.where(np.abs(side) < 1e-9, 0, np.sign(side))[T]
        assert not np.any((s.max(axis=1) > 0) & (s.min(axis=1) < 0))
        assert np.sum(np.abs(side) < 1e-9) >= 2 * np.sqrt(1 - c * c) / (1.2 * spacing)


def test_poisson_patch_rejects_crossing_lines_and_bad_spacing():
    with pytest.raises(ValueError, match="lines 0 and 1"):
        shapes.poisson_patch(0.1, [(0.35, 0.3), (0.45, 2.2)], seed=0)
    with pytest.raises(ValueError, match="distance"):
        shapes.poisson_patch(0.1, [(1.2, 0.0)])
    with pytest.raises(ValueError, match="spacing"):
        shapes.poisson_patch(0.0)


def test_fold_is_isometric_to_round_off_and_bends_only_the_lines():
    flat = shapes.poisson_patch(0.1, LINES, seed=1)
    angles = [np.pi / 3, -np.pi / 4, 0.4 * np.pi]
    folded = shapes.fold(flat, LINES, angles)
    np.testing.assert_array_equal(folded.faces, flat.faces)
    change = np.abs(all_edge_lengths(folded) - all_edge_lengths(flat))
    assert change.max() < 1e-14                                    # round-off
    np.testing.assert_allclose(folded.face_areas, flat.face_areas, rtol=1e-13)
    # each fold bends exactly the edges on its line, by minus its angle
    theta = folded.bending_angles
    a, b = flat.dual_edge_vertices.T
    P = flat.vertices[:, :2]
    for (c, angle), t in zip(LINES, angles):
        u = np.array([np.cos(angle), np.sin(angle)])
        on = (np.abs(P[a] @ u - c) < 1e-9) & (np.abs(P[b] @ u - c) < 1e-9)
        assert on.sum() > 5
        np.testing.assert_allclose(theta[on], -t, atol=1e-12)
    bent = np.abs(theta) > 1e-12
    on_any = np.zeros_like(bent)
    for c, angle in LINES:
        u = np.array([np.cos(angle), np.sin(angle)])
        on_any |= (np.abs(P[a] @ u - c) < 1e-9) & (np.abs(P[b] @ u - c) < 1e-9)
    np.testing.assert_array_equal(bent, on_any)
    # not a fold along grid lines: the three fold directions differ
    s = np.linalg.svd(folded.vertices - folded.vertices.mean(axis=0), compute_uv=False)
    assert s[2] > 0.1 * s[0]
    # the grid of folded_plane folded by fold along the same grid line agrees
    grid = shapes.folded_plane(9, folds=0)
    np.testing.assert_allclose(shapes.fold(grid, [(0.25, 0.0)], 0.7).vertices,
                               shapes.folded_plane(9, folds=3, angle=[0, 0, 0.7]).vertices,
                               atol=1e-14)


def test_fold_nested_lines_and_bad_input():
    flat = shapes.poisson_patch(0.1, [(0.2, 0.0), (0.65, 0.4)], seed=2)
    folded = shapes.fold(flat, [(0.2, 0.0), (0.65, 0.4)], [0.5, -0.8])
    assert np.abs(all_edge_lengths(folded) - all_edge_lengths(flat)).max() < 1e-14
    with pytest.raises(ValueError, match="cuts through"):
        shapes.fold(flat, [(0.4, 1.0)], 0.3)
    with pytest.raises(ValueError, match="flat"):
        shapes.fold(folded, [(0.2, 0.0)], 0.3)
    with pytest.raises(ValueError, match="angles"):
        shapes.fold(flat, [(0.2, 0.0)], 4.0)


def test_spherical_cap_lies_on_the_sphere_and_is_not_minimal():
    angle = np.pi / 3
    m = shapes.spherical_cap(0.1, angle, seed=0)
    np.testing.assert_allclose(np.linalg.norm(m.vertices, axis=1), 1.0, atol=1e-14)
    assert np.all(m.vertices[:, 2] >= np.cos(angle) - 1e-14)
    np.testing.assert_allclose(m.total_area, 2 * np.pi * (1 - np.cos(angle)), rtol=0.02)
    assert np.all(np.sum(m.face_normals * m.face_centroids, axis=1) > 0)   # outward
    inner = np.setdiff1d(np.arange(m.n_faces), m.boundary_edge_faces)
    # not minimal: H_i > 0 on every interior face, H_i ~ A_i / R (R = 1); the
    # planar Delaunay faces are not the hull's, so a few edges bend inward
    H = face_mean_curvature(m)[inner]
    assert np.all(H > 0) and abs(np.median(H / m.face_areas[inner]) - 1) < 0.1
    assert np.mean(m.bending_angles > 0) > 0.9
    with pytest.raises(ValueError, match="angle"):
        shapes.spherical_cap(angle=np.pi)


# ----------------------------------------------------------------------
# minimal surfaces
def test_catenoid_and_helicoid_patches_are_minimal_disks():
    cat = shapes.catenoid_patch(21, 41)
    hel = shapes.helicoid_patch(21, 41)
    for m in (cat, hel):
        assert m.n_boundary_loops == 1 and m.genus == 0 and m.is_simply_connected
        assert relative_mean_curvature(m) < 1e-3
    # a non-minimal surface of similar resolution fails the same criterion
    assert relative_mean_curvature(shapes.torus(2.0, 1.0, 48, 24)) > 1e-2
    x, y, z = cat.vertices.T
    np.testing.assert_allclose(np.hypot(x, y), np.cosh(z), rtol=1e-12)
    away = cat.face_centroids * [1, 1, 0]                 # normals point off the axis
    assert np.all(np.sum(cat.face_normals * away, axis=1) > 0)
    x, y, z = hel.vertices.T
    np.testing.assert_allclose(x * np.cos(z) + y * np.sin(z), 0.0, atol=1e-12)


def test_helicoid_is_conjugate_to_catenoid():
    cat = shapes.catenoid_patch(21, 41)
    hel = shapes.helicoid_patch(21, 41)
    np.testing.assert_array_equal(cat.faces, hel.faces)
    # isometric (same metric cosh^2 u (du^2 + dv^2)) up to discretisation
    np.testing.assert_allclose(all_edge_lengths(hel), all_edge_lengths(cat), rtol=2e-3)
    # same Gauss map and an associated-family member is minimal too
    np.testing.assert_allclose(np.sum(cat.face_normals * hel.face_normals, axis=1), 1.0,
                               atol=1e-2)
    t = np.pi / 4
    mid = cat.with_vertices(np.cos(t) * cat.vertices + np.sin(t) * hel.vertices)
    assert relative_mean_curvature(mid) < 1e-3


def test_catenoid_rejects_closed_sweep():
    with pytest.raises(ValueError, match="disk"):
        shapes.catenoid_patch(v_max=np.pi)


# ----------------------------------------------------------------------
# bumps
def test_bumpy_plane_has_opposite_bumps():
    for m in (shapes.bumpy_plane(), shapes.bumpy_plane(25, jitter=0.2, seed=4)):
        assert m.n_boundary_loops == 1 and m.genus == 0
        assert np.all(m.face_normals[:, 2] > 0)
        H = face_mean_curvature(m)
        right = m.face_centroids[:, 0] > 0
        assert H[right].sum() > 0.1 and H[~right].sum() < -0.1
        assert abs(H[right].sum() + H[~right].sum()) < 0.1 * H[right].sum()
    z = shapes.bumpy_plane(33, amplitude=0.3).vertices[:, 2]
    assert 0.25 < z.max() <= 0.3 and -0.3 <= z.min() < -0.25


def test_bumpy_plane_jitter_keeps_boundary_and_rotation_is_rigid():
    flat = shapes.bumpy_plane(17)
    moved = shapes.bumpy_plane(17, jitter=0.2, seed=0)
    boundary = np.unique(flat.boundary_edges)
    np.testing.assert_array_equal(moved.vertices[boundary], flat.vertices[boundary])
    assert not np.allclose(moved.vertices, flat.vertices)
    c, s = np.cos(0.3), np.sin(0.3)
    Q = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    turned = shapes.bumpy_plane(17, jitter=0.2, seed=0, rotation=Q)
    np.testing.assert_allclose(turned.vertices, moved.vertices @ Q.T, atol=1e-15)
    with pytest.raises(ValueError, match="rotation"):
        shapes.bumpy_plane(rotation=2 * np.eye(3))
    with pytest.raises(ValueError, match="jitter"):
        shapes.bumpy_plane(jitter=0.3)


def test_bent_bumpy_plane_keeps_its_halves_and_loses_the_swap_symmetry():
    kw = dict(width=0.12, centre=(0.5, 0.2))
    flat = shapes.bumpy_plane(33, **kw)
    bent = shapes.bumpy_plane(33, bend=0.6, **kw)
    np.testing.assert_array_equal(bent.faces, flat.faces)
    # the halves beyond the strip |x| <= size / 20 move rigidly
    a, b = bent.edges.T
    x = flat.vertices[:, 0]
    halves = (np.minimum(x[a], x[b]) > 0.1) | (np.maximum(x[a], x[b]) < -0.1)
    np.testing.assert_allclose(all_edge_lengths(bent)[halves], all_edge_lengths(flat)[halves],
                               rtol=1e-12)
    # the strip only bends where the bumps have decayed: nearly isometric
    ratio = all_edge_lengths(bent) / all_edge_lengths(flat)
    assert np.abs(ratio - 1).max() < 0.02
    # each half turned by the bend angle: its far normals tilt by 0.6
    right = flat.face_centroids[:, 0] > 0.9
    np.testing.assert_allclose(np.arccos(bent.face_normals[right, 2]), 0.6, atol=0.05)
    # no point reflection or mirror maps the bumps onto each other any more
    top = np.argmax(flat.vertices[:, 2])
    low = np.argmin(flat.vertices[:, 2])
    np.testing.assert_allclose(flat.vertices[top, :2], [0.5, 0.2], atol=0.05)
    np.testing.assert_allclose(flat.vertices[low, :2], [-0.5, -0.2], atol=0.05)
    assert np.allclose(np.sort(flat.vertices[:, 2]), np.sort(-flat.vertices[:, 2]))
    z = bent.vertices[:, 2]
    assert not np.allclose(np.sort(z), np.sort(-z), atol=1e-3)
    with pytest.raises(ValueError, match="bend"):
        shapes.bumpy_plane(bend=2.0)
    with pytest.raises(ValueError, match="centre"):
        shapes.bumpy_plane(centre=(1.0,))


# ----------------------------------------------------------------------
# determinism
RANDOM = {
    "random_sphere": lambda seed: shapes.random_sphere(100, seed=seed),
    "noisy_sphere": lambda seed: shapes.noisy_sphere(1, 0.1, seed=seed),
    "flipped_icosphere": lambda seed: shapes.flipped_icosphere(2, 0.2, seed=seed),
    "bumpy_plane": lambda seed: shapes.bumpy_plane(9, jitter=0.2, seed=seed),
    "poisson_patch": lambda seed: shapes.poisson_patch(0.2, LINES[:1], seed=seed),
    "spherical_cap": lambda seed: shapes.spherical_cap(0.2, seed=seed),
}


@pytest.mark.parametrize("name", sorted(RANDOM))
def test_seeded_shapes_are_deterministic(name):
    a, b, c = RANDOM[name](7), RANDOM[name](7), RANDOM[name](8)
    assert isinstance(a, Mesh)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    assert not (np.array_equal(a.vertices, c.vertices) and np.array_equal(a.faces, c.faces))


# ----------------------------------------------------------------------
# random_sphere with a minimum spacing, Moebius inversion
def test_random_sphere_min_spacing_is_a_spaced_outward_hull():
    n, spacing = 400, 0.75
    m = shapes.random_sphere(n, seed=3, min_spacing=spacing)
    V = m.vertices
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), 1.0)
    assert m.is_closed and m.euler_characteristic == 2
    assert m.n_faces == 2 * m.n_vertices - 4
    assert signed_volume(m) > 0
    # brute force: no pair closer than the requested spacing
    d = np.linalg.norm(V[:, None] - V[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    radius = spacing * np.sqrt(8 * np.pi / (np.sqrt(3) * n))
    assert d.min() >= radius
    # maximal (dart throwing saturates): a count near the random-packing density,
    # and far better triangles than the uniform hull
    assert 0.4 * n < m.n_vertices < n
    T = m.triangles
    e = np.linalg.norm(V[T[:, [1, 2, 0]]] - V[T], axis=-1)
    uniform = shapes.random_sphere(m.n_vertices, seed=3)
    eu = np.linalg.norm(uniform.vertices[uniform.triangles[:, [1, 2, 0]]]
                        - uniform.vertices[uniform.triangles], axis=-1)
    assert (e.min(axis=1) / e.max(axis=1)).min() > 3 * (eu.min(axis=1) / eu.max(axis=1)).min()


def test_random_sphere_min_spacing_matches_sequential_dart_throwing():
    """The vectorised rounds equal the one-by-one sequential algorithm."""
    rng = np.random.default_rng(5)
    P = rng.standard_normal((600, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    r = 0.2
    kept = []
    for k, p in enumerate(P):
        if all(np.linalg.norm(p - P[q]) > r for q in kept):
            kept.append(k)
    np.testing.assert_array_equal(shapes.poisson_disk(P, r), kept)


def test_random_sphere_min_spacing_validation():
    with pytest.raises(ValueError, match="min_spacing"):
        shapes.random_sphere(100, seed=0, min_spacing=1.5)
    with pytest.raises(ValueError, match="min_spacing"):
        shapes.random_sphere(100, seed=0, min_spacing=0)


def test_invert_maps_spheres_to_spheres_and_keeps_orientation():
    sphere = shapes.icosphere(2)
    c = np.array([3.0, 0.5, -0.2])
    inv = shapes.invert(sphere, c)
    # a sphere not through c maps to a sphere: centre c + (m - c)/(|m-c|^2 - r^2),
    # radius r / ||m-c|^2 - r^2|  (m = 0, r = 1)
    k = np.dot(c, c) - 1.0
    centre, radius = c - c / k, 1.0 / k
    np.testing.assert_allclose(np.linalg.norm(inv.vertices - centre, axis=1), radius)
    assert signed_volume(inv) > 0                      # faces reversed: still outward
    np.testing.assert_array_equal(inv.faces, sphere.faces[:, ::-1])
    # an involution
    np.testing.assert_allclose(shapes.invert(inv, c).vertices, sphere.vertices, atol=1e-12)
    quads = shapes.uv_sphere(6, 8, quads=True)
    assert shapes.invert(quads, c).n_faces == quads.n_faces
    with pytest.raises(ValueError, match="vertex"):
        shapes.invert(sphere, sphere.vertices[0])
    with pytest.raises(ValueError, match="centre"):
        shapes.invert(sphere, [1.0, 2.0])


def test_inversion_centre_lies_outside_at_the_distance():
    sphere = shapes.icosphere(2)
    diagonal = np.linalg.norm(np.ptp(sphere.vertices, axis=0))
    for axis in range(3):
        for sign in (1, -1):
            c = shapes.inversion_centre(sphere, 0.05, axis, sign)
            gap = np.min(np.linalg.norm(sphere.vertices - c, axis=1))
            assert gap == pytest.approx(0.05 * diagonal)
            assert sign * c[axis] > 1                      # beyond the extreme vertex
    with pytest.raises(ValueError, match="axis"):
        shapes.inversion_centre(sphere, 0.05, 3)
    with pytest.raises(ValueError, match="distance"):
        shapes.inversion_centre(sphere, 0, 0)
