"""Spectral shape descriptors: wave kernel signatures (Sec. 5.4, Fig. 12).

* :func:`wks`: the wave kernel signature of Aubry, Schlickewei, Cremers
  2011 ("The wave kernel signature: a quantum mechanical approach to shape
  analysis") from scalar (e.g. Laplace-Beltrami) eigenpairs.
* :func:`dirac_signature`: the same construction on Dirac eigenfunctions,
  with the rigid-motion invariants of Thm 5.2 in place of the squared
  Laplacian eigenfunctions.
* :func:`kernel_signature`: the construction itself, for any per-eigenpair
  features (used by :func:`dirac.baselines.ljc17_signature`).
* :func:`invariants`: the per-face quantities of an eigenfunction that are
  invariant under rigid motions or isometries (Thm 5.2, Fig. 14), the
  features of :func:`dirac_signature`.
"""

from dataclasses import dataclass

import numpy as np

from . import quaternion as Q
from .checks import check_array, check_int, check_mesh
from .spectra import canonicalize

__all__ = ["Invariants", "invariants", "kernel_signature", "wks", "dirac_signature"]


@dataclass(frozen=True)
class Invariants:
    """Per-face quantities of an eigenfunction phi (Thm 5.2, Fig. 14),
    written ``phi_i = |phi_i| (cos(t_i/2) + sin(t_i/2) u_i)``.

    Attributes
    ----------
    norm : (..., m) float array
        |phi_i|: invariant under isometries (Thm 4.3).
    cos_half_angle : (..., m) float array
        cos(t_i / 2) = Re(phi_i) / |phi_i|, in [-1, 1]: invariant under
        rigid motions.
    axis_normal : (..., m) float array
        <u_i, n_i>, in [-1, 1]: invariant under rigid motions. The axis u_i
        is taken with sin(t_i/2) >= 0; where sin(t_i/2) vanishes
        (|Im phi_i| <= 1e-12 |phi_i|) u_i is undefined and 0 is returned.
    """

    norm: np.ndarray
    cos_half_angle: np.ndarray
    axis_normal: np.ndarray


def invariants(mesh, phi):
    """The rigid-motion invariants of Dirac eigenfunctions (Thm 5.2).

    phi is first canonicalised (:func:`dirac.spectra.canonicalize`: right
    multiplication by the unit quaternion making sum_i A_i phi_i a positive
    real, as in Liu et al. 2017, Sec. 4.3), which removes the ambiguity
    phi -> phi q of eigenvectors.

    Parameters
    ----------
    mesh : Mesh
    phi : (m, 4) or (..., m, 4) float array
        Face quaternions, e.g. ``spectrum(mesh, k).phi``.

    Returns
    -------
    Invariants
        Arrays of shape ``phi.shape[:-1]``.
    """
    check_mesh(mesh)
    phi = canonicalize(check_array("phi", phi, (..., mesh.n_faces, 4)), mesh.face_areas)
    size = Q.norm(phi)
    axis = Q.vector_part(phi)
    sine = np.linalg.norm(axis, axis=-1)
    defined = sine > 1e-12 * size
    along = np.einsum("...ic,ic->...i", axis, mesh.face_normals)
    axis_normal = np.where(defined, along / np.where(defined, sine, 1.0), 0.0)
    cos_half = np.divide(phi[..., 0], size, out=np.zeros_like(size), where=size > 0)
    return Invariants(norm=size, cos_half_angle=cos_half, axis_normal=axis_normal)


def _check_values(values):
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"values must be a non-empty 1-d finite array, got shape "
                         f"{values.shape}")
    return values


