"""Self-checks before hand-in: run your answer on the public cases of a part.

This file ships with the assignment, next to the notebook, with ``selfcheck.json``: the public
cases of every autograded part (fixed, the same for everybody, distinct from the hidden cases
that grade you), the expected outputs, the outputs of the classic mistakes on them and a link
to the book section that explains each part. It needs numpy and sympy only; nothing in it can
compute a hidden case. A self-check cell calls::

    from selfcheck import report
    report("ps1_from_homogeneous", from_homogeneous)

which prints the part's verdict and never raises, so that one Run All shows every part: all
public cases pass, not answered yet, or the first public case your answer gets wrong (the
call, what you returned and what was expected, aligned row by row with the differing entries
marked ``^``, the classic mistake your output matches, if any, and where to read about it). On a
noisy scene, where correct methods differ, an answer is judged as the hidden tests judge it, by a
bound shipped with the case (the largest sum of squared reprojection errors of a sound camera,
the band of sound RMS errors), and the message says what the answer reaches. The
notebook's last cell calls :func:`summary`, which lists every part's verdict and raises
:class:`SelfCheckFailed` if one failed. None of it is graded: the hidden tests in the test cells
run whatever it says. :func:`self_check` is the same check raising at a failure.

From a terminal, in the notebook's folder, ``python selfcheck.py [NOTEBOOK.ipynb]`` runs the
whole notebook in a fresh kernel (it needs Jupyter's ``nbclient``), prints one line per part and
exits with 1 if a part fails or a cell raises, with 0 when every answered part passes.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import textwrap
import traceback
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

__all__ = ["SelfCheckFailed", "Verdict", "self_check", "report", "summary", "verdict",
           "verdicts", "load", "describe_failure", "describe_call", "describe_value", "validate",
           "main", "sum_of_squares", "within_bound"]

#: The data file written at release time (by ``exercises/build_source.py``).
DATA = Path(__file__).resolve().with_name("selfcheck.json")

#: Messages are wrapped to this many characters (arrays are split into column groups).
WIDTH = 100

#: The summary cell's lines are wrapped to this many characters.
SUMMARY_WIDTH = 80

#: An argument with more entries than this, whose text is longer than ``SHOWN_CHARS``, is
#: shown by its shape and its first values.
SHOWN_ENTRIES, SHOWN_CHARS = 16, 72

#: The verdicts of a part's self-check.
PASS, FAIL, BLANK = "pass", "fail", "not answered yet"

#: Set by the validate command: the file each verdict is appended to, one JSON line each.
VERDICTS_ENV = "SELFCHECK_VERDICTS"

#: The grade_id suffix of a self-check cell, and the grade_id of the notebook's summary cell.
CELL_SUFFIX, SUMMARY_ID = "_selfcheck", "selfcheck_summary"


class SelfCheckFailed(AssertionError):
    """A public case the answer gets wrong; its message says which and how."""

    def _render_traceback_(self):
        # IPython (JupyterLab, the classic notebook, nbgrader's executor) shows these lines
        # instead of a traceback: the message is the whole story.
        return [f"Self-check failed: {self}"]


@dataclass(frozen=True)
class Verdict:
    """What a part's self-check found.

    Attributes
    ----------
    part : str
        The part id.
    status : str
        :data:`PASS`, :data:`FAIL` or :data:`BLANK`.
    reason : str
        One line: the failing call and why, the classic mistake it matches and the link.
    message : str
        The whole message shown under the self-check cell.
    """

    part: str
    status: str
    reason: str
    message: str

    def line(self) -> str:
        """``part: verdict: reason`` on one line (never cut)."""
        return f"{self.part}: {self.status}" + (f": {self.reason}" if self.reason else "")


#: Part id -> its latest verdict in this kernel, in the order the parts were first checked.
_VERDICTS: dict[str, Verdict] = {}


class _Bad(Exception):
    """An answer that is not numbers of the right kind: one sentence, no traceback."""


def load(path: str | Path | None = None) -> dict:
    """Read the public self-check data (``selfcheck.json`` next to this file by default)."""
    return json.loads(Path(path or DATA).read_text(encoding="utf-8"))


def _student_line(exc: BaseException) -> str:
    """Where in the student's code ``exc`` was raised: the innermost frame outside this file
    (a line of its own in a message: code is never wrapped)."""
    here = str(Path(__file__).resolve())
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if str(Path(f.filename).resolve()) != here and "site-packages" not in f.filename]
    if not frames:
        return ""
    f = frames[-1]
    where = "your code" if f.filename.startswith("<") or "ipykernel" in f.filename \
        else Path(f.filename).name
    text = f" `{f.line.strip()}`" if f.line else ""
    return f"(in {f.name}, line {f.lineno} of {where}:{text})"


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


def sum_of_squares(P, X, pixels) -> float:
    """The sum of squared reprojection errors of the camera ``P`` on the points ``X`` and
    their ``pixels``, inf for one that cannot project a point (as the hidden tests compute it)."""
    P = np.asarray(P, dtype=float)
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        return math.inf
    Xh = np.hstack([X, np.ones((len(X), 1))])
    projected = Xh @ P.T
    depth = projected[:, 2]
    if np.any(np.abs(depth) <= 1e-12 * np.linalg.norm(P[2]) * np.linalg.norm(Xh, axis=1)):
        return math.inf
    r = (projected[:, :2] / depth[:, None] - pixels).ravel()
    return float(r @ r)


def within_bound(got, case: dict) -> bool:
    """Whether ``got`` is within the bound of a noisy public scene: a camera whose sum of
    squared reprojection errors is at most the bound's ``max``, or an RMS error in its band."""
    bound = case["bound"]
    if bound["type"] == "ssr":
        return sum_of_squares(got, *case["args"][:2]) <= bound["max"]
    value = np.asarray(got, dtype=float)
    return value.shape == () and bound["min"] <= float(value) <= bound["max"]


