"""Arithmetic expressions in x, y, z, parsed and never executed.

The command line (``dirac paint --rho``) lets users prescribe a curvature as
a formula of the face centroids, such as ``"10*x*y*z"``, or as a file;
:func:`evaluate_expression` turns such a string into numbers without
``eval``, :func:`face_rho` into the integrated rho of a mesh.
"""

import ast
import math
import operator as _op
from pathlib import Path

import numpy as np

from .curvature import integrate_density

__all__ = ["evaluate_expression", "face_rho", "FUNCTIONS"]

_BINARY = {ast.Add: _op.add, ast.Sub: _op.sub, ast.Mult: _op.mul, ast.Div: _op.truediv,
           ast.Pow: _op.pow, ast.Mod: _op.mod}
_UNARY = {ast.UAdd: _op.pos, ast.USub: _op.neg}
FUNCTIONS = {name: getattr(np, name) for name in
             ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "sinh", "cosh",
              "tanh", "exp", "log", "sqrt", "abs", "sign", "floor", "ceil")}
FUNCTIONS.update(asin=np.arcsin, acos=np.arccos, atan=np.arctan, atan2=np.arctan2,
                 minimum=np.minimum, maximum=np.maximum, min=np.minimum, max=np.maximum)
_CONSTANTS = {"pi": math.pi, "e": math.e}
_MAX_LENGTH = 1000


def evaluate_expression(text, x, y, z):
    """Evaluate an arithmetic expression in x, y, z without ``eval``.

    The expression is parsed with :mod:`ast` and interpreted node by node;
    only numbers, the names x, y, z, pi, e, the operators ``+ - * / ** %``
    (and unary ``-``, ``+``) and the functions sin, cos, tan, arcsin (asin),
    arccos (acos), arctan (atan), atan2, sinh, cosh, tanh, exp, log, sqrt,
    abs, sign, floor, ceil, min, max are allowed. Numbers are float64, so
    huge powers overflow to inf instead of running for ever.

    Parameters
    ----------
    text : str
        E.g. ``"y"``, ``"x*y*z"``, ``"exp(-(x**2 + y**2) / 0.1)"``.
    x, y, z : (m,) float arrays

    Returns
    -------
    (m,) float array

    Raises
    ------
    ValueError
        For a syntax error or anything outside the allowed subset (names,
        attributes, keyword arguments, subscripts, comprehensions, ...).
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError("the expression is empty")
    if len(text) > _MAX_LENGTH:
        raise ValueError(f"the expression is longer than {_MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as err:
        raise ValueError(f"cannot parse the expression {text!r}: {err.msg}") from None
    names = {"x": np.asarray(x, float), "y": np.asarray(y, float), "z": np.asarray(z, float)}
    allowed = "numbers, x, y, z, pi, e, + - * / ** %, and " + ", ".join(sorted(FUNCTIONS))

    def bad(what):
        return ValueError(f"{what} is not allowed in the expression {text!r} "
                          f"(allowed: {allowed})")

    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise bad(f"the constant {node.value!r}")
            return np.float64(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in _CONSTANTS:
                return np.float64(_CONSTANTS[node.id])
            raise bad(f"the name {node.id!r}")
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](walk(node.operand))
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                name = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise bad(f"calling {name!r}")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise bad("keyword or starred arguments")
            func = FUNCTIONS[node.func.id]
            try:
                return func(*[walk(a) for a in node.args])
            except TypeError:
                raise ValueError(f"wrong number of arguments to {node.func.id} in "
                                 f"{text!r}") from None
        raise bad(f"{type(node).__name__} ({ast.unparse(node)!r})")

    with np.errstate(all="ignore"):
        value = walk(tree)
    return np.broadcast_to(np.asarray(value, dtype=float), names["x"].shape).copy()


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
