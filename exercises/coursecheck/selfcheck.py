"""Self-checks before hand-in: run your answer on the public cases of a part.

This file ships with the assignment, next to the notebook, with ``selfcheck.json``: the public
cases of every autograded part (fixed, the same for everybody, distinct from the hidden cases
that grade you), the expected outputs, the outputs of the classic mistakes on them and a link
to the book section that explains each part. It needs numpy and sympy only; nothing in it can
compute a hidden case. A self-check cell calls::

    from selfcheck import self_check
    self_check("ps1_from_homogeneous", from_homogeneous)

and fails (a :class:`SelfCheckFailed`, shown as a short message, no traceback) at the first
public case your answer gets wrong: the call, what you returned and what was expected, aligned
row by row with the differing entries marked ``^``, the classic mistake your output matches,
if any, and where to read about it. It is not graded: the hidden tests in the next cell run
whatever it says.
"""

from __future__ import annotations

import json
import math
import sys
import traceback
import warnings
from pathlib import Path

import numpy as np

__all__ = ["SelfCheckFailed", "self_check", "load", "describe_failure"]

#: The data file written at release time (by ``exercises/build_source.py``).
DATA = Path(__file__).resolve().with_name("selfcheck.json")


class SelfCheckFailed(AssertionError):
    """A public case the answer gets wrong; its message says which and how."""

    def _render_traceback_(self):
        # IPython (JupyterLab, the classic notebook, nbgrader's executor) shows these lines
        # instead of a traceback: the message is the whole story.
        return [f"Self-check failed: {self}"]


class _Bad(Exception):
    """An answer that is not numbers of the right kind: one sentence, no traceback."""


def load(path: str | Path | None = None) -> dict:
    """Read the public self-check data (``selfcheck.json`` next to this file by default)."""
    return json.loads(Path(path or DATA).read_text(encoding="utf-8"))


def _student_line(exc: BaseException) -> str:
    """Where in the student's code ``exc`` was raised: the innermost frame outside this file."""
    here = str(Path(__file__).resolve())
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if str(Path(f.filename).resolve()) != here and "site-packages" not in f.filename]
    if not frames:
        return ""
    f = frames[-1]
    where = "your code" if f.filename.startswith("<") or "ipykernel" in f.filename \
        else Path(f.filename).name
    text = f" `{f.line.strip()}`" if f.line else ""
    return f" (in {f.name}, line {f.lineno} of {where}:{text})"


def _floats(value, kind: str):
    """The answer's value as a float array, or :class:`_Bad` with one sentence."""
    if kind == "sympy":
        import sympy

        if callable(value) and not isinstance(value, sympy.Basic | sympy.MatrixBase):
            raise _Bad("it is a function; this part wants a sympy expression or Matrix")
        return value
    if value is None:
        raise _Bad("it returned None (a missing return statement?)")
    mod = type(value).__module__ or ""
    if mod.startswith("sympy"):
        raise _Bad(f"it returned a sympy object ({type(value).__name__}); this part wants "
                   "numbers: a numpy array or a float (use np.array(..., dtype=float))")
    if isinstance(value, str | bytes):
        raise _Bad(f"it returned a string ({value!r:.40}); this part wants numbers")
    try:
        arr = np.asarray(value)
    except Exception:  # ragged lists and other shapes numpy cannot read
        raise _Bad(f"it returned a {type(value).__name__} that is not a regular array of "
                   "numbers") from None
    if arr.dtype.kind not in "biuf":
        raise _Bad(f"it returned a {type(value).__name__} of {arr.dtype} values; this part "
                   "wants real numbers")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise _Bad("it returned NaN or infinite values (a division by zero?)")
    return arr


