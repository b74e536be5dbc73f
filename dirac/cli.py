"""The ``dirac`` command line: Dirac operators on one's own meshes.

``dirac COMMAND --help`` describes each command; ``python -m dirac`` is the
same program. MESH arguments are a file path (obj, off, ply, stl, ...; OBJ
files may hold polygons) or a registry name such as ``spot`` (see
``dirac.data.registry``). Exit status: 0 on success, 2 with a one-line
message on bad input (unknown mesh, unreadable file, invalid mesh, k out of
range, a malformed expression), 1 if ``dirac info`` finds an invalid mesh
or a figure notebook fails.
"""

import argparse
import contextlib
import os
import sys
import textwrap
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from tqdm.auto import tqdm

from . import __version__, plot
from . import quaternion as Q
from .curvature import integrate_density, willmore_energy
from .eigensolver import ConvergenceError
from .expressions import FUNCTIONS, evaluate_expression
from .immersion import dirac_immersion, fair
from .io import read_mesh, read_validated, save_mesh
from .mesh import Mesh
from .metrics import align
from .painting import paint_curvature, transfer_curvature, transfer_curvature_iterative
from .spectra import spectrum

__all__ = ["main", "face_rho"]

_PROG = "dirac"


def face_rho(mesh, spec):
    """Prescribed integrated curvature rho (m,) for ``dirac paint``.

    Parameters
    ----------
    mesh : Mesh
    spec : str
        Either a file (``.npy``, or text with one number per face) holding
        rho itself, integrated per face (units of length); or an expression
        in x, y, z (:func:`evaluate_expression`) giving a mean curvature
        (units 1/length) at the face centroids, integrated over each face:
        ``rho_i = f(c_i) A_i``. So ``1`` on the unit sphere is its own mean
        curvature.

    Returns
    -------
    (m,) float array
    """
    path = Path(spec)
    if path.suffix and path.is_file():
        try:
            rho = np.load(path, allow_pickle=False) if path.suffix == ".npy" \
                else np.loadtxt(path, delimiter="," if path.suffix == ".csv" else None)
        except ValueError as err:
            raise ValueError(f"cannot read rho from {path}: {err}") from None
        rho = np.asarray(rho, dtype=float).ravel()
        if rho.shape != (mesh.n_faces,):
            raise ValueError(f"{path} holds {rho.size} values, the mesh has "
                             f"{mesh.n_faces} faces (rho needs one value per face)")
        return rho
    if path.suffix in (".npy", ".txt", ".csv") and not path.exists():
        raise FileNotFoundError(f"no rho file at {path}")
    c = mesh.face_centroids
    return integrate_density(mesh, evaluate_expression(spec, c[:, 0], c[:, 1], c[:, 2]))


# ----------------------------------------------------------------------
# output helpers
class _Steps:
    """A tqdm bar over named stages (stderr), silent with --quiet or when
    stderr is not a terminal."""

    def __init__(self, names, quiet):
        self.bar = tqdm(total=len(names), disable=not _progress(quiet), file=sys.stderr,
                        leave=False,
                        bar_format="{desc:<28} {bar} {n_fmt}/{total_fmt} [{elapsed}]")
        self.names = list(names)

    def __enter__(self):
        return self

    def step(self, index):
        self.bar.set_description_str(self.names[index])
        if index:
            self.bar.update(1)

    def __exit__(self, kind, *exc):
        if kind is None:
            self.bar.update(self.bar.total - self.bar.n)
        self.bar.close()


def _progress(quiet):
    """Progress bars unless --quiet, and only on a terminal."""
    return not quiet and sys.stderr.isatty()


def _save_png(fig, path):

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"images are written as PNG: {path} must end in .png")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: no directory {path.parent}")
    plot.savefig(fig, path)


