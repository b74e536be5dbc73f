"""Tests for dirac.mesh: validation, topology, dual edges, normals, bending angles."""

import re

import igl
import numpy as np
import pytest

from dirac import load_mesh, shapes
from dirac.mesh import Mesh
from helpers import random_rotation


def octahedron():
    V = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return V, F


def cube():
    V = np.array([[x, y, z] for z in (0.0, 1.0) for y in (0.0, 1.0) for x in (0.0, 1.0)])
    F = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4],
                  [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
    return V, F


def square_pair(up):
    """Unit square in z = 0 (normal +z) and a unit square hinged on its edge x = 1:
    going down (normal +x, a convex fold like a cube's edge) or up (normal -x)."""
    z = 1.0 if up else -1.0
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, z], [1, 1, z]])
    return Mesh(V, [[0, 1, 2, 3], [1, 4, 5, 2]])


def directed_halfedges(faces):
    """{(a, b): face} from the faces' loops, written out independently."""
    out = {}
    for f, loop in enumerate(faces):
        loop = list(loop)
        for a, b in zip(loop, loop[1:] + loop[:1]):
            out[(int(a), int(b))] = f
    return out


# ----------------------------------------------------------------------
# validation
def test_octahedron_is_valid():
    m = Mesh(*octahedron())
    assert m.is_closed and m.n_faces == 8 and m.dual_faces.shape == (12, 2)
    assert np.all(m.bending_angles > 0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_coordinates(bad):
    V, F = octahedron()
    V[3, 1] = bad
    with pytest.raises(ValueError, match=r"non-finite.*vertices 3"):
        Mesh(V, F)


@pytest.mark.parametrize("index", [6, 7, -1])
def test_index_out_of_range(index):
    V, F = octahedron()
    F[2, 1] = index
    with pytest.raises(ValueError, match=rf"out of range \[0, 6\).*{index}"):
        Mesh(V, F)


def test_repeated_vertex_in_face():
    V, F = cube()
    F = [list(f) for f in F]
    F[3] = [2, 6, 7, 6]
    with pytest.raises(ValueError, match=r"faces 3 repeat a vertex"):
        Mesh(V, F)


def test_zero_area_face():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    with pytest.raises(ValueError, match=r"faces 1 have zero area"):
        Mesh(V, [[0, 1, 3], [0, 2, 1]])


def test_non_manifold_edge_names_edge_and_faces():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]])
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match=r"non-manifold") as err:
        Mesh(V, F)
    assert "(0, 1) in faces [0, 1, 2]" in str(err.value)


@pytest.mark.parametrize("make", [octahedron,
                                  lambda: (shapes.icosphere(1).vertices,
                                           np.array(shapes.icosphere(1).faces))])
def test_inconsistent_orientation_names_faces(make):
    V, F = make()
    F = F.copy()
    flipped = 5
    F[flipped] = F[flipped, ::-1]
    with pytest.raises(ValueError, match="inconsistently oriented") as err:
        Mesh(V, F)
    pairs = re.findall(r"\((\d+), (\d+)\) in faces (\d+) and (\d+)", str(err.value))
    assert len(pairs) == 3         # the three edges of the flipped triangle
    for a, b, i, j in pairs:
        assert flipped in (int(i), int(j))
        assert {int(a), int(b)} <= set(F[flipped].tolist())


def test_unused_vertex():
    V, F = octahedron()
    V = np.vstack([V, [[5.0, 5, 5]]])
    with pytest.raises(ValueError, match=r"vertices 6 are used by no face"):
        Mesh(V, F)


@pytest.mark.parametrize("V, F, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), int), "V has no vertices"),
    (np.eye(3), np.zeros((0, 3), int), "F has no faces"),
    (np.eye(3), [], "F has no faces"),
])
def test_empty(V, F, message):
    with pytest.raises(ValueError, match=message):
        Mesh(V, F)


