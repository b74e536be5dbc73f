"""Bad input gives clear errors, nothing silently wrong (issue 9), and
``dirac.repair`` (dirac/mesh_repair.py) makes broken meshes usable.

Already covered elsewhere and not repeated here:

* Mesh validation messages (non-finite coordinates, indices out of range,
  repeated-vertex and zero-area faces, non-manifold edges named with their
  faces, inconsistent orientation, unreferenced vertices, empty meshes):
  tests/test_mesh.py;
* k out of range, unknown operator / method / averaging names, rho of the
  wrong length or non-finite for ``spectrum``: tests/test_spectra.py
  (test_bad_k, test_bad_names_and_rho);
* unreadable files, missing paths and unknown registry names:
  tests/test_data.py;
* Dirac immersions of a torus or two components, fairing of two components:
  tests/test_immersion.py (test_dirac_immersion_needs_simple_connectivity);
* operators symmetric and W invariant under similarities of random spheres
  (hypothesis): tests/test_operators.py (test_random_spheres_under_similarities).

Here: the repair suggested by those messages, the remaining cases, open
meshes, and a property-based test that runs the whole pipeline on random
meshes and random corruptions of them.
"""

import re

import igl
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dirac
from dirac import repair, shapes
from helpers import euler_rotation


def signed_volume(V, F):
    V, F = np.asarray(V), np.asarray(F)
    return np.einsum("ij,ij->", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])) / 6.0


def ico(level=1):
    m = shapes.icosphere(level)
    return np.array(m.vertices), np.array(m.faces)


# ----------------------------------------------------------------------
# non-manifold camel: named edges, a suggested repair, and the repair works
@pytest.fixture(scope="module")
def camel_arrays():
    V, F = igl.read_triangle_mesh(str(dirac.data.fetch("camel_gallop_01")))
    return V, F


def test_camel_message_lists_edges_and_suggests_repair(camel_arrays):
    with pytest.raises(ValueError) as err:
        dirac.Mesh(*camel_arrays)
    message = str(err.value)
    assert message.startswith("non-manifold edges (shared by 3 or more faces)")
    assert len(re.findall(r"\(\d+, \d+\) in faces \[\d+, \d+, \d+", message)) == 5
    assert "dirac.repair(V, F)" in message


def test_repaired_camel_builds_a_mesh_and_has_a_spectrum(camel_arrays):
    V, F = repair(*camel_arrays)
    mesh = dirac.Mesh(V, F)
    assert mesh.is_closed and mesh.n_faces == 9998      # one face of a triple kept
    assert igl.is_edge_manifold(F)[0]
    s = dirac.spectrum(mesh, 2)
    assert s.values.shape == (2,) and np.all(np.isfinite(s.values))
    assert np.all(np.isfinite(s.phi))
    # a single component, as Dirac immersions need
    V1, F1 = repair(*camel_arrays, largest_component=True)
    one = dirac.Mesh(V1, F1)
    assert one.n_components == 1 and one.is_simply_connected and one.n_faces == 9994


# ----------------------------------------------------------------------
# each invalid mesh: Mesh names the problem, repair fixes what can be fixed
def _flip_one(V, F):
    F = F.copy()
    F[5] = F[5, ::-1]
    return V, F


def _soup(V, F):
    return V[F.ravel()], np.arange(F.size).reshape(-1, 3)


def _duplicate_face(V, F):
    return V, np.vstack([F, F[:1]])


def _degenerate_face(V, F):
    return V, np.vstack([F, [[F[0, 0], F[0, 0], F[0, 1]]]])


def _unreferenced(V, F):
    return np.vstack([V, [[9.0, 9, 9]]]), F


def _zero_area(V, F):
    """A sliver: a vertex at the midpoint of an edge, its face collinear."""
    a, b = F[0, 0], F[0, 1]
    V = np.vstack([V, 0.5 * (V[a] + V[b])])
    return V, np.vstack([F, [[a, len(V) - 1, b]]])


