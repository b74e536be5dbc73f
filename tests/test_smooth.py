"""Tests for dirac.smooth: the Dirac spectra of smooth reference surfaces."""

import numpy as np
import pytest

import dirac
from dirac import shapes
from dirac.smooth import flat_torus_dirac_magnitudes, sphere_dirac_eigenvalues


def test_sphere_shells_have_n_values_of_each_sign():
    values = sphere_dirac_eigenvalues(20)
    for n in range(1, 5):
        assert np.sum(values == n) == n and np.sum(values == -n) == n
    assert np.all(np.diff(np.abs(values)) >= 0)
    np.testing.assert_array_equal(sphere_dirac_eigenvalues(5), [1, -1, 2, -2, 2])
    np.testing.assert_allclose(sphere_dirac_eigenvalues(20, radius=2.0), values / 2)


def test_sphere_spectrum_is_the_limit_of_the_discrete_one():
    """A second route: the intrinsic operator on a fine icosphere."""
    exact = np.sort(sphere_dirac_eigenvalues(20))
    errors = [np.max(np.abs(np.sort(dirac.spectrum(shapes.icosphere(level), 20).values) - exact))
              for level in (2, 3)]
    assert errors[1] < 0.1 and errors[1] < errors[0] / 3       # second order: ~ / 4


def _brute_force(radii, eps, count, box=60):
    m, n = np.meshgrid(np.arange(-box, box + 1) + eps[0], np.arange(-box, box + 1) + eps[1])
    return np.sort(np.hypot(m / radii[0], n / radii[1]).ravel())[:count]


@pytest.mark.parametrize("radii", [(1.0, 1.0), (1.0, 0.1), (0.3, 2.0)])
@pytest.mark.parametrize("eps", [(0.5, 0.5), (0.5, 0.0), (0.0, 0.5), (0.0, 0.0)])
def test_flat_torus_magnitudes_are_the_nearest_lattice_points(radii, eps):
    np.testing.assert_array_equal(flat_torus_dirac_magnitudes(radii, eps, 120),
                                  _brute_force(radii, eps, 120))


def test_flat_torus_known_values():
    np.testing.assert_allclose(flat_torus_dirac_magnitudes((1, 1), (0.5, 0.5), 5),
                               [np.sqrt(0.5)] * 4 + [np.sqrt(2.5)])
    periodic = flat_torus_dirac_magnitudes((1, 1), (0, 0), 5)
    np.testing.assert_array_equal(periodic, [0, 1, 1, 1, 1])       # harmonic spinors
    # swapping the circles swaps the roles
    np.testing.assert_allclose(flat_torus_dirac_magnitudes((1, 0.1), (0.5, 0), 30),
                               flat_torus_dirac_magnitudes((0.1, 1), (0, 0.5), 30))


@pytest.mark.parametrize("args, match", [
    (((1, -1), (0.5, 0.5), 3), "positive"),
    (((1, 1, 1), (0.5, 0.5), 3), "shape"),
    (((1, 1), (0.25, 0.5), 3), "0 and 0.5"),
    (((1, 1), (0.5, 0.5), 0), "count"),
])
def test_flat_torus_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        flat_torus_dirac_magnitudes(*args)


def test_sphere_bad_input():
    with pytest.raises(ValueError, match="k"):
        sphere_dirac_eigenvalues(0)
    with pytest.raises(ValueError, match="radius"):
        sphere_dirac_eigenvalues(3, radius=0)
