"""Paper-vs-ours tables for the figure notebooks (NOTEBOOKS.md).

Every figure notebook collects its claims in a :class:`Report`: one row per
quantity the paper prints or asserts, with the paper's value, ours, the
tolerance we accept and whether the claim holds. The report prints as a
table ``quantity | paper | ours | tolerance | holds``, is saved as
``figNN_<what>.json`` beside the figure, and ``assert_all`` turns every
asserted row into an assertion::

    rep = report.Report("fig02_willmore", "Willmore energy of nets")
    rep.mesh("bunny", bunny)                      # its quality, in the JSON
    rep.add("W (icosphere 3)", paper=12.59, ours=w, tolerance=0.05)
    rep.add("W invariant under inversion", paper="293.53 vs 293.54",
            ours=f"{w0:.2f} vs {w1:.2f}", tolerance="relative change < 1e-4",
            holds=abs(w1 - w0) < 1e-4 * w0)
    print(rep.table())
    rep.save(report.figures_dir())
    rep.assert_all()

Three kinds of rows, and the strict status they give (NOTEBOOKS.md):

* :meth:`Report.add`, a claim compared with a tolerance. A claim we cannot
  reproduce stays in the table with ``asserted=False``: shown, compared,
  failing, not asserted.
* :meth:`Report.not_comparable`, a paper number that cannot be compared
  (its mesh is unknown, its definition ambiguous), with the reason.
* :meth:`Report.info`, context that is no claim (a setting, an
  observation of ours); it never carries a paper number.

The status is computed, not typed: "reproduced" only if every claim (every
compared row and every not-comparable one) is compared and holds,
"partly" if some do, "not reproduced" if none does.

:func:`fast` and :func:`figures_dir` read the environment variables of the
notebook runner (:mod:`dirac.repro.figures`): ``DIRAC_FAST`` selects the small
setting, ``DIRAC_FIGURES_DIR`` the output directory.
"""

import json
import math
import numbers
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..checks import check_int, check_mesh
from ..io import atomic_write
from ..metrics import mesh_quality
from .environment import environment

__all__ = ["Row", "Report", "fast", "figures_dir"]

DIGITS = 6
"""Significant digits of the floats written to JSON and shown in tables."""


def fast():
    """True if ``DIRAC_FAST`` is set to anything but ``""`` or ``"0"``.

    The notebooks' small setting (``make test``, ``python -m dirac.repro
    --fast``); unset, they run at the paper's resolution.
    """
    return os.environ.get("DIRAC_FAST", "").strip() not in ("", "0")


def figures_dir(default="../figures"):
    """The directory the notebooks write their PNG and JSON into, created.

    ``DIRAC_FIGURES_DIR`` if set and non-empty, else ``default`` (relative
    to the working directory: the notebooks run in ``notebooks/``, so the
    default is the checkout's ``figures/``).

    Returns
    -------
    pathlib.Path
    """
    path = Path(os.environ.get("DIRAC_FIGURES_DIR") or default)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _value(x, name, digits=DIGITS):
    """A JSON-able scalar: None, str, bool, int, or float (rounded)."""
    if x is None or isinstance(x, (str, bool)):
        return x
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, numbers.Integral):
        return int(x)
    if isinstance(x, numbers.Real):
        x = float(x)
        if not math.isfinite(x):
            return str(x)                  # "nan", "inf": JSON has no such numbers
        return float(f"{x:.{digits}g}")
    raise TypeError(f"{name} must be a number, a string or None, got {type(x).__name__}")


def _number(x):
    """x as a float if it is a real number (not a bool), else None."""
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = x.item()
    if isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)):
        return float(x)
    return None