def _sympy_value(expr, subs: dict):
    import sympy

    mapping = {s: subs[s.name] for s in expr.free_symbols if s.name in subs}
    value = expr.subs(mapping)
    entries = list(value) if isinstance(value, sympy.MatrixBase) else [value]
    for entry in entries:
        left = sorted(s.name for s in sympy.sympify(entry).free_symbols)
        if left:
            raise _Bad(f"it still contains the symbol(s) {', '.join(left)} after substituting "
                       "the part's symbols")
    try:
        numbers = [float(sympy.sympify(e).evalf(30)) for e in entries]
    except TypeError:
        raise _Bad("it does not evaluate to real numbers") from None
    if not all(math.isfinite(n) for n in numbers):
        raise _Bad("it evaluates to NaN or infinity")
    if isinstance(value, sympy.MatrixBase) and value.cols != 1:
        return np.array(numbers).reshape(value.rows, value.cols)
    return np.array(numbers) if isinstance(value, sympy.MatrixBase) else np.array(numbers[0])


def _unit(x):
    n = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.where(n == 0, 1.0, n)


def same(got, expected, compare: dict) -> bool:
    """Compare like the hidden tests: entry by entry, or up to scale (whole, or per row)."""
    a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if a.shape != b.shape:
        return False
    if compare["type"] == "allclose":
        return bool(np.allclose(a, b, rtol=compare["rtol"], atol=compare["atol"]))
    if a.size == 0:
        return False
    x, y = (a.reshape(-1), b.reshape(-1)) if compare["axis"] is None else (a, b)
    if np.any(np.linalg.norm(x, axis=-1) == 0) or np.any(np.linalg.norm(y, axis=-1) == 0):
        return False
    x, y = _unit(x), _unit(y)
    sign = np.where(np.sum(x * y, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    return bool(np.allclose(x, sign * y, rtol=compare["rtol"], atol=compare["atol"]))


def _best_scale(got, expected, compare: dict):
    """``got`` rescaled (least squares) to ``expected``'s scale, for a projective comparison."""
    g, e = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if compare["type"] == "allclose" or g.shape != e.shape:
        return g
    if compare["axis"] is None:
        den = float(np.sum(g * g))
        return g * (float(np.sum(g * e)) / den) if den else g
    den = np.sum(g * g, axis=-1, keepdims=True)
    return g * np.where(den == 0, 1.0, np.sum(g * e, axis=-1, keepdims=True) / np.where(
        den == 0, 1.0, den))


def _num(v: float, boolean: bool) -> str:
    if boolean:
        return "True" if v else "False"
    return f"{v:.6g}"


def _show_value(value, boolean: bool) -> str:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return _num(float(arr), boolean)
    return "[" + ", ".join(_show_value(v, boolean) for v in arr) + "]"


def aligned(got, expected, compare: dict, boolean: bool = False) -> list:
    """Lines showing ``got`` and ``expected`` row by row with differing entries marked ``^``.

    Nothing is cut: every entry of both arrays is shown.
    """
    g = np.asarray(got, dtype=float)
    e = np.asarray(expected, dtype=float)
    if g.shape != e.shape:
        return [f"returned (shape {g.shape}): {_show_value(g, boolean)}",
                f"expected (shape {e.shape}): {_show_value(e, boolean)}"]
    if g.ndim == 0:
        return [f"returned {_num(float(g), boolean)}", f"expected {_num(float(e), boolean)}"]
    scaled = _best_scale(g, e, compare)
    if compare["type"] == "allclose":
        tol = compare["atol"] + compare["rtol"] * np.abs(e)
    else:
        tol = compare["atol"] + 1e-6 * np.linalg.norm(e.reshape(-1) if compare["axis"] is None
                                                      else e, axis=-1, keepdims=True)
        tol = np.broadcast_to(tol, e.shape) if e.ndim else tol
    differ = np.abs(scaled - e) > tol
    g2, e2, d2 = (np.atleast_2d(x) for x in (g, e, differ))
    if g.ndim == 1:
        g2, e2, d2 = g2, e2, d2
    width = max(len(_num(v, boolean)) for v in np.concatenate([g2.ravel(), e2.ravel()]))
    lines = []
    for i in range(g2.shape[0]):
        head = f"row {i}: " if g.ndim > 1 else ""
        pad = " " * len(head)
        cells_g = "  ".join(_num(v, boolean).rjust(width) for v in g2[i])
        cells_e = "  ".join(_num(v, boolean).rjust(width) for v in e2[i])
        marks = "  ".join(("^" if d else " ").rjust(width) for d in d2[i])
        lines.append(f"{head}returned [{cells_g}]")
        lines.append(f"{pad}expected [{cells_e}]")
        if d2[i].any():
            lines.append(f"{pad}          {marks}".rstrip())
    if compare["type"] != "allclose":
        lines.append("(compared up to scale: ^ marks the entries that differ even after "
                     "rescaling what you returned to the expected scale)")
    return lines


def _call_text(part: dict, case: dict) -> str:
    if "subs" in case:
        subs = ", ".join(f"{k}={v:g}" for k, v in case["subs"].items())
        return f"{part['call']} at {subs}"
    names = part["arg_names"] or [f"arg{i}" for i in range(len(case["args"]))]
    args = ", ".join(f"{n}={_show_value(a, False)}" for n, a in zip(names, case["args"],
                                                                   strict=False))
    call = part["call"]
    return f"({call})({args})" if call.startswith("lambda") else f"{call}({args})"


def describe_failure(part_id: str, part: dict, case: dict, got, mistakes: dict,
                     book_base: str) -> str:
    """The message for a public case that ``got`` gets wrong."""
    lines = [f"{part_id} (not graded: the hidden tests in the next cell run anyway)",
             f"call: {_call_text(part, case)}"]
    lines += aligned(got, case["expected"], part["compare"], part.get("boolean", False))
    for name, wrong in case.get("mistakes", {}).items():
        if same(got, wrong, part["compare"]) or (
                np.shape(got) == np.shape(wrong) and np.allclose(got, wrong)):
            lines.append(f"This matches a classic mistake ({name}): {mistakes[name]}.")
    lines.append(f"Read: {book_base}{part['book']}")
    return "\n".join(lines)


def _run(answer, part: dict, case: dict):
    if "subs" in case:
        expr = _floats(answer, "sympy")
        return _sympy_value(expr, case["subs"])
    if not callable(answer):
        raise _Bad(f"it is a {type(answer).__name__}, not a function")
    args = [np.array(a, dtype=float) for a in case["args"]]
    return _floats(answer(*args), "function")


def self_check(part_id: str, answer, data: dict | None = None) -> None:
    """Run ``answer`` on the public cases of ``part_id``; raise at the first wrong one.

    Parameters
    ----------
    part_id : str
        The part's id (the next cell's nbgrader ``grade_id``).
    answer : callable or sympy expression or str
        What the hidden test passes to ``check``; a sympy answer may be given by its name,
        looked up in the caller's globals (the notebook's namespace).
    data : dict, optional
        The public data (default: :func:`load`).

    Raises
    ------
    SelfCheckFailed
        At the first public case the answer gets wrong, with the message described above; a
        blank answer says ``not answered yet (NotImplementedError)``.
    """
    data = data if data is not None else load()
    part = data["parts"][part_id]
    book_base = data.get("book_base", "")
    if isinstance(answer, str):  # a sympy answer, by the name the notebook assigns
        namespace = sys._getframe(1).f_globals
        if answer not in namespace:
            raise SelfCheckFailed(f"{part_id}: not answered yet (NotImplementedError): "
                                  f"{answer} is not defined; run the cell that assigns it")
        answer = namespace[answer]
    for case in part["cases"]:
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                got = _run(answer, part, case)
        except NotImplementedError:
            raise SelfCheckFailed(f"{part_id}: not answered yet (NotImplementedError)") from None
        except _Bad as exc:
            raise SelfCheckFailed(f"{part_id}: {_call_text(part, case)}: {exc}.\n"
                                  f"Read: {book_base}{part['book']}") from None
        except Exception as exc:  # the student's code may raise anything
            message = f"{type(exc).__name__}: {exc}"
            raise SelfCheckFailed(f"{part_id}: {_call_text(part, case)} raised {message}"
                                  f"{_student_line(exc)}\nRead: {book_base}{part['book']}"
                                  ) from None
        if not same(got, case["expected"], part["compare"]):
            raise SelfCheckFailed(describe_failure(part_id, part, case, got, data["mistakes"],
                                                   book_base))
    print(f"{part_id}: all {len(part['cases'])} public cases pass (the hidden tests grade).",
          file=sys.stdout)
