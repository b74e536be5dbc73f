"""The cotangent Laplace-Beltrami operator: its spectrum and its low-pass
filter (Figs. 5, 12, 16).

The scalar baseline: ``L u = lambda M u`` with L the cotangent Laplacian and
M a lumped mass matrix, both from libigl (``igl.cotmatrix``,
``igl.massmatrix``).
"""

import igl
import numpy as np
import scipy.linalg as sla_dense
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..checks import check_int, check_mesh

__all__ = ["cotan_laplacian", "vertex_mass", "laplace_spectrum", "laplace_reconstruction"]

_MASS_TYPES = {"voronoi": igl.MASSMATRIX_TYPE_VORONOI,
               "barycentric": igl.MASSMATRIX_TYPE_BARYCENTRIC}

_DENSE_LIMIT = 600


def cotan_laplacian(mesh):
    """(n, n) positive semi-definite cotangent Laplacian ``-igl.cotmatrix``
    (off-diagonal entries -(cot a + cot b)/2), on the fan triangulation."""
    return (-igl.cotmatrix(mesh.vertices, np.asarray(mesh.triangles, dtype=np.int64))).tocsr()


def vertex_mass(mesh, kind="barycentric"):
    """(n,) diagonal of ``igl.massmatrix`` (units of area)."""
    try:
        t = _MASS_TYPES[kind]
    except (KeyError, TypeError):
        raise ValueError(f"mass must be one of {sorted(_MASS_TYPES)}, got {kind!r}") from None
    M = igl.massmatrix(mesh.vertices, np.asarray(mesh.triangles, dtype=np.int64), t)
    return np.asarray(M.diagonal()).ravel()


def _canonical_signs(vectors):
    """Flip each column so that its entry of largest magnitude (lowest index
    among those equal to 10 digits) is positive."""
    mag = np.abs(vectors)
    top = np.round(mag / np.maximum(mag.max(axis=0, keepdims=True), 1e-300), 10)
    pick = np.argmax(top, axis=0)
    sign = np.sign(vectors[pick, np.arange(vectors.shape[1])])
    sign[sign == 0] = 1.0
    return vectors * sign


def laplace_spectrum(mesh, k, *, mass="voronoi"):
    """The k smallest eigenpairs of the cotangent Laplace-Beltrami operator.

    Solves ``L u = lambda M u`` with ``L = -igl.cotmatrix`` (positive
    semi-definite) and M ``igl.massmatrix`` of the given type, by scipy's
    ``eigsh`` in shift-invert mode about a small negative shift (dense
    LAPACK below 600 vertices). Polygon meshes use their fan triangulation.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Number of eigenpairs, in [1, n - 1].
    mass : {"voronoi", "barycentric"}
        ``igl.MASSMATRIX_TYPE_VORONOI`` or ``..._BARYCENTRIC``.

    Returns
    -------
    values : (k,) float array
        Eigenvalues, ascending, units 1/length^2 (0 first on closed meshes).
        The unit sphere gives l (l + 1) with multiplicity 2 l + 1.
    vectors : (k, n) float array
        M-orthonormal eigenvectors, one per row (``vectors[p]`` belongs to
        ``values[p]``; ``vectors @ M @ vectors.T = I``), as for every
        spectrum of the package; each with a deterministic sign: its entry
        of largest magnitude (lowest vertex index on ties) is positive.
        Within a degenerate eigenspace the basis is whatever the solver
        returns.
    """
    check_mesh(mesh)
    n = mesh.n_vertices
    k = check_int("k", k, 1, n - 1)
    L = cotan_laplacian(mesh)
    m = vertex_mass(mesh, mass)
    if n <= _DENSE_LIMIT:
        values, vectors = sla_dense.eigh(L.toarray(), np.diag(m))
        values, vectors = values[:k], vectors[:, :k]
    else:
        M = sp.diags(m).tocsc()
        shift = -1e-8 * L.diagonal().sum() / m.sum()
        v0 = np.cos(np.arange(n) * 0.7 + 0.3)       # deterministic start
        values, vectors = sla.eigsh(L.tocsc(), k=k, M=M, sigma=shift, which="LM", v0=v0)
        order = np.argsort(values, kind="stable")
        values, vectors = values[order], vectors[:, order]
    vectors = vectors / np.sqrt(np.einsum("i,ik,ik->k", m, vectors, vectors))
    return values, _canonical_signs(vectors).T


def laplace_reconstruction(mesh, k):
    """Laplace-Beltrami low-pass filter (Vallet and Levy 2008; Fig. 16).

    The vertex coordinates are projected on the first k eigenvectors of the
    cotangent Laplacian with Voronoi mass (libigl; a polygon mesh uses its
    fan triangulation), ``-L u = lambda M u``, M-orthonormal:
    ``V_k = U U^T M V``.

    Parameters
    ----------
    mesh : Mesh
    k : int, in [1, n - 1]

    Returns
    -------
    Mesh
        Same faces, projected positions (not rescaled).
    """
    check_mesh(mesh)
    k = check_int("k", k, 1)
    if k >= mesh.n_vertices:
        raise ValueError(f"k must be smaller than the number of vertices "
                         f"({mesh.n_vertices}), got {k}")
    U = laplace_spectrum(mesh, k, mass="voronoi")[1].T
    M = sp.diags(vertex_mass(mesh, "voronoi"))
    V = mesh.vertices
    try:
        return mesh.with_vertices(U @ (U.T @ (M @ V)))
    except ValueError as err:
        raise ValueError(f"the projection on {k} eigenvectors degenerates faces ({err}); "
                         "use a larger k (k <= 3 flattens any shape)") from None
