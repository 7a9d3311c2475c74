"""Evaluate a student's answer on test cases, turning every result into plain JSON numbers.

This module is the only part of coursecheck that runs next to the student's code in the
hardened grader, where it is copied into the sandbox as ``coursecheck/kernel.py`` beside a
``coursecheck/__init__.py`` whose ``check`` only says the answer was taken
(:data:`coursecheck.grading.KERNEL_INIT`) and the grader's wire format
``autograder/protocol.py``. It therefore imports numpy, sympy, the standard library and that
protocol module only, never the reference library, and it never sees an expected answer: it
only calls and converts (with ``protocol.encode_value``, the same validation the grader
applies to what comes back).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import warnings

import numpy as np
import sympy

from autograder.protocol import (
    EXPR_NODES,
    MAX_EXPR_DEPTH,
    MAX_EXPR_NODES,
    MAX_MESSAGE,
    MAX_NUMBERS,
    SYMBOL_NAME,
    Rejected,
    encode_value,
)

__all__ = ["evaluate", "encode_expr", "to_floats", "Rejected"]

#: Largest number of entries accepted in one returned value (the protocol's one limit).
MAX_ENTRIES = MAX_NUMBERS

#: Convert a returned value strictly to finite floats: the protocol's encoder, the one
#: validation of output on both sides of the jail.
to_floats = encode_value


def _short(text: str, limit: int = MAX_MESSAGE) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value) -> str:
    t = type(value)
    module = getattr(t, "__module__", "")
    return t.__name__ if module in ("builtins", "") else f"{module}.{t.__name__}"


def _sympy_scalar(expr, where: str) -> float:
    expr = sympy.sympify(expr)
    left = sorted(s.name for s in expr.free_symbols)
    if left:
        raise Rejected(f"{where}: the expression still contains the symbol(s) {', '.join(left)}")
    num = expr.evalf(30)
    if num.is_finite is False or num is sympy.nan:
        raise Rejected(f"{where}: the expression is not finite ({num})")
    try:
        value = float(num)
    except TypeError:
        if num.has(sympy.I) or (num.is_real is False and num.is_finite):
            raise Rejected(
                f"{where}: the expression has a complex value {_short(num, 60)}") from None
        raise Rejected(f"{where}: the expression does not evaluate to a number "
                       f"({_short(num, 80)})") from None
    if not math.isfinite(value):
        raise Rejected(f"{where}: the expression is not finite ({num})")
    return value


def _evaluate_sympy(answer, subs: dict):
    if isinstance(answer, sympy.MatrixBase | sympy.Basic):
        mapping = {s: subs[s.name] for s in answer.free_symbols if s.name in subs}
        value = answer.subs(mapping)
        if isinstance(value, sympy.MatrixBase):
            rows = [[_sympy_scalar(value[i, j], f"entry ({i}, {j})") for j in range(value.cols)]
                    for i in range(value.rows)]
            if value.cols == 1:
                return [r[0] for r in rows]
            return rows
        return _sympy_scalar(value, "value")
    if callable(answer):
        raise Rejected("expected a sympy expression or matrix, got a function")
    if isinstance(answer, np.ndarray) and answer.dtype.kind == "O":
        raise Rejected("expected a sympy Matrix, got a numpy array of objects; "
                       "use sympy.Matrix(...) instead")
    return to_floats(answer)


#: sympy's functions that a tree may name, by their sympy class.
_FUNCTIONS = {sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.exp: "exp",
              sympy.log: "log", sympy.Abs: "Abs"}


def _encode_node(expr, depth: int, budget: list):
    budget[0] -= 1
    if budget[0] < 0:
        raise Rejected(f"the expression has more than {MAX_EXPR_NODES} parts; simplify it")
    if depth > MAX_EXPR_DEPTH:
        raise Rejected(f"the expression is nested deeper than {MAX_EXPR_DEPTH}; simplify it")
    if not isinstance(expr, sympy.Basic):
        raise Rejected(f"the expression contains a {_type_name(expr)}, not a sympy object")
    if expr.is_Integer:
        return int(expr)
    if expr.is_Rational:
        return ["Rational", int(expr.p), int(expr.q)]
    if expr.is_Float:
        value = float(expr)
        if not math.isfinite(value):
            raise Rejected("the expression contains nan or infinity")
        return ["Float", value]
    if expr is sympy.pi:
        return ["pi"]
    if expr is sympy.E:
        return ["E"]
    if expr.is_Symbol and type(expr) is sympy.Symbol:
        if not SYMBOL_NAME.fullmatch(expr.name):
            raise Rejected(f"the symbol {_short(expr.name, 40)!r} has a name that is not a "
                           "plain identifier")
        return ["Symbol", expr.name]
    name = {sympy.Add: "Add", sympy.Mul: "Mul", sympy.Pow: "Pow"}.get(type(expr))
    name = name or _FUNCTIONS.get(type(expr))
    if name is None or name not in EXPR_NODES:
        raise Rejected(f"the expression uses {_short(type(expr).__name__, 40)}, which this part "
                       "does not accept (allowed: numbers, symbols, +, *, **, sin, cos, tan, exp, "
                       "log, Abs, pi, E)")
    return [name, *(_encode_node(a, depth + 1, budget) for a in expr.args)]


def encode_expr(answer):
    """Encode a sympy expression or Matrix as the protocol's symbolic tree.

    Parameters
    ----------
    answer : sympy expression or sympy Matrix
        The student's answer.

    Returns
    -------
    tree : int or list
        See :func:`autograder.protocol.check_expr` (a Matrix becomes ``["Matrix", rows, cols,
        entry, ...]``).

    Raises
    ------
    Rejected
        For anything that is not made of the protocol's nodes, or too large.

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> encode_expr(sympy.Matrix([x / 2, 3]))
    ['Matrix', 2, 1, ['Mul', ['Rational', 1, 2], ['Symbol', 'x']], 3]
    """
    budget = [MAX_EXPR_NODES]
    try:
        if isinstance(answer, sympy.MatrixBase):
            if not (0 < answer.rows <= 64 and 0 < answer.cols <= 64):
                raise Rejected(f"the Matrix has shape {answer.shape}; at most 64 x 64")
            return ["Matrix", answer.rows, answer.cols,
                    *(_encode_node(sympy.sympify(e), 1, budget) for e in answer)]
        if callable(answer) and not isinstance(answer, sympy.Basic):
            raise Rejected("expected a sympy expression or matrix, got a function")
        if isinstance(answer, bool | int | float):
            answer = sympy.sympify(answer)
        if not isinstance(answer, sympy.Basic):
            raise Rejected(f"expected a sympy expression or Matrix, got {_type_name(answer)}")
        return _encode_node(answer, 0, budget)
    except RecursionError:
        raise Rejected("the expression is nested too deeply; simplify it") from None


def _where(exc: BaseException) -> str:
    """The line of the student's code that raised ``exc`` (innermost frame outside numpy and
    this file), as `` (line N: `text`)``; empty if there is none."""
    import traceback

    here = os.path.abspath(__file__)
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if os.path.abspath(f.filename) != here and "site-packages" not in f.filename]
    if not frames:
        return ""
    frame = frames[-1]
    text = f": `{frame.line.strip()}`" if frame.line else ""
    return f" (in {frame.name}, line {frame.lineno}{text})"


def _call(answer, args, kwargs):
    if not callable(answer):
        raise Rejected(f"expected a function, got {_type_name(answer)}")
    return answer(*args, **kwargs)


def _evaluate_one(answer, case) -> dict:
    try:
        if not isinstance(case, dict):
            return {"error": "malformed test case (not a JSON object)"}
        if "args" in case:
            args = [np.array(a, dtype=float) for a in case["args"]]
            kwargs = {str(k): np.array(v, dtype=float) for k, v in case.get("kwargs", {}).items()}
            result = _call(answer, args, kwargs)
            return {"value": to_floats(result)}
        if "subs" in case:
            subs = {str(k): float(v) for k, v in case["subs"].items()}
            return {"value": _evaluate_sympy(answer, subs)}
        if "expr" in case:
            return {"expr": encode_expr(answer)}
        return {"error": "malformed test case (neither 'args', 'subs' nor 'expr')"}
    except Rejected as exc:
        return {"error": _short(exc)}
    except RecursionError:
        return {"error": "RecursionError: maximum recursion depth exceeded"}
    except (Exception, SystemExit) as exc:  # the student's code may raise anything
        return {"error": _short(f"{type(exc).__name__}: {exc}{_where(exc)}")}


def evaluate(answer, cases):
    """Evaluate the student's answer on every case.

    Parameters
    ----------
    answer : callable or sympy expression or sympy Matrix
        The student's function (for cases with ``"args"``) or sympy expression (for cases with
        ``"subs"``).
    cases : list of dict
        JSON cases. ``{"args": [a0, a1, ...]}`` calls ``answer(np.asarray(a0, float), ...)``
        (an optional ``"kwargs"`` object adds keyword arguments, also as float arrays);
        ``{"subs": {"name": value}}`` substitutes every free symbol of ``answer`` whose name is
        a key and evaluates the result to floats with ``.subs(...)`` and ``evalf``;
        ``{"expr": {...}}`` encodes the expression itself (:func:`encode_expr`), for a part
        graded by symbolic equivalence.

    Returns
    -------
    results : list of dict
        One entry per case, in order: ``{"value": float or nested list of float}``,
        ``{"expr": tree}`` or
        ``{"error": "message"}`` (an exception in the student's code, or a value that is not
        finite real numbers). Everything is plain JSON.

    Notes
    -----
    Anything the student's code writes to ``sys.stderr`` and every warning is swallowed while it
    runs, because nbgrader gives zero points to a test cell with stderr output. Floating-point
    error states are ignored (a division by zero shows up as a rejected non-finite value).

    Examples
    --------
    >>> evaluate(lambda x: 2 * x, [{"args": [[1, 2]]}])
    [{'value': [2.0, 4.0]}]
    >>> evaluate(lambda x: "no", [{"args": [1]}])[0]["error"]
    "returned a string ('no'); expected numbers"
    >>> evaluate(sympy.Symbol("a") ** 2, [{"subs": {"a": 3.0}}])
    [{'value': 9.0}]
    """
    if not isinstance(cases, list | tuple):
        raise TypeError(f"cases must be a list, got {type(cases).__name__}")
    results = []
    sink = io.StringIO()
    for case in cases:
        with warnings.catch_warnings(), contextlib.redirect_stderr(sink), \
                np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            results.append(_evaluate_one(answer, case))
    return results
