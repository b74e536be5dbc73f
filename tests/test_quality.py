"""Tests for dirac.quality: the check of a deformed surface (folded edges,
quasi-conformal error)."""

import warnings

import numpy as np
import pytest

import dirac
from dirac import shapes
from dirac.quality import DegenerateSurfaceWarning, check_surface


def test_a_rigid_motion_is_a_perfect_result():
    m = shapes.noisy_sphere(2, 0.1, seed=0)
    R, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    check = check_surface(m, m.with_vertices(2.0 * m.vertices @ R.T + 1.0), residual=1e-12)
    assert check.folded_edges == 0 and np.isclose(check.quasi_conformal_error, 1.0)
    assert not check.degenerate and check.reasons == () and "residual 1e-12" in check.summary()


def crumpled(mesh, amount, seed=0):
    """The mesh with every vertex moved at random by amount times the mean
    edge length: folded edges and stretched faces everywhere."""
    step = amount * mesh.edge_lengths.mean()
    noise = np.random.default_rng(seed).normal(size=mesh.vertices.shape)
    return mesh.with_vertices(mesh.vertices + step * noise)


def test_a_crumpled_surface_is_degenerate():
    m = shapes.icosphere(2)
    check = check_surface(m, crumpled(m, 3.0))
    assert check.folded_edges > 0.01 * check.interior_edges
    assert check.degenerate and "folded" in check.reasons[0]
    # stretched 20 times along x: no fold, but far from conformal
    stretched = check_surface(m, m.with_vertices(m.vertices * [20.0, 1.0, 1.0]))
    assert stretched.folded_edges == 0 and 10 < stretched.quasi_conformal_error < 20
    assert stretched.reasons == (f"its mean quasi-conformal error is "
                                 f"{stretched.quasi_conformal_error:.4g} (above 10; 1 is "
                                 "conformal)",)
    with pytest.warns(DegenerateSurfaceWarning, match="the result is degenerate: .* folded"):
        check.warn()
    with warnings.catch_warnings():
        warnings.simplefilter("error", DegenerateSurfaceWarning)
        with pytest.raises(DegenerateSurfaceWarning):
            check.warn()
    # a little noise: neither folds nor stretch beyond the thresholds
    assert not check_surface(m, crumpled(m, 0.02)).degenerate


def test_spot_immersion_passes():
    spot = dirac.load_mesh("spot")
    immersion = dirac.dirac_immersion(spot)
    check = check_surface(spot, immersion)
    assert not check.degenerate and check.folded_edges == 0
    assert 1.0 < check.quasi_conformal_error < 1.3
    assert check.residual == immersion.closing_residual and check.residual < 0.5
    assert check_surface(spot, immersion.mesh).residual is None


def test_folds_already_in_the_input_do_not_count():
    pillow = dirac.Mesh(np.eye(3), [[0, 1, 2], [0, 2, 1]])
    check = check_surface(pillow, pillow.with_vertices(pillow.vertices * 2))
    assert check.folded_edges == 0 and not check.degenerate
    with pytest.raises(ValueError, match="same faces"):
        check_surface(pillow, shapes.icosphere(0))