def _show(x):
    """A table cell: numbers to DIGITS digits, pipes escaped for Markdown."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.{DIGITS}g}"                  # already rounded to the report's digits
    return str(x).replace("|", "\\|")


@dataclass(frozen=True)
class Row:
    """One row of a report: see :meth:`Report.add` for the fields.

    ``check`` says whether the row is a claim compared with a tolerance,
    ``asserted`` whether :meth:`Report.assert_all` asserts it; a
    not-comparable row has ``check=False`` and a note that starts with
    "not comparable:", an informational one ``check=False`` and no paper
    value. ``holds`` is None where nothing was compared.
    """

    quantity: str
    paper: object
    ours: object
    tolerance: object
    holds: bool | None
    note: str = ""
    check: bool = True
    asserted: bool = True

    @property
    def comparable(self):
        return not self.note.startswith(NOT_COMPARABLE)

    @property
    def is_claim(self):
        """Compared with a tolerance, or a paper number that could not be."""
        return self.check or not self.comparable

    def reason(self):
        """Why the claim is not reproduced, in words ("" if it holds)."""
        if not self.comparable:
            return f"{self.quantity}: {self.note}"
        if self.holds is None:
            return f"{self.quantity}: not computed"
        if not self.holds:
            paper = "" if self.paper in (None, "") else f", paper {_show(self.paper)}"
            return f"{self.quantity}: ours {_show(self.ours)}{paper}"
        return ""


NOT_COMPARABLE = "not comparable: "


class Report:
    """The "paper vs ours" table of one figure.

    Parameters
    ----------
    figure : str
        File stem of the figure, ``"figNN_<what>"`` (``"sec54_tessellation"``).
    title : str, optional
        What the figure shows, one line.
    parameters : dict, optional
        The setting the numbers were computed in (resolutions, k, seeds),
        saved with them; JSON-able values.
    digits : int
        Significant digits kept of every float (default ``DIGITS``): fewer
        for numbers derived from eigenvectors, whose last digits depend on
        the BLAS threading.
    """

    def __init__(self, figure, title="", parameters=None, digits=DIGITS):
        if not isinstance(figure, str) or not figure or "/" in figure:
            raise ValueError(f"figure must be a file stem such as 'fig02_willmore', "
                             f"got {figure!r}")
        self.figure = figure
        self.title = title
        self.parameters = dict(parameters or {})
        self.digits = check_int("digits", digits, 1, 17)
        self.rows = []
        self.meshes = {}
        self.environment = None         # the environment of a loaded file
        self.saved_fast = None          # the "fast" flag of a loaded file

    def add(self, quantity, paper, ours, tolerance=None, holds=None, note="", asserted=True,
            floor=None):
        """Add a claim compared with a tolerance, and return its row.

        Parameters
        ----------
        quantity : str
            What is compared, with units where they matter.
        paper : float or str or None
            The paper's number; a string for a claim that is not one number
            (``"< 1e-8"``, ``"identical"``), None for a claim of ours that
            the paper does not state (a check of the method).
        ours : float or str or None
            Our number; None if it could not be computed (the row then
            neither holds nor fails: ``holds`` is None, and the claim does
            not count as reproduced).
        tolerance : float or str or None
            Absolute tolerance on ``|ours - paper|``, or a description of the
            criterion when ``holds`` is given. Say in ``note`` where it comes
            from (a convergence order, a noise level, the paper's digits).
        holds : bool, optional
            Whether the claim holds. When not given it is computed as
            ``|ours - paper| <= tolerance``, which needs all three to be
            numbers (a ValueError says so otherwise); NaN never holds.
            Non-finite numbers are stored as the strings "nan", "inf".
        note : str
            Which mesh, which setting, where the tolerance comes from, why a
            claim is not reproduced.
        asserted : bool
            False for a claim shown and compared but known not to hold;
            :meth:`assert_all` skips it (it still lowers the status).
        floor : float, optional
            A number ``ours`` of magnitude below floor is stored as the
            string ``"< floor"`` (``holds`` is still computed from the exact
            value): round-off (1e-13) is not reproducible across machines,
            its bound is.

        Returns
        -------
        Row
        """
        self._check_quantity(quantity)
        raw = [_number(x) for x in (paper, ours, tolerance)]
        paper, ours = self._value(paper, "paper"), self._value(ours, "ours", floor)
        tolerance = self._value(tolerance, "tolerance")
        if holds is None and ours is not None:
            if any(x is None for x in raw):
                raise ValueError(
                    f"row {quantity!r}: pass holds=True/False explicitly unless paper, "
                    f"ours and tolerance are all numbers (got {paper!r}, {ours!r}, "
                    f"{tolerance!r})")
            p, o, t = raw
            holds = bool(abs(o - p) <= t)           # False for NaN
        elif holds is not None:
            if not isinstance(holds, (bool, np.bool_)):
                raise TypeError(f"holds must be a bool or None, got {type(holds).__name__}")
            holds = bool(holds)
        if note.startswith(NOT_COMPARABLE):
            raise ValueError("a compared row's note cannot start with 'not comparable:'; "
                             "use Report.not_comparable")
        row = Row(quantity, paper, ours, tolerance, holds, str(note), True, bool(asserted))
        self.rows.append(row)
        return row

    def not_comparable(self, quantity, paper, ours, reason, floor=None):
        """Add a paper number that cannot be compared with ours, and why.

        It caps the figure's status at "partly" and is never asserted.

        Parameters
        ----------
        quantity : str
        paper : float or str
            The paper's number or claim.
        ours : float or str or None
            Our nearest number, shown for the reader.
        reason : str
            Why no comparison is possible (the paper's mesh is unknown, its
            definition is ambiguous, ...).
        floor : float, optional
            As in :meth:`add`.

        Returns
        -------
        Row
        """
        self._check_quantity(quantity)
        if paper in (None, ""):
            raise ValueError(f"row {quantity!r}: a not-comparable row carries the paper's "
                             "number or claim")
        if not isinstance(reason, str) or not reason.strip():
            raise ValueError(f"row {quantity!r}: say why it cannot be compared")
        row = Row(quantity, self._value(paper, "paper"), self._value(ours, "ours", floor),
                  None, None, NOT_COMPARABLE + reason.strip(), False, False)
        self.rows.append(row)
        return row

    def info(self, quantity, ours, note="", floor=None):
        """Add context that is no claim (a setting, an observation of ours):
        shown with holds "info", never asserted, not counted in the status,
        and never carrying a paper number. ``floor`` as in :meth:`add`.

        Returns
        -------
        Row
        """
        self._check_quantity(quantity)
        row = Row(quantity, None, self._value(ours, "ours", floor), None, None, str(note),
                  False, False)
        self.rows.append(row)
        return row

    def mesh(self, name, mesh):
        """Record an input mesh's quality (:func:`dirac.metrics.mesh_quality`)
        under ``"meshes"`` in the JSON, and return it.

        Returns
        -------
        dict
        """
        check_mesh(mesh)
        quality = mesh_quality(mesh)
        self.meshes[str(name)] = {k: self._value(v, k) for k, v in quality.items()}
        return self.meshes[str(name)]

    @staticmethod
    def _check_quantity(quantity):
        if not isinstance(quantity, str) or not quantity:
            raise ValueError(f"quantity must be a non-empty string, got {quantity!r}")

    def _value(self, x, name, floor=None):
        number = _number(x)
        if floor is not None and number is not None and abs(number) < floor:
            return f"< {floor:g}"
        return _value(x, name, self.digits)

    def tally(self):
        """(held, total): the claims that hold, and all claims (compared
        rows and not-comparable ones)."""
        claims = [r for r in self.rows if r.is_claim]
        return sum(r.check and r.holds is True for r in claims), len(claims)

    @property
    def status(self):
        """``"reproduced"`` (every claim compared and holding), ``"partly"``
        (some do), ``"not reproduced"`` (none does) or ``"not computed"`` (no
        claim)."""
        held, total = self.tally()
        if not total:
            return "not computed"
        if held == total:
            return "reproduced"
        return "partly" if held else "not reproduced"

    def reasons(self):
        """Why the status is not "reproduced", one phrase per claim (list of str)."""
        return [r.reason() for r in self.rows if r.is_claim and r.reason()]

    def failures(self):
        """The asserted rows that do not hold (list of Row)."""
        return [r for r in self.rows if r.asserted and r.holds is False]

    def table(self, title=True):
        """The rows as a Markdown table "quantity | paper | ours | tolerance |
        holds | note", columns padded for plain-text reading (str), after a
        line with the figure, its title and status unless ``title=False``."""
        head = ["quantity", "paper", "ours", "tolerance", "holds", "note"]
        body = []
        for r in self.rows:
            if not r.comparable:
                holds = "not comparable"
            elif r.holds is None:
                holds = "n/a" if r.check else "info"
            else:
                holds = _show(r.holds) + ("" if r.asserted else " (not asserted)")
            body.append([_show(r.quantity), _show(r.paper), _show(r.ours),
                         _show(r.tolerance), holds, _show(r.note)])
        width = [max(len(line[i]) for line in [head] + body) for i in range(len(head))]
        fmt = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, width)) + " |"  # noqa: E731
        lines = [fmt(head), "|" + "|".join("-" * (w + 2) for w in width) + "|"]
        lines += [fmt(line) for line in body]
        if not title:
            return "\n".join(lines)
        heading = f"{self.figure}: {self.title}" if self.title else self.figure
        return f"{heading} ({self.status})\n\n" + "\n".join(lines)

    def __str__(self):
        return self.table()

    def to_dict(self):
        """The JSON content (dict): figure, title, fast, status, claims held
        and total, parameters, the input meshes' quality, the environment
        (:func:`dirac.repro.environment.environment`), rows."""
        held, total = self.tally()
        return {"figure": self.figure, "title": self.title, "fast": fast(),
                "status": self.status, "claims": {"held": held, "total": total},
                "environment": environment(),
                "parameters": {k: _json_ready(v, self.digits) for k, v in self.parameters.items()},
                "meshes": self.meshes,
                "rows": [asdict(r) for r in self.rows]}

    def save(self, directory=None):
        """Write ``<figure>.json`` into ``directory`` (default
        :func:`figures_dir`): sorted keys, floats rounded to ``DIGITS``
        significant digits, so two runs give the same bytes.

        Returns
        -------
        pathlib.Path
        """
        directory = figures_dir() if directory is None else Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"{self.figure}.json"
        with atomic_write(path) as file:
            file.write(json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n")
        return path

    @classmethod
    def load(cls, path):
        """Read a report written by :meth:`save` (e.g. to tabulate it).

        The ``fast`` flag of the file is in ``report.saved_fast``.
        """
        data = json.loads(Path(path).read_text())
        rep = cls(data["figure"], data.get("title", ""), data.get("parameters"))
        rep.rows = [Row(**row) for row in data["rows"]]
        rep.meshes = data.get("meshes", {})
        rep.environment = data.get("environment")
        rep.saved_fast = data.get("fast")
        return rep

    def assert_all(self):
        """Raise AssertionError listing every asserted row that does not hold."""
        bad = self.failures()
        if bad:
            lines = [f"  {r.quantity}: paper {_show(r.paper)}, ours {_show(r.ours)}, "
                     f"tolerance {_show(r.tolerance)}" + (f" ({r.note})" if r.note else "")
                     for r in bad]
            raise AssertionError(f"{self.figure}: {len(bad)} of {len(self.rows)} claims "
                                 "do not hold:\n" + "\n".join(lines))


def _json_ready(x, digits=DIGITS):
    if isinstance(x, dict):
        return {str(k): _json_ready(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)) or (isinstance(x, np.ndarray) and x.ndim > 0):
        return [_json_ready(v, digits) for v in x]
    return _value(x, "a parameter", digits)