@pytest.mark.parametrize("corrupt, message", [
    (_flip_one, "inconsistently oriented"),
    (_duplicate_face, "non-manifold"),
    (_degenerate_face, "repeat a vertex"),
    (_unreferenced, "used by no face"),
    (_zero_area, "zero area"),
])
def test_repair_fixes_what_mesh_rejects(corrupt, message):
    V0, F0 = ico()
    V, F = corrupt(V0, F0)
    with pytest.raises(ValueError, match=message):
        dirac.Mesh(V, F)
    mesh = dirac.Mesh(*repair(V, F))
    assert (mesh.n_faces, mesh.n_vertices, mesh.genus) == (80, 42, 0) and mesh.is_closed
    assert signed_volume(mesh.vertices, mesh.faces) > 0
    assert abs(dirac.willmore_energy(mesh) - dirac.willmore_energy(dirac.Mesh(V0, F0))) < 1e-9


def test_triangle_soup_is_many_components_until_repaired():
    """A soup (every face with its own vertices) is valid, but as 80 separate
    triangles; repair merges it back into the sphere."""
    V, F = _soup(*ico())
    assert dirac.Mesh(V, F).n_components == 80
    mesh = dirac.Mesh(*repair(V, F))
    assert (mesh.n_components, mesh.n_vertices, mesh.is_closed) == (1, 42, True)
    assert signed_volume(mesh.vertices, mesh.faces) > 0


def test_repair_of_repeated_copies():
    """Two equal copies keep one; a face and its reverse cancel; two equal
    copies and a reversed one keep one (the camel's case)."""
    V, F = ico()
    assert repair(V, np.vstack([F, F[:1]]))[1].shape == (80, 3)
    assert repair(V, np.vstack([F, F[:1], F[:1, ::-1]]))[1].shape == (80, 3)
    assert repair(V, np.vstack([F, F[:1, [1, 2, 0]], F[:1, ::-1]]))[1].shape == (80, 3)
    open_ = repair(V, np.vstack([F, F[:1, ::-1]]))[1]
    assert open_.shape == (79, 3) and dirac.Mesh(V, open_).n_boundary_loops == 1


def test_inconsistent_orientation_message_suggests_repair():
    with pytest.raises(ValueError, match=r"Orient the faces consistently, e\.g\. with "
                                         r"dirac\.repair\(V, F\)"):
        dirac.Mesh(*_flip_one(*ico()))


def test_repair_keeps_valid_meshes_unchanged():
    for mesh in (dirac.load_mesh("spot"), dirac.load_mesh("woody"), shapes.icosphere(2)):
        V, F = repair(mesh.vertices, mesh.faces)
        assert np.array_equal(V, mesh.vertices) and np.array_equal(F, mesh.faces)


def test_repair_orients_closed_components_outward():
    V, F = ico()
    V2, F2 = repair(V, F[:, ::-1])
    assert np.array_equal(F2, F)
    assert np.all(dirac.Mesh(V2, F2).bending_angles > 0)


@pytest.mark.parametrize("V, F, error, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), int), ValueError, "empty"),
    (np.eye(3), np.zeros((0, 3), int), ValueError, "empty"),
    (np.array([[0.0, 0, 0], [1, 0, 0], [0, np.nan, 0]]), [[0, 1, 2]], ValueError,
     "non-finite"),
    (np.eye(3), [[0, 1, 3]], ValueError, r"out of range \[0, 3\)"),
    (np.eye(3), [[0, 1, -1]], ValueError, "out of range"),
    (np.eye(4)[:, :3], [[0, 1, 2, 3]], ValueError, "triangle meshes"),
    (np.eye(3), [[0, 1, 2.5]], TypeError, "integer"),
    (np.full((3, 3), "a"), [[0, 1, 2]], TypeError, "numeric"),
    (np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), [[0, 1, 2]], ValueError, "degenerate"),
    (np.eye(3), [[0, 1, 2], [0, 2, 1]], ValueError, "cancels"),
])
def test_repair_refuses_what_it_cannot_fix(V, F, error, message):
    with pytest.raises(error, match=message):
        repair(V, F)


# ----------------------------------------------------------------------
# applications on meshes that are not simply connected
def test_fair_on_a_torus_says_why():
    with pytest.raises(ValueError, match=r"not simply connected \(genus 1.*does not close"):
        dirac.fair(shapes.torus(n_major=12, n_minor=6), 1, progress=False)


