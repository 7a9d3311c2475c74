"""The one wire format between a jailed kernel and the trusted grader, with one set of limits.

A kernel answers each graded part with one JSON line ``{"part": str, "results": [...]}``; each
result is ``{"value": finite float or regular nesting of them}``, ``{"expr": tree}`` (a symbolic
answer, see :func:`check_expr`) or ``{"error": str}``. Both
sides use this module: the jail encodes what the student's code returned with
:func:`encode_value` and writes :func:`result_line`; the trusted side reads with
:func:`parse_line` or re-validates a results list with :func:`check_results`, because whatever
left the jail is data from a hostile process.

The module is standard library only (it is copied into the jail, next to the course's evaluator,
as ``autograder/protocol.py``), and it reads numpy values through ``memoryview`` of their raw
buffer, so it needs no numpy import and a subclass cannot lie through ``__array__``, ``view``
or ``tolist``.

Examples
--------
>>> line = result_line("p1", [{"value": encode_value([1, 2.5])}, {"error": "ValueError: x"}])
>>> parse_line(line)
('p1', [{'value': [1.0, 2.5]}, {'error': 'ValueError: x'}])

"""

from __future__ import annotations

import json
import math
import re
import struct

__all__ = [
    "MAX_NUMBERS", "MAX_DEPTH", "MAX_MESSAGE", "MAX_LINE", "MAX_RESULTS",
    "Rejected", "Malformed", "encode_value", "result_line", "parse_line", "check_results",
    "clean_text", "EXPR_NODES", "MAX_EXPR_NODES", "MAX_EXPR_DEPTH", "MAX_EXPR_INT", "SYMBOL_NAME",
    "check_expr",
]

#: Largest number of numbers in one returned value (one case's result).
MAX_NUMBERS = 100_000
#: Deepest nesting of lists (or array dimensions) in one value.
MAX_DEPTH = 8
#: Longest error message kept in a result (longer ones are cut, ending in "...").
MAX_MESSAGE = 300
#: Largest number of results (cases) for one part.
MAX_RESULTS = 1_000
#: Longest result line, in characters: room for a part whose results hold 2 x MAX_NUMBERS
#: numbers written with ``repr`` (at most 24 characters each, plus a separator).
MAX_LINE = 2 * MAX_NUMBERS * 26 + 64 * 1024
#: Largest total of numbers over one part's results.
MAX_TOTAL_NUMBERS = 2 * MAX_NUMBERS
# An int strictly beyond this cannot become a float (float(2**1024) overflows).
_MAX_INT = 2**1023
# A JSON integer literal longer than this many digits is beyond _MAX_INT (309 digits) anyway,
# and refusing it before int() keeps a huge literal from costing quadratic time.
_MAX_INT_DIGITS = 310
# struct codes of the buffer formats that hold real numbers (bool, integers, floats).
_NUMERIC_CODES = frozenset("?bBhHiIlLqQnNefd")
#: The node names a symbolic answer's tree may use, with their number of arguments (None: any
#: number, at least two). The trusted side rebuilds a tree from exactly these constructors.
EXPR_NODES = {
    "Add": None, "Mul": None, "Pow": 2, "Symbol": 1, "Rational": 2, "Float": 1, "Integer": 1,
    "pi": 0, "E": 0, "sin": 1, "cos": 1, "tan": 1, "exp": 1, "log": 1, "Abs": 1,
    "Matrix": None,
}
#: Largest number of nodes (every list and every leaf) in one symbolic answer.
MAX_EXPR_NODES = 20_000
#: Deepest nesting of one symbolic answer's tree.
MAX_EXPR_DEPTH = 200
#: Largest integer in a symbolic tree (a numerator, a denominator, an exponent, a matrix size).
MAX_EXPR_INT = 10**40
#: A symbol's name: an identifier that does not start with an underscore, at most 40 characters.
SYMBOL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,39}")
_SURROGATE = re.compile("[\ud800-\udfff]")
# What a terminal, a log viewer or a page would act on rather than show: C0 controls but tab
# and newline, DEL, the C1 controls (U+0080-U+009F: U+009B is CSI and U+009D OSC, which a
# terminal obeys like ESC [ and ESC ], e.g. an OSC 52 clipboard write) and the bidi controls
# that reorder what is shown (U+202A-U+202E embeddings and overrides, U+2066-U+2069 isolates,
# U+200E/U+200F marks, U+061C Arabic letter mark), which can make a file name or a line of code
# read as something else ("Trojan Source").
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f"
                      "\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