def test_faces_with_fewer_than_three_vertices():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    with pytest.raises(ValueError, match="faces 1 have fewer than 3 vertices"):
        Mesh(V, [[0, 1, 2], [2, 3]])
    with pytest.raises(ValueError, match="fewer than 3 vertices"):
        Mesh(V, np.array([[0, 1], [2, 3]]))


@pytest.mark.parametrize("V", [np.zeros((4, 2)), np.zeros(12), np.zeros((2, 3, 2))])
def test_bad_vertex_shape(V):
    with pytest.raises(ValueError, match=r"V must have shape \(n, 3\)"):
        Mesh(V, [[0, 1, 2]])


def test_bad_face_shape():
    V, _ = octahedron()
    with pytest.raises(ValueError, match="faces must be"):
        Mesh(V, np.zeros((2, 2, 3), int))


def test_bad_types():
    V, F = octahedron()
    with pytest.raises(TypeError, match="V must be a numeric"):
        Mesh(V.astype(str), F)
    with pytest.raises(TypeError, match="integer"):
        Mesh(V, F + 0.5)
    # integral floats are accepted as indices
    assert Mesh(V, F.astype(float)).n_faces == 8


# ----------------------------------------------------------------------
# accepted meshes
def test_open_mesh_woody():
    m = load_mesh("woody")
    assert not m.is_closed
    assert m.n_boundary_loops == 1 and m.boundary_edges.shape == (119, 2)
    assert m.genus == 0 and m.n_components == 1 and m.is_simply_connected
    assert m.euler_characteristic == 1
    # boundary edges are not dual edges: 3F = 2E_interior + B
    assert 3 * m.n_faces == 2 * m.dual_faces.shape[0] + m.boundary_edges.shape[0]


def test_several_components():
    V, F = octahedron()
    m = Mesh(np.vstack([V, V + 3.0]), np.vstack([F, F + 6]))
    assert m.n_components == 2
    assert np.array_equal(m.face_components, np.repeat([0, 1], 8))
    assert m.euler_characteristic == 4 and m.is_closed
    assert not m.is_simply_connected


def test_mixed_polygons():
    """A cube with its top face split into two triangles (a list of lists)."""
    V, F = cube()
    F = [list(f) for f in F]
    assert F.pop(1) == [4, 5, 7, 6]
    F += [[4, 5, 7], [4, 7, 6]]
    m = Mesh(V, F)
    assert not m.is_triangle_mesh and isinstance(m.faces, list)
    assert np.array_equal(m.face_sizes, [4, 4, 4, 4, 4, 3, 3])
    assert m.euler_characteristic == 2 and m.genus == 0 and m.is_closed
    assert np.isclose(m.total_area, 6.0)
    assert np.allclose(m.face_areas[-2:], 0.5)
    assert m.triangles.shape == (2 * 5 + 2, 3)
    # the flat diagonal of the split face has bending angle 0, the cube edges pi/2
    theta = np.sort(m.bending_angles)
    assert np.isclose(theta[0], 0, atol=1e-12) and np.allclose(theta[1:], np.pi / 2)


def test_quads():
    m = Mesh(*cube())
    assert m.face_sizes.tolist() == [4] * 6 and m.faces.shape == (6, 4)
    assert np.allclose(m.face_areas, 1.0)
    assert np.allclose(m.bending_angles, np.pi / 2)
    assert np.isclose(m.net_violation, 0)
    # outward normals
    assert np.allclose(np.sum(m.face_normals * (m.face_centroids - 0.5), axis=1), 0.5)


# ----------------------------------------------------------------------
# dual edges
@pytest.mark.parametrize("mesh", [shapes.icosphere(1), shapes.uv_sphere(5, 6, quads=True),
                                  shapes.folded_plane(5, folds=1)],
                         ids=["icosphere", "quad sphere", "folded plane"])
