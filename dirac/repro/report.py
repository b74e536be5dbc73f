"""Paper-vs-ours tables for the figure notebooks (NOTEBOOKS.md).

Every figure notebook collects its claims in a :class:`Report`: one row per
quantity the paper prints or asserts, with the paper's value, ours, the
tolerance we accept and whether the claim holds. The report prints as a
table ``quantity | paper | ours | tolerance | holds``, is saved as
``figNN_<what>.json`` beside the figure, and ``assert_all`` turns every
checked row into an assertion::

    rep = report.Report("fig02_willmore", "Willmore energy of nets")
    rep.add("W (icosphere 3)", paper=12.59, ours=w, tolerance=0.05)
    rep.add("W invariant under inversion", paper="293.53 vs 293.54",
            ours=f"{w0:.2f} vs {w1:.2f}", holds=abs(w1 - w0) < 1e-2 * w0)
    print(rep.table())
    rep.save(report.figures_dir())
    rep.assert_all()

A claim we cannot reproduce stays in the table with ``check=False``: it is
shown (and makes the status "partly"), but not asserted. Context that is no
claim (a setting, an observation) goes in with :meth:`Report.info`.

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

from ..checks import check_int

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

    ``holds`` is None for a row not computed or for context
    (:meth:`Report.info`, which also has ``check=False``).
    """

    quantity: str
    paper: object
    ours: object
    tolerance: object
    holds: bool | None
    note: str = ""
    check: bool = True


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
        self.saved_fast = None          # the "fast" flag of a loaded file

    def add(self, quantity, paper, ours, tolerance=None, holds=None, note="", check=True,
            floor=None):
        """Add a row and return it.

        Parameters
        ----------
        quantity : str
            What is compared, with units where they matter.
        paper : float or str or None
            The paper's number; a string for a claim that is not one number
            (``"< 1e-8"``, ``"identical"``), None if the paper gives none.
        ours : float or str or None
            Our number; None if it could not be computed (the row then
            neither holds nor fails: ``holds`` is None).
        tolerance : float or str or None
            Absolute tolerance on ``|ours - paper|``, or a description of the
            criterion when ``holds`` is given.
        holds : bool, optional
            Whether the claim holds. When not given it is computed as
            ``|ours - paper| <= tolerance``, which needs all three to be
            numbers (a ValueError says so otherwise); NaN never holds.
            Non-finite numbers are stored as the strings "nan", "inf".
        note : str
            Which mesh, which setting, why a claim is not reproduced.
        check : bool
            False for a claim shown but known not to hold (or not asserted);
            :meth:`assert_all` skips it.
        floor : float, optional
            A number ``ours`` of magnitude below floor is stored as the
            string ``"< floor"`` (``holds`` is still computed from the exact
            value): round-off (1e-13) is not reproducible across machines,
            its bound is.

        Returns
        -------
        Row
        """
        if not isinstance(quantity, str) or not quantity:
            raise ValueError(f"quantity must be a non-empty string, got {quantity!r}")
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
        row = Row(quantity, paper, ours, tolerance, holds, str(note), bool(check))
        self.rows.append(row)
        return row

    def _value(self, x, name, floor=None):
        number = _number(x)
        if floor is not None and number is not None and abs(number) < floor:
            return f"< {floor:g}"
        return _value(x, name, self.digits)

    def info(self, quantity, paper, ours, note="", floor=None):
        """Add a row that is context, not a claim (a setting, a value the
        paper prints for another mesh, an observation of ours): shown with
        holds "info", never asserted, not counted in the status. ``floor``
        as in :meth:`add`.

        Returns
        -------
        Row
        """
        if not isinstance(quantity, str) or not quantity:
            raise ValueError(f"quantity must be a non-empty string, got {quantity!r}")
        row = Row(quantity, self._value(paper, "paper"), self._value(ours, "ours", floor),
                  None, None, str(note), False)
        self.rows.append(row)
        return row

    @property
    def status(self):
        """``"reproduced"`` (every computed row holds), ``"partly"`` (some
        do), ``"not reproduced"`` (none does) or ``"not computed"`` (no
        computed row)."""
        done = [r.holds for r in self.rows if r.holds is not None]
        if not done:
            return "not computed"
        if all(done):
            return "reproduced"
        return "partly" if any(done) else "not reproduced"

    def failures(self):
        """The checked rows that do not hold (list of Row)."""
        return [r for r in self.rows if r.check and r.holds is False]

    def table(self, title=True):
        """The rows as a Markdown table "quantity | paper | ours | tolerance |
        holds | note", columns padded for plain-text reading (str), after a
        line with the figure, its title and status unless ``title=False``."""
        head = ["quantity", "paper", "ours", "tolerance", "holds", "note"]
        body = []
        for r in self.rows:
            if r.holds is None:
                holds = "n/a" if r.check else "info"
            else:
                holds = _show(r.holds) + ("" if r.check else " (not asserted)")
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
        """The JSON content (dict): figure, title, fast, status, parameters, rows."""
        return {"figure": self.figure, "title": self.title, "fast": fast(),
                "status": self.status,
                "parameters": {k: _json_ready(v, self.digits) for k, v in self.parameters.items()},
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
        path.write_text(json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n")
        return path

    @classmethod
    def load(cls, path):
        """Read a report written by :meth:`save` (e.g. to tabulate it).

        The ``fast`` flag of the file is in ``report.saved_fast``.
        """
        data = json.loads(Path(path).read_text())
        rep = cls(data["figure"], data.get("title", ""), data.get("parameters"))
        rep.rows = [Row(**row) for row in data["rows"]]
        rep.saved_fast = data.get("fast")
        return rep

    def assert_all(self):
        """Raise AssertionError listing every checked row that does not hold."""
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