# A terminal escape sequence as ESC starts it (IPython's coloured tracebacks: ESC [ 0;31m),
# dropped whole: removing only the ESC would leave "[0;31m" in the text. CSI (ESC [ ... final
# byte), OSC (ESC ] ... BEL or ESC \) and the two-character escapes.
_ANSI = re.compile(r"\x1b\[[0-?]*[ -/]*[@-~]|\x1b\][^\x07\x1b]*(?:\x07|\x1b\\)?|\x1b[@-Z\\-_]")


class Rejected(ValueError):
    """A returned value that is not a finite real number or a regular array of them.

    The message is meant for the student (it completes "the answer ...").
    """


class Malformed(ValueError):
    """A result line or results list that is not exactly what :func:`result_line` writes."""


def clean_text(text, limit: int | None = None) -> str:
    r"""Make any text safe to print, log or record: valid UTF-8, no control character.

    The one cleaning of student-controlled text (file names, cell sources, outputs, MIME
    types, messages) before it reaches a terminal, a log, the gradebook or a page.

    Parameters
    ----------
    text : object
        Usually a str; anything else is passed through ``str`` (bytes are decoded as UTF-8 with
        replacement).
    limit : int, optional
        Cut to this many characters, ending in "...".

    Returns
    -------
    str
        Lone surrogates and undecodable bytes become U+FFFD; dropped: C0 controls but tab and
        newline (NUL, ESC...), DEL, the C1 controls U+0080-U+009F (CSI, OSC...) and the bidi
        controls U+202A-U+202E, U+2066-U+2069, U+200E, U+200F and U+061C. Every other
        character (accents, CJK, emoji) is kept.

    Examples
    --------
    >>> clean_text("a\udc80b\x00c") == "a\ufffdbc"
    True
    >>> clean_text(b"caf\xe9") == "caf\ufffd"
    True
    >>> clean_text("\x9b31mJos\u00e9\u202e \u5f20\x9d52;c;eA==\x07")  # CSI, RLO, OSC
    '31mJosé 张52;c;eA=='
    >>> clean_text("\x1b[0;31mKeyError\x1b[0m")  # an IPython traceback's colours
    'KeyError'
    >>> clean_text("x" * 10, limit=6)
    'xxx...'

    """
    if isinstance(text, bytes | bytearray):
        text = bytes(text).decode("utf-8", "replace")
    elif not isinstance(text, str):
        text = str(text)
    # A lone surrogate cannot be encoded to UTF-8 (json, sqlite and every file writer fail on
    # it): mark it the way a decoder marks a broken character.
    text = _SURROGATE.sub("\ufffd", text)
    text = _ANSI.sub("", text)
    text = _CONTROL.sub("", text)
    if limit is not None and len(text) > limit:
        text = text[: max(limit - 3, 0)] + "..."
    return text


def _short(text: str, limit: int = MAX_MESSAGE) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value) -> str:
    t = type(value)
    module = getattr(t, "__module__", "") or ""
    return t.__name__ if module in ("builtins", "") else f"{module}.{t.__name__}"


def _from_python(value):
    t = type(value)
    if t is int and abs(value) > _MAX_INT:
        raise Rejected("returned an integer too large for a float")
    number = float(value)
    if not math.isfinite(number):
        raise Rejected("returned nan or inf; expected finite numbers")
    return number


def _buffer_is_honest(t) -> bool:
    # From Python 3.12 a Python class may define __buffer__ (PEP 688) and so hand out any
    # bytes it likes; only buffers exported by C code (slot wrappers) are read.
    for cls in t.__mro__:
        if "__buffer__" in cls.__dict__:
            return type(cls.__dict__["__buffer__"]).__name__ == "wrapper_descriptor"
    return True


def _is_masked(t) -> bool:
    return any(c.__name__ == "MaskedArray" and str(c.__module__).startswith("numpy")
               for c in t.__mro__)


