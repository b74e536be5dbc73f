"""The timed routes of the benchmarks, each run in a fresh process.

    python -m benchmarks.routes ROUTE MESH K      (prints one JSON line)

Routes (k quaternionic eigenpairs of the signed problem, Eq. 26, on the
intrinsic operator; k eigenpairs for the Laplacian):

- ``laplace``: libigl cotangent Laplacian and Voronoi mass, scipy ``eigsh``
  shift-invert (what users run for a Laplace spectrum);
- ``ours``: ``dirac.spectrum(mesh, k)`` with the backend ``DIRAC_SOLVER``
  names (the caller sets it in the child's environment);
- ``arpack``: ARPACK (scipy ``eigsh``) on the same complex pencil as ours,
  inverted with the same factorisation (:func:`dirac.linalg.factorize`),
  asked for both complex copies of k + 2 eigenpairs;
- ``naive``: the authors' MATLAB route ``eigs(m1, m2, 4k, 'sm')`` on the
  real 4|V| matrices, as scipy ``eigs`` with its defaults (COLAMD).

:func:`measure` runs one route in its own process with a given environment
and returns its time (the route's call only, after the mesh is loaded: wall
and CPU seconds, the latter less sensitive to a busy machine), its peak
resident memory (the whole process) and the backend it used. The
modules are imported before the clock starts.
"""

import json
import os
import resource
import subprocess
import sys
import time

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import dirac
from dirac.linalg import backend, factorize, single_threaded

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def load(name):
    """A registered mesh, or ``icosphereN`` (N Loop subdivisions)."""
    if name.startswith("icosphere"):
        return dirac.shapes.icosphere(int(name[len("icosphere"):]))
    return dirac.load_mesh(name)


def _ours(mesh, k):
    return dirac.spectrum(mesh, k).values


def _laplace(mesh, k):
    L = -igl.cotmatrix(mesh.vertices, mesh.triangles)
    M = igl.massmatrix(mesh.vertices, mesh.triangles, igl.MASSMATRIX_TYPE_VORONOI)
    return sla.eigsh(L, k, M, sigma=-1e-8)[0]


def _pencil(mesh):
    """The complex Eq. 26 pencil of dirac.spectrum: L = A^H D M^-1 D A
    (regularised as there) and R = A^H D A."""
    D = dirac.intrinsic_dirac(mesh, form="complex")
    A = dirac.averaging_matrix(mesh, form="complex")
    B = (D @ A).tocsr()
    L = B.conj().T @ sp.diags(1.0 / np.repeat(mesh.face_areas, 2)) @ B
    N = A.conj().T @ dirac.mass_matrix(mesh, form="complex") @ A
    delta = 1e-14 * L.diagonal().real.sum() / N.diagonal().real.sum()
    lumped = sp.diags(np.asarray(abs(N).sum(axis=1)).ravel())
    R = A.conj().T @ B
    return (L + delta * lumped).tocsr(), (0.5 * (R + R.conj().T)).tocsr()


def _arpack(mesh, k):
    L, R = _pencil(mesh)
    with single_threaded():
        factor = factorize(L)
        Linv = sla.LinearOperator(L.shape, matvec=factor.solve, dtype=complex)
        mu = sla.eigsh(R, 2 * (k + 2), M=L, Minv=Linv, which="LM",
                       return_eigenvectors=False)
    return np.sort(1.0 / mu)


def _naive(mesh, k):
    D = dirac.intrinsic_dirac(mesh)
    A = dirac.averaging_matrix(mesh)
    m_inv = sp.diags(1.0 / np.repeat(mesh.face_areas, 4))
    m1 = (A.T @ D @ m_inv @ D @ A).tocsc()
    m2 = (A.T @ D @ A).tocsc()
    values = sla.eigs(m1, 4 * k, m2, sigma=0)[0].real
    return np.sort(values[np.argsort(np.abs(values))][::4])


ROUTES = {"laplace": _laplace, "ours": _ours, "arpack": _arpack, "naive": _naive}


def environment(threads, solver=None):
    """The child's environment: this one without the thread variables
    (``threads=None``, a user's default) or with them set to ``threads``;
    ``DIRAC_SOLVER`` set to ``solver`` (or removed)."""
    env = {k: v for k, v in os.environ.items()
           if k not in THREAD_VARIABLES and k != "DIRAC_SOLVER"}
    if threads is not None:
        env.update({var: str(threads) for var in THREAD_VARIABLES})
    if solver is not None:
        env["DIRAC_SOLVER"] = solver
    return env


def measure(route, name, k, env, timeout=3600):
    """Run one route on one mesh in a fresh process.

    Returns
    -------
    dict
        ``faces``, ``seconds`` and ``cpu_seconds`` (the route's call, wall
        and user + system), ``peak_mib`` (the
        process's peak resident memory) and ``backend``
        (:func:`dirac.linalg.backend` in the child), and the machine's
        one-minute load average at the end (above the core count, other
        processes were competing for the cores).

    Raises
    ------
    RuntimeError
        If the child fails or runs past ``timeout`` seconds.
    """
    cmd = [sys.executable, "-m", "benchmarks.routes", route, name, str(k)]
    try:
        done = subprocess.run(cmd, check=False, env=env, capture_output=True, text=True,
                              timeout=timeout,
                              cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{route} on {name} ran past {timeout} s") from None
    if done.returncode != 0:
        raise RuntimeError(f"{route} on {name} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None):
    route, name, k = argv or sys.argv[1:]
    mesh = load(name)
    before = resource.getrusage(resource.RUSAGE_SELF)
    start = time.perf_counter()
    ROUTES[route](mesh, int(k))
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_SELF)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    print(json.dumps({"faces": int(mesh.n_faces), "seconds": seconds, "cpu_seconds": cpu,
                      "peak_mib": after.ru_maxrss / 1024.0, "backend": backend(),
                      "load_average": os.getloadavg()[0]}))


if __name__ == "__main__":
    main()
