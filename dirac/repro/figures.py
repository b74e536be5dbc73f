"""Run the figure notebooks: ``python -m dirac.repro [--fast] [--only fig07 ...] [--jobs N]``.

Executes every ``*.ipynb`` of the notebooks directory (``--notebooks``,
default ``notebooks/`` in the working directory, i.e. a checkout's root)
with nbclient (kernel ``python3``, i.e. the Python running this module;
working directory the notebooks directory), ``--jobs`` of them at a time
(default: the number of cores; each kernel uses one BLAS thread), and
prints one line per notebook with its run time as it finishes. The
notebooks write their PNG and JSON into the figures directory
(``--figures``, else ``DIRAC_FIGURES_DIR``, else ``figures/`` beside the
notebooks directory), and the runner keeps beside them the executed copy
of each notebook that ran, ``<stem>.ipynb`` with its outputs (the site shows
them); the notebook files themselves are only read, so they stay without
outputs. Run times go to ``runtimes.json`` and a summary to ``README.md`` in
the same directory.

``--fast`` sets ``DIRAC_FAST=1`` (the small setting of ``make test``);
without it the notebooks run at the paper's resolution (``make figures``).
A fast run never writes into the committed figures: without ``--figures``
or ``DIRAC_FIGURES_DIR`` it writes into a new temporary directory and says
where. The exit status is 1 if any notebook failed; the others still run.
"""

import argparse
import json
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import nbformat
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

from ..io import atomic_write
from .environment import environment_table
from .report import Report

__all__ = ["EXPECTED", "notebooks", "run_notebook", "write_report", "main"]

EXPECTED = [f"fig{n:02d}" for n in range(1, 18)] + ["sec54_tessellation"]
"""Figure keys of the paper: Figs. 1-17 and the inset of Sec. 5.4."""

CELL_TIMEOUT = 1200
"""Seconds one cell may run before the notebook counts as failed."""


def _key(stem):
    return stem if stem in EXPECTED else stem.split("_")[0]


def _read_runtimes(figures):
    path = figures / "runtimes.json"
    return json.loads(path.read_text()) if path.exists() else {}


def notebooks(directory, only=()):
    """The figure notebooks, sorted by name.

    Parameters
    ----------
    directory : str or os.PathLike
        The notebooks directory.
    only : sequence of str
        Figure keys (``"fig07"``, ``"sec54_tessellation"``) or notebook
        stems to keep; empty keeps all.

    Returns
    -------
    list of pathlib.Path
    """
    found = sorted(Path(directory).glob("*.ipynb"))
    return [p for p in found if not only or p.stem in only or _key(p.stem) in only]


def run_notebook(path, env):
    """Execute a notebook in memory, in its own directory.

    Parameters
    ----------
    path : pathlib.Path
        The ``.ipynb`` file; it is read, never written.
    env : dict of str to str
        Environment of the kernel.

    Returns
    -------
    nbformat.NotebookNode
        The executed notebook, with its outputs; the cells' execution
        timestamps are dropped, so that two runs with the same outputs give
        the same file.

    Raises
    ------
    Exception
        Whatever nbclient raises when a cell fails (``CellExecutionError``),
        times out or the kernel dies.
    """
    nb = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory(prefix="dirac-kernel-") as sockets:
        # on POSIX the kernel talks over Unix sockets in a private directory:
        # over TCP every kernel warns that its traffic is not encrypted
        transport = ({"transport": "ipc", "ip": os.path.join(sockets, "kernel")}
                     if os.name == "posix" else {})
        km = KernelManager(kernel_name="python3", **transport)
        client = NotebookClient(nb, km=km, timeout=CELL_TIMEOUT, shutdown_kernel="immediate",
                                resources={"metadata": {"path": str(path.parent)}})
        try:
            # nbclient leaves the kernel and the client's channels to whoever
            # passed the manager in, unless told to clean up: left open, each
            # channel's socket retried the dead kernel every 0.1 s (libzmq
            # calls rand() for it, which once perturbed METIS's orders,
            # dirac.ordering), and one heartbeat thread stayed per notebook
            client.execute(env=env, cleanup_kc=True)
        finally:
            if km.has_kernel:
                km.shutdown_kernel(now=True)
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
    return nb