def _dtype_text(value, fmt: str) -> str:
    try:
        return _short(str(value.dtype), 40)
    except Exception:  # noqa: BLE001 - only for a message; the value may be anything
        return fmt


def _reshape(flat, shape):
    if not shape:
        return flat[0]
    if len(shape) == 1:
        return list(flat)
    step = len(flat) // shape[0] if shape[0] else 0
    return [_reshape(flat[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0])]


def _from_buffer(value):
    """Read a numeric buffer (numpy array or scalar, array.array...) into nested floats."""
    t = type(value)
    if not _buffer_is_honest(t):
        raise Rejected(f"returned an object of type {_type_name(value)} with its own buffer; "
                       "return a plain numpy array")
    if _is_masked(t):
        raise Rejected("returned a masked array; return a plain numpy array")
    try:
        view = memoryview(value)
    except (TypeError, ValueError, BufferError):
        raise Rejected(f"returned an array of dtype {_dtype_text(value, '?')}; "
                       "expected numbers") from None
    with view:
        fmt = view.format
        order, code = ("@", fmt) if fmt[:1] not in "@=<>!" else (fmt[0], fmt[1:])
        if code.startswith("Z"):
            raise Rejected(f"returned complex numbers (dtype {_dtype_text(value, fmt)}); "
                           "expected real numbers")
        if code == "O":
            raise Rejected("returned a numpy array of Python objects (dtype object); "
                           "convert it with np.array(..., dtype=float)")
        if code not in _NUMERIC_CODES or struct.calcsize(order + code) != view.itemsize:
            raise Rejected(f"returned an array of dtype {_dtype_text(value, fmt)}; "
                           "expected numbers")
        if view.ndim > MAX_DEPTH:
            raise Rejected("returned a value nested too deeply")
        shape = tuple(view.shape)
        size = math.prod(shape)
        if size > MAX_NUMBERS:
            raise Rejected(f"returned {size} numbers, more than the {MAX_NUMBERS} allowed")
        # tobytes() is the C-order copy of the raw items whatever the strides.
        flat = struct.unpack(f"{order}{size}{code}", view.tobytes())
    floats = [float(x) for x in flat]
    if not all(math.isfinite(x) for x in floats):
        raise Rejected("returned nan or inf; expected finite numbers")
    return shape, _reshape(floats, shape)


def _encode(value, depth: int):
    """Return (shape, encoded) for one value."""
    if depth > MAX_DEPTH:
        raise Rejected("returned a value nested too deeply")
    t = type(value)
    if t is bool or t is int or t is float:
        return (), _from_python(value)
    if t is list or t is tuple:
        if len(value) > MAX_NUMBERS:
            raise Rejected(f"returned more than {MAX_NUMBERS} numbers")
        parts = [_encode(v, depth + 1) for v in value]
        shapes = {s for s, _ in parts}
        if len(shapes) > 1:
            raise Rejected("returned a ragged sequence (items of shapes "
                           + ", ".join(str(s) for s in sorted(shapes, key=str)) + ")")
        inner = shapes.pop() if shapes else ()
        shape = (len(parts),) + inner
        if math.prod(shape) > MAX_NUMBERS:
            raise Rejected(f"returned more than {MAX_NUMBERS} numbers")
        if len(shape) > MAX_DEPTH + 1:
            raise Rejected("returned a value nested too deeply")
        return shape, [p for _, p in parts]
    if isinstance(value, str | bytes | bytearray):
        raise Rejected(f"returned a string ({_short(repr(value), 60)}); expected numbers")
    if value is None:
        raise Rejected("returned None; did you forget a return statement?")
    if str(getattr(t, "__module__", "")).split(".")[0] == "sympy":
        raise Rejected(
            "returned a sympy object; return numbers (for example np.array(M, dtype=float))")
    try:
        memoryview(value).release()
        has_buffer = True
    except TypeError:
        has_buffer = False
    except (ValueError, BufferError):
        has_buffer = True  # a buffer of a kind we cannot read: _from_buffer says which
    if has_buffer:
        return _from_buffer(value)
    raise Rejected(
        f"returned an object of type {_type_name(value)}; expected a numpy array, "
        "a list of numbers or a float")


