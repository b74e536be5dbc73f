"""The test meshes of the paper's figures: a registry and a cache.

Every mesh is named in ``dirac/data/registry.csv``, installed with the
package, by a file name, the URL of a byte-for-byte copy in a public
repository pinned to a commit, its SHA-256 hash and its credit. A name is
looked up in

1. the directory in the environment variable ``DIRAC_DATA_DIR``, if set (it
   must exist: a mistyped directory is an error, not silently skipped);
2. the user cache, ``pooch.os_cache("dirac")`` or ``DIRAC_CACHE_DIR``;
3. its URL, downloaded into the cache.

Every file is checked against its hash before use, wherever it was found,
so a network is never needed when ``DIRAC_DATA_DIR`` holds the files.

``python -m dirac.data fetch [NAME ...]`` makes meshes available (all of
them without names) and prints one line per mesh, or one line saying what
went wrong (exit status 2). :func:`dirac.load_mesh` reads a registered mesh
by its name.
"""

import argparse
import csv
import difflib
import logging
import os
import sys
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import pooch

__all__ = ["MeshSource", "registry", "fetch", "fetch_all"]


class MeshSource(NamedTuple):
    """One row of the mesh registry.

    Attributes
    ----------
    name : str
        Registry name, the file stem (``"spot"``).
    file : str
        File name in the data directory and the cache (``"spot.obj"``).
    url : str
        Download address, pinned to a commit.
    sha256 : str
        SHA-256 hash of the file, 64 hexadecimal digits.
    vertices, faces : int
        Vertex and face counts of the file.
    surface : str
        Topology (closed, manifold, genus); ``camel_gallop_01`` is not
        edge-manifold and does not load.
    credit : str
        Author, source and licence.
    """

    name: str
    file: str
    url: str
    sha256: str
    vertices: int
    faces: int
    surface: str
    credit: str


def registry():
    """The registered meshes.

    Returns
    -------
    dict of str to MeshSource
        Registry name to its entry, in the order of ``registry.csv``.
    """
    sources = {}
    with resources.files(__name__).joinpath("registry.csv").open(newline="") as table:
        for row in csv.DictReader(table):
            row.update(vertices=int(row["vertices"]), faces=int(row["faces"]))
            sources[row["name"]] = MeshSource(**row)
    return sources


def _source(name):
    sources = registry()
    if name not in sources:
        close = difflib.get_close_matches(name, sources, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown mesh {name!r}.{hint} Known meshes: {', '.join(sources)}")
    return sources[name]


def _cache_dir():
    return Path(os.environ.get("DIRAC_CACHE_DIR") or pooch.os_cache("dirac"))


def _data_dirs():
    """[DIRAC_DATA_DIR] if it is set (NotADirectoryError if it is not a
    directory), else []."""
    folder = os.environ.get("DIRAC_DATA_DIR")
    if not folder:
        return []
    if not Path(folder).is_dir():
        raise NotADirectoryError(
            f"DIRAC_DATA_DIR is {folder}, which is not a directory: point it at the "
            "directory holding the registered meshes (see data/README.md), or unset it")
    return [Path(folder)]


def _check_hash(path, expected):
    actual = pooch.file_hash(str(path), alg="sha256")
    if actual != expected:
        raise ValueError(
            f"{path} does not match the registry: sha256 expected {expected}, got {actual}. "
            "The file is corrupt or a different version: delete it to download it again, "
            "or set DIRAC_DATA_DIR to a directory holding the registered files.")


def fetch(name):
    """Path of a registered mesh file, checked against its hash.

    Looks in ``DIRAC_DATA_DIR``, then in the cache (``DIRAC_CACHE_DIR``,
    default ``pooch.os_cache("dirac")``), then downloads into the cache.

    Parameters
    ----------
    name : str
        A registry name, see :func:`registry`.

    Returns
    -------
    pathlib.Path
        The verified file.

    Raises
    ------
    ValueError
        For an unknown name, or a file whose SHA-256 differs from the
        registry's.
    NotADirectoryError
        If ``DIRAC_DATA_DIR`` is set to something that is not a directory.
    ConnectionError
        If the file is nowhere on disk and cannot be downloaded.
    """
    source = _source(name)
    for folder in _data_dirs() + [_cache_dir()]:
        path = folder / source.file
        if path.is_file():
            _check_hash(path, source.sha256)
            return path
    logger = pooch.get_logger()
    level = logger.level
    logger.setLevel(logging.WARNING)         # no "Downloading data from ..." line
    try:
        return Path(pooch.retrieve(source.url, known_hash=f"sha256:{source.sha256}",
                                   fname=source.file, path=_cache_dir(), progressbar=True))
    except OSError as err:
        raise ConnectionError(
            f"could not download {source.file} from {source.url} ({type(err).__name__}: "
            "no network?). Without a network, set DIRAC_DATA_DIR to a directory holding "
            "the registered files (see data/README.md).") from err
    finally:
        logger.setLevel(level)


def fetch_all():
    """Paths of all registered mesh files, see :func:`fetch`.

    Returns
    -------
    dict of str to pathlib.Path
        Registry name to its verified file.
    """
    return {name: fetch(name) for name in registry()}


def main(argv=None):
    """``python -m dirac.data fetch [NAME ...]``: fetch meshes, print their paths.

    Returns
    -------
    int
        Exit status: 0 when every mesh is available, 2 after one line on
        stderr saying why one is not (unknown name, no network, a hash
        mismatch, a bad ``DIRAC_DATA_DIR``).
    """
    parser = argparse.ArgumentParser(prog="python -m dirac.data",
                                     description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    fetch_cmd = commands.add_parser("fetch",
                                    help="make registered meshes available (default: all)")
    fetch_cmd.add_argument("names", nargs="*", metavar="NAME", help="registry names")
    args = parser.parse_args(argv)
    for name in args.names or registry():
        try:
            path = fetch(name)
        except (ValueError, OSError) as err:
            print(f"{parser.prog} fetch: error: {' '.join(str(err).split())}", file=sys.stderr)
            return 2
        print(f"{name:<16} {path}")
    return 0
