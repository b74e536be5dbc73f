"""Tests for dirac.quality: the share of W in a few faces, and the check of a
deformed surface (folded edges, quasi-conformal error)."""

import warnings

import numpy as np
import pytest

import dirac
from dirac import shapes
from dirac.quality import DegenerateSurfaceWarning, check_surface, willmore_share


def test_willmore_share_known_values():
    spot = dirac.load_mesh("spot")
    share, count = willmore_share(spot)
    assert count == 59 and 0.1 < share < 0.2               # W spread over spot
    w = dirac.mean_curvature_half_density(spot) ** 2
    assert np.isclose(share, np.sort(w)[-59:].sum() / w.sum(), rtol=1e-12)
    assert willmore_share(spot, 1.0) == (pytest.approx(1.0), spot.n_faces)
    lion_share, _ = willmore_share(dirac.load_mesh("lion"))
    assert lion_share > 0.999                              # W = 1.2e34 in a few faces
    assert willmore_share(shapes.folded_plane(5, folds=0)) == (0.0, 1)   # W = 0
    with pytest.raises(ValueError, match="fraction"):
        willmore_share(spot, 0)


def test_a_rigid_motion_is_a_perfect_result():
    m = shapes.noisy_sphere(2, 0.1, seed=0)
    R, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    check = check_surface(m, m.with_vertices(2.0 * m.vertices @ R.T + 1.0), residual=1e-12)
    assert check.folded_edges == 0 and np.isclose(check.quasi_conformal_error, 1.0)
    assert not check.degenerate and check.reasons == () and "residual 1e-12" in check.summary()


def test_a_crumpled_disk_is_degenerate():
    """Before: 'dirac immersion woody' (face problem) gave this surface with
    exit status 0: 126 edges folded by more than 3 rad, mean quasi-conformal
    error 1.6e4."""
    woody = dirac.load_mesh("woody")
    out = dirac.dirac_immersion(woody, method="face")
    check = check_surface(woody, out)
    assert check.folded_edges > 0.05 * check.interior_edges
    assert check.quasi_conformal_error > 1000
    assert check.degenerate and len(check.reasons) == 2
    with pytest.warns(DegenerateSurfaceWarning, match="the result is degenerate: .* folded"):
        check.warn()
    with warnings.catch_warnings():
        warnings.simplefilter("error", DegenerateSurfaceWarning)
        with pytest.raises(DegenerateSurfaceWarning):
            check.warn()
    # the vertex problem's immersion of the same disk passes
    with pytest.warns(dirac.IllPosedWarning):
        good = check_surface(woody, dirac.dirac_immersion(woody, method="vertex"))
    assert not good.degenerate and good.quasi_conformal_error < 10


def test_spot_immersion_passes():
    spot = dirac.load_mesh("spot")
    check = check_surface(spot, dirac.dirac_immersion(spot))
    assert not check.degenerate and check.folded_edges == 0
    assert 1.0 < check.quasi_conformal_error < 1.3


def test_folds_already_in_the_input_do_not_count():
    pillow = dirac.Mesh(np.eye(3), [[0, 1, 2], [0, 2, 1]])
    check = check_surface(pillow, pillow.with_vertices(pillow.vertices * 2))
    assert check.folded_edges == 0 and not check.degenerate
    with pytest.raises(ValueError, match="same faces"):
        check_surface(pillow, shapes.icosphere(0))