# ----------------------------------------------------------------------
# commands
def _cmd_info(args):

    V, F, label = read_mesh(args.mesh, args.repair)
    sizes = np.array([len(f) for f in F])
    kinds = ", ".join(f"{c} {'triangles' if s == 3 else 'quads' if s == 4 else f'{s}-gons'}"
                      for s, c in zip(*np.unique(sizes, return_counts=True)))
    print(f"mesh             {label}")
    print(f"vertices         {V.shape[0]}")
    print(f"faces            {len(F)} ({kinds})")
    try:
        mesh = Mesh(V, F)
    except (ValueError, TypeError) as err:
        print(f"valid            no: {err}")
        return 1
    print(f"boundary loops   {mesh.n_boundary_loops}")
    print(f"components       {mesh.n_components}")
    print(f"Euler char.      {mesh.euler_characteristic}")
    print(f"genus            {mesh.genus}")
    print(f"total area       {mesh.total_area:.6g}")
    print(f"Willmore energy  {willmore_energy(mesh):.6g}   (Eq. 11; 4 pi = {4 * np.pi:.4f})")
    net = mesh.net_violation
    print(f"net violation    {net:.3g}" + ("   (planar faces)" if net < 1e-12 else ""))
    print("valid            yes" + ("" if mesh.is_simply_connected else
                                     "   (not simply connected: no Dirac immersion or fairing)"))
    return 0


def _cmd_spectrum(args):

    with _Steps(["loading mesh", "solving eigenproblem", "writing output"],
                args.quiet) as steps:
        steps.step(0)
        mesh = read_validated(args.mesh, args.repair)
        method = args.method
        steps.step(1)
        s = spectrum(mesh, args.k, operator=args.operator, method=method,
                     averaging=args.averaging)
        steps.step(2)
        magnitude = Q.norm(s.phi)                                  # (k, m)
        if args.csv:
            path = Path(args.csv)
            header = "index,eigenvalue"
            rows = np.column_stack([np.arange(1, s.values.size + 1), s.values])
            np.savetxt(path, rows, delimiter=",", header=header, comments="",
                       fmt=["%d", "%.12g"])
        if args.phi_csv:
            header = "face,x,y,z," + ",".join(f"abs_phi_{i}" for i in range(1, s.values.size + 1))
            rows = np.column_stack([np.arange(mesh.n_faces), mesh.face_centroids, magnitude.T])
            np.savetxt(Path(args.phi_csv), rows, delimiter=",", header=header, comments="",
                       fmt=["%d"] + ["%.12g"] * (rows.shape[1] - 1))
        if args.plot:
            _save_png(_spectrum_figure(mesh, s, magnitude), args.plot)
    print(f"# {s.operator} Dirac operator, method {s.method}"
          + (f", {s.averaging} averaging" if s.averaging else "")
          + f", {mesh.n_faces} faces; eigenvalues in 1/length")
    for i, value in enumerate(s.values, 1):
        print(f"{i:4d} {value: .10g}")
    return 0


def _spectrum_figure(mesh, s, magnitude, panels=5):

    n = min(panels, s.values.size)
    fig, axes = plt.subplots(1, n + 1, figsize=(3.2 * (n + 1), 3.2), layout="constrained")
    plot.plot_spectra([s.values], ax=axes[0], title=f"{s.operator}, {s.method}")
    for i in range(n):
        plot.render(mesh, magnitude[i], axes[i + 1], colorbar=False,
                    title=f"|phi_{i + 1}|, lambda = {s.values[i]:.4g}",
                    cull=mesh.is_closed)
    return fig


def _render_pair(before, after, titles):

    return plot.render_row([before, after], titles=titles,
                           cull=before.is_closed and after.is_closed)


def _cmd_immersion(args):

    with _Steps(["loading mesh", "Dirac immersion", "writing output"], args.quiet) as steps:
        steps.step(0)
        mesh = read_validated(args.mesh, args.repair)
        steps.step(1)
        out = dirac_immersion(mesh, args.k, method=args.method,
                              averaging=args.averaging).mesh
        steps.step(2)
        save_mesh(out, args.output)
        w0, w1 = willmore_energy(mesh), willmore_energy(out)
        if args.png:
            _save_png(_render_pair(mesh, out, [f"input, W = {w0:.2f}",
                                               f"immersion {args.k}, W = {w1:.2f}"]), args.png)
    print(f"wrote {args.output}: Dirac immersion {args.k} of {mesh!r}; "
          f"Willmore energy {w0:.6g} -> {w1:.6g}")
    return 0


