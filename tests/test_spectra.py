"""The paper's eigenproblems (Sec. 4.3): known spectra, symmetries, invariances."""

import warnings

import numpy as np
import pytest
import scipy.linalg

import dirac
from dirac import quaternion as Q
from dirac import shapes

# Unit sphere, intrinsic operator: +-k with quaternionic multiplicity k (Sec. 5.1).
SPHERE_12 = np.array([-3, -3, -3, -2, -2, -1, 1, 2, 2, 3, 3, 3], dtype=float)


@pytest.fixture(scope="module")
def ico4():
    return shapes.icosphere(4)


@pytest.fixture(scope="module")
def ico4_spectrum(ico4):
    return dirac.spectrum(ico4, 12)


def test_unit_icosphere_gives_the_integers(ico4_spectrum):
    # 12 quaternionic values = the 24 of the complex form
    assert np.abs(ico4_spectrum.values - SPHERE_12).max() < 0.01


def test_covariant_averaging_gives_the_integers(ico4):
    s = dirac.spectrum(ico4, 12, averaging="covariant")
    assert np.abs(s.values - SPHERE_12).max() < 0.01


@pytest.mark.parametrize("mesh, tol", [
    # latitude-longitude: anisotropic triangles near the poles; measured 0.020
    (shapes.uv_sphere(36, 72), 0.03),
    # 1 % radial noise with covariant averaging; measured 0.015
    (shapes.noisy_sphere(4, 0.01, seed=0), 0.03),
])
def test_other_sphere_meshings_give_the_integers(mesh, tol):
    s = dirac.spectrum(mesh, 12, averaging="covariant")
    assert np.abs(s.values - SPHERE_12).max() < tol


def test_random_hull_sphere_deviation_is_documented():
    # The convex hull of uniformly random points has slivers (min angle
    # ~0.3 degrees, area ratio ~4000): the spectrum keeps its structure
    # (symmetric, multiplicities 1, 2, 3) but is biased upwards by up to 25 %.
    s = dirac.spectrum(shapes.random_sphere(1200, seed=0), 12)
    assert np.all(np.sign(s.values) == np.sign(SPHERE_12))
    ratio = np.abs(s.values) / np.abs(SPHERE_12)
    assert np.all((ratio > 0.95) & (ratio < 1.35))


def test_extrinsic_sphere_has_one_zero_eigenvalue(ico4):
    s = dirac.spectrum(ico4, 4, operator="extrinsic")
    small = np.abs(s.values) < 1e-8
    assert small.sum() == 1
    # the kernel is the constant spinor (rigid motion)
    phi = s.phi[np.flatnonzero(small)[0]]
    assert np.allclose(phi, phi[0], atol=1e-10)
    # the rest sit near intrinsic - 1: 1 (x2), -2 (x1), ...
    assert np.abs(np.sort(np.abs(s.values[~small])) - [1, 1, 2]).max() < 0.01


def test_face_problem_has_spurious_near_zero_modes(ico4):
    s = dirac.spectrum(ico4, 8, method="face")
    # true first eigenvalue is 1; the face-based Eq. 25 has +-0.21 modes
    assert np.abs(s.values).min() < 0.3
    assert np.any(np.abs(np.abs(s.values) - 1) < 0.01)


def test_face_problem_solves_the_eigen_equation(ico4):
    s = dirac.spectrum(ico4, 6, method="face")
    D = dirac.intrinsic_dirac(ico4)
    M = dirac.mass_matrix(ico4)
    for lam, phi in zip(s.values, s.phi):
        x = phi.ravel()
        assert np.linalg.norm(D @ x - lam * (M @ x)) < 1e-6 * np.linalg.norm(D @ x)


def test_intrinsic_face_spectrum_is_symmetric():
    mesh = shapes.icosphere(2)
    s = dirac.spectrum(mesh, 24, method="face")
    v = np.sort(s.values)
    # compare the clusters fully inside the computed range
    inner = np.abs(v) < np.abs(v).max() - 1e-6
    assert np.allclose(np.sort(v[inner]), np.sort(-v[inner]), atol=1e-8)