def encode_value(obj):
    """Convert a returned value strictly to finite floats.

    Parameters
    ----------
    obj : object
        What the student's code returned. Accepted: Python ``bool``/``int``/``float``, objects
        exposing a numeric buffer (numpy arrays and scalars of boolean, integer or floating
        dtype, read through ``memoryview`` of their raw buffer), and lists or tuples of those
        with a regular shape.

    Returns
    -------
    float or nested list of float

    Raises
    ------
    Rejected
        For anything else (``None``, strings, complex, object or string dtype, ragged
        sequences, sympy objects, non-finite numbers, more than ``MAX_NUMBERS`` numbers,
        nesting deeper than ``MAX_DEPTH``, integers beyond float range), with a reason the
        student can read.

    Examples
    --------
    >>> encode_value([[1, 2], (3.5, True)])
    [[1.0, 2.0], [3.5, 1.0]]
    >>> import array
    >>> encode_value(array.array("i", [4, 5]))
    [4.0, 5.0]
    >>> encode_value(None)
    Traceback (most recent call last):
    ...
    autograder.protocol.Rejected: returned None; did you forget a return statement?
    >>> encode_value([1, [2]])
    Traceback (most recent call last):
    ...
    autograder.protocol.Rejected: returned a ragged sequence (items of shapes (), (1,))
    >>> encode_value(10**400)
    Traceback (most recent call last):
    ...
    autograder.protocol.Rejected: returned an integer too large for a float
    >>> encode_value(float("nan"))
    Traceback (most recent call last):
    ...
    autograder.protocol.Rejected: returned nan or inf; expected finite numbers

    """
    try:
        return _encode(obj, 0)[1]
    except RecursionError:
        raise Rejected("returned a value nested too deeply") from None


def result_line(part: str, results) -> str:
    """Return the JSON line that carries one part's results (no NaN, no newline inside).

    Examples
    --------
    >>> result_line("p", [{"value": 1.0}])
    '{"part": "p", "results": [{"value": 1.0}]}'

    """
    return json.dumps({"part": str(part), "results": results}, allow_nan=False)


def _reject_constant(name):
    raise Malformed(f"non-finite constant {name}")


def _parse_int(text: str):
    if len(text.lstrip("-")) > _MAX_INT_DIGITS:
        raise Malformed("integer too large for a float")
    return int(text)


def _check_value(value, depth: int, budget: list):
    """Return the value as floats, counting numbers against budget[0]."""
    if depth > MAX_DEPTH:
        raise Malformed("value nested too deeply")
    t = type(value)
    if t is int or t is float:
        if t is int and abs(value) > _MAX_INT:
            raise Malformed("integer too large for a float")
        number = float(value)
        if not math.isfinite(number):
            raise Malformed("non-finite number")
        budget[0] -= 1
        if budget[0] < 0:
            raise Malformed("too many numbers")
        return number
    if t is list:
        if len(value) > MAX_NUMBERS:
            raise Malformed("too many numbers")
        return [_check_value(v, depth + 1, budget) for v in value]
    raise Malformed(f"not a number: {t.__name__}")


def _expr_int(value, what: str) -> int:
    if type(value) is not int or abs(value) > MAX_EXPR_INT:
        raise Malformed(f"expression: {what} must be an integer of at most 40 digits")
    return value


def _check_number_node(node):
    """Return a number leaf of a symbolic tree: an int of at most 40 digits or a finite float."""
    if type(node) is int:
        return _expr_int(node, "a number")
    if not math.isfinite(node):
        raise Malformed("expression: non-finite number")
    return node


#: The nodes whose arguments are data (a name, integers, a float), not sub-trees.
_ATOM_NODES = ("Symbol", "Rational", "Integer", "Float")


