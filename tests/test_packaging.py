"""The set-up files: pyproject.toml is the one dependency list; notebooks carry no outputs."""

import json
import re
import sys
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def read_environment(text):
    """Conda specs and pip lines under ``dependencies:`` of an environment.yml.

    Parameters
    ----------
    text : str
        The file's text, in the block style of ``conda env export``.

    Returns
    -------
    conda, pip : list of str
        The list items, pip's sub-list separately.
    """
    conda, pip = [], []
    section, pip_indent = None, None
    for raw in text.splitlines():
        line = raw.split(" #")[0].rstrip()
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        indent = len(line) - len(line.lstrip())
        item = line.strip()
        if indent == 0:
            section, pip_indent = item.split(":")[0], None
        elif section != "dependencies" or not item.startswith("- "):
            continue
        elif pip_indent is not None and indent > pip_indent:
            pip.append(item[2:].strip())
        elif item == "- pip:":
            pip_indent = indent
        else:
            pip_indent = None
            conda.append(item[2:].strip())
    return conda, pip


def notebook_problems(nb):
    """What a notebook stored in git must not carry.

    Parameters
    ----------
    nb : dict
        A notebook as parsed from its JSON.

    Returns
    -------
    list of str
        One message per code cell with outputs or an execution count.
    """
    problems = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("outputs"):
            problems.append(f"cell {i} has outputs")
        if cell.get("execution_count") is not None:
            problems.append(f"cell {i} has execution count {cell['execution_count']}")
    return problems


def test_read_environment():
    text = ("name: x\nchannels:\n  - conda-forge\ndependencies:\n  - python>=3.10  # any\n"
            "  - pip\n  - pip:\n      - -e .[a,b]\n  - numpy\nvariables:\n  - notapackage\n")
    assert read_environment(text) == (["python>=3.10", "pip", "numpy"], ["-e .[a,b]"])


def test_environment_installs_only_through_pyproject():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    conda, pip = read_environment((ROOT / "environment.yml").read_text())
    # conda adds only what has no wheel on PyPI: scikit-sparse (CHOLMOD)
    assert sorted(re.split(r"[<>=!~ ]", spec)[0] for spec in conda) == [
        "pip", "python", "scikit-sparse"]
    assert len(pip) == 1
    match = re.fullmatch(r"-e \.\[([\w,-]+)\]", pip[0])
    assert match, f"pip should install only the project, got {pip[0]!r}"
    extras = match.group(1).split(",")
    assert set(extras) <= set(pyproject["project"]["optional-dependencies"])


def test_pyproject_declares_the_stack():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {re.split(r"[<>=!~; \[]", dep)[0] for dep in project["dependencies"]}
    assert names == {"numpy", "scipy", "libigl", "matplotlib", "pooch", "tqdm", "pymetis",
                     "threadpoolctl"}
    extras = project["optional-dependencies"]
    assert {"test", "notebooks", "fast"} <= set(extras)
    assert [re.split(r"[<>=!~; \[]", dep)[0] for dep in extras["fast"]] == ["scikit-sparse"]


def test_notebook_problems_finds_outputs():
    nb = {"cells": [
        {"cell_type": "markdown", "source": "# Fig. 1"},
        {"cell_type": "code", "source": "1", "outputs": [], "execution_count": None},
        {"cell_type": "code", "source": "1 + 1", "execution_count": 3,
         "outputs": [{"output_type": "execute_result", "data": {"text/plain": "2"}}]},
    ]}
    assert notebook_problems(nb) == ["cell 2 has outputs", "cell 2 has execution count 3"]


@pytest.mark.parametrize("path", sorted((ROOT / "notebooks").glob("*.ipynb")),
                         ids=lambda p: p.name)
def test_committed_notebooks_have_no_outputs(path):
    problems = notebook_problems(json.loads(path.read_text()))
    assert not problems, f"{path.name}: {'; '.join(problems)}; clear its outputs before committing"
