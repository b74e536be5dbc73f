"""The notebook runner behind ``make figures``."""

import json
import os
import pathlib
import sys

import nbformat
import pytest

from dirac import shapes
from dirac.repro import figures, report

RECORD = """\
import json, os, pathlib, sys
out = pathlib.Path(os.environ["DIRAC_FIGURES_DIR"])
(out / "fig03_ok.json").write_text(json.dumps(
    {"python": sys.executable, "cwd": os.getcwd(), "fast": os.environ.get("DIRAC_FAST")}))
"""


def write_notebook(path, source):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# test"), nbformat.v4.new_code_cell(source)]
    nbformat.write(nb, path)
    return path.read_bytes()


@pytest.fixture
def repo(tmp_path, monkeypatch):
    """A checkout with an empty notebooks/, as the working directory, and
    DIRAC_FIGURES_DIR set to out/."""
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DIRAC_FIGURES_DIR", str(tmp_path / "out"))
    return tmp_path


def test_no_notebooks_is_not_an_error(repo, capsys):
    assert figures.main([]) == 0
    assert "no notebooks yet" in capsys.readouterr().out
    assert figures.main(["--only", "fig09"]) == 2


def test_notebooks_selects_by_figure_key(repo):
    for stem in ["fig01_spectra", "fig10_quads", "sec54_tessellation"]:
        write_notebook(repo / "notebooks" / f"{stem}.ipynb", "")
    chosen = figures.notebooks(repo / "notebooks", ["fig01", "sec54_tessellation"])
    assert [p.stem for p in chosen] == ["fig01_spectra", "sec54_tessellation"]
    chosen = figures.notebooks(repo / "notebooks", ["fig10_quads"])
    assert [p.stem for p in chosen] == ["fig10_quads"]
    assert len(figures.notebooks(repo / "notebooks")) == 3


def test_runs_all_reports_failures_and_leaves_notebooks_alone(repo, capsys):
    ok = write_notebook(repo / "notebooks" / "fig03_ok.ipynb", RECORD)
    bad = write_notebook(repo / "notebooks" / "fig04_bad.ipynb", "raise RuntimeError('boom')")
    assert figures.main(["--fast", "--jobs", "1"]) == 1

    out = repo / "out"
    record = json.loads((out / "fig03_ok.json").read_text())
    assert record == {"python": sys.executable, "cwd": str(repo / "notebooks"), "fast": "1"}
    runtimes = json.loads((out / "runtimes.json").read_text())
    assert {k: (v["ok"], v["fast"]) for k, v in runtimes.items()} == {
        "fig03_ok": (True, True), "fig04_bad": (False, True)}
    assert (repo / "notebooks" / "fig03_ok.ipynb").read_bytes() == ok
    assert (repo / "notebooks" / "fig04_bad.ipynb").read_bytes() == bad
    lines = capsys.readouterr().out.splitlines()
    assert "fig03_ok.ipynb" in lines[1] and " ok " in lines[1]
    assert "fig04_bad.ipynb" in lines[2] and "FAILED" in lines[2]
    assert lines[-1].startswith("total") and "fig04_bad.ipynb" in lines[-1]


RENDEZVOUS = """\
import os, pathlib, time
out = pathlib.Path(os.environ["DIRAC_FIGURES_DIR"])
(out / "{me}.started").write_text("")
deadline = time.time() + 60
while not (out / "{other}.started").exists():
    assert time.time() < deadline, "the other notebook never ran beside this one"
    time.sleep(0.1)
(out / "{me}.json").write_text("{{}}")
"""


def test_jobs_run_notebooks_side_by_side(repo, capsys):
    # each notebook waits for the other to start: only a parallel run finishes
    for me, other in (("fig01_a", "fig02_b"), ("fig02_b", "fig01_a")):
        write_notebook(repo / "notebooks" / f"{me}.ipynb", RENDEZVOUS.format(me=me, other=other))
    assert figures.main(["--fast", "--jobs", "2"]) == 0
    runtimes = json.loads((repo / "out" / "runtimes.json").read_text())
    assert {k: v["ok"] for k, v in runtimes.items()} == {"fig01_a": True, "fig02_b": True}
    assert "2 at a time" in capsys.readouterr().out


def test_jobs_must_be_positive(repo):
    with pytest.raises(SystemExit):
        figures.main(["--jobs", "0"])