def _check_atom_node(name: str, args: list) -> list:
    """Return a clean copy of a ``Symbol``, ``Rational``, ``Integer`` or ``Float`` node.

    Parameters
    ----------
    name : str
        One of :data:`_ATOM_NODES`.
    args : list
        Its arguments (their number already checked against :data:`EXPR_NODES`).

    Returns
    -------
    node : list

    """
    if name == "Symbol":
        if type(args[0]) is not str or not SYMBOL_NAME.fullmatch(args[0]):
            raise Malformed("expression: a symbol's name must be an identifier that does not "
                            "start with an underscore")
        return [name, args[0]]
    if name == "Rational":
        p, q = _expr_int(args[0], "a numerator"), _expr_int(args[1], "a denominator")
        if q == 0:
            raise Malformed("expression: a Rational with denominator 0")
        return [name, p, q]
    if name == "Integer":
        return [name, _expr_int(args[0], "an Integer")]
    if type(args[0]) is not float or not math.isfinite(args[0]):
        raise Malformed("expression: a Float must hold a finite float")
    return [name, args[0]]


def _check_matrix_node(args: list, depth: int, budget: list) -> list:
    """Return a clean copy of a ``Matrix`` node: rows, columns, then its entries row by row.

    Parameters
    ----------
    args : list
        The node's arguments.
    depth : int
        The node's depth (a matrix is only at the top: 0).
    budget : list of int
        ``[nodes left]``, shared by the whole tree.

    Returns
    -------
    node : list

    """
    if depth:
        raise Malformed("expression: a Matrix only at the top")
    if len(args) < 2:
        raise Malformed("expression: Matrix needs rows and columns")
    rows, cols = _expr_int(args[0], "rows"), _expr_int(args[1], "columns")
    if not 0 < rows <= 64 or not 0 < cols <= 64 or len(args) != 2 + rows * cols:
        raise Malformed("expression: Matrix needs rows * columns entries (at most 64 x 64)")
    return ["Matrix", rows, cols, *(_check_node(a, depth + 1, budget) for a in args[2:])]


def _check_node(node, depth: int, budget: list):
    """Return a clean copy of one node of a symbolic tree, counting nodes against budget[0]."""
    budget[0] -= 1
    if budget[0] < 0:
        raise Malformed(f"expression: more than {MAX_EXPR_NODES} nodes")
    if depth > MAX_EXPR_DEPTH:
        raise Malformed(f"expression: nested deeper than {MAX_EXPR_DEPTH}")
    t = type(node)
    if t is int or t is float:  # type(), not isinstance: a bool is not a number here
        return _check_number_node(node)
    if t is not list or not node or type(node[0]) is not str:
        raise Malformed("expression: a node must be a number or a list [name, ...]")
    name, args = node[0], node[1:]
    if name not in EXPR_NODES:
        raise Malformed(f"expression: unknown node {clean_text(name, 40)!r}")
    arity = EXPR_NODES[name]
    if arity is not None and len(args) != arity:
        raise Malformed(f"expression: {name} takes {arity} argument(s), got {len(args)}")
    if name in _ATOM_NODES:
        return _check_atom_node(name, args)
    if name == "Matrix":
        return _check_matrix_node(args, depth, budget)
    if arity is None and len(args) < 2:
        raise Malformed(f"expression: {name} takes at least two arguments")
    return [name, *(_check_node(a, depth + 1, budget) for a in args)]


def check_expr(tree):
    """Validate a symbolic answer's tree from a hostile process; return a clean copy.

    Parameters
    ----------
    tree : object
        A number (int of at most 40 digits, or finite float), or a list ``[name, arg, ...]``
        whose name is a key of :data:`EXPR_NODES`: ``["Symbol", name]`` (an identifier not
        starting with ``_``), ``["Integer", n]``, ``["Rational", p, q]``, ``["Float", x]``,
        ``["pi"]``, ``["E"]``, ``["Add", a, b, ...]``, ``["Mul", a, b, ...]``, ``["Pow", a,
        b]``, ``["sin", a]`` ... and, at the top only, ``["Matrix", rows, cols, entry, ...]``
        (row by row). At most :data:`MAX_EXPR_NODES` nodes, nested at most
        :data:`MAX_EXPR_DEPTH` deep.

    Returns
    -------
    tree : int or float or list
        The same tree, rebuilt from validated parts.

    Raises
    ------
    Malformed
        For anything else, saying what is wrong.

    Examples
    --------
    >>> check_expr(["Add", ["Symbol", "x"], ["Rational", 1, 2]])
    ['Add', ['Symbol', 'x'], ['Rational', 1, 2]]
    >>> check_expr(["Symbol", "__import__"])
    Traceback (most recent call last):
    ...
    autograder.protocol.Malformed: expression: a symbol's name must be an identifier that does \
not start with an underscore
    >>> check_expr(["eval", "1"])
    Traceback (most recent call last):
    ...
    autograder.protocol.Malformed: expression: unknown node 'eval'

    """
    try:
        return _check_node(tree, 0, [MAX_EXPR_NODES])
    except RecursionError:
        raise Malformed("expression: nested too deeply") from None