def test_dual_edge_convention(mesh):
    half = directed_halfedges(mesh.faces)
    V = mesh.vertices
    for (i, j), (a, b), e in zip(mesh.dual_faces, mesh.dual_edge_vertices,
                                 mesh.dual_edge_vectors):
        assert half[(a, b)] == i          # a -> b in face i's loop
        assert half[(b, a)] == j          # b -> a in face j's loop: e_ji = -e_ij
        assert np.array_equal(e, V[b] - V[a])
    assert np.allclose(mesh.edge_lengths, np.linalg.norm(mesh.dual_edge_vectors, axis=1))
    # every directed half-edge is either half of a dual edge or a boundary edge
    n_half = 2 * mesh.dual_faces.shape[0] + mesh.boundary_edges.shape[0]
    assert n_half == len(half) == mesh.corners.size
    for (a, b), f in zip(mesh.boundary_edges, mesh.boundary_edge_faces):
        assert half[(a, b)] == f and (b, a) not in half


# ----------------------------------------------------------------------
# bending angles
def test_bending_angles_positive_on_convex_mesh():
    m = shapes.icosphere(2)
    assert np.all(m.bending_angles > 0)
    # the dihedral angles of an icosphere are small and all below pi / 4
    assert np.all(m.bending_angles < np.pi / 4)


def test_bending_angles_negative_after_reversing_faces():
    m = shapes.icosphere(2)
    r = Mesh(m.vertices, np.array(m.faces)[:, ::-1])
    assert np.all(r.bending_angles < 0)
    assert np.allclose(np.sort(r.bending_angles), np.sort(-m.bending_angles))
    assert np.allclose(r.face_normals, -m.face_normals)


@pytest.mark.parametrize("up, theta", [(False, np.pi / 2), (True, -np.pi / 2)])
def test_bending_angle_of_a_right_angle_fold(up, theta):
    m = square_pair(up)
    assert m.dual_faces.shape == (1, 2)
    assert np.allclose(m.face_normals[0], [0, 0, 1])
    assert np.allclose(m.face_normals[1], [-1, 0, 0] if up else [1, 0, 0])
    assert np.isclose(m.bending_angles[0], theta)
    # independent of which face comes first
    m2 = Mesh(m.vertices, np.array(m.faces)[::-1])
    assert np.isclose(m2.bending_angles[0], theta)


@pytest.mark.parametrize("beta", [0.3, 1.0, 2.5, -0.7, -2.9])
def test_bending_angle_of_a_hinge(beta):
    """Two triangles on the x axis; the second folded by beta below the first."""
    V = np.array([[0.0, 0, 0], [2, 0, 0], [1, 1, 0], [1, -np.cos(beta), -np.sin(beta)]])
    m = Mesh(V, [[0, 1, 2], [1, 0, 3]])
    assert np.isclose(m.bending_angles[0], beta)


def test_bending_angles_invariant_under_rigid_motion():
    rng = np.random.default_rng(1)
    m = shapes.noisy_sphere(2, 0.1, seed=3)
    R = random_rotation(rng)
    moved = m.with_vertices(m.vertices @ R.T + [1.0, -2.0, 0.5])
    assert np.allclose(moved.bending_angles, m.bending_angles, atol=1e-12)
    # a reflection reverses the orientation, hence the sign
    mirrored = m.with_vertices(m.vertices * [1.0, 1.0, -1.0])
    assert np.allclose(mirrored.bending_angles, -m.bending_angles, atol=1e-12)


# ----------------------------------------------------------------------
# geometry against libigl
def test_areas_and_normals_against_libigl():
    m = load_mesh("bunny")
    V, F = m.vertices, np.asarray(m.faces)
    assert np.allclose(m.face_areas, 0.5 * igl.doublearea(V, F), rtol=1e-10, atol=0)
    assert np.allclose(m.face_normals, igl.per_face_normals(V, F), atol=1e-10)
    assert np.isclose(m.total_area, 0.5 * igl.doublearea(V, F).sum())