def _cmd_fair(args):

    mesh = read_validated(args.mesh, args.repair)
    meshes = fair(mesh, args.iterations, progress=_progress(args.quiet),
                  method=args.method, averaging=args.averaging)
    save_mesh(meshes[-1], args.output)
    energies = [willmore_energy(m) for m in meshes]
    if args.png:
        _save_png(_render_pair(meshes[0], meshes[-1],
                               [f"input, W = {energies[0]:.2f}",
                                f"{args.iterations} iterations, W = {energies[-1]:.2f}"]),
                  args.png)
    print("# iteration  Willmore energy")
    for i, w in enumerate(energies):
        print(f"{i:4d} {w:.8g}")
    print(f"wrote {args.output}")
    return 0


def _cmd_transfer(args):

    with _Steps(["loading meshes", "spin transformation", "writing output"],
                args.quiet) as steps:
        steps.step(0)
        source = read_validated(args.source, args.repair)
        target = read_validated(args.target, args.repair)
        method = args.method
        steps.step(1)
        if args.iterations:
            out = transfer_curvature_iterative(source, target, iterations=args.iterations,
                                               operator=args.operator, method=method,
                                               averaging=args.averaging,
                                               progress=_progress(args.quiet))[-1]
        else:
            out = transfer_curvature(source, target, operator=args.operator, method=method,
                                     averaging=args.averaging).mesh
        steps.step(2)
        save_mesh(out, args.output)
    _, error = align(out, target)
    print(f"wrote {args.output}: {args.source} with the curvature of {args.target} "
          f"({args.operator}); distance to the target after similarity alignment "
          f"{error:.4g}")
    return 0


def _cmd_paint(args):

    with _Steps(["loading mesh", "spin transformation", "writing output"],
                args.quiet) as steps:
        steps.step(0)
        mesh = read_validated(args.mesh, args.repair)
        rho = face_rho(mesh, args.rho)
        steps.step(1)
        out = paint_curvature(mesh, rho, operator=args.operator, method=args.method,
                              averaging=args.averaging).mesh
        steps.step(2)
        save_mesh(out, args.output)
        if args.png:
            _save_png(_render_pair(mesh, out, ["input", f"painted: {args.rho}"]), args.png)
    print(f"wrote {args.output}: {mesh!r} painted with rho in "
          f"[{rho.min():.4g}, {rho.max():.4g}] ({args.operator})")
    return 0


def _cmd_figures(args):
    try:
        from .repro import figures  # optional: needs the notebook extras
    except ImportError as err:
        raise ValueError(f"dirac figures needs the notebook extras ({err}); install "
                         "them with pip install 'dirac[notebooks]'") from None
    argv = (["--fast"] if args.fast else []) + (["--only", *args.only] if args.only else [])
    return figures.main(argv)


# ----------------------------------------------------------------------
# parser
class _Formatter(argparse.HelpFormatter):
    """Wrap each paragraph of descriptions and epilogs, keep blank lines
    between paragraphs and indented (example) lines as they are."""

    def _fill_text(self, text, width, indent):
        out = []
        for paragraph in text.split("\n\n"):
            lines = paragraph.splitlines()
            if any(line.startswith("  ") for line in lines):
                out.append("\n".join(indent + line for line in lines))
            else:
                out.append(textwrap.fill(" ".join(paragraph.split()), width,
                                         initial_indent=indent, subsequent_indent=indent))
        return "\n\n".join(out)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (exit status 2) instead of usage + error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


_EPILOG = """\
MESH is a file (obj, off, ply, stl; OBJ files may hold polygons) or a
registry name: spot, spot_sphere, bunny, bunny_fine, teddy, homer,
cheburashka, fandisk, woody, cat, lion, camel_gallop_01/03/06, man,
woman, tpose_man, walking_woman, armadillo.

examples:
  dirac info spot
  dirac spectrum spot -k 10 --csv spot.csv --plot spot.png
  dirac spectrum woody -k 6 --operator extrinsic
  dirac immersion spot -k 1 -o spot_immersion.obj --png spot_immersion.png
  dirac fair spot --iterations 5 -o spot_fair.obj
  dirac transfer spot_sphere spot -o cow.obj
  dirac paint spot_sphere --rho "10*x*y*z" --operator extrinsic -o painted.obj
  dirac figures --fast --only fig07

exit status: 0 on success, 2 on bad input (one line on stderr), 1 if
'dirac info' finds an invalid mesh or a figure notebook fails."""