def test_immersion_of_an_annulus_says_why():
    ann = shapes.torus(n_major=12, n_minor=6)
    keep = np.flatnonzero(ann.face_centroids[:, 2] > 0.05)   # the upper half: an annulus
    V, F = igl.remove_unreferenced(np.array(ann.vertices), np.array(ann.faces)[keep])[:2]
    annulus = dirac.Mesh(V, F)
    assert annulus.n_boundary_loops == 2
    with pytest.raises(ValueError, match="2 boundary loops"):
        dirac.dirac_immersion(annulus)


def test_immersion_k_beyond_the_spectrum():
    # beyond what can be asked for: an error before any work
    with pytest.raises(ValueError, match=r"k must be an integer in \[1, 6\]"):
        dirac.dirac_immersion(shapes.icosphere(0), 10)
    # within it, but more than the positive eigenvalues among them
    with pytest.raises(ValueError, match="only .* positive eigenvalues"):
        dirac.dirac_immersion(shapes.icosphere(0), 6)


# ----------------------------------------------------------------------
# open meshes: spectra (face method) and spin transformations work
@pytest.fixture(scope="module")
def woody():
    return dirac.load_mesh("woody")


@pytest.mark.parametrize("operator", ["intrinsic", "extrinsic"])
def test_open_mesh_face_spectrum(woody, operator):
    assert not woody.is_closed
    # 5: the kernel (woody's face operator has one) and two +- pairs
    s = dirac.spectrum(woody, 5, operator=operator, method="face")
    assert np.all(np.isfinite(s.values)) and np.all(np.isfinite(s.phi))
    if operator == "intrinsic":
        assert np.allclose(np.sort(s.values), -np.sort(s.values)[::-1], rtol=1e-6)


def test_open_mesh_spin_transformation(woody):
    """Boundary faces have fewer terms and boundary edges enter the position
    solve: a prescribed bump of curvature, solved with the face problem,
    closes up to round-off, boundary included, and keeps the one boundary
    loop. (woody is planar, so both operators agree; rho = 0 would pick a
    non-smooth kernel vector of the face problem, which degenerates faces.)"""
    c, L = woody.face_centroids, np.sqrt(woody.total_area)
    rho = np.exp(-np.sum((c - c.mean(0)) ** 2, axis=1) / (0.05 * L ** 2)) / L * woody.face_areas
    sol = dirac.solve_spin(woody, rho, operator="extrinsic", method="face")
    assert sol.sigma < 1e-6          # dimensionless: D phi = rho phi holds
    result = dirac.spin_transform(woody, sol.phi, operator="extrinsic")
    out, residual = result.mesh, result.closing_residual
    assert residual < 1e-5 and out.n_boundary_loops == 1
    assert np.all(np.isfinite(out.vertices)) and out.n_faces == woody.n_faces
    # a constant unit quaternion rotates woody, boundary edges and all
    q = np.tile([np.cos(0.4), np.sin(0.4), 0.0, 0.0], (woody.n_faces, 1))
    turned = dirac.spin_transform(woody, q, operator="extrinsic")
    assert turned.closing_residual < 1e-10 and dirac.align(turned.mesh, woody).error < 1e-10


# ----------------------------------------------------------------------
# rho and operator names in the spin-transformation functions
def test_spin_functions_check_rho_and_operator():
    m = shapes.icosphere(1)
    with pytest.raises(ValueError, match="one value per face"):
        dirac.solve_spin(m, np.ones(3))
    with pytest.raises(ValueError, match="one value per face"):
        dirac.paint_curvature(m, np.ones(m.n_faces + 1))
    with pytest.raises(ValueError, match="non-finite"):
        dirac.paint_curvature(m, np.full(m.n_faces, np.inf), operator="extrinsic")
    with pytest.raises(ValueError, match="operator"):
        dirac.paint_curvature(m, np.zeros(m.n_faces), operator="laplace")
    with pytest.raises(ValueError, match="unknown operator"):
        dirac.solve_spin(m, None, operator="laplace")
    with pytest.raises(ValueError, match="operator"):
        dirac.transfer_curvature(m, m, operator="laplace")
    with pytest.raises(ValueError, match="method"):
        dirac.paint_curvature(m, np.zeros(m.n_faces), method="edge")


