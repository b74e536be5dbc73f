"""Small helpers shared by the test modules (imported as ``helpers``: pytest
puts this directory on the path)."""

import numpy as np
from scipy.spatial.transform import Rotation


def random_rotation(rng):
    """A random proper rotation matrix (3, 3) from a numpy Generator."""
    R, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return R * np.sign(np.linalg.det(R))


def rigid(mesh):
    """The mesh moved by a fixed, generic rigid motion."""
    R = Rotation.from_euler("xyz", [0.3, 1.1, -0.7]).as_matrix()
    return mesh.with_vertices(mesh.vertices @ R.T + [0.3, -1.0, 2.0])