def _parser():

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bars (they are only shown on a terminal)")
    common.add_argument("--repair", action="store_true",
                        help="repair the mesh first with dirac.repair (merge duplicate "
                             "vertices, split non-manifold edges, orient faces)")

    solver = argparse.ArgumentParser(add_help=False)
    solver.add_argument("--method", choices=("auto", "vertex", "face"), default="auto",
                        help="eigenproblem: 'vertex' (Eq. 26, vertex quaternions averaged "
                             "to faces; smooth on closed meshes) or 'face' (Eq. 25; for "
                             "meshes with boundary). Default 'auto': vertex on closed "
                             "meshes, face on open ones")
    solver.add_argument("--averaging", choices=("auto", "covariant", "plain"), default="auto",
                        help="vertex-to-face averaging of the vertex method: 'covariant' (the "
                             "authors' code), 'plain' (the paper's text), or 'auto' "
                             "(default): covariant for the intrinsic operator, plain for the "
                             "extrinsic one")

    parser = _Parser(prog=_PROG, formatter_class=_Formatter,
                     description="Intrinsic and extrinsic discrete Dirac operators (Ye et "
                                 "al., SGP 2018) on your own meshes.",
                     epilog=_EPILOG)
    parser.add_argument("--version", action="version", version=f"dirac {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    def command(name, help, description, parents=(common,)):
        return commands.add_parser(name, help=help, description=description,
                                   parents=list(parents),
                                   formatter_class=_Formatter)

    p = command("info", "vertex and face counts, topology, Willmore energy, validation",
                "Print the vertex and face counts, face kinds, boundary loops, connected "
                "components, Euler characteristic and genus, total area, Willmore energy "
                "(Eq. 11) and whether the mesh passes dirac.Mesh's validation (exit "
                "status 1 and the reason if it does not).")
    p.add_argument("mesh", metavar="MESH", help="mesh file or registry name")
    p.set_defaults(run=_cmd_info)

    p = command("spectrum", "eigenvalues of the intrinsic or extrinsic Dirac operator",
                "Print the K eigenvalues of smallest magnitude (units 1/length, each "
                "listed once per quaternionic multiplicity) of the intrinsic (Eq. 19) or "
                "extrinsic (Eq. 13) Dirac operator; optionally write them, the per-face "
                "magnitudes |phi| of the eigenfunctions, or a picture.",
                parents=(common, solver))
    p.add_argument("mesh", metavar="MESH", help="mesh file or registry name")
    p.add_argument("-k", type=int, default=10, metavar="K",
                   help="number of eigenvalues (default 10)")
    p.add_argument("--operator", choices=("intrinsic", "extrinsic"), default="intrinsic",
                   help="Dirac operator (default intrinsic)")
    p.add_argument("--csv", metavar="FILE", help="write 'index,eigenvalue' rows to FILE")
    p.add_argument("--phi-csv", metavar="FILE",
                   help="write one row per face: face, centroid x, y, z and |phi_i| of "
                        "each eigenfunction")
    p.add_argument("--plot", metavar="FILE.png",
                   help="draw the spectrum and |phi| of the first eigenfunctions")
    p.set_defaults(run=_cmd_spectrum)

    p = command("immersion", "k-th Dirac immersion (Sec. 5.3) of a genus-0 mesh or disk",
                "Spin-transform the mesh by the eigenfunction of the k-th smallest "
                "positive eigenvalue of the intrinsic Dirac operator (Figs. 8, 9, 11). "
                "The mesh must be simply connected (one closed genus-0 component or "
                "one disk).", parents=(common, solver))
    p.add_argument("mesh", metavar="MESH", help="mesh file or registry name")
    p.add_argument("-k", type=int, default=1, metavar="K",
                   help="which positive eigenvalue (default 1)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.obj",
                   help="where to write the immersed mesh")
    p.add_argument("--png", metavar="FILE.png", help="draw input and result side by side")
    p.set_defaults(run=_cmd_immersion)

    p = command("fair", "fast fairing by repeated Dirac immersions (Fig. 15)",
                "Replace the mesh N times by its first Dirac immersion, rebuilding the "
                "operator each time (Sec. 5.3, Fig. 15); the Willmore energy, printed "
                "per iteration, falls towards 4 pi. The mesh must be simply connected.",
                parents=(common, solver))
    p.add_argument("mesh", metavar="MESH", help="mesh file or registry name")
    p.add_argument("-n", "--iterations", type=int, required=True, metavar="N",
                   help="number of iterations")
    p.add_argument("-o", "--output", required=True, metavar="OUT.obj",
                   help="where to write the last iterate")
    p.add_argument("--png", metavar="FILE.png", help="draw input and result side by side")
    p.set_defaults(run=_cmd_fair)

    p = command("transfer", "give SOURCE the mean curvature of TARGET (Fig. 7)",
                "Spin-transform SOURCE so that its mean curvature half-density becomes "
                "that of TARGET (Sec. 5.2, Fig. 7), e.g. spot_sphere -> spot. Both meshes "
                "must have the same faces. Prints the distance to TARGET after "
                "similarity alignment.", parents=(common, solver))
    p.add_argument("source", metavar="SOURCE", help="mesh file or registry name")
    p.add_argument("target", metavar="TARGET", help="mesh with the same faces")
    p.add_argument("-o", "--output", required=True, metavar="OUT.obj",
                   help="where to write the transformed source")
    p.add_argument("--operator", choices=("intrinsic", "extrinsic"), default="intrinsic",
                   help="intrinsic: rho = h(target) sqrt(A); extrinsic (Crane et al. "
                        "2011): rho = (h(target) - h(source)) sqrt(A). Default intrinsic")
    p.add_argument("--iterations", type=int, default=0, metavar="N",
                   help="transfer in N partial steps, rebuilding the operator (default: "
                        "one step)")
    p.set_defaults(run=_cmd_transfer)

    p = command("paint", "spin transformation with prescribed curvature (Figs. 7, 10)",
                "Solve D phi = rho phi (Eq. 27) and spin-transform the mesh by phi.\n\n"
                "RHO is a file or an expression. A file (.npy, or text with one number "
                "per face) holds rho itself, integrated per face (units of length). An "
                "expression in x, y, z (the face centroids), such as 'y', 'x*y*z' or "
                "'exp(-(x**2+y**2)/0.1)', gives a mean curvature (units 1/length) that "
                "is integrated over each face, rho_i = f(c_i) A_i. With the intrinsic "
                "operator it is the new mean curvature ('1' keeps the unit sphere), "
                "with the extrinsic one its change ('0' is the identity). Expressions "
                "are parsed, never executed: numbers, x, y, z, pi, e, + - * / ** %, "
                "and " + ", ".join(sorted(FUNCTIONS)) + ".",
                parents=(common, solver))
    p.add_argument("mesh", metavar="MESH", help="mesh file or registry name")
    p.add_argument("--rho", required=True, metavar="FILE_OR_EXPRESSION",
                   help="prescribed curvature, see above")
    p.add_argument("-o", "--output", required=True, metavar="OUT.obj",
                   help="where to write the painted mesh")
    p.add_argument("--operator", choices=("intrinsic", "extrinsic"), default="intrinsic",
                   help="Dirac operator (default intrinsic)")
    p.add_argument("--png", metavar="FILE.png", help="draw input and result side by side")
    p.set_defaults(run=_cmd_paint)

    p = command("figures", "regenerate the paper's figures from the notebooks",
                "Execute the figure notebooks (notebooks/*.ipynb of the source checkout) "
                "and write their PNG and JSON files and figures/README.md: the engine "
                "behind 'make figures' (python -m dirac.repro). Needs the notebook "
                "extras.", parents=())
    p.add_argument("--fast", action="store_true",
                   help="the small setting of 'make test' (DIRAC_FAST=1)")
    p.add_argument("--only", nargs="+", default=(), metavar="KEY",
                   help="figure keys or notebook stems, e.g. fig07")
    p.set_defaults(run=_cmd_figures)
    return parser


def _one_line(err):
    text = " ".join(str(err).split()) or type(err).__name__
    return text


@contextlib.contextmanager
def _warnings_as_lines():
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"{_PROG}: warning: {_one_line(message)}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield


def main(argv=None):
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 2 on bad input (after a one-line message
        on stderr), 1 if ``dirac info`` finds an invalid mesh or a figure
        notebook fails.
    """

    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else 2
    try:
        with _warnings_as_lines():
            return int(args.run(args) or 0)
    except BrokenPipeError:          # e.g. dirac info spot | head -1
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, TypeError, OSError, ConvergenceError) as err:
        print(f"{_PROG} {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{_PROG} {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
