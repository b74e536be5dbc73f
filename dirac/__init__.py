"""dirac: intrinsic and extrinsic discrete Dirac operators.

A reproduction of Ye, Diamanti, Tang, Guibas, Hoffmann, "A unified discrete
framework for intrinsic and extrinsic Dirac operators for geometry
processing", Computer Graphics Forum 37(5) (SGP 2018).
"""

from . import data, plot, quaternion, report, shapes
from .applications import (Invariants, align, dirac_immersion, fair, invariants,
                           laplace_reconstruction, mean_quasi_conformal_error,
                           quasi_conformal_error, spectral_reconstruction)
from .curvature import (edge_mean_curvature, gaussian_curvature_density, mean_curvature,
                        net_mean_curvature,
                        mean_curvature_half_density, willmore_energy)
from .data import load_mesh
from .mesh import Mesh
from .repair import repair
from .operators import (averaging_matrix, dirac_operator, extrinsic_dirac,
                        hyperedges, intrinsic_dirac, mass_matrix)
from .spectra import (ConvergenceError, IllPosedWarning, Spectrum, SpinSolution,
                      canonicalize, solve_spin, spectrum)
from .spin import (integrate_edges, minimal_family, paint_curvature, spin_edge_vectors,
                   spin_transform, transfer_curvature, transfer_curvature_iterative)
from . import baselines, descriptors

__version__ = "0.1.0"