def test_isometry_invariance_of_face_spectrum():
    flat = shapes.folded_plane(9, folds=0)
    folded = shapes.folded_plane(9)
    assert np.allclose(flat.edge_lengths, folded.edge_lengths, atol=1e-12)
    a = dirac.spectrum(flat, 8, method="face")
    b = dirac.spectrum(folded, 8, method="face")
    assert np.abs(a.values - b.values).max() < 1e-8
    # basis-independent per-face density of each degenerate cluster
    for lam in np.unique(np.round(a.values, 6)):
        ia = np.abs(a.values - lam) < 1e-6
        ib = np.abs(b.values - lam) < 1e-6
        da = np.sum(Q.norm(a.phi[ia]) ** 2, axis=0)
        db = np.sum(Q.norm(b.phi[ib]) ** 2, axis=0)
        assert np.allclose(da, db, atol=1e-6 * da.max())


def test_extrinsic_face_spectrum_sees_the_fold():
    flat = shapes.folded_plane(9, folds=0)
    folded = shapes.folded_plane(9)
    a = dirac.spectrum(flat, 6, operator="extrinsic", method="face")
    b = dirac.spectrum(folded, 6, operator="extrinsic", method="face")
    assert np.abs(a.values - b.values).max() > 1e-3


def test_vertex_problem_on_open_mesh_is_ill_posed():
    # no boundary condition: D A has an exact kernel (both sides of Eq. 26
    # vanish on it) and the remaining eigenvalues see the fold
    flat = shapes.folded_plane(9, folds=0)
    folded = shapes.folded_plane(9)
    B = (dirac.intrinsic_dirac(flat, form="complex") @ dirac.averaging_matrix(flat, form="complex"))
    sv = np.linalg.svd(B.toarray(), compute_uv=False)
    assert np.sum(sv < 1e-10 * sv.max()) >= 2
    with pytest.warns(dirac.IllPosedWarning, match="method='face'") as caught:
        a = dirac.spectrum(flat, 4, method="vertex", averaging="plain")
    assert caught[0].filename == __file__           # points at the caller's line
    with pytest.warns(dirac.IllPosedWarning):
        b = dirac.spectrum(folded, 4, method="vertex", averaging="plain")
    assert np.abs(a.values - b.values).max() > 1e-2
    # asked for on purpose: no warning, the same numbers; or an error
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = dirac.spectrum(flat, 4, method="vertex", averaging="plain", ill_posed="ignore")
    assert np.array_equal(again.values, a.values)
    with pytest.raises(ValueError, match="ill-posed"):
        dirac.spectrum(flat, 4, method="vertex", ill_posed="raise")
    # "auto" (the default) takes the face problem on open meshes
    assert dirac.spectrum(flat, 4).method == "face"
    assert dirac.spectrum(shapes.icosphere(2), 4).method == "vertex"


def test_eigenvectors_are_normalised_and_canonical(ico4_spectrum, ico4):
    A = ico4.face_areas
    phi = ico4_spectrum.phi
    assert np.allclose(np.einsum("i,kic,kic->k", A, phi, phi), 1.0, atol=1e-8)
    s = np.einsum("i,kic->kc", A, phi)
    strong = Q.norm(s) > 1e-6
    assert strong.any()
    assert np.allclose(s[strong, 1:], 0.0, atol=1e-10)
    assert np.all(s[strong, 0] > 0)


def test_vertex_quaternions_average_to_face_quaternions(ico4_spectrum, ico4):
    assert ico4_spectrum.averaging == "covariant"           # the intrinsic default
    A = dirac.averaging_matrix(ico4, covariant=True)
    for x, f in zip(ico4_spectrum.vertex_phi, ico4_spectrum.phi):
        assert np.allclose(A @ x.ravel(), f.ravel(), atol=1e-12)


def test_repeated_runs_are_identical():
    mesh = shapes.icosphere(3)
    a = dirac.spectrum(mesh, 6)
    b = dirac.spectrum(mesh, 6)
    assert np.array_equal(a.values, b.values)
    assert np.array_equal(a.phi, b.phi)


def test_canonicalize_removes_right_multiplication():
    rng = np.random.default_rng(1)
    phi = rng.standard_normal((50, 4))
    areas = rng.uniform(0.5, 1.5, 50)
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    a = dirac.canonicalize(phi, areas)
    b = dirac.canonicalize(Q.mul(phi, q), areas)
    c = dirac.canonicalize(-phi, areas)
    assert np.allclose(a, b, atol=1e-12) and np.allclose(a, c, atol=1e-12)


