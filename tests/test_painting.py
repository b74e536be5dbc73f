"""Tests for dirac.painting: curvature painting and transfer (Sec. 5.2, Fig. 7)."""

import numpy as np
import pytest

from dirac import shapes
from dirac.curvature import mean_curvature
from dirac.io import load_mesh
from dirac.metrics import align
from dirac.painting import paint_curvature, transfer_curvature, transfer_curvature_iterative
from helpers import ellipsoid


# ----------------------------------------------------------------------
# curvature painting and transfer
def test_paint_zero_extrinsic_is_identity():
    m = ellipsoid(2)
    painted = paint_curvature(m, np.zeros(m.n_faces), operator="extrinsic")
    assert align(painted.mesh, m).error < 1e-10


def test_paint_own_curvature_intrinsic_is_nearly_identity():
    """rho = H: the sphere solves D phi = H phi up to discretisation."""
    m = shapes.icosphere(3)
    assert align(paint_curvature(m, mean_curvature(m)).mesh, m).error < 1e-4


@pytest.mark.parametrize("operator", ["intrinsic", "extrinsic"])
def test_transfer_to_itself(operator):
    m = ellipsoid(2)
    assert align(transfer_curvature(m, m, operator=operator).mesh, m).error < 1e-3


def test_transfer_needs_same_faces():
    a, b = shapes.icosphere(1), shapes.icosphere(2)
    with pytest.raises(ValueError, match="same faces"):
        transfer_curvature(a, b)
    with pytest.raises(ValueError, match="same faces"):
        transfer_curvature_iterative(a, b, 2)
    with pytest.raises(ValueError, match="step"):
        transfer_curvature_iterative(a, a, 2, step=0)
    with pytest.raises(ValueError, match="iterations"):
        transfer_curvature_iterative(a, a, 0)


def test_spot_transfer():
    """Fig. 7: spot_sphere -> spot (RMS vertex error after similarity
    alignment, relative to the bounding-box diagonal). The sphere is at
    10.5 %; one solve reaches 7.5 % with either operator; the iterative
    extrinsic transfer (steps of 0.3) improves at every step and is below
    3 % after 10 steps (1.6 %; 1.0 % at its best, after about 20)."""
    spot, sphere = load_mesh("spot"), load_mesh("spot_sphere")
    start = align(sphere, spot).error
    assert start == pytest.approx(0.1055, abs=1e-3)
    for operator in ("intrinsic", "extrinsic"):
        assert align(transfer_curvature(sphere, spot, operator=operator).mesh, spot).error < 0.08
    meshes = transfer_curvature_iterative(sphere, spot, 10, step=0.3, progress=False)
    errors = [align(x, spot).error for x in meshes]
    assert len(meshes) == 11 and meshes[0] is sphere
    assert np.all(np.diff(errors) < 0)
    assert errors[-1] < 0.03
