"""Is a computed surface usable? A check of the result of a deformation.

Spin transformations (Dirac immersions, fairing, curvature painting and
transfer) can return a surface that exists but is crumpled: on the
registered disk ``woody`` the face problem's first Dirac immersion folds
many edges flat and is far from conformal, although every face has a
positive area. :func:`check_surface` measures such a result
against its input (same faces); :class:`SurfaceCheck` holds the numbers and
says whether the result is degenerate and why, and
:meth:`SurfaceCheck.warn` issues a :class:`DegenerateSurfaceWarning`, which
a user can turn into an error::

    warnings.simplefilter("error", dirac.quality.DegenerateSurfaceWarning)

A result is degenerate when

* more than 1 % of its interior edges are folded (|bending angle| > 3 rad,
  within 8 degrees of folding flat) that are not folded in the input, or
* its mean quasi-conformal error (:func:`dirac.metrics.mean_quasi_conformal_error`)
  exceeds 10: Dirac immersions are conformal (the paper's values tend to 1,
  Fig. 13).

The first Dirac immersions of the registry's closed meshes, and the vertex
problem's immersion of ``woody``, stay well inside both bounds; the face
problem's immersion of ``woody`` is far outside both. The smallest face area
and the closing residual of the position solve are reported too, but decide
nothing: good results have tiny faces and residuals of a few tenths.
"""

import warnings
from dataclasses import dataclass

import numpy as np

from .checks import check_same_faces, outside_stacklevel
from .metrics import mean_quasi_conformal_error
from .spin import SpinTransformation

__all__ = ["SurfaceCheck", "DegenerateSurfaceWarning", "check_surface"]

FOLD_ANGLE = 3.0            # radians
MAX_FOLDED_SHARE = 0.01
MAX_QUASI_CONFORMAL = 10.0


class DegenerateSurfaceWarning(UserWarning):
    """A computed surface is crumpled (see :func:`check_surface`)."""


@dataclass(frozen=True)
class SurfaceCheck:
    """The measures of :func:`check_surface`.

    Attributes
    ----------
    folded_edges : int
        Interior edges of the result with |bending angle| > 3 rad that are
        not folded in the input.
    interior_edges : int
    quasi_conformal_error : float
        Area-weighted mean over the faces, >= 1 (1 is conformal).
    min_area_ratio : float
        Smallest face area of the result over its mean face area.
    residual : float or None
        The closing residual of the position solve, when given.
    """

    folded_edges: int
    interior_edges: int
    quasi_conformal_error: float
    min_area_ratio: float
    residual: float | None = None

    @property
    def reasons(self):
        """tuple of str: why the result is degenerate (empty if it is not)."""
        out = []
        if self.folded_edges > MAX_FOLDED_SHARE * self.interior_edges:
            out.append(f"{self.folded_edges} of its {self.interior_edges} interior edges "
                       f"are folded by more than {FOLD_ANGLE:g} rad (more than "
                       f"{MAX_FOLDED_SHARE:.0%})")
        if self.quasi_conformal_error > MAX_QUASI_CONFORMAL:
            out.append(f"its mean quasi-conformal error is {self.quasi_conformal_error:.4g} "
                       f"(above {MAX_QUASI_CONFORMAL:g}; 1 is conformal)")
        return tuple(out)

    @property
    def degenerate(self):
        return bool(self.reasons)

    def summary(self):
        """One line: the measures, and the reasons if degenerate."""
        text = (f"{self.folded_edges} newly folded edges, mean quasi-conformal error "
                f"{self.quasi_conformal_error:.4g}, smallest face area "
                f"{self.min_area_ratio:.2g} of the mean"
                + ("" if self.residual is None else f", closing residual {self.residual:.3g}"))
        return text if not self.degenerate else (
            "the result is degenerate: " + "; ".join(self.reasons) + f" ({text})")

    def warn(self, stacklevel=None):
        """Issue a :class:`DegenerateSurfaceWarning` if the result is degenerate.

        ``stacklevel`` as in :func:`warnings.warn`, counted from the caller of
        this method; by default the warning points at the first caller
        outside the dirac package."""
        if self.degenerate:
            level = outside_stacklevel() if stacklevel is None else stacklevel + 1
            warnings.warn(self.summary(), DegenerateSurfaceWarning, stacklevel=level)
        return self


def check_surface(mesh, result, residual=None):
    """Measure a deformed surface against its input.

    Parameters
    ----------
    mesh : Mesh
        The input.
    result : Mesh or SpinTransformation
        The deformed surface, with the same faces: a mesh, or the result of
        :func:`dirac.spin_transform` and the applications built on it
        (:func:`dirac.dirac_immersion`, :func:`dirac.paint_curvature`, ...),
        whose closing residual is then reported.
    residual : float, optional
        The closing residual of the position solve, for a ``result`` given
        as a mesh; reported only.

    Returns
    -------
    SurfaceCheck

    Examples
    --------
    >>> check_surface(mesh, dirac.dirac_immersion(mesh)).warn()   # doctest: +SKIP
    """
    if isinstance(result, SpinTransformation):
        result, residual = result.mesh, result.closing_residual
    check_same_faces(mesh, result, ("mesh", "result"))
    folded = ((np.abs(result.bending_angles) > FOLD_ANGLE)
              & (np.abs(mesh.bending_angles) <= FOLD_ANGLE))
    areas = result.face_areas
    return SurfaceCheck(folded_edges=int(folded.sum()),
                        interior_edges=int(folded.size),
                        quasi_conformal_error=mean_quasi_conformal_error(mesh, result),
                        min_area_ratio=float(areas.min() / areas.mean()),
                        residual=None if residual is None else float(residual))