def test_rho_shifts_the_spectrum(ico4):
    # D - rho with rho = c A_i shifts every face eigenvalue by -c
    c = 0.25
    b = dirac.spectrum(ico4, 4, method="face", rho=c * ico4.face_areas)
    a = dirac.spectrum(ico4, 8, method="face")
    dist = np.abs((b.values + c)[:, None] - a.values[None, :]).min(axis=1)
    assert np.all(dist < 1e-8)


def test_solve_spin_finds_the_identity_for_the_extrinsic_operator(ico4):
    sol = dirac.solve_spin(ico4, None, operator="extrinsic")
    assert sol.sigma < 1e-10 and sol.residual < 1e-6
    assert np.allclose(sol.phi, sol.phi[0], atol=1e-8)


def test_solve_spin_finds_the_first_eigenvector(ico4):
    # intrinsic, rho = lambda_1 A_i: D phi = rho phi has (near) solutions
    sol = dirac.solve_spin(ico4, 1.0007 * ico4.face_areas)
    assert sol.sigma < 1e-5
    s = dirac.solve_spin(ico4, 1.5 * ico4.face_areas)
    assert s.sigma > 100 * sol.sigma


@pytest.mark.parametrize("k", [0, -1, 2.5, True, 10 ** 6])
def test_bad_k(k, ico4):
    with pytest.raises(ValueError, match="k must be"):
        dirac.spectrum(ico4, k)


def test_bad_names_and_rho(ico4):
    with pytest.raises(ValueError, match="unknown operator"):
        dirac.spectrum(ico4, 2, operator="laplace")
    with pytest.raises(ValueError, match="method"):
        dirac.spectrum(ico4, 2, method="edge")
    with pytest.raises(ValueError, match="averaging"):
        dirac.spectrum(ico4, 2, averaging="mean")
    with pytest.raises(ValueError, match="one value per face"):
        dirac.spectrum(ico4, 2, rho=np.ones(3))
    with pytest.raises(ValueError, match="non-finite"):
        dirac.spectrum(ico4, 2, rho=np.full(ico4.n_faces, np.nan))
    with pytest.raises(TypeError, match="dirac.Mesh"):
        dirac.spectrum(np.zeros((3, 3)), 2)


def test_callable_operator(ico4):
    s = dirac.spectrum(ico4, 2, operator=dirac.intrinsic_dirac)
    assert np.abs(np.abs(s.values) - 1).max() < 0.01


def test_polygon_mesh_spectrum():
    quads = shapes.uv_sphere(24, 48, quads=True)
    s = dirac.spectrum(quads, 6, averaging="covariant")
    assert np.abs(np.sort(np.abs(s.values)) - [1, 1, 2, 2, 2, 2]).max() < 0.05


def test_vertex_domain_operator_takes_the_place_of_D_A():
    mesh = shapes.icosphere(3)

    def composed(m, form="real"):
        return dirac.intrinsic_dirac(m, form=form) @ dirac.averaging_matrix(m, form=form)
    composed.domain = "vertex"
    a = dirac.spectrum(mesh, 6, averaging="plain")
    b = dirac.spectrum(mesh, 6, operator=composed)           # "auto": plain, as composed
    assert b.averaging == "plain"
    assert np.allclose(a.values, b.values, rtol=1e-8)
    with pytest.raises(ValueError, match="method='vertex'"):
        dirac.spectrum(mesh, 2, operator=composed, method="face")


def test_small_face_eigenvalues_are_accurate():
    # eigenvalues spanning decades (1e-5 ... 5e-3): the final Rayleigh-Ritz
    # step on D itself keeps the small ones accurate (without it, the
    # squared form left relative residuals of 0.2 and a 22 % error)
    mesh = shapes.folded_plane(25, folds=0)
    s = dirac.spectrum(mesh, 8, method="face")
    D = dirac.intrinsic_dirac(mesh)
    M = dirac.mass_matrix(mesh)
    for lam, phi in zip(s.values, s.phi):
        x = phi.ravel()
        assert np.linalg.norm(D @ x - lam * (M @ x)) <= 3e-4 * abs(lam) * np.linalg.norm(M @ x)


