"""Spectrum benchmark: ours against the Laplacian and a naive route, one run.

    python -m benchmarks.spectrum [--k 50] [--meshes spot bunny_fine icosphere6]

For each mesh, in separate processes (so peak memory is per route):
- ours: ``dirac.spectrum(mesh, k, method="vertex")``;
- laplace: libigl cotangent Laplacian and Voronoi mass, scipy ``eigsh``
  shift-invert, k eigenpairs (what users run today);
- naive (spot only): the authors' MATLAB route ``eigs(m1, m2, 4k, 'sm')`` on
  the real 4|V| Eq. 26 matrices, as scipy ``eigs`` with default options.
Ratios are taken within the same run, as these machines are noisy.
"""

import argparse
import multiprocessing as mp
import resource
import time

import numpy as np


def _mesh(name):
    import dirac
    if name.startswith("icosphere"):
        return dirac.shapes.icosphere(int(name[len("icosphere"):]))
    return dirac.load_mesh(name)


def _ours(mesh, k):
    import dirac
    return dirac.spectrum(mesh, k).values


def _laplace(mesh, k):
    import igl
    import scipy.sparse.linalg as sla
    L = -igl.cotmatrix(mesh.vertices, mesh.triangles)
    M = igl.massmatrix(mesh.vertices, mesh.triangles, igl.MASSMATRIX_TYPE_VORONOI)
    return sla.eigsh(L, k, M, sigma=-1e-8)[0]


def _naive(mesh, k):
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    import dirac
    D = dirac.intrinsic_dirac(mesh)
    A = dirac.averaging_matrix(mesh)
    m_inv = sp.diags(1.0 / np.repeat(mesh.face_areas, 4))
    m1 = (A.T @ D @ m_inv @ D @ A).tocsc()
    m2 = (A.T @ D @ A).tocsc()
    values = sla.eigs(m1, 4 * k, m2, sigma=0)[0].real
    return np.sort(values[np.argsort(np.abs(values))][::4])


ROUTES = {"ours": _ours, "laplace": _laplace, "naive": _naive}


def _run(route, name, k, queue):
    mesh = _mesh(name)
    start = time.perf_counter()
    ROUTES[route](mesh, k)
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    queue.put((mesh.n_faces, seconds, peak))


def measure(route, name, k):
    """(faces, seconds, peak MiB) of one route on one mesh, in a fresh process."""
    context = mp.get_context("spawn")
    queue = context.Queue()
    proc = context.Process(target=_run, args=(route, name, k, queue))
    proc.start()
    proc.join()
    if proc.exitcode != 0:
        raise RuntimeError(f"{route} on {name} failed (exit {proc.exitcode})")
    return queue.get()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--meshes", nargs="+", default=["spot", "bunny_fine", "icosphere6"])
    args = parser.parse_args(argv)
    print(f"k = {args.k} quaternionic eigenpairs (Laplace: k eigenpairs)")
    print(f"{'mesh':<12} {'faces':>7} {'route':<8} {'seconds':>8} {'/laplace':>9} "
          f"{'/naive':>7} {'peak MiB':>9}")
    for name in args.meshes:
        rows = {r: measure(r, name, args.k) for r in ("laplace", "ours")}
        if name == "spot":
            rows["naive"] = measure("naive", name, args.k)
        for route, (faces, seconds, peak) in rows.items():
            naive = f"{seconds / rows['naive'][1]:7.3f}" if "naive" in rows else f"{'-':>7}"
            print(f"{name:<12} {faces:>7} {route:<8} {seconds:8.2f} "
                  f"{seconds / rows['laplace'][1]:9.1f} {naive} {peak:9.0f}")


if __name__ == "__main__":
    main()