def _mesh_table(meshes):
    """The input meshes' quality as a Markdown table ("" without meshes)."""
    if not meshes:
        return ""
    lines = ["| input mesh | faces | min angle (deg) | max bending (deg) | W | "
             "top 1 % share of W |", "|---|---|---|---|---|---|"]
    for name, q in meshes.items():
        lines.append(f"| {name} | {q['faces']} | {q['min_angle_deg']:.3g} | "
                     f"{q['max_bending_deg']:.4g} | {q['willmore']:.5g} | "
                     f"{q['top1pct_willmore_share']:.2f} |")
    return "\n".join(lines) + "\n"


def write_report(figures):
    """Write ``README.md`` in the figures directory: the reproduction report.

    At the top, a summary table of every expected figure with its status
    (:attr:`dirac.repro.report.Report.status`, from the paper's claims
    alone), the paper claims held out of those compared, the paper numbers
    that cannot be compared, the findings, what does not hold, in words, and
    its notebook's run time from ``runtimes.json`` ("not yet" without a
    JSON); then one section per figure with the image, the report's title,
    its "paper against ours" and findings tables, the quality of its input
    meshes and a link to the executed notebook when there is one.

    Parameters
    ----------
    figures : pathlib.Path
        The figures directory.
    """
    runtimes = _read_runtimes(figures)
    found = {_key(p.stem): p for p in sorted(figures.glob("*.json"))}
    summary = ["| figure | status | paper claims held / compared | not comparable | findings "
               "| what does not hold | run time |", "|---|---|---|---|---|---|---|"]
    sections, records = [], {}
    for key in EXPECTED:
        if key not in found:
            summary.append(f"| {key} | not yet | | | | no notebook | |")
            continue
        try:
            report = Report.load(found[key])
        except (KeyError, TypeError, ValueError):
            summary.append(f"| {key} | unreadable | | | | {found[key].name} is not a report | |")
            continue
        if report.environment:
            records[key] = report.environment
        t = report.tally()
        reason = "; ".join(report.reasons()).replace("|", "\\|")
        run = runtimes.get(found[key].stem)
        seconds = ("" if run is None
                   else f"{run['seconds']:.0f} s" + ("" if run["ok"] else ", failed"))
        anchor = found[key].stem
        summary.append(f"| [{key}](#{anchor}) | {report.status} | {t['held']} / {t['compared']} "
                       f"| {t['not_comparable']} | {t['findings']} | {reason} | {seconds} |")
        png, executed = found[key].with_suffix(".png"), found[key].with_suffix(".ipynb")
        image = f"![{png.stem}]({png.name})\n\n" if png.exists() else ""
        notebook = (f" The executed notebook: [{executed.name}]({executed.name})."
                    if executed.exists() else "")
        table = report.table(title=False)
        meshes = _mesh_table(report.meshes)
        setting = (" (fast setting)" if report.saved_fast else "") + \
            (" (not the paper's parameters)" if report.exploring else "")
        sections.append(f'<a id="{anchor}"></a>\n## {key}: {report.title}\n\n'
                        f"{image}Status: **{report.status}** ({t['held']} of {t['compared']} "
                        f"paper claims hold, {t['not_comparable']} not comparable, "
                        f"{t['findings']} findings){setting}. "
                        f"Numbers: [{found[key].name}]({found[key].name}).{notebook}"
                        f"\n\n{table}\n" + (f"\n{meshes}" if meshes else ""))
    total = sum(r["seconds"] for r in runtimes.values())
    text = ("# Figures of Ye et al. 2018, reproduced\n\n"
            "Written by `make figures` (`python -m dirac.repro`) from the notebooks' "
            f"JSON files; total notebook run time {total:.0f} s. Each figure's rows are of "
            "three kinds: the paper's claims, compared under the paper's route (its text, "
            "then its authors' code) with a stated tolerance; the paper's numbers that cannot "
            "be compared (their mesh or parameter is not given), with our nearest number; "
            "and our findings beyond the paper. The status comes from the paper's claims "
            "alone: *reproduced* when every one holds and the caption's claim is among "
            "them, *not reproduced* when the caption's claim fails, *partly* "
            "otherwise.\n\n"
            + "\n".join(summary) + "\n\n" + _environment_section(records)
            + "\n".join(sections))
    with atomic_write(figures / "README.md") as file:
        file.write(text)