def test_canonicalize_falls_back_to_generic_weights_where_the_sum_vanishes():
    """On a closed mesh phi_i = n_i has sum_i A_i phi_i = 0 (the vector
    areas of a closed surface sum to zero), and every |phi_i| is 1: the
    generic weights then fix the right factor, making sum_i A_i w_i phi_i a
    positive real, whatever phi -> phi q, and an error of 1e-10 in phi moves
    the result by about that over |sum_i A_i w_i phi_i| (the largest face,
    the rule before, was any of 320 equal ones, picked by the rounding)."""
    from dirac.spectra import _generic_weights
    mesh = shapes.icosphere(2)                                 # centrally symmetric
    A = mesh.face_areas
    phi = Q.from_vector(mesh.face_normals)
    assert np.linalg.norm(np.einsum("i,ic->c", A, phi)) < 1e-12
    w = _generic_weights(mesh.n_faces)
    assert w.min() >= 0.5 and w.max() < 1.5 and np.unique(w).size == mesh.n_faces
    rng = np.random.default_rng(3)
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    reference = dirac.canonicalize(phi, A)
    s = np.einsum("i,ic->c", A * w, reference)
    assert s[0] > 0.01 * A.sum() and np.allclose(s[1:], 0, atol=1e-14)
    for given in (Q.mul(phi, q), -phi, phi + 1e-10 * rng.standard_normal(phi.shape)):
        out = dirac.canonicalize(given, A)
        assert np.all(np.isfinite(out))
        assert np.abs(out - reference).max() < 1e-7
    assert np.array_equal(dirac.canonicalize(np.zeros((4, 4)), np.ones(4)), np.zeros((4, 4)))


# ----------------------------------------------------------------------
# Spectrum and DiracProblem
def test_spectrum_repr_select_and_eigenspaces(ico4_spectrum):
    s = ico4_spectrum
    text = repr(s)
    assert text.startswith("Spectrum(12 eigenpairs of the intrinsic operator, method vertex")
    assert len(text) < 300 and "\n" not in text
    positive = s.select(s.values > 0)
    assert np.array_equal(positive.values, s.values[s.values > 0])
    assert positive.phi.shape == (6, s.phi.shape[1], 4) and positive.vertex_phi.shape[0] == 6
    assert np.array_equal(s.select(slice(0, 3)).phi, s.phi[:3])
    assert np.array_equal(s.select([0, 5]).values, s.values[[0, 5]])
    assert len(s) == 12
    # the unit sphere: multiplicities 3, 2, 1, 1, 2, 3 of -3 .. 3
    assert [len(g) for g in s.eigenspaces(1e-3)] == [3, 2, 1, 1, 2, 3]
    assert [len(g) for g in dirac.eigenspaces([0.0, 1.0, 1.0 + 1e-9, 2.0])] == [1, 2, 1]
    with pytest.raises(ValueError, match="1-d"):
        s.select(np.ones((2, 2), dtype=bool))


def test_dirac_problem_reuses_its_factorisation_with_identical_results(monkeypatch):
    from dirac import linalg
    mesh = shapes.noisy_sphere(3, 0.1, seed=4)           # sparse path, no symmetry
    calls = {"factorize": 0, "ordering": 0}

    def counted(name, function):
        def wrapper(*args, **kwargs):
            calls[name] += 1
            return function(*args, **kwargs)
        return wrapper

    monkeypatch.setattr(linalg, "factorize", counted("factorize", linalg.factorize))
    monkeypatch.setattr(linalg, "nested_dissection",
                        counted("ordering", linalg.nested_dissection))
    problem = dirac.DiracProblem(mesh, averaging="covariant")
    assert "intrinsic operator, method vertex, covariant averaging" in repr(problem)
    a = problem.spectrum(6)
    b = problem.spectrum(6)
    assert calls["factorize"] == 1                              # factorised once
    assert np.array_equal(a.values, b.values) and np.array_equal(a.phi, b.phi)
    # several rho: new matrices, one sparsity pattern (of the quaternion
    # blocks), hence one ordering in all; the results of the one-off solves
    rho = [0.9 * mesh.face_areas, 1.1 * mesh.face_areas]
    solutions = [problem.solve_spin(r) for r in rho]
    assert calls["factorize"] == 3 and calls["ordering"] <= 1   # 0: an earlier test's
    one_off = dirac.spectrum(mesh, 6, averaging="covariant")
    assert np.array_equal(a.values, one_off.values) and np.array_equal(a.phi, one_off.phi)
    for r, sol in zip(rho, solutions):
        again = dirac.solve_spin(mesh, r, averaging="covariant")
        assert sol.sigma == again.sigma and np.array_equal(sol.phi, again.phi)