def test_spectrum_on_a_mesh_from_load_mesh_of_a_bad_file(tmp_path):
    path = tmp_path / "flipped.obj"
    V, F = _flip_one(*ico())
    igl.write_triangle_mesh(str(path), V, F)
    with pytest.raises(ValueError, match="flipped.obj: inconsistently oriented"):
        dirac.load_mesh(path)


def test_extrinsic_face_spectrum_of_a_small_mesh_has_k_values():
    # dense path: the kernel (lambda = 0) and the next eigenvalue
    s = dirac.spectrum(shapes.random_sphere(8, 0), 2, operator="extrinsic", method="face")
    assert s.values.shape == (2,)


def test_intrinsic_face_spectrum_of_a_small_open_mesh():
    m = shapes.random_sphere(12, 0)
    V, F = igl.remove_unreferenced(np.array(m.vertices), np.array(m.faces)[1:])[:2]
    s = dirac.spectrum(dirac.Mesh(V, F), 2, method="face")
    assert s.values.shape == (2,)


# ----------------------------------------------------------------------
# property-based: random meshes, rigid motions, random corruptions
CORRUPTIONS = ["none", "nan", "index", "flip", "duplicate_face", "repeat", "drop",
               "unreferenced", "soup"]


def _corrupt(V, F, kind, rng):
    V, F = V.copy(), F.copy()
    f = rng.integers(len(F))
    if kind == "nan":
        V[rng.integers(len(V)), rng.integers(3)] = rng.choice([np.nan, np.inf])
    elif kind == "index":
        F[f, rng.integers(3)] = rng.choice([-1, len(V), len(V) + 7])
    elif kind == "flip":
        F[f] = F[f, ::-1]
    elif kind == "duplicate_face":
        F = np.vstack([F, F[f]])
    elif kind == "repeat":
        F[f, 1] = F[f, 0]
    elif kind == "drop":
        F = np.delete(F, f, axis=0)
    elif kind == "unreferenced":
        V = np.vstack([V, rng.normal(size=(1, 3))])
    elif kind == "soup":
        V, F = V[F.ravel()], np.arange(F.size).reshape(-1, 3)
    return V, F


@settings(max_examples=20, deadline=None)
@given(n=st.integers(8, 24), seed=st.integers(0, 2 ** 32 - 1),
       angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
       shift=st.tuples(*[st.floats(-10, 10)] * 3),
       kind=st.sampled_from(CORRUPTIONS))
def test_random_meshes_only_raise_documented_errors(n, seed, angles, shift, kind):
    mesh = shapes.random_sphere(n, seed)
    R = euler_rotation("xyz", angles)
    moved = mesh.with_vertices(mesh.vertices @ R.T + np.array(shift))
    # rigid motions: W and both spectra unchanged
    assert abs(dirac.willmore_energy(moved) / dirac.willmore_energy(mesh) - 1) < 1e-9
    for operator, method in (("intrinsic", "face"), ("intrinsic", "vertex"),
                             ("extrinsic", "vertex")):
        a = dirac.spectrum(mesh, 2, operator=operator, method=method).values
        b = dirac.spectrum(moved, 2, operator=operator, method=method).values
        assert a.shape == b.shape == (2,)
        assert np.allclose(a, b, rtol=1e-7, atol=1e-9)
    # corruptions: Mesh raises ValueError/TypeError or accepts; repair either
    # gives a valid Mesh on which spectra work, or raises ValueError
    V, F = _corrupt(np.array(moved.vertices), np.array(moved.faces), kind,
                    np.random.default_rng(seed))
    try:
        dirac.Mesh(V, F)
    except (ValueError, TypeError):
        pass
    try:
        V2, F2 = repair(V, F)
    except ValueError as err:
        assert kind in ("nan", "index"), err
        return
    fixed = dirac.Mesh(V2, F2)
    assert fixed.n_faces >= len(moved.faces) - 1
    if fixed.is_closed:
        s = dirac.spectrum(fixed, 2)
        assert s.values.shape == (2,) and np.all(np.isfinite(s.values))
