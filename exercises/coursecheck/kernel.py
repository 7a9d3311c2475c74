"""Evaluate a student's answer on test cases, turning every result into plain JSON numbers.

This module is the only part of coursecheck that runs next to the student's code in the
hardened grader, where it is copied into the sandbox as ``coursecheck/kernel.py`` beside the
emit shim (``emit_shim.py`` copied as ``coursecheck/__init__.py``). It therefore imports
numpy, sympy and the standard library only, never the reference library, and it never sees an
expected answer: it only calls, converts and (in emit mode) writes results.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import warnings

import numpy as np
import sympy

__all__ = ["evaluate", "emit", "to_floats", "Rejected"]

#: Largest number of entries accepted in one returned value.
MAX_ENTRIES = 100_000
#: Longest error message kept in a result.
MAX_MESSAGE = 300
_MAX_DEPTH = 8


class Rejected(ValueError):
    """A returned value that is not a finite real number or a regular array of them."""


def _short(text: str, limit: int = MAX_MESSAGE) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value) -> str:
    t = type(value)
    module = getattr(t, "__module__", "")
    return t.__name__ if module in ("builtins", "") else f"{module}.{t.__name__}"


def _from_ndarray(value) -> np.ndarray:
    # Look at the raw buffer: an ndarray subclass cannot lie through __array__ or view().
    arr = np.ndarray.view(value, np.ndarray)
    if isinstance(value, np.ma.MaskedArray):
        raise Rejected("returned a masked array; return a plain numpy array")
    kind = arr.dtype.kind
    if kind == "c":
        raise Rejected(f"returned complex numbers (dtype {arr.dtype}); expected real numbers")
    if kind == "O":
        raise Rejected(
            "returned a numpy array of Python objects (dtype object); "
            "convert it with np.array(..., dtype=float)"
        )
    if kind not in "biuf":
        raise Rejected(f"returned an array of dtype {arr.dtype}; expected numbers")
    if arr.size > MAX_ENTRIES:
        raise Rejected(f"returned {arr.size} numbers, more than the {MAX_ENTRIES} allowed")
    return arr.astype(float)


def _to_array(value, depth: int = 0) -> np.ndarray:
    if depth > _MAX_DEPTH:
        raise Rejected("returned a value nested too deeply")
    t = type(value)
    if t is bool or t is int or t is float:
        if t is int and abs(value) > 2**1023:
            raise Rejected("returned an integer too large for a float")
        return np.array(float(value))
    if isinstance(value, np.generic):
        return _from_ndarray(np.asarray(value))
    if isinstance(value, np.ndarray):
        return _from_ndarray(value)
    if t is list or t is tuple:
        if len(value) > MAX_ENTRIES:
            raise Rejected(f"returned more than {MAX_ENTRIES} numbers")
        parts = [_to_array(v, depth + 1) for v in value]
        shapes = {p.shape for p in parts}
        if len(shapes) > 1:
            raise Rejected(
                "returned a ragged sequence (items of shapes "
                + ", ".join(str(s) for s in sorted(shapes, key=str)) + ")"
            )
        arr = np.stack(parts) if parts else np.zeros((0,))
        if arr.size > MAX_ENTRIES:
            raise Rejected(f"returned more than {MAX_ENTRIES} numbers")
        return arr
    if isinstance(value, str | bytes):
        raise Rejected(f"returned a string ({_short(repr(value), 60)}); expected numbers")
    if isinstance(value, sympy.Basic | sympy.MatrixBase):
        raise Rejected(
            "returned a sympy object; return numbers (for example np.array(M, dtype=float))"
        )
    if value is None:
        raise Rejected("returned None; did you forget a return statement?")
    raise Rejected(
        f"returned an object of type {_type_name(value)}; expected a numpy array, "
        "a list of numbers or a float"
    )


def to_floats(value):
    """Convert a returned value strictly to finite floats.

    Parameters
    ----------
    value : object
        What the student's code returned. Accepted: Python ``int``/``float``/``bool``, numpy
        scalars and arrays of boolean, integer or floating dtype (subclasses are read through
        their raw buffer), and lists or tuples of those with a regular shape.

    Returns
    -------
    floats : float or nested list of float
        ``np.asarray(value, dtype=float).tolist()`` for an accepted value.

    Raises
    ------
    Rejected
        For anything else: objects with their own ``__array__``, object, complex or string
        arrays, ragged sequences, sympy objects, ``None``, non-finite numbers.

    Examples
    --------
    >>> to_floats(np.arange(3))
    [0.0, 1.0, 2.0]
    >>> to_floats([[1, 2], (3.5, True)])
    [[1.0, 2.0], [3.5, 1.0]]
    """
    arr = _to_array(value)
    if not np.all(np.isfinite(arr)):
        raise Rejected("returned nan or inf; expected finite numbers")
    return arr.tolist()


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
        return {"error": "malformed test case (neither 'args' nor 'subs')"}
    except Rejected as exc:
        return {"error": _short(exc)}
    except RecursionError:
        return {"error": "RecursionError: maximum recursion depth exceeded"}
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the student's code may raise anything
        return {"error": _short(f"{type(exc).__name__}: {exc}")}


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
        a key and evaluates the result to floats with ``.subs(...)`` and ``evalf``.

    Returns
    -------
    results : list of dict
        One entry per case, in order: ``{"value": float or nested list of float}`` or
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


def emit(part_id: str, answer, points=None) -> None:
    """Emit mode of ``check``: evaluate on the grader's cases and append the results.

    Parameters
    ----------
    part_id : str
        The part id (the test cell's ``grade_id``); the key of the cases in
        ``$COURSECHECK_CASES``.
    answer : callable or sympy expression
        The student's answer.
    points : float, optional
        Ignored (the trusted grader knows the points); accepted so that test cells read the same
        in both modes.

    Returns
    -------
    None

    Notes
    -----
    Reads the JSON object ``{part_id: [case, ...], ...}`` from the file named by
    ``$COURSECHECK_CASES`` and appends one line ``{"part": part_id, "results": [...]}`` to the
    file named by ``$COURSECHECK_RESULTS``. A part with no cases in the file gets
    ``"results": []``. Prints only that the answer was recorded.
    """
    cases_path = os.environ.get("COURSECHECK_CASES")
    results_path = os.environ.get("COURSECHECK_RESULTS")
    if not cases_path or not results_path:
        raise RuntimeError("coursecheck emit mode needs COURSECHECK_CASES and COURSECHECK_RESULTS")
    with open(cases_path, encoding="utf-8") as fh:
        table = json.load(fh)
    cases = table.get(str(part_id), []) if isinstance(table, dict) else []
    results = evaluate(answer, cases)
    line = json.dumps({"part": str(part_id), "results": results}, allow_nan=False)
    with open(results_path, "a", encoding="utf-8") as fh:
        fh.write(line + "\n")
    print(f"{part_id}: answer recorded for grading.")
    return None