def _judged(got, case: dict, compare: dict) -> bool:
    """Judge one public case: by its bound on a noisy scene, by value otherwise."""
    return within_bound(got, case) if "bound" in case else same(got, case["expected"], compare)


def _bound_lines(got, case: dict) -> list:
    """Why an answer fails a noisy scene's bound: what it reaches and what is allowed."""
    bound = case["bound"]
    lines = wrap(f"This scene has pixel noise (about {bound['sigma']:g} px), so correct methods "
                 "return different cameras; yours is judged as the hidden tests judge it.")
    if bound["type"] == "ssr":
        ssr = sum_of_squares(got, *case["args"][:2])
        reached = "cannot project every point" if math.isinf(ssr) else f"{ssr:.6g} px^2"
        lines += [f"sum of squared reprojection errors: {reached}",
                  f"at most allowed: {bound['max']:.6g} px^2 (the best camera reaches "
                  f"{bound['best']:.6g} px^2)"]
    else:
        value = np.asarray(got, dtype=float)
        shown = f"{float(value):.6g} px" if value.shape == () else f"shape {value.shape}"
        lines += [f"returned RMS error: {shown}",
                  f"a sound estimate's: {bound['min']:.6g} to {bound['max']:.6g} px"]
    return lines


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


#: A bracketed group up to this long is never split across lines (``[R -RC; 0 1]``).
_KEEP_WHOLE = 40


def _keep_groups_whole(text: str) -> str:
    """``text`` with the spaces of short ``[...]`` groups (and of longer groups' short inner
    groups) made unbreakable (NUL) for :mod:`textwrap`."""
    out, depth, start = [], 0, 0
    for i, char in enumerate(text):
        if char == "[":
            if depth == 0:
                out.append(text[start:i])
                start = i
            depth += 1
        elif char == "]" and depth:
            depth -= 1
            if depth == 0:
                group = text[start:i + 1]
                out.append(group.replace(" ", "\0") if len(group) <= _KEEP_WHOLE
                           else "[" + _keep_groups_whole(group[1:-1]) + "]")
                start = i + 1
    out.append(text[start:])
    return "".join(out)


def wrap(line: str, indent: str = "    ", width: int = WIDTH) -> list:
    """A prose line as lines of at most ``width`` characters (words, links and short
    bracketed values kept whole, continuation lines indented)."""
    lines = textwrap.wrap(_keep_groups_whole(line), width, subsequent_indent=indent,
                          break_long_words=False, break_on_hyphens=False)
    return [part.replace("\0", " ") for part in lines] or [line]


