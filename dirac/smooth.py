"""Dirac spectra of smooth surfaces: the references of the discrete ones.

* :func:`sphere_dirac_eigenvalues`: the round sphere of radius R, whose
  Dirac operator has the eigenvalues +-n/R, each with quaternionic
  multiplicity n (n = 1, 2, ...; Fig. 4).
* :func:`flat_torus_dirac_magnitudes`: a flat torus, product of circles of
  radii a and b, whose Dirac eigenvalues with a spin structure eps are
  +-|((m + eps_1) / a, (n + eps_2) / b)| over the lattice points (m, n):
  one magnitude per point (Fig. 5, the thin-tube limit of a torus).

The eigenvalues are in the units of :func:`dirac.spectrum` (1 / length).
"""

import numpy as np

from .checks import check_array, check_int, check_number

__all__ = ["sphere_dirac_eigenvalues", "flat_torus_dirac_magnitudes"]


def sphere_dirac_eigenvalues(k, radius=1.0):
    """The k quaternionic Dirac eigenvalues of smallest magnitude of a round sphere.

    Parameters
    ----------
    k : int >= 1
    radius : float > 0

    Returns
    -------
    (k,) float array
        In order of magnitude; the 2n values of magnitude n / radius
        alternate in sign, positive first: ``1, -1, 2, -2, 2, -2, 3, ...``
        for radius 1 (a k that ends inside a shell has one more positive
        value there).
    """
    k = check_int("k", k, 1)
    radius = check_number("radius", radius, 0, closed=(False, True))
    n = np.arange(1, k + 1)
    magnitudes = np.repeat(n, 2 * n)[:k]
    return np.where(np.arange(k) % 2 == 0, 1.0, -1.0) * magnitudes / radius


def flat_torus_dirac_magnitudes(radii, spin_structure, count):
    """The smallest Dirac magnitudes of a flat torus, one per lattice point.

    Parameters
    ----------
    radii : (2,) float > 0
        The radii a, b of the two circles (the torus is 2 pi a x 2 pi b; for
        a thin torus of revolution, the major and minor radii).
    spin_structure : (2,) each 0 or 0.5
        eps: 0.5 on a circle around which spinors are antiperiodic (the
        bounding spin structure of that circle), 0 where they are periodic.
        A round torus in space has (0.5, 0.5); the figure-eight torus (0.5, 0).
    count : int >= 1

    Returns
    -------
    (count,) float array, increasing
        ``|((m + eps_1) / a, (n + eps_2) / b)|`` over the lattice points
        closest to the origin; each is the magnitude of a pair +-lambda of
        quaternionic eigenvalues (the points (m, n) and (-m - 2 eps_1,
        -n - 2 eps_2) give the two signs).
    """
    a, b = check_array("radii", radii, (2,))
    if min(a, b) <= 0:
        raise ValueError(f"radii must be positive, got {radii!r}")
    eps = check_array("spin_structure", spin_structure, (2,))
    if not np.all(np.isin(eps, (0.0, 0.5))):
        raise ValueError(f"spin_structure must be two of 0 and 0.5, got {spin_structure!r}")
    count = check_int("count", count, 1)
    # count + 2 points (m, n_0) along the longer circle lie within this bound,
    # so the box of indices up to it holds the count smallest
    long_, short = (a, b) if a >= b else (b, a)
    bound = np.hypot((count // 2 + 2) / long_, 0.5 / short)
    m = np.arange(-np.ceil(bound * a) - 1, np.ceil(bound * a) + 2)
    n = np.arange(-np.ceil(bound * b) - 1, np.ceil(bound * b) + 2)
    mm, nn = np.meshgrid(m + eps[0], n + eps[1])
    return np.sort(np.hypot(mm / a, nn / b).ravel())[:count]
