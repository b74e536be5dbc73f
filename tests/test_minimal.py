"""Tests for dirac.minimal: the associated family of minimal surfaces (Fig. 3)."""

import numpy as np
import pytest

from dirac import shapes
from dirac.metrics import align
from dirac.minimal import minimal_family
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