def _row_lines(head: str, cells: list, marks: list, width: int) -> list:
    """One row's ``returned``/``expected``/marks lines, its columns split into groups so that
    no line is longer than :data:`WIDTH` (each group headed by the entries it shows)."""
    n = len(cells[0])
    label_width = len(f"{head}entries {n - 1}-{n - 1}: returned []")
    per_line = max(1, (WIDTH - label_width) // (width + 2))
    groups = [(0, n)] if len(head) + 11 + n * (width + 2) <= WIDTH else \
        [(a, min(a + per_line, n)) for a in range(0, n, per_line)]
    lines = []
    for a, b in groups:
        label = head if len(groups) == 1 else f"{head}entries {a}-{b - 1}: "
        pad = " " * len(label)
        lines.append(f"{label}returned [{'  '.join(cells[0][a:b])}]")
        lines.append(f"{pad}expected [{'  '.join(cells[1][a:b])}]")
        if any(m.strip() for m in marks[a:b]):
            lines.append(f"{pad}          {'  '.join(marks[a:b])}".rstrip())
    return lines


def aligned(got, expected, compare: dict, boolean: bool = False) -> list:
    """Lines showing ``got`` and ``expected`` row by row with differing entries marked ``^``.

    Nothing is cut: every entry of both arrays is shown (a long row in groups of columns).
    """
    g = np.asarray(got, dtype=float)
    e = np.asarray(expected, dtype=float)
    if g.shape != e.shape:
        return [*wrap(f"returned (shape {g.shape}): {_show_value(g, boolean)}"),
                *wrap(f"expected (shape {e.shape}): {_show_value(e, boolean)}")]
    if g.ndim == 0:
        return [f"returned {_num(float(g), boolean)}", f"expected {_num(float(e), boolean)}"]
    differ = differing(g, e, compare)
    if g.ndim > 2:  # no rows to align: both in full, and how many entries differ
        return [*wrap(f"returned: {_show_value(g, boolean)}"),
                *wrap(f"expected: {_show_value(e, boolean)}"),
                f"({int(np.count_nonzero(differ))} of {differ.size} entries differ)"]
    g2, e2, d2 = (np.atleast_2d(x) for x in (g, e, differ))
    width = max(len(_num(v, boolean)) for v in np.concatenate([g2.ravel(), e2.ravel()]))
    lines = []
    for i in range(g2.shape[0]):
        cells = [[_num(v, boolean).rjust(width) for v in row] for row in (g2[i], e2[i])]
        marks = [("^" if d else " ").rjust(width) for d in d2[i]]
        lines += _row_lines(f"row {i}: " if g.ndim > 1 else "", cells, marks, width)
    if compare["type"] != "allclose":
        lines += wrap("(compared up to scale: ^ marks the entries that differ at the scale "
                      "that makes the most entries agree)", indent="")
    return lines


def describe_value(value) -> str:
    """An argument as a person reads it: every entry when there are at most
    :data:`SHOWN_ENTRIES` or they fit in :data:`SHOWN_CHARS` characters, otherwise its shape
    and its first row (or first values)."""
    arr = np.asarray(value, dtype=float)
    text = _show_value(arr, False)
    if arr.size <= SHOWN_ENTRIES or len(text) <= SHOWN_CHARS:
        return text
    if arr.ndim == 2 and arr.shape[1] <= 4:
        return f"<array {arr.shape}, first row {_show_value(arr[0], False)}>"
    return f"<array {arr.shape}, starting {_show_value(arr.ravel()[:3], False)[:-1]}, ...]>"


def describe_call(call: str, arg_names, case: dict) -> str:
    """What was called, readable: ``f(x=[1, 2], X=<array (30, 3), first row [...]>)``, or the
    expression and the values substituted for a sympy part (shared with the feedback)."""
    if "subs" in case:
        subs = ", ".join(f"{k}={v:.6g}" for k, v in case["subs"].items())
        return f"{call} at {subs}"
    names = list(arg_names or []) or [f"arg{i}" for i in range(len(case["args"]))]
    args = ", ".join(f"{n}={describe_value(a)}" for n, a in zip(names, case["args"],
                                                               strict=False))
    return f"({call})({args})" if call.startswith("lambda") else f"{call}({args})"


def _call_text(part: dict, case: dict) -> str:
    return describe_call(part["call"], part["arg_names"], case)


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


def _matched_mistakes(part: dict, case: dict, got, pattern: list | None) -> list:
    """The names of the classic mistakes whose output on ``case`` is what ``got`` is."""
    return [name for name, wrong in case.get("mistakes", {}).items()
            if (pattern is None or name in pattern)
            and (same(got, wrong, part["compare"])
                 or (np.shape(got) == np.shape(wrong) and np.allclose(got, wrong)))]


def describe_failure(part_id: str, part: dict, case: dict, got, mistakes: dict,
                     book_base: str, pattern: list | None = None) -> str:
    """The message for a public case that ``got`` gets wrong (``pattern``: for a yes/no part,
    the mistakes whose answers agree on every public case)."""
    lines = [*wrap(f"{part_id} (not graded: the hidden tests in the next cell run anyway)"),
             *wrap(f"call: {_call_text(part, case)}")]
    if "bound" in case:
        lines += _bound_lines(got, case)
    else:
        lines += aligned(got, case["expected"], part["compare"], part.get("boolean", False))
    for name in _matched_mistakes(part, case, got, pattern):
        lines += wrap(f"This matches a classic mistake ({name}): {mistakes[name]}.")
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


def _failed(part_id: str, details: str, link: str, where: str = "") -> Verdict:
    """A failing verdict whose message is ``details`` (wrapped), ``where`` (a line of code,
    kept whole) and the link; its reason is all of it on one line."""
    return Verdict(part_id, FAIL, " ".join(filter(None, [details, where])) + f"; read {link}",
                   "\n".join([*wrap(f"{part_id}: {details}"), *filter(None, [where]),
                              f"Read: {link}"]))


def verdict(part_id: str, answer, data: dict | None = None,
            namespace: dict | None = None) -> Verdict:
    """Run ``answer`` on the public cases of ``part_id`` and say what came out (never raises
    for anything the answer does).

    Parameters
    ----------
    part_id : str
        The part's id (the test cell's nbgrader ``grade_id``).
    answer : callable or sympy expression or str
        What the hidden test passes to ``check``; a sympy answer may be given by its name,
        looked up in ``namespace``.
    data : dict, optional
        The public data (default: :func:`load`).
    namespace : dict, optional
        Where a sympy answer given by its name is looked up (the notebook's globals).

    Returns
    -------
    Verdict
        Passing, not answered yet, or failing at the first public case the answer gets wrong.

    Raises
    ------
    ValueError
        If ``part_id`` is not a part of the data.
    """
    data = data if data is not None else load()
    if part_id not in data["parts"]:
        raise ValueError(f"expected the id of a part of {data.get('assignment', 'this set')} "
                         f"({', '.join(sorted(data['parts']))}), got {part_id!r}")
    part = data["parts"][part_id]
    link = f"{data.get('book_base', '')}{part['book']}"
    blank = Verdict(part_id, BLANK, "", f"{part_id}: not answered yet (NotImplementedError)")
    if isinstance(answer, str):  # a sympy answer, by the name the notebook assigns
        if answer not in (namespace or {}):
            return Verdict(part_id, BLANK, f"{answer} is not defined",
                           f"{blank.message}: {answer} is not defined; run the cell that "
                           "assigns it")
        answer = namespace[answer]
    for case in part["cases"]:
        call = _call_text(part, case)
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                got = _run(answer, part, case)
        except NotImplementedError:
            return blank
        except _Bad as exc:
            return _failed(part_id, f"{call}: {exc}.", link)
        except Exception as exc:  # noqa: BLE001 - the student's code may raise anything
            return _failed(part_id, f"{call} raised {type(exc).__name__}: {exc}", link,
                           _student_line(exc))
        if not _judged(got, case, part["compare"]):
            pattern = _yes_no_pattern(answer, part) if part.get("boolean") else None
            named = [f"it matches a classic mistake ({name}): {data['mistakes'][name]}"
                     for name in _matched_mistakes(part, case, got, pattern)]
            wrong = ("returned a value outside what a sound estimate reaches on this noisy "
                     "scene" if "bound" in case else "returned a wrong value")
            reason = "; ".join([f"{call} {wrong}", *named, f"read {link}"])
            return Verdict(part_id, FAIL, reason, describe_failure(
                part_id, part, case, got, data["mistakes"], data.get("book_base", ""),
                pattern))
    return Verdict(part_id, PASS, "",
                   f"{part_id}: all {len(part['cases'])} public cases pass (the hidden tests "
                   "grade).")


def _record(found: Verdict) -> None:
    """Keep the verdict for :func:`summary`, and for the validate command when it asks."""
    _VERDICTS[found.part] = found
    path = os.environ.get(VERDICTS_ENV)
    if path:
        with open(path, "a", encoding="utf-8") as out:
            out.write(json.dumps(asdict(found)) + "\n")


def verdicts() -> dict:
    """Part id -> its latest :class:`Verdict` in this process (what :func:`summary` lists)."""
    return dict(_VERDICTS)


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
    found = verdict(part_id, answer, data, sys._getframe(1).f_globals)
    _record(found)
    if found.status != PASS:
        raise SelfCheckFailed(found.message)
    print(found.message, file=sys.stdout)


def report(part_id: str, answer, data: dict | None = None) -> None:
    """The self-check cell: print the verdict of ``answer`` on the public cases of ``part_id``
    (its whole message) and keep it for :func:`summary`; never raises for a wrong answer, so
    that Run All goes on to every other part.

    Parameters
    ----------
    part_id, answer, data
        As for :func:`self_check`.
    """
    found = verdict(part_id, answer, data, sys._getframe(1).f_globals)
    _record(found)
    prefix = "Self-check failed: " if found.status != PASS else ""
    sys.stdout.write(prefix + found.message + "\n")
    sys.stdout.flush()


def _summary_lines(verdicts: list) -> tuple[list, bool]:
    """One line per part and a closing line; whether every answered part passes."""
    failing = [v for v in verdicts if v.status == FAIL]
    blank = [v for v in verdicts if v.status == BLANK]
    lines = [v.line() for v in verdicts]
    if failing:
        lines.append(f"{len(failing)} of {len(verdicts)} parts fail their self-check: fix them "
                     "before you hand in (each self-check cell above shows its failure in full).")
    elif blank:
        lines.append(f"Every answered part passes; {len(blank)} of {len(verdicts)} not answered "
                     "yet.")
    else:
        lines.append(f"All {len(verdicts)} parts pass their self-checks (the hidden tests "
                     "grade).")
    return lines, not failing


def summary(data: dict | None = None) -> None:
    """The notebook's last cell: list every part's verdict (from the self-check cells run in
    this kernel) and raise if one failed.

    Parameters
    ----------
    data : dict, optional
        The public data (default: :func:`load`); its parts are the ones listed.

    Raises
    ------
    SelfCheckFailed
        If a part's self-check failed or never ran in this kernel (its message lists every
        part), so that ``nbgrader validate`` and an interrupted Run All show it.
    """
    data = data if data is not None else load()
    missing = [Verdict(p, FAIL, "not checked: run its self-check cell", "")
               for p in sorted(data["parts"]) if p not in _VERDICTS]
    lines, ok = _summary_lines([_VERDICTS[p] for p in _VERDICTS if p in data["parts"]]
                               + missing)
    # nbgrader validate cuts an error's lines at 85 characters: these stay shorter
    text = "\n".join(part for line in lines for part in wrap(line, width=SUMMARY_WIDTH))
    if not ok:
        raise SelfCheckFailed(f"summary\n{text}")
    print(f"Self-check summary\n{text}")


def _cell_error(cell) -> str | None:
    """``Name: message`` of a code cell's error output, if it has one."""
    for out in cell.get("outputs", []):
        if out.get("output_type") == "error":
            return f"{out.get('ename', 'Error')}: {out.get('evalue', '')}"
    return None


def _verdicts_of(nb, recorded: list) -> list:
    """Each part's verdict in an executed notebook: the last one its self-check cell recorded,
    or what stopped that cell, a broken cell and a failing visible test."""
    latest = {v.part: v for v in recorded}
    found, broken = {}, []
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        meta = cell.metadata.get("nbgrader", {})
        gid, error = meta.get("grade_id", ""), _cell_error(cell)
        if gid.endswith(CELL_SUFFIX):
            part = gid[: -len(CELL_SUFFIX)]
            found[part] = latest.get(part) or Verdict(
                part, FAIL, f"its self-check cell raised {error or 'nothing and did not run'}",
                "")
        elif error is None or gid == SUMMARY_ID:
            continue
        elif meta.get("grade") and not meta.get("solution") and gid in found:
            if found[gid].status == PASS:  # its visible tests catch what the public cases miss
                found[gid] = Verdict(gid, FAIL, f"its visible tests raised {error}", "")
        elif not error.startswith("NotImplementedError"):  # a blank raises that: not answered
            broken.append(Verdict(gid or f"cell {index + 1}", FAIL, f"the cell raised {error}",
                                  ""))
    return list(found.values()) + broken


def validate(notebook: str | os.PathLike, timeout: float = 600) -> tuple[int, list]:
    """Run a notebook top to bottom in a fresh kernel (every cell, errors or not) and judge it.

    Parameters
    ----------
    notebook : path-like
        The ``.ipynb``; it runs in its own folder, where ``selfcheck.py`` must be.
    timeout : float
        Seconds any one cell may take.

    Returns
    -------
    status : int
        0 when every answered part passes its self-check (and its visible tests) and no cell
        raises; 1 otherwise; 2 when the notebook cannot be run (then the lines say why).
    lines : list of str
        One line per part (``part: verdict: reason``) and a closing line.
    """
    path = Path(notebook)
    try:
        import nbformat
        from nbclient import NotebookClient
        from nbclient.exceptions import CellTimeoutError, DeadKernelError
    except ImportError as exc:
        return 2, [f"validate needs Jupyter's nbclient and nbformat ({exc}); install them with "
                   "`python -m pip install nbclient` or run it where Jupyter is installed"]
    if path.suffix != ".ipynb" or not path.is_file():
        return 2, [f"expected a notebook file (.ipynb), got {str(path)!r}"]
    if not (path.parent / "selfcheck.py").is_file() or not (path.parent /
                                                             "selfcheck.json").is_file():
        return 2, [f"{path.parent} lacks selfcheck.py or selfcheck.json: keep the files of the "
                   "problem set's zip next to the notebook"]
    nb = nbformat.read(path, as_version=4)
    kernel = nb.metadata.get("kernelspec", {}).get("name", "python3")
    with tempfile.TemporaryDirectory() as tmp:
        record = Path(tmp) / "verdicts.jsonl"
        before = os.environ.get(VERDICTS_ENV)
        os.environ[VERDICTS_ENV] = str(record)  # the kernel inherits this environment
        try:
            NotebookClient(nb, timeout=timeout, allow_errors=True, kernel_name=kernel,
                           resources={"metadata": {"path": str(path.parent.resolve())}}
                           ).execute()
        except CellTimeoutError:
            return 1, [f"a cell ran longer than {timeout:g} s (an endless loop?); nothing else "
                       "was checked"]
        except DeadKernelError as exc:
            return 1, [f"the kernel died ({exc}); nothing else was checked"]
        finally:
            if before is None:
                os.environ.pop(VERDICTS_ENV, None)
            else:
                os.environ[VERDICTS_ENV] = before
        text = record.read_text(encoding="utf-8") if record.exists() else ""
    recorded = [Verdict(**json.loads(line)) for line in text.splitlines() if line.strip()]
    verdicts = _verdicts_of(nb, recorded)
    if not verdicts:
        return 1, [f"{path.name} has no self-check cell: is it this course's notebook?"]
    lines, ok = _summary_lines(verdicts)
    return (0 if ok else 1), lines


def main(argv: list | None = None) -> int:
    """``python selfcheck.py [NOTEBOOK.ipynb]``: validate a notebook; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="python selfcheck.py",
        description="Run the notebook in a fresh kernel and list every part's self-check "
                    "verdict; exit 1 if a part fails or a cell raises.")
    parser.add_argument("notebook", nargs="?",
                        help="the notebook (default: the one .ipynb next to selfcheck.py)")
    parser.add_argument("--timeout", type=float, default=600,
                        help="seconds one cell may run (default 600)")
    args = parser.parse_args(argv)
    notebook = args.notebook
    if notebook is None:
        found = sorted(DATA.parent.glob("*.ipynb"))
        if len(found) != 1:
            parser.error(f"expected one notebook next to selfcheck.py, found {len(found)}: "
                         "name it, e.g. python selfcheck.py ps1_homogeneous.ipynb")
        notebook = found[0]
    status, lines = validate(notebook, timeout=args.timeout)
    print("\n".join(lines))
    return status


if __name__ == "__main__":
    raise SystemExit(main())