def test_paint_reports_its_solution():
    mesh = shapes.icosphere(2)
    rho = dirac.integrate_density(mesh, 1.0 + 0.3 * mesh.face_centroids[:, 1])
    problem = dirac.DiracProblem(mesh)
    painted = problem.paint(rho)
    solution = problem.solve_spin(rho)
    assert painted.solution.sigma == solution.sigma
    assert np.array_equal(painted.phi, solution.phi)
    assert np.array_equal(painted.mesh.vertices,
                          dirac.spin_transform(mesh, solution.phi).mesh.vertices)
    assert painted.closing_residual < 0.05
    with pytest.raises(ValueError, match="operator must be one of"):
        dirac.DiracProblem(mesh, operator=dirac.intrinsic_dirac).paint(rho)


def test_convergence_error_carries_the_converged_part():
    err = dirac.ConvergenceError("no luck", values=[1.0, 2.0], vectors=np.ones((2, 3, 4)))
    assert str(err) == "no luck" and np.array_equal(err.values, [1.0, 2.0])
    assert err.vectors.shape == (2, 3, 4)
    assert dirac.ConvergenceError("none").values.size == 0


# ----------------------------------------------------------------------
# what exists: exact kernels, the range of k
def _dense_face_spectrum(mesh, operator):
    D = dirac.dirac_operator(mesh, operator, form="complex").toarray()
    M = dirac.mass_matrix(mesh, form="complex").toarray()
    return scipy.linalg.eigh(D, M, eigvals_only=True)[::2]     # each value twice


@pytest.mark.parametrize("operator", ["intrinsic", "extrinsic"])
def test_face_method_returns_the_exact_kernel_of_planar_open_meshes(operator):
    """woody is planar and open (and has an odd number of faces): its face
    operator has an exact kernel (dense LAPACK: 4e-17 and 3e-16 against
    4.6e-4 next), which the iteration on Eq. 25 cannot see and the spectrum
    must nevertheless list, with an eigenvector that D maps to zero."""
    woody = dirac.load_mesh("woody")
    s = dirac.spectrum(woody, 5, operator=operator, method="face")
    assert np.sum(np.abs(s.values) < 1e-12) == 1
    assert np.abs(s.values).max() > 1e-4                      # the rest are genuine
    zero = int(np.argmin(np.abs(s.values)))
    D = dirac.dirac_operator(woody, operator, form="real")
    residual = np.linalg.norm(D @ s.phi[zero].ravel()) / np.linalg.norm(s.phi[zero])
    assert residual < 1e-10


def test_face_method_kernel_of_an_odd_open_mesh():
    """An odd number of faces and a spectrum symmetric about 0 (n_i phi_i maps
    lambda to -lambda): one eigenvalue must be 0."""
    grid = shapes.folded_plane(17, folds=1)                 # 512 triangles
    centre = grid.face_centroids - grid.face_centroids.mean(axis=0)
    drop = int(np.argmin(np.linalg.norm(centre, axis=1)))  # a hole: no bowtie vertex
    odd = dirac.Mesh(grid.vertices, np.delete(np.asarray(grid.faces), drop, axis=0))
    assert odd.n_faces % 2 == 1 and 2 * odd.n_faces > 600     # the iterative route
    exact = _dense_face_spectrum(odd, "intrinsic")
    assert np.abs(exact).min() < 1e-12
    s = dirac.spectrum(odd, 3, method="face")
    assert np.abs(s.values).min() < 1e-12
    assert np.allclose(np.sort(np.abs(s.values)), np.sort(np.abs(exact))[:3], atol=1e-10)