def test_write_report_lists_every_figure(tmp_path):
    route = "Eq. 11 (text)"
    good = report.Report("fig02_willmore", title="Willmore energy")
    good.claim("W, sphere", 12.59, 12.60, 0.03, route=route, central=True)
    good.not_comparable("W, bunny", 293.53, 301.2, "the surface is not named")
    good.finding("W, plain averaging", 12.7)
    good.save(tmp_path)
    (tmp_path / "fig02_willmore.png").write_bytes(b"")
    (tmp_path / "fig02_willmore.ipynb").write_text("{}")
    bad = report.Report("sec54_tessellation", title="Tessellations")
    bad.mesh("icosphere(1)", shapes.icosphere(1))
    bad.claim("W, flipped", 16.35, 15.0, 0.1, route=route, asserted=False)
    bad.claim("W, regular", 12.76, 12.74, 0.1, route=route, central=True)
    bad.save(tmp_path)
    (tmp_path / "fig05_tori.json").write_text("{}")
    (tmp_path / "runtimes.json").write_text(json.dumps(
        {"fig02_willmore": {"seconds": 41.6, "ok": True, "fast": False}}))
    figures.write_report(tmp_path)
    text = (tmp_path / "README.md").read_text()
    head, _, body = text.partition("|---|---|---|---|---|---|---|")
    rows = [line for line in body.split("\n\n")[0].splitlines() if line.startswith("| ")]
    assert len(rows) == len(figures.EXPECTED) == 18
    assert rows[0] == "| fig01 | not yet | | | | no notebook | |"
    assert rows[1] == "| [fig02](#fig02_willmore) | reproduced | 1 / 1 | 1 | 1 |  | 42 s |"
    assert rows[4].startswith("| fig05 | unreadable |")
    assert rows[-1] == ("| [sec54_tessellation](#sec54_tessellation) | partly | 1 / 2 | 0 | 0 | "
                        "W, flipped: ours 15, paper 16.35 |  |")
    # one section per reported figure, with its image, tables, meshes and notebook
    assert "## fig02: Willmore energy" in body and "![fig02_willmore](fig02_willmore.png)" in body
    assert "[fig02_willmore.ipynb](fig02_willmore.ipynb)" in body
    assert "Findings" in body and "W, plain averaging" in body
    assert "## sec54_tessellation: Tessellations" in body and "| W, flipped" in body
    assert "[sec54_tessellation.ipynb]" not in body
    assert "| icosphere(1) | 80 |" in body
    assert "total notebook run time 42 s" in head and "*reproduced*" in head


def test_the_executed_copy_is_kept_beside_the_figures(repo, capsys):
    source = write_notebook(repo / "notebooks" / "fig03_ok.ipynb", "print(6 * 7)")
    assert figures.main([]) == 0
    executed = nbformat.read(repo / "out" / "fig03_ok.ipynb", as_version=4)
    assert executed.cells[1].outputs[0]["text"] == "42\n"
    assert "execution" not in executed.cells[1].metadata      # no timestamps
    assert (repo / "notebooks" / "fig03_ok.ipynb").read_bytes() == source


def test_runs_only_from_a_checkout(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert figures.main([]) == 2
    assert "no notebooks directory" in capsys.readouterr().err


def test_fast_run_never_writes_the_committed_figures(repo, monkeypatch, capsys):
    """Without DIRAC_FIGURES_DIR a fast run writes into a temporary directory,
    not into figures/ beside the notebooks, and says where."""
    monkeypatch.delenv("DIRAC_FIGURES_DIR")
    write_notebook(repo / "notebooks" / "fig03_ok.ipynb", RECORD)
    assert figures.main(["--fast"]) == 0
    assert not (repo / "figures").exists()
    first = capsys.readouterr().out.splitlines()[0]
    scratch = first.split("writing into ")[1]
    assert "dirac-figures-fast-" in scratch
    assert json.loads((pathlib.Path(scratch) / "fig03_ok.json").read_text())["fast"] == "1"


def _children():
    """Command lines of this process's child processes (Linux /proc)."""
    out = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) == os.getpid():
                out.append((stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode())
        except (OSError, IndexError, ValueError):
            continue
    return out


@pytest.mark.skipif(not pathlib.Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_notebook_run_shuts_its_kernel_down(tmp_path, capfd):
    """The kernel runs over Unix sockets (no 'not encrypted' warning of TCP)
    and is shut down after the run, pass or fail."""
    good = tmp_path / "good.ipynb"
    write_notebook(good, "print(6 * 7)")
    figures.run_notebook(good, dict(os.environ))
    bad = tmp_path / "bad.ipynb"
    write_notebook(bad, "raise RuntimeError('boom')")
    with pytest.raises(Exception, match="boom"):
        figures.run_notebook(bad, dict(os.environ))
    assert not [c for c in _children() if "ipykernel" in c]
    assert "without encryption" not in capfd.readouterr().err


def test_a_notebook_run_leaves_no_client_behind(tmp_path):
    """Pass or fail, the kernel client's channels are closed: no zmq socket
    stays open (each retried the dead kernel every 0.1 s) and no heartbeat
    thread stays running (one of each per notebook before)."""
    import gc
    import threading

    import zmq
    good, bad = tmp_path / "good.ipynb", tmp_path / "bad.ipynb"
    write_notebook(good, "print(6 * 7)")
    write_notebook(bad, "raise RuntimeError('boom')")
    figures.run_notebook(good, dict(os.environ))      # the runner thread of nbclient starts
    threads = threading.active_count()
    figures.run_notebook(good, dict(os.environ))
    with pytest.raises(Exception, match="boom"):
        figures.run_notebook(bad, dict(os.environ))
    gc.collect()
    assert not [o for o in gc.get_objects() if isinstance(o, zmq.Socket) and not o.closed]
    assert threading.active_count() <= threads
