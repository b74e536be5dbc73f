"""The package's import graph: no cycle, whichever module comes first."""

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import dirac

PACKAGE = Path(dirac.__file__).parent
MODULES = sorted(m.name for m in pkgutil.walk_packages(dirac.__path__, "dirac.")
                 if not m.name.endswith("__main__"))
# function-level imports of dirac modules allowed, with the reason
OPTIONAL = {("cli.py", "repro"): "the notebook runner needs the optional notebook extras"}


def _fresh(statement):
    return subprocess.Popen([sys.executable, "-c", statement], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_every_module_imports_first_in_a_fresh_interpreter():
    """``import dirac.X`` as the first statement works for every module X (a
    module-level import cycle fails for some starting module). Importing any
    submodule runs ``dirac/__init__.py`` first, so the modules it loads all
    start the same way, through ``import dirac``; the others (the command
    line, the harness, ...) are each started in an interpreter of their own."""
    out, err = _fresh("import sys, dirac; print(' '.join(sorted(sys.modules)))").communicate(
        timeout=120)
    assert not err.strip() or "Error" not in err, err
    loaded = set(out.split())
    rest = [name for name in MODULES if name not in loaded]
    assert "dirac.cli" in rest and "dirac.spectra" not in rest
    failed = {}
    for name, process in [(name, _fresh(f"import {name}")) for name in rest]:
        _, err = process.communicate(timeout=120)
        if process.returncode:
            failed[name] = err.strip().splitlines()[-1]
    assert not failed, failed


def _function_level_imports(path):
    """(module, line) of the imports of dirac modules inside functions."""
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for inner in ast.walk(node):
            if isinstance(inner, ast.ImportFrom) and (inner.level or
                                                       (inner.module or "").startswith("dirac")):
                found.append(((inner.module or "").lstrip("."), inner.lineno))
            elif isinstance(inner, ast.Import):
                found += [(a.name, inner.lineno) for a in inner.names if a.name.startswith("dirac")]
    return found


def test_no_function_level_imports_of_dirac_modules():
    offending = [f"{path.relative_to(PACKAGE)}:{line} imports {module}"
                 for path in sorted(PACKAGE.rglob("*.py"))
                 for module, line in _function_level_imports(path)
                 if (str(path.relative_to(PACKAGE)), module) not in OPTIONAL]
    assert not offending, offending


def test_the_scan_finds_function_level_imports(tmp_path):
    source = tmp_path / "x.py"
    source.write_text("import numpy\n\ndef f():\n    from .spectra import spectrum\n"
                      "    import dirac.mesh\n    import os\n")
    assert _function_level_imports(source) == [("spectra", 4), ("dirac.mesh", 5)]


def test_public_names_resolve_and_modules_are_not_shadowed():
    import types
    assert len(dirac.__all__) == len(set(dirac.__all__))
    for name in dirac.__all__:
        assert hasattr(dirac, name), name
    # a function imported into the package never hides a submodule of the same name
    for info in pkgutil.iter_modules(dirac.__path__):
        value = getattr(dirac, info.name, None)
        assert value is None or isinstance(value, types.ModuleType), info.name