def test_the_advertised_range_of_k_works():
    """Half the unknowns where the dense route can take over: the largest k
    asked for is solved (densely), and its smallest values agree with the
    iterative route's; beyond it, a clear error before any work."""
    problem = dirac.DiracProblem(shapes.random_sphere(330, seed=2))
    assert 2 * problem.n_unknowns > 600 and problem.max_k == problem.n_unknowns // 2
    s = problem.spectrum(problem.max_k)
    assert s.values.size == problem.max_k and np.all(np.isfinite(s.values))
    few = problem.spectrum(6)                                  # iterative
    nearest = np.sort(s.values[np.argsort(np.abs(s.values), kind="stable")[:6]])
    assert np.allclose(nearest, few.values, rtol=1e-9)
    with pytest.raises(ValueError, match=rf"k must be an integer in \[1, {problem.max_k}\]"):
        problem.spectrum(problem.max_k + 1)
    # beyond the dense limit, an eighth of the unknowns
    fine = dirac.DiracProblem(shapes.icosphere(5))
    assert fine.max_k == fine.n_unknowns // 8
    with pytest.raises(ValueError, match=r"k must be an integer in \[1, 1280\]"):
        fine.spectrum(5000)
    with pytest.raises(ValueError, match=r"k must be an integer in \[1, 1280\]"):
        dirac.dirac_immersion(shapes.icosphere(5), 5000)


def test_averaging_auto_is_covariant_for_the_intrinsic_operator_only():
    """Covariant averaging rotates each corner value into the face's frame:
    right for the intrinsic operator, whose spinors live in the faces'
    frames (the first immersion of a lumpy unit sphere is round, lambda_1 ~
    1; plain averaging gives a spurious 1.37), and wrong for the extrinsic
    one, whose constant spinor (the identity, rigid motions) it destroys."""
    sphere = shapes.icosphere(3)
    assert dirac.spectrum(sphere, 2).averaging == "covariant"
    assert dirac.spectrum(sphere, 2, operator="extrinsic").averaging == "plain"
    assert dirac.spectrum(sphere, 2, operator=dirac.intrinsic_dirac).averaging == "covariant"
    plain = dirac.spectrum(sphere, 2, operator="extrinsic", averaging="plain").values
    covariant = dirac.spectrum(sphere, 2, operator="extrinsic", averaging="covariant").values
    assert np.abs(plain).min() < 1e-10 and np.abs(covariant).min() > 0.5
    lumpy = shapes.noisy_sphere(2, 0.1, seed=1)
    first = {av: dirac.dirac_immersion(lumpy, averaging=av).eigenvalue
             for av in ("covariant", "plain")}
    assert abs(first["covariant"] - 1) < 0.01 and abs(first["plain"] - 1) > 0.3


def test_progress_shows_the_converged_pairs_and_changes_nothing(capsys):
    mesh = shapes.noisy_sphere(3, 0.1, seed=4)           # the iterative route
    quiet = dirac.spectrum(mesh, 4)
    shown = dirac.spectrum(mesh, 4, progress=True)
    err = capsys.readouterr().err
    assert "eigenpairs" in err and "/6 " in err           # k + the margin of 2, from the solver
    assert np.array_equal(quiet.values, shown.values) and np.array_equal(quiet.phi, shown.phi)


# ----------------------------------------------------------------------
# a k that cuts through a +-lambda tie (issue 24)
@pytest.mark.parametrize("scale", [1.0, 1e-6, 1e3])
def test_a_tie_at_the_cut_prefers_the_positive_eigenvalues(scale):
    """k = 8 on icosphere(2) takes 1 + 1 + 2 + 2 values of |lambda| = 1.01 and
    2.01, then 2 of the four with |lambda| = 2.98 (+-2.98, twice each): the
    positive pair, at every scale (before: +2.98 at scale 1 and 1e-6, -2.98
    at 1e3, by the last bits of |lambda|) and in a thread."""
    from concurrent.futures import ThreadPoolExecutor
    m = shapes.icosphere(2)
    mesh = m.with_vertices(m.vertices * scale)
    with ThreadPoolExecutor(1) as pool:
        threaded = pool.submit(dirac.spectrum, mesh, 8).result()
    for s in (dirac.spectrum(mesh, 8), threaded):
        values = s.values * scale
        assert np.sum(values > 0) == 5 and np.sum(values < 0) == 3, values
        assert np.allclose(values[-2:], 2.980421776695, rtol=1e-9)
    # the choice is made by a relative tolerance, not by the last bit
    from dirac.spectra import smallest_magnitude
    values = np.array([-3.0 * (1 + 1e-12), -1.0, 1.0, 3.0])
    assert np.array_equal(smallest_magnitude(values, 3), [1, 2, 3])
    assert np.array_equal(smallest_magnitude(-values[::-1], 3), [1, 2, 3])
    assert np.array_equal(smallest_magnitude(np.array([-3.0, -1.0, 1.0, 3.1]), 3), [0, 1, 2])