def kernel_signature(values, features, *, n_energies=100, variance=6.0):
    """Wave-kernel-signature construction for arbitrary per-eigenpair features.

    ASC11 Sec. 3: with log-energies ``e_1 < ... < e_N`` sampled uniformly in
    ``[log |lambda_min|, log |lambda_max|]`` over the nonzero eigenvalues and
    ``sigma = variance * (e_2 - e_1)``,

        S(x, e) = sum_k g_k(x) exp(-(e - log|lambda_k|)^2 / (2 sigma^2)) / C_e,
        C_e = sum_k exp(-(e - log|lambda_k|)^2 / (2 sigma^2)),

    i.e. normalised per energy. With ``g_k = phi_k^2`` this is the WKS.
    Eigenvalues with ``|lambda| <= 1e-8 max |lambda|`` (kernels: constants
    of the Laplacian, rigid motions of the extrinsic Dirac operator) are
    skipped, as in ASC11. Signed eigenvalues (Dirac) enter through
    ``|lambda|``. (ASC11's published code ends the range at
    ``log(lambda_max) / 1.02``; we use the full range.)

    Parameters
    ----------
    values : (k,) float array
        Eigenvalues (any units; only their logarithms' differences matter).
    features : (n, k) float array
        Feature g_k(x) of eigenpair k at element x.
    n_energies : int, >= 2
    variance : float, > 0
        Width of the Gaussians in multiples of the energy spacing (ASC11: 6).

    Returns
    -------
    (n, n_energies) float array
    """
    values = _check_values(values)
    features = np.asarray(features, dtype=float)
    if features.ndim != 2 or features.shape[1] != values.size:
        raise ValueError(f"features must have shape (n, {values.size}), got {features.shape}")
    n_energies = check_int("n_energies", n_energies, 2)
    if not variance > 0:
        raise ValueError(f"variance must be positive, got {variance!r}")
    lam = np.abs(values)
    keep = lam > 1e-8 * lam.max()
    if np.count_nonzero(keep) < 2:
        raise ValueError("need at least two nonzero eigenvalues")
    log_l = np.log(lam[keep])
    lo, hi = log_l.min(), log_l.max()
    if hi - lo <= 1e-12 * max(abs(lo), 1.0):
        raise ValueError("the nonzero eigenvalues span no range of energies")
    e = np.linspace(lo, hi, int(n_energies))
    sigma = variance * (e[1] - e[0])
    W = np.exp(-(e[:, None] - log_l[None, :]) ** 2 / (2.0 * sigma ** 2))
    return (features[:, keep] @ W.T) / W.sum(axis=1)


def wks(values, vectors, *, n_energies=100, variance=6.0):
    """Wave kernel signature (Aubry, Schlickewei, Cremers 2011).

    ``WKS(x, e) = sum_k phi_k(x)^2 exp(-(e - log lambda_k)^2 / (2 sigma^2))
    / C_e`` (:func:`kernel_signature`), skipping the zero eigenvalue.

    Parameters
    ----------
    values : (k,) float array
        Eigenvalues, e.g. of :func:`dirac.baselines.laplace_spectrum`.
    vectors : (k, n) float array
        The eigenvectors, one per row (``vectors[p]`` belongs to
        ``values[p]``), mass-orthonormal.
    n_energies : int
    variance : float
        Gaussian width in energy steps (ASC11's default 6).

    Returns
    -------
    (n, n_energies) float array
        Positive; with M-orthonormal vectors ``sum_x M_x WKS(x, e) = 1`` for
        every energy e. Invariant under isometries (through the Laplacian).
    """
    vectors = np.asarray(vectors, dtype=float)
    return kernel_signature(values, (vectors ** 2).T, n_energies=n_energies,
                            variance=variance)


def dirac_signature(mesh, spectrum, *, n_energies=100, variance=6.0,
                    channels=("norm", "cos", "axis")):
    """Dirac kernel signature (Sec. 5.4, Fig. 12).

    The WKS construction (:func:`kernel_signature`) on the eigenpairs of a
    Dirac spectrum, with the features of Thm 5.2 in place of phi_k^2
    (:func:`invariants`, which canonicalises phi first),
    one block of ``n_energies`` columns per channel:

    * ``"norm"``: ``|phi_k,i|^2 * total area`` (intrinsic; the area factor
      makes it dimensionless, mean 1 per eigenfunction);
    * ``"cos"``: ``cos(t_k,i / 2)``, the normalised real part;
    * ``"axis"``: ``<u_k,i, n_i>``, the angle between rotation axis and normal.

    All three are invariant under rigid motions, unlike the
    quaternion components (:func:`dirac.baselines.ljc17_signature`). Signed
    eigenvalues enter through |lambda|; zero eigenvalues are skipped.

    Parameters
    ----------
    mesh : Mesh
        The mesh of the spectrum (for the normals and areas).
    spectrum : dirac.Spectrum
        Face eigenfunctions ``spectrum.phi`` (k, m, 4) with ``values`` (k,).
    n_energies : int
    variance : float
    channels : sequence of {"norm", "cos", "axis"}

    Returns
    -------
    (m, len(channels) * n_energies) float array, channel blocks in order.
    """
    inv = invariants(mesh, spectrum.phi)
    table = {"norm": inv.norm ** 2 * mesh.total_area, "cos": inv.cos_half_angle,
             "axis": inv.axis_normal}
    unknown = [c for c in channels if c not in table]
    if unknown or not len(channels):
        raise ValueError(f"channels must be a non-empty sequence of {sorted(table)}, "
                         f"got {channels!r}")
    return np.concatenate([kernel_signature(spectrum.values, table[c].T,
                                            n_energies=n_energies, variance=variance)
                            for c in channels], axis=1)
