"""The ``dirac`` command line (dirac/cli.py): every command on ``spot`` and on
a mesh file, help texts, and a one-line message with exit status 2 for bad
input. Commands run in-process through ``main(argv)``; one subprocess checks
``python -m dirac``."""

import os
import subprocess
import sys
from pathlib import Path

import igl
import numpy as np
import pytest

import dirac
from dirac import shapes
from dirac.cli import face_rho, main
from dirac.expressions import evaluate_expression
from dirac.io import read_validated, save_mesh

COMMANDS = ["info", "spectrum", "immersion", "fair", "transfer", "paint", "figures"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad_input(code, err, *words):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], lines[0]


@pytest.fixture(scope="module")
def ico_file(tmp_path_factory):
    """A level-2 icosphere written as OBJ (a mesh given by path)."""
    path = tmp_path_factory.mktemp("meshes") / "ico2.obj"
    m = shapes.icosphere(2)
    igl.write_triangle_mesh(str(path), m.vertices, np.asarray(m.faces, dtype=np.int64))
    return path


@pytest.fixture(scope="module")
def ico_copy_file(ico_file):
    """The same icosphere squashed, for transfer (same faces)."""
    m = dirac.load_mesh(ico_file)
    path = ico_file.parent / "ellipsoid.obj"
    save_mesh(m.with_vertices(m.vertices * [1.0, 1.0, 0.6]), path)
    return path


