"""Time dirac.plot.render on large meshes, to a 150-dpi PNG, headless.

Run: ``python benchmarks/plot_render.py``. Prints seconds per stage for a
Loop-subdivided icosahedron (81,920 triangles), a uv-sphere of quads with
triangles at the poles (48,000 faces: the list-of-polygons path), and bunny_fine (26,392
triangles, from the mesh registry).
"""

import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from dirac import load_mesh, plot, shapes  # noqa: E402


def bench(name, mesh, path):
    t0 = time.perf_counter()
    ax = plot.render(mesh, mesh.face_centroids[:, 1], camera=(20, 30))
    t1 = time.perf_counter()
    plot.savefig(ax.figure, path, dpi=150)
    t2 = time.perf_counter()
    plt.close(ax.figure)
    print(f"{name:<28} {mesh.n_faces:>7} faces  render {t1 - t0:5.2f} s  "
          f"savefig {t2 - t1:5.2f} s  total {t2 - t0:5.2f} s")


def main():
    cases = [("icosphere (Loop x6)", shapes.icosphere(6)),
             ("uv-sphere, quads + tris", shapes.uv_sphere(n_lat=120, n_lon=400, quads=True)),
             ("bunny_fine", load_mesh("bunny_fine"))]
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, mesh) in enumerate(cases):
            bench(name, mesh, Path(tmp) / f"{i}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
