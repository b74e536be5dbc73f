"""Spin transformations with prescribed curvature (Sec. 5.2, Figs. 7, 10).

Curvature painting solves ``D phi = rho phi`` for a prescribed integrated
curvature rho (Eq. 24, in the sense of Eq. 27) and applies phi as a spin
transformation; curvature transfer chooses rho so that a mesh takes on the
mean curvature half-density of another with the same faces, in one solve or
in partial steps.
"""

from tqdm.auto import tqdm

from .checks import check_int, check_number, check_same_faces, check_spin_operator
from .curvature import integrate_half_density, mean_curvature_half_density
from .quality import check_surface
from .spectra import DiracProblem

__all__ = ["paint_curvature", "transfer_curvature", "transfer_curvature_iterative"]


def paint_curvature(mesh, rho, *, operator="intrinsic", method="auto", averaging="auto",
                    ill_posed="warn"):
    """Spin transformation with prescribed curvature rho (Figs. 7, 10).

    Solves ``D phi = rho phi`` in the sense of Eq. 27
    (:meth:`dirac.DiracProblem.solve_spin`) and applies phi
    (:func:`dirac.spin_transform`). By Eqs. 23 and 17 the new integrated
    mean curvature is ``rho_i |phi_i|^2`` (intrinsic) or
    ``(rho_i + H_i) |phi_i|^2`` (extrinsic), so rho prescribes the new mean
    curvature half-density (intrinsic) or its change (extrinsic), up to the
    solvability of the Dirac equation. To paint several rho on one mesh,
    use :meth:`dirac.DiracProblem.paint`, which orders the matrices once.

    Parameters
    ----------
    mesh : Mesh
    rho : (m,) float array
        Integrated curvature per face, units of length (a half-density times
        sqrt(A_i), e.g. :func:`dirac.integrated_density`).
    operator : {"intrinsic", "extrinsic"}
    method, averaging, ill_posed : str
        As in :class:`dirac.DiracProblem`; "auto" takes the face problem on
        open meshes.

    Returns
    -------
    dirac.SpinTransformation
        The painted mesh (centred, with the input's total area), phi, the
        closing residual, and the Eq. 27 solution (``solution.sigma``,
        ``solution.residual``).
    """
    check_spin_operator(operator)
    result = DiracProblem(mesh, operator=operator, method=method, averaging=averaging,
                          ill_posed=ill_posed).paint(rho)
    check_surface(mesh, result).warn()
    return result


def _transfer_rho(current, h_current, h_target, operator):
    """rho taking the half-density of current from h_current to h_target:
    Eq. 23 (intrinsic, h_target itself) or Eq. 17 (extrinsic, the change)."""
    change = h_target if operator == "intrinsic" else h_target - h_current
    return integrate_half_density(current, change)


def transfer_curvature(source, target, *, operator="intrinsic", method="auto",
                       averaging="auto", ill_posed="warn"):
    """Give ``source`` the mean curvature half-density of ``target`` (Fig. 7).

    One spin transformation of ``source`` with (Sec. 5.2)

    * intrinsic: ``rho_i = h_i(target) sqrt(A_i(source))``, so that the new
      half-density is h(target) (Eq. 23);
    * extrinsic (the route of Crane et al. 2011):
      ``rho_i = (h_i(target) - h_i(source)) sqrt(A_i(source))``, the change
      of half-density (Eq. 17).

    Parameters
    ----------
    source, target : Mesh
        Meshes with the same faces, e.g. ``load_mesh("spot_sphere")`` and
        ``load_mesh("spot")``.
    operator : {"intrinsic", "extrinsic"}
    method, averaging, ill_posed : str
        As in :class:`dirac.DiracProblem`.

    Returns
    -------
    dirac.SpinTransformation
        As :func:`paint_curvature`: the transformed source, centred, with
        the source's total area. Compare it with ``target`` after
        :func:`dirac.align`.
    """
    check_same_faces(source, target, ("source", "target"))
    check_spin_operator(operator)
    rho = _transfer_rho(source, mean_curvature_half_density(source),
                        mean_curvature_half_density(target), operator)
    return paint_curvature(source, rho, operator=operator, method=method, averaging=averaging,
                           ill_posed=ill_posed)


def transfer_curvature_iterative(source, target, iterations=40, *, step=0.3,
                                 operator="extrinsic", method="auto", averaging="auto",
                                 ill_posed="warn", progress=True):
    """Curvature transfer in partial steps, rebuilding the operator each time.

    Each iteration spin-transforms the current mesh X towards the target
    half-density h* by a fraction ``step`` of the remaining change:

    * intrinsic: ``rho_i = (h_i(X) + step (h*_i - h_i(X))) sqrt(A_i(X))``,
      the new half-density wanted after the step (Eq. 23);
    * extrinsic: ``rho_i = step (h*_i - h_i(X)) sqrt(A_i(X))``, the change
      wanted in the step (Eq. 17; the paper authors' ``curvature_transfer_iter``,
      without their removal of the mean of rho).

    With ``step=1`` the first iteration is :func:`transfer_curvature`.
    Small steps keep each Dirac equation close to solvable, which the
    one-shot transfer is not. The extrinsic route (default) prescribes only
    the change and converges on spot_sphere -> spot (Fig. 7's notebook
    shows by how much); the intrinsic route prescribes the whole
    half-density each time and does not converge.

    Parameters
    ----------
    source, target : Mesh
        Same faces.
    iterations : int, >= 1
    step : float, in (0, 1]
        Fraction of the remaining half-density change per iteration.
    operator, method, averaging, ill_posed, progress
        As in :func:`transfer_curvature` and :class:`dirac.DiracProblem`;
        progress shows a tqdm bar.

    Returns
    -------
    list of Mesh
        The source, then each of the ``iterations`` iterates (centred, with
        the source's total area).
    """
    check_same_faces(source, target, ("source", "target"))
    check_spin_operator(operator)
    iterations = check_int("iterations", iterations, 1)
    step = check_number("step", step, 0, 1, closed=(False, True))
    h_target = mean_curvature_half_density(target)
    meshes = [source]
    for _ in tqdm(range(iterations), desc="curvature transfer", disable=not progress):
        current = meshes[-1]
        h = mean_curvature_half_density(current)
        h_step = h + step * (h_target - h)
        problem = DiracProblem(current, operator=operator, method=method,
                               averaging=averaging, ill_posed=ill_posed)
        meshes.append(problem.paint(_transfer_rho(current, h, h_step, operator)).mesh)
    check_surface(source, meshes[-1]).warn()
    return meshes
