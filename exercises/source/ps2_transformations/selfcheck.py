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


def _scale_that_fits(g, e, rtol: float):
    """The scale c for which c g matches e in the most entries (tried: the ratios e_i / g_i of
    the first 32 non-zero entries, which bounds the work on a huge answer), so that the marks
    fall on the entries that are really wrong."""
    best, best_count = 1.0, -1
    tol = rtol * max(float(np.max(np.abs(e))), 1e-300) if e.size else 0.0
    nonzero = np.flatnonzero(np.abs(g.ravel()) > 1e-300)[:32]
    for gi, ei in zip(g.ravel()[nonzero], e.ravel()[nonzero], strict=True):
        c = ei / gi
        count = int(np.sum(np.abs(c * g - e) <= tol))
        if count > best_count:
            best, best_count = c, count
    return best


def differing(got, expected, compare: dict):
    """A boolean array: the entries of ``got`` that differ from ``expected`` (for a comparison
    up to scale, after the scale that makes the most entries agree; per row for row points)."""
    g, e = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if compare["type"] == "allclose":
        return ~np.isclose(g, e, rtol=compare["rtol"], atol=compare["atol"])
    rtol = max(compare["rtol"], 1e-9) * 10
    if compare["axis"] is None or g.ndim < 2:
        c = _scale_that_fits(g, e, rtol)
        return np.abs(c * g - e) > rtol * max(float(np.max(np.abs(e))), 1e-12)
    out = np.zeros(g.shape, dtype=bool)
    for i in range(g.shape[0]):
        c = _scale_that_fits(g[i], e[i], rtol)
        out[i] = np.abs(c * g[i] - e[i]) > rtol * max(float(np.max(np.abs(e[i]))), 1e-12)
    return out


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
    differ = differing(g, e, compare)
    if g.ndim > 2:  # no rows to align: both in full, and how many entries differ
        return [f"returned: {_show_value(g, boolean)}", f"expected: {_show_value(e, boolean)}",
                f"({int(np.count_nonzero(differ))} of {differ.size} entries differ)"]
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
        lines.append("(compared up to scale: ^ marks the entries that differ at the scale "
                     "that makes the most entries agree)")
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


def _yes_no_pattern(answer, part: dict) -> list | None:
    """The mistakes of a yes/no part whose answers agree with ``answer``'s on every public case
    (one True or False fits too many mistakes to name one from a single case)."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            got = [_run(answer, part, case) for case in part["cases"]]
    except Exception:  # noqa: BLE001 - then name from the failing case alone
        return None
    names = {n for case in part["cases"] for n in case.get("mistakes", {})}
    return sorted(n for n in names if all(
        same(g, case["mistakes"].get(n, case["expected"]), part["compare"])
        for g, case in zip(got, part["cases"], strict=True)))


def describe_failure(part_id: str, part: dict, case: dict, got, mistakes: dict,
                     book_base: str, pattern: list | None = None) -> str:
    """The message for a public case that ``got`` gets wrong (``pattern``: for a yes/no part,
    the mistakes whose answers agree on every public case)."""
    lines = [f"{part_id} (not graded: the hidden tests in the next cell run anyway)",
             f"call: {_call_text(part, case)}"]
    lines += aligned(got, case["expected"], part["compare"], part.get("boolean", False))
    for name, wrong in case.get("mistakes", {}).items():
        if pattern is not None and name not in pattern:
            continue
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
            pattern = _yes_no_pattern(answer, part) if part.get("boolean") else None
            raise SelfCheckFailed(describe_failure(part_id, part, case, got, data["mistakes"],
                                                   book_base, pattern))
    print(f"{part_id}: all {len(part['cases'])} public cases pass (the hidden tests grade).",
          file=sys.stdout)