# ----------------------------------------------------------------------
# help
def test_help_lists_every_command(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0
    for name in COMMANDS:
        assert name in out
    text = " ".join(out.split())
    assert "registry name" in text and "exit status" in text


@pytest.mark.parametrize("command", COMMANDS)
def test_each_command_has_help(capsys, command):
    code, out, _ = run(capsys, command, "--help")
    assert code == 0
    assert out.startswith(f"usage: dirac {command}")
    assert len(out.splitlines()) > 5


def test_python_m_dirac_help():
    env = dict(os.environ, PYTHONPATH=str(Path(dirac.__file__).parents[1]))
    proc = subprocess.run([sys.executable, "-m", "dirac", "--help"], capture_output=True,
                          text=True, env=env, timeout=120)
    assert proc.returncode == 0 and "usage: dirac" in proc.stdout and not proc.stderr


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and dirac.__version__ in out


# ----------------------------------------------------------------------
# commands
def test_info_spot(capsys):
    code, out, _ = run(capsys, "info", "spot")
    assert code == 0
    fields = dict(line.split(None, 1) for line in out.splitlines() if line.strip()
                  and not line.startswith(("Euler", "boundary", "total", "Willmore", "net")))
    assert fields["vertices"] == "2930" and fields["faces"].startswith("5856 (5856 triangles")
    assert "genus            0" in out and "Euler char.      2" in out
    assert "Willmore energy  151.56" in out and "valid            yes" in out


def test_info_by_path(capsys, ico_file):
    code, out, _ = run(capsys, "info", ico_file)
    assert code == 0 and "vertices         162" in out and "320 triangles" in out


def test_info_polygon_obj(capsys, tmp_path):
    path = tmp_path / "quads.obj"
    save_mesh(shapes.uv_sphere(6, 12, quads=True), path)
    code, out, _ = run(capsys, "info", path)
    assert code == 0 and "quads" in out and "genus            0" in out


def test_info_invalid_mesh_exits_1_and_says_why(capsys):
    code, out, _ = run(capsys, "info", "camel_gallop_01")
    assert code == 1
    assert "valid            no: non-manifold edges" in out and "dirac.repair" in out


def test_info_repair(capsys):
    code, out, _ = run(capsys, "info", "camel_gallop_01", "--repair")
    assert code == 0 and "valid            yes" in out


def test_spectrum_spot(capsys, tmp_path):
    csv, phi, png = tmp_path / "s.csv", tmp_path / "phi.csv", tmp_path / "s.png"
    code, out, _ = run(capsys, "spectrum", "spot", "-k", 2, "--csv", csv,
                       "--phi-csv", phi, "--plot", png, "--quiet")
    assert code == 0
    printed = [float(line.split()[1]) for line in out.splitlines() if not line.startswith("#")]
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.allclose(table[:, 1], printed, rtol=1e-8) and table.shape == (2, 2)
    faces = np.loadtxt(phi, delimiter=",", skiprows=1)
    assert faces.shape == (5856, 6) and np.all(faces[:, 4:] >= 0)
    assert png.stat().st_size > 1000


def test_spectrum_by_path_is_the_sphere_spectrum(capsys, ico_file):
    code, out, _ = run(capsys, "spectrum", ico_file, "-k", 2, "--averaging", "covariant")
    values = [float(line.split()[1]) for line in out.splitlines() if not line.startswith("#")]
    assert code == 0 and np.allclose(np.abs(values), 1, atol=0.05)


def test_spectrum_chooses_face_method_on_open_mesh(capsys):
    code, out, err = run(capsys, "spectrum", "woody", "-k", 2, "--operator", "extrinsic")
    assert code == 0 and "method face" in out and "warning" not in err


def test_immersion(capsys, tmp_path, ico_file):
    for mesh in ("spot", ico_file):
        out_file, png = tmp_path / "imm.obj", tmp_path / "imm.png"
        code, out, _ = run(capsys, "immersion", mesh, "-o", out_file, "--png", png)
        assert code == 0 and "Willmore energy" in out
        result = dirac.load_mesh(out_file)
        assert result.n_faces == dirac.load_mesh(mesh).n_faces and png.is_file()


def test_fair_one_iteration(capsys, tmp_path, ico_file):
    for mesh in ("spot", ico_file):
        out_file = tmp_path / "fair.obj"
        code, out, _ = run(capsys, "fair", mesh, "--iterations", 1, "-o", out_file)
        assert code == 0
        energies = [float(line.split()[1]) for line in out.splitlines()[1:3]]
        assert energies[1] <= energies[0] + 1e-6
        assert dirac.load_mesh(out_file).n_vertices == dirac.load_mesh(mesh).n_vertices


def test_transfer(capsys, tmp_path, ico_file, ico_copy_file):
    out_file = tmp_path / "t.obj"
    code, out, _ = run(capsys, "transfer", "spot_sphere", "spot", "-o", out_file)
    assert code == 0 and "distance to the target" in out
    assert float(out.split()[-1]) < 0.2
    code, out, _ = run(capsys, "transfer", ico_file, ico_copy_file, "-o", out_file,
                       "--operator", "extrinsic")
    assert code == 0


def test_paint(capsys, tmp_path, ico_file):
    out_file, png = tmp_path / "p.obj", tmp_path / "p.png"
    code, out, _ = run(capsys, "paint", "spot_sphere", "--rho", "10*x*y*z",
                       "--operator", "extrinsic", "-o", out_file, "--png", png)
    assert code == 0 and png.is_file()
    assert dirac.load_mesh(out_file).n_faces == 5856
    # the unit sphere's own curvature keeps it round (intrinsic)
    code, _, _ = run(capsys, "paint", ico_file, "--rho", "1", "-o", out_file)
    painted = dirac.load_mesh(out_file)
    assert code == 0 and dirac.align(painted, dirac.load_mesh(ico_file))[1] < 1e-2


def test_paint_rho_from_file(capsys, tmp_path, ico_file):
    mesh = dirac.load_mesh(ico_file)
    rho = tmp_path / "rho.npy"
    np.save(rho, np.zeros(mesh.n_faces))
    out_file = tmp_path / "p.obj"
    code, _, _ = run(capsys, "paint", ico_file, "--rho", rho, "--operator", "extrinsic",
                     "-o", out_file)
    assert code == 0 and dirac.align(dirac.load_mesh(out_file), mesh)[1] < 1e-8
    np.save(rho, np.zeros(3))
    code, _, err = run(capsys, "paint", ico_file, "--rho", rho, "-o", out_file)
    assert_bad_input(code, err, "3 values", "320 faces")


def test_figures_delegates(capsys, monkeypatch):
    import dirac.repro.figures as figures
    seen = []
    monkeypatch.setattr(figures, "main", lambda argv: seen.append(argv) or 0)
    code, _, _ = run(capsys, "figures", "--fast", "--only", "fig07", "fig15")
    assert code == 0 and seen == [["--fast", "--only", "fig07", "fig15"]]


# ----------------------------------------------------------------------
# bad input: exit 2, one line, no traceback
@pytest.mark.parametrize("argv, words", [
    (["info", "spto"], ["unknown mesh 'spto'", "Did you mean 'spot'"]),
    (["info", "missing/mesh.obj"], ["no mesh file at missing/mesh.obj"]),
    (["spectrum", "spot", "-k", "0"], ["k must be an integer in [1,"]),
    (["spectrum", "spot", "-k", "many"], ["invalid int value: 'many'"]),
    (["spectrum", "spot", "--operator", "laplace"], ["invalid choice: 'laplace'"]),
    (["immersion", "spot", "-k", "0", "-o", "x.obj"], ["k must be an integer >= 1"]),
    (["fair", "spot", "--iterations", "0", "-o", "x.obj"], ["iterations must be"]),
    (["paint", "spot", "--rho", "x +", "-o", "x.obj"], ["cannot parse the expression"]),
    (["paint", "spot", "--rho", "__import__('os').system('true')", "-o", "x.obj"],
     ["not allowed", "__import__"]),
    (["paint", "spot", "--rho", "x.__class__", "-o", "x.obj"], ["not allowed"]),
    (["paint", "spot", "--rho", "w * 2", "-o", "x.obj"], ["the name 'w'"]),
    (["paint", "spot", "--rho", "log(x - 5)", "-o", "x.obj"], ["non-finite"]),
    (["paint", "spot", "--rho", "rho.npy", "-o", "x.obj"], ["no rho file"]),
    (["transfer", "spot", "bunny", "-o", "x.obj"], ["same faces"]),
    (["spectrum"], ["required"]),
    (["frobnicate"], ["invalid choice"]),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, words):
    code, _, err = run(capsys, *argv)
    assert_bad_input(code, err, *words)


def test_not_simply_connected_mesh_is_refused(capsys, tmp_path):
    torus = tmp_path / "torus.obj"
    save_mesh(shapes.torus(n_major=12, n_minor=6), torus)
    for command in (["immersion", torus, "-o", tmp_path / "x.obj"],
                    ["fair", torus, "-n", 1, "-o", tmp_path / "x.obj"]):
        code, _, err = run(capsys, *command)
        assert_bad_input(code, err, "not simply connected (genus 1")


def test_invalid_mesh_file_and_unwritable_output(capsys, tmp_path, ico_file):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 nan\nf 1 2 3\nf 1 3 4\n")
    code, _, err = run(capsys, "spectrum", bad, "-k", 1)
    assert_bad_input(code, err, "bad.obj", "non-finite")
    code, _, err = run(capsys, "immersion", ico_file, "-o", tmp_path / "no" / "x.obj")
    assert_bad_input(code, err, "no directory")
    code, _, err = run(capsys, "immersion", ico_file, "-o", tmp_path / "x.xyz")
    assert_bad_input(code, err, ".obj")


# ----------------------------------------------------------------------
# helpers
def test_expression_evaluation():
    x, y, z = np.array([0.0, 1.0]), np.array([2.0, 3.0]), np.array([-1.0, 0.5])
    assert np.allclose(evaluate_expression("x*y*z", x, y, z), x * y * z)
    assert np.allclose(evaluate_expression("-sqrt(abs(z)) + 2**x % 3", x, y, z),
                       -np.sqrt(abs(z)) + 2 ** x % 3)
    assert np.allclose(evaluate_expression("exp(-(x**2+y**2)/0.1) + pi", x, y, z),
                       np.exp(-(x ** 2 + y ** 2) / 0.1) + np.pi)
    assert np.allclose(evaluate_expression("2", x, y, z), [2.0, 2.0])
    assert np.all(np.isinf(evaluate_expression("10**10**10", x, y, z)))   # no hang
    for text in ["__import__('os')", "x.real", "[x]", "x if y else z", "lambda: 1",
                 "sin(x=1)", "open('f')", "'text'", "True", "x[0]", "(x, y)", "x < y"]:
        with pytest.raises(ValueError, match="not allowed"):
            evaluate_expression(text, x, y, z)
    for text in ["", "x +", "x" * 2000]:
        with pytest.raises(ValueError):
            evaluate_expression(text, x, y, z)


def test_face_rho_integrates_the_expression():
    m = shapes.icosphere(1)
    assert np.allclose(face_rho(m, "1"), m.face_areas)
    assert np.allclose(face_rho(m, "y"), m.face_centroids[:, 1] * m.face_areas)


def test_polygon_obj_round_trip(tmp_path):
    quads = shapes.uv_sphere(6, 12, quads=True)
    path = tmp_path / "quads.obj"
    save_mesh(quads, path)
    back = read_validated(path)
    assert not back.is_triangle_mesh
    assert np.allclose(back.vertices, quads.vertices)
    assert all(np.array_equal(a, b) for a, b in zip(back.faces, quads.faces))
    with pytest.raises(ValueError, match=".obj"):
        save_mesh(quads, tmp_path / "quads.off")