def check_results(results):
    r"""Validate a results list from a hostile process; return a clean copy.

    Parameters
    ----------
    results : object
        Should be a list of ``{"value": number or nested list of numbers}``,
        ``{"expr": tree}`` (see :func:`check_expr`) or ``{"error": str}``, at most
        ``MAX_RESULTS`` entries.

    Returns
    -------
    list of dict
        Numbers as Python floats (range-checked before conversion), error messages cleaned
        with :func:`clean_text` and cut to ``MAX_MESSAGE``.

    Raises
    ------
    Malformed
        For anything else: other types (bool is not a number), extra keys, non-finite numbers,
        integers beyond float range, more than ``MAX_NUMBERS`` numbers in one value or
        ``MAX_TOTAL_NUMBERS`` in all, nesting deeper than ``MAX_DEPTH``.

    Examples
    --------
    >>> check_results([{"value": [1, 2]}, {"error": "bad\x00"}])
    [{'value': [1.0, 2.0]}, {'error': 'bad'}]
    >>> check_results([{"value": 10**401}])
    Traceback (most recent call last):
    ...
    autograder.protocol.Malformed: integer too large for a float
    >>> check_results([{"value": True}])
    Traceback (most recent call last):
    ...
    autograder.protocol.Malformed: not a number: bool

    """
    if type(results) is not list:
        raise Malformed("results are not a list")
    if len(results) > MAX_RESULTS:
        raise Malformed(f"more than {MAX_RESULTS} results")
    total = [MAX_TOTAL_NUMBERS]
    clean = []
    try:
        for item in results:
            if type(item) is not dict or len(item) != 1:
                raise Malformed("bad result entry")
            if "value" in item:
                before = total[0]
                value = _check_value(item["value"], 0, total)
                if before - total[0] > MAX_NUMBERS:
                    raise Malformed("too many numbers")
                clean.append({"value": value})
            elif "expr" in item:
                clean.append({"expr": check_expr(item["expr"])})
            elif "error" in item and type(item["error"]) is str:
                clean.append({"error": clean_text(item["error"], MAX_MESSAGE)})
            else:
                raise Malformed("bad result entry")
    except RecursionError:
        raise Malformed("value nested too deeply") from None
    return clean


def parse_line(line):
    """Parse one result line strictly.

    Parameters
    ----------
    line : str or bytes
        One line as :func:`result_line` writes it.

    Returns
    -------
    part : str
    results : list of dict
        As :func:`check_results` returns them.

    Raises
    ------
    Malformed
        For anything but that exact shape, or a line longer than ``MAX_LINE``.

    Examples
    --------
    >>> parse_line('{"part": "a", "results": [{"value": NaN}]}')
    Traceback (most recent call last):
    ...
    autograder.protocol.Malformed: non-finite constant NaN

    """
    if isinstance(line, bytes | bytearray):
        if len(line) > MAX_LINE:
            raise Malformed("line too long")
        line = bytes(line).decode("utf-8", "replace")
    if type(line) is not str:
        raise Malformed("not text")
    if len(line) > MAX_LINE:
        raise Malformed("line too long")
    try:
        doc = json.loads(line, parse_constant=_reject_constant, parse_int=_parse_int)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise Malformed(f"not JSON: {_short(exc, 80)}") from None
    if type(doc) is not dict or set(doc) != {"part", "results"}:
        raise Malformed("not a {part, results} object")
    part, results = doc["part"], doc["results"]
    if type(part) is not str or type(results) is not list:
        raise Malformed("bad part or results")
    return clean_text(part, 200), check_results(results)