def _environment_section(records):
    """The environment the figures were computed in, once ("" without records);
    the figures whose record differs from the first one's are named."""
    if not records:
        return ""
    first_key, first = next(iter(records.items()))
    ignore = ("blas",)             # the loaded BLAS threads follow the environment variables
    same = lambda r: all(r.get(k) == first.get(k) for k in set(r) | set(first)  # noqa: E731
                         if k not in ignore)
    others = [key for key, r in records.items() if not same(r)]
    note = ("" if not others else
            f" The record of {', '.join(others)} differs from that of {first_key} (see "
            "their JSON files).")
    return ("## The environment\n\nThe figures were computed with the following software "
            f"(the record of {first_key}).{note}\n\n" + environment_table(first) + "\n\n")


def main(argv=None):
    """Run the notebooks, record their run times, write the report.

    Returns
    -------
    int
        Exit status: 0 if every notebook ran, 1 if one failed, 2 if
        ``--only`` matched no notebook.
    """
    parser = argparse.ArgumentParser(prog="python -m dirac.repro",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--fast", action="store_true", help="small setting (DIRAC_FAST=1)")
    parser.add_argument("--only", nargs="+", default=(), metavar="KEY",
                        help="figure keys or notebook stems to run, e.g. fig07")
    parser.add_argument("--notebooks", default="notebooks", metavar="DIR",
                        help="the notebooks directory (default: notebooks/ here)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="notebooks run at the same time (default: the number of "
                             "cores)")
    parser.add_argument("--figures", metavar="DIR",
                        help="where the figures go (default: DIRAC_FIGURES_DIR, else "
                             "figures/ beside the notebooks; a fast run: a new "
                             "temporary directory)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")

    source = Path(args.notebooks).resolve()
    if not source.is_dir():
        print(f"no notebooks directory {source}: run from the root of a checkout of "
              "dirac or pass --notebooks DIR", file=sys.stderr)
        return 2
    paths = notebooks(source, args.only)
    if not paths:
        if args.only:
            print(f"no notebook matches {' '.join(args.only)}", file=sys.stderr)
            return 2
        print(f"no notebooks yet in {source}: nothing to run")
        return 0

    figures = args.figures or os.environ.get("DIRAC_FIGURES_DIR")
    if not figures and args.fast:
        figures = tempfile.mkdtemp(prefix="dirac-figures-fast-")
    figures = Path(figures or source.parent / "figures").resolve()
    figures.mkdir(parents=True, exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k != "DIRAC_FAST"}
    env["DIRAC_FIGURES_DIR"] = str(figures)
    # one BLAS thread: sparse solves on 2 cores only oversubscribe with more
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    if args.fast:
        env["DIRAC_FAST"] = "1"
    setting = "fast" if args.fast else "full"
    jobs = min(args.jobs, len(paths))
    print(f"{len(paths)} notebooks, {setting} setting, {jobs} at a time, writing into {figures}")

    def timed(path):
        t0 = time.perf_counter()
        try:
            executed = run_notebook(path, env)
            with atomic_write(figures / path.name) as file:
                nbformat.write(executed, file)
            error = None
        except Exception as err:  # a failing notebook must not stop the others
            error = err
        return error, time.perf_counter() - t0

    runtimes = _read_runtimes(figures)
    failed = []
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=jobs) as pool:      # each kernel is a process
        futures = {pool.submit(timed, path): path for path in paths}
        for i, future in enumerate(as_completed(futures), 1):
            path = futures[future]
            error, seconds = future.result()
            status = "ok" if error is None else "FAILED"
            if error is not None:
                failed.append(path.name)
                print(f"{path.name} failed:\n{error}", file=sys.stderr)
            runtimes[path.stem] = {"seconds": round(seconds, 1), "ok": error is None,
                                   "fast": args.fast}
            print(f"[{i:2d}/{len(paths)}] {path.name:<40} {status:<6} {seconds:7.1f} s",
                  flush=True)
    failed.sort()
    with atomic_write(figures / "runtimes.json") as file:
        file.write(json.dumps(runtimes, indent=2, sort_keys=True) + "\n")
    write_report(figures)

    total = time.perf_counter() - start
    print(f"total {total:.1f} s; {len(paths) - len(failed)} ran, {len(failed)} failed"
          + (f": {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0