def test_polygon_area_and_normal():
    """A planar regular hexagon in a tilted plane: area 3 sqrt(3)/2, normal the plane's."""
    t = np.arange(6) * np.pi / 3
    P = np.stack([np.cos(t), np.sin(t), np.zeros(6)], axis=1)
    R = random_rotation(np.random.default_rng(0))
    m = Mesh(P @ R.T, [list(range(6))])
    assert np.isclose(m.face_areas[0], 1.5 * np.sqrt(3))
    assert np.allclose(m.face_normals[0], R[:, 2])
    assert np.allclose(m.face_centroids[0], 0, atol=1e-15)


def test_net_violation():
    assert shapes.icosphere(2).net_violation < 1e-12
    assert load_mesh("woody").net_violation < 1e-12
    assert shapes.uv_sphere(8, 12, quads=True).net_violation < 1e-12
    # a planar square next to a non-planar quad
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0.5], [2, 1, 0]])
    m = Mesh(V, [[0, 1, 2, 3], [1, 4, 5, 2]])
    i, j = m.dual_faces[0]
    e = m.dual_edge_vectors[0]
    expected = abs(np.dot(m.face_normals[i] + m.face_normals[j], e)) / np.linalg.norm(e)
    assert m.net_violation > 0.05
    assert np.isclose(m.net_violation, expected)


# ----------------------------------------------------------------------
# topology
@pytest.mark.parametrize("mesh, chi, genus, loops", [
    (shapes.icosphere(2), 2, 0, 0),
    (shapes.uv_sphere(6, 8, quads=True), 2, 0, 0),
    (shapes.torus(1.0, 0.4, 12, 8), 0, 1, 0),
    (shapes.folded_plane(6, folds=1), 1, 0, 1),
    (shapes.catenoid_patch(5, 7), 1, 0, 1),
], ids=["icosphere", "quad sphere", "torus", "plane", "catenoid"])
def test_euler_characteristic_and_genus(mesh, chi, genus, loops):
    assert mesh.euler_characteristic == chi
    assert mesh.genus == genus
    assert mesh.n_boundary_loops == loops
    assert mesh.is_closed == (loops == 0)
    assert mesh.is_simply_connected == (genus == 0)


def test_annulus_has_two_boundary_loops():
    """A cylinder without caps: chi 0, genus 0, two boundary loops."""
    n = 8
    t = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(t), np.sin(t), np.zeros(n)], axis=1)
    V = np.vstack([ring, ring + [0, 0, 1.0]])
    k = (np.arange(n) + 1) % n
    F = np.stack([np.arange(n), k, k + n, np.arange(n) + n], axis=1)
    m = Mesh(V, F)
    assert m.n_boundary_loops == 2 and m.euler_characteristic == 0 and m.genus == 0
    assert not m.is_simply_connected
    assert np.all(np.sum(m.face_normals * m.face_centroids, axis=1) > 0)   # outward


def test_with_vertices_keeps_faces():
    m = shapes.uv_sphere(5, 6, quads=True)
    s = m.with_vertices(2.0 * m.vertices + 1.0)
    assert all(np.array_equal(a, b) for a, b in zip(s.faces, m.faces))
    assert np.allclose(s.face_areas, 4.0 * m.face_areas)
    assert np.allclose(s.bending_angles, m.bending_angles)
    assert np.array_equal(s.dual_faces, m.dual_faces)
    with pytest.raises(ValueError, match="V must have shape"):
        m.with_vertices(m.vertices[:-1])


def test_properties_are_read_only():
    m = shapes.icosphere(1)
    for a in (m.vertices, m.vector_areas, m.face_areas, m.face_normals, m.face_centroids,
              m.vertex_normals, m.dual_faces, m.dual_edge_vertices, m.dual_edge_vectors,
              m.edge_lengths, m.bending_angles, m.edges, m.face_components,
              m.vertex_components, m.triangles,
              shapes.uv_sphere(4, 8, quads=True).triangles):
        with pytest.raises(ValueError):
            a[0] = 0


def test_camel_gallop_01_is_rejected_as_non_manifold():
    with pytest.raises(ValueError, match="non-manifold edges") as err:
        load_mesh("camel_gallop_01")
    assert re.search(r"\(\d+, \d+\) in faces \[\d+, \d+, \d+", str(err.value))
