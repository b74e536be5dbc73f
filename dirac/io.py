"""Reading and writing meshes.

:func:`load_mesh` gives a validated :class:`dirac.Mesh` from a registry name
(:mod:`dirac.data`) or a file; :func:`save_mesh` writes one. The command
line reads through :func:`read_mesh`, which keeps the polygons of OBJ files.
"""

from pathlib import Path

import igl
import numpy as np

from . import data
from .mesh import Mesh
from .mesh_repair import repair as repair_mesh

__all__ = ["load_mesh", "read_mesh", "read_validated", "save_mesh"]


def load_mesh(name_or_path):
    """Read a mesh from a registry name or a file.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A registry name (``"spot"``, see :func:`dirac.data.registry`), fetched
        as in :func:`dirac.data.fetch`; or the path of any triangle mesh file
        libigl reads (obj, off, ply, stl, ...). A string with neither a
        directory nor a suffix is taken as a name.

    Returns
    -------
    Mesh
        The validated mesh: vertices (n, 3) float64, faces (m, 3) int64.

    Raises
    ------
    ValueError
        For an unknown name, a hash mismatch, a file libigl cannot read or
        that holds no faces, or a mesh that :class:`Mesh` rejects (the
        registered ``camel_gallop_01`` is not edge-manifold and raises).
    FileNotFoundError
        If a path does not exist.
    ConnectionError
        If a registered file is nowhere on disk and cannot be downloaded.
    """
    if isinstance(name_or_path, str) and Path(name_or_path).stem == name_or_path:
        path = data.fetch(name_or_path)
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise FileNotFoundError(f"no mesh file at {path}")
    try:
        V, F = igl.read_triangle_mesh(str(path))
    except RuntimeError as err:
        raise ValueError(f"libigl cannot read a mesh from {path}: {err}") from err
    if F.size == 0:
        raise ValueError(f"{path} holds no faces (empty or not a mesh file)")
    try:
        return Mesh(V.astype(np.float64), F.astype(np.int64))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err


def _read_polygon_obj(path):
    """Vertices and polygon faces (list of index arrays) of an OBJ file."""
    V, F = [], []
    with open(path) as file:
        for number, line in enumerate(file, 1):
            parts = line.split()
            if not parts:
                continue
            try:
                if parts[0] == "v":
                    V.append([float(t) for t in parts[1:4]])
                elif parts[0] == "f":
                    face = [int(t.split("/")[0]) for t in parts[1:]]
                    F.append([i - 1 if i > 0 else len(V) + i for i in face])
            except ValueError:
                raise ValueError(f"{path}, line {number}: cannot read {line.strip()!r}") \
                    from None
    if any(len(v) != 3 for v in V):
        raise ValueError(f"{path}: vertex lines need 3 coordinates")
    return np.array(V, dtype=float).reshape(-1, 3), F


def _registry_name(spec):
    return isinstance(spec, str) and Path(spec).stem == spec and not Path(spec).exists()


def read_mesh(spec, repair=False):
    """The raw arrays of a mesh path or registry name.

    Returns
    -------
    V : (n, 3) float array
    F : (m, 3) int array, or list of index arrays (OBJ polygons)
    label : str
        The file the mesh came from.
    """
    if _registry_name(spec):
        path = data.fetch(spec)
    else:
        path = Path(spec)
        if not path.is_file():
            raise FileNotFoundError(f"no mesh file at {path} (and {spec!r} is not a "
                                    "registry name)")
    V = F = None
    if path.suffix.lower() == ".obj":
        V, F = _read_polygon_obj(path)
        if F and all(len(f) == 3 for f in F):
            F = np.array(F, dtype=np.int64)
    if V is None:
        try:
            V, F = igl.read_triangle_mesh(str(path))
        except (RuntimeError, ValueError) as err:
            raise ValueError(f"libigl cannot read a mesh from {path}: {err}") from None
    if len(F) == 0:
        raise ValueError(f"{path} holds no faces (empty or not a mesh file)")
    if repair:
        if isinstance(F, list):
            raise ValueError(f"{path}: --repair works on triangle meshes only")
        V, F = repair_mesh(V, F)
    return np.asarray(V, dtype=np.float64), F, str(path)


def read_validated(spec, repair=False):
    """A validated :class:`dirac.Mesh` from a path or registry name, read as
    :func:`read_mesh` reads it."""
    V, F, label = read_mesh(spec, repair)
    try:
        return Mesh(V, F)
    except (ValueError, TypeError) as err:
        raise type(err)(f"{label}: {err}") from None


def save_mesh(mesh, path):
    """Write a mesh: libigl for triangles (any format it writes, by suffix),
    a plain OBJ writer for polygons.

    Parameters
    ----------
    mesh : Mesh
    path : str or os.PathLike
        A .obj, .off, .ply or .stl file (polygon meshes: .obj).
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: no directory {path.parent}")
    if mesh.is_triangle_mesh:
        if path.suffix.lower() not in (".obj", ".off", ".ply", ".stl", ".mesh", ".wrl"):
            raise ValueError(f"cannot write {path}: use a .obj, .off, .ply or .stl file")
        ok = igl.write_triangle_mesh(str(path), np.ascontiguousarray(mesh.vertices),
                                     np.ascontiguousarray(mesh.faces, dtype=np.int64))
        if ok is False:
            raise ValueError(f"libigl could not write {path}")
        return
    if path.suffix.lower() != ".obj":
        raise ValueError(f"cannot write the polygon mesh to {path}: use a .obj file")
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.vertices]
    lines += ["f " + " ".join(str(int(i) + 1) for i in f) for f in mesh.faces]
    path.write_text("\n".join(lines) + "\n")


