"""How a returned value is compared with the reference's: entry by entry, or up to scale."""

from __future__ import annotations

import contextlib
import contextvars
from dataclasses import dataclass

import numpy as np
from projective_camera.homogeneous import projectively_equal

__all__ = ["Allclose", "NotEquivalent", "Projective", "Symbolic", "judged_in_process",
           "rebuild"]


@dataclass(frozen=True)
class Allclose:
    """Entry-by-entry comparison: same shape and ``np.allclose(got, expected, rtol, atol)``.

    Parameters
    ----------
    rtol : float, optional (default: 1e-6)
        Relative tolerance.
    atol : float, optional (default: 1e-8)
        Absolute tolerance.

    Examples
    --------
    >>> Allclose()([1.0, 2.0], [1.0, 2.0 + 1e-9])
    True
    >>> Allclose()([1.0, 2.0], [[1.0, 2.0]])
    False
    """

    rtol: float = 1e-6
    atol: float = 1e-8

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return f"entry by entry with rtol={self.rtol:g}, atol={self.atol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` matches ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=self.rtol, atol=self.atol))


@dataclass(frozen=True)
class Projective:
    """Comparison up to scale with ``projective_camera.projectively_equal``.

    Parameters
    ----------
    axis : None or int, optional (default: None)
        None compares the whole array as one projective object (one scale factor, for a vector
        or a matrix); ``-1`` compares a batch of row points, each with its own scale.
    rtol : float, optional (default: 1e-6)
        Relative tolerance on the unit-normalized entries.
    atol : float, optional (default: 1e-9)
        Absolute tolerance on the unit-normalized entries.

    Examples
    --------
    >>> Projective()([[1.0, 2.0], [3.0, 4.0]], [[-2.0, -4.0], [-6.0, -8.0]])
    True
    >>> Projective(axis=-1)([[1.0, 2.0], [3.0, 4.0]], [[2.0, 4.0], [-3.0, -4.0]])
    True
    >>> Projective()([0.0, 0.0], [1.0, 0.0])
    False
    """

    axis: int | None = None
    rtol: float = 1e-6
    atol: float = 1e-9

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        what = "each row up to its own scale" if self.axis is not None else "up to scale"
        return f"{what}, by projective equality with rtol={self.rtol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` is projectively equal to ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        if a.shape != b.shape or a.size == 0:
            return False
        try:
            same = projectively_equal(a, b, rtol=self.rtol, atol=self.atol, axis=self.axis)
            return bool(np.all(same))
        except ValueError:  # an all-zero vector represents no projective point
            return False


#: The constructors a symbolic tree is rebuilt from (the protocol's node names); nothing else
#: is ever called on a student's tree: no sympify, no parse_expr, no eval.
def _constructors():
    import sympy as sp

    return {"Add": sp.Add, "Mul": sp.Mul, "Pow": sp.Pow, "sin": sp.sin, "cos": sp.cos,
            "tan": sp.tan, "exp": sp.exp, "log": sp.log, "Abs": sp.Abs}


#: Largest |integer exponent| (and denominator of a rational one) in a symbolic answer: more
#: than any answer of this course needs, few enough that expanding stays cheap.
MAX_EXPONENT = 64


class NotEquivalent(ValueError):
    """A symbolic answer that cannot be the expected one; the message is for the student."""


def rebuild(tree, symbols: dict):
    """Rebuild a validated symbolic tree with whitelisted sympy constructors only.

    Parameters
    ----------
    tree : int or float or list
        A tree as :func:`autograder.protocol.check_expr` returns it.
    symbols : dict
        Name -> sympy Symbol carrying the part's stated assumptions; a name not in it is
        refused (the question defines every symbol the answer may use).

    Returns
    -------
    sympy expression or sympy ImmutableMatrix

    Raises
    ------
    NotEquivalent
        For an undefined symbol or an exponent beyond :data:`MAX_EXPONENT`.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", positive=True)
    >>> rebuild(["Pow", ["Symbol", "x"], ["Rational", 1, 2]], {"x": x}) == sp.sqrt(x)
    True
    """
    import sympy as sp

    made = _constructors()

    def node(t):
        if type(t) is int:
            return sp.Integer(t)
        if type(t) is float:
            return sp.Rational(repr(t))  # 0.5 -> 1/2 exactly as written, not its binary value
        name, args = t[0], t[1:]
        if name == "Symbol":
            if args[0] not in symbols:
                raise NotEquivalent(f"it uses the symbol {args[0]}, which the question does "
                                    f"not define (defined: {', '.join(sorted(symbols))})")
            return symbols[args[0]]
        if name in ("Integer", "Float"):
            return node(args[0])
        if name == "Rational":
            return sp.Rational(args[0], args[1])
        if name == "pi":
            return sp.pi
        if name == "E":
            return sp.E
        if name == "Matrix":
            rows, cols = args[0], args[1]
            return sp.ImmutableMatrix(rows, cols, [node(a) for a in args[2:]])
        built = [node(a) for a in args]
        if name == "Pow" and built[1].is_Rational and (
                abs(built[1].p) > MAX_EXPONENT or built[1].q > MAX_EXPONENT):
            raise NotEquivalent(f"it has the exponent {built[1]}; this part accepts exponents "
                                f"up to {MAX_EXPONENT}")
        return made[name](*built)

    return node(tree)


def _entries(value) -> tuple:
    import sympy as sp

    if isinstance(value, sp.MatrixBase):
        return value.shape, list(value)
    return (), [value]


def _number(expr, point: dict):
    import sympy as sp

    value = expr.evalf(30, subs=point) if expr.free_symbols else expr.evalf(30)
    if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo) or not value.is_number:
        return None
    re, im = value.as_real_imag()
    if abs(im) > 1e-20 * max(1.0, abs(re)):
        return None
    return float(re)


def _judge(got, expected, spec: dict) -> tuple:
    """In the child process: (True or False, message). See :meth:`Symbolic.verdict`."""
    import numpy as np
    import sympy as sp

    symbols = {}
    for name, (low, _high, signed) in spec["ranges"].items():
        positive = low > 0 and not signed
        symbols[name] = sp.Symbol(name, positive=True) if positive else sp.Symbol(name, real=True)
    try:
        mine = rebuild(got, symbols)
    except NotEquivalent as exc:
        return False, str(exc)
    theirs = rebuild(expected, symbols)
    (shape, a), (want, b) = _entries(mine), _entries(theirs)
    if shape != want:
        what = f"a Matrix of shape {shape}" if shape else "a single expression"
        return False, f"it is {what}, not the Matrix of shape {want} the question asks for"
    rng = np.random.default_rng(spec["seed"])
    for _ in range(spec["samples"]):
        point = {}
        for name, (low, high, signed) in spec["ranges"].items():
            v = rng.uniform(low, high) * (rng.choice([-1, 1]) if signed else 1)
            point[symbols[name]] = sp.Float(float(v), 30)
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            want_value = _number(y, point)
            if want_value is None:
                continue  # the reference is not defined here: no test at this point
            got_value = _number(x, point)
            shown = ", ".join(f"{s}={float(v):.4g}" for s, v in point.items())
            where = f"entry {i}" if shape else "the expression"
            if got_value is None:
                return False, f"{where} is not a finite real number at {shown}"
            if abs(got_value - want_value) > spec["rtol"] * max(1.0, abs(want_value)):
                return False, (f"{where} is another function of the symbols: at {shown} it "
                               f"evaluates to {got_value:.6g}, which is wrong")
    if spec.get("numeric_only"):
        return True, ""
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        difference = x - y
        if not any(step(difference) == 0 for step in (
                lambda d: d, sp.cancel, lambda d: sp.expand(sp.together(d)), sp.trigsimp,
                sp.simplify)):
            where = f"entry {i}" if shape else "the expression"
            return False, (f"{where} agrees with the reference at the sample points, but "
                           "sympy cannot reduce its difference from the reference to 0: it is "
                           "another expression")
    return True, ""


def _guarded_judge(got, expected, spec: dict) -> tuple:
    """:func:`_judge`, with a tree too deep for sympy as ``(None, "too large")`` and any other
    sympy failure as a wrong answer; a MemoryError is left to the caller (whose limit it is)."""
    try:
        return _judge(got, expected, spec)
    except MemoryError:
        raise
    except RecursionError:
        return None, "too large"
    except Exception as exc:  # noqa: BLE001 - a sympy failure on a student's tree is a 0
        return False, f"sympy could not work with it ({type(exc).__name__})"


def _child(write_fd: int, got, expected, spec) -> None:  # pragma: no cover - forked child
    """Judge in the forked child, write the JSON verdict to ``write_fd`` and never return."""
    import json
    import os
    import resource

    code = 0
    try:
        # the budget comes on top of the address space the fork inherits: a limit below it
        # would fail the first allocation (or a lazy import) whatever the answer
        with open("/proc/self/statm") as statm:
            inherited = int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        limit = inherited + spec["memory"]
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        try:
            verdict = _guarded_judge(got, expected, spec)
        except MemoryError:
            verdict = (None, "too large")
        data = json.dumps(verdict).encode()
        while data:
            data = data[os.write(write_fd, data):]
    except BaseException:  # noqa: BLE001 - the child must end here whatever happened
        code = 1
    finally:
        os._exit(code)


def _run_child(got, expected, spec: dict, timeout: float):
    """Fork, judge in the child, and return its verdict, or (None, why) after ``timeout`` s.

    A bare fork (not multiprocessing) so that it also works inside daemonic worker processes,
    which multiprocessing forbids to have children.
    """
    import json
    import os
    import select
    import signal
    import time

    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        os.close(read_fd)
        _child(write_fd, got, expected, spec)
    os.close(write_fd)
    chunks, deadline, done = [], time.monotonic() + timeout, False
    try:
        while not done:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([read_fd], [], [], left)[0]:
                break
            chunk = os.read(read_fd, 65536)
            chunks.append(chunk)
            done = not chunk
    finally:
        os.close(read_fd)
        if not done:
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    if not done:
        return None, "too slow"
    try:
        equal, message = json.loads(b"".join(chunks).decode())
    except ValueError:
        return None, "too large"
    return equal, message


#: True while the caller bounds the time and memory of the whole scoring (the grader's scoring
#: worker, :func:`autograder.course.checker.scoring_budget`): see :func:`judged_in_process`.
_IN_PROCESS = contextvars.ContextVar("judged_in_process", default=False)


@contextlib.contextmanager
def judged_in_process():
    """Within the block, :class:`Symbolic` judges in this process, with no limit of its own.

    For a caller that bounds the whole scoring of a part itself (one budget for every
    verdict, the named mistakes' too, and kills the process beyond it): a per-verdict limit
    inside it would only make the score depend on the machine's speed. A MemoryError is raised
    to the caller.
    """
    token = _IN_PROCESS.set(True)
    try:
        yield
    finally:
        _IN_PROCESS.reset(token)


@dataclass(frozen=True)
class Symbolic:
    """Comparison of sympy answers by symbolic equivalence, bounded in time and memory.

    Both answers arrive as protocol trees (``{"expr": tree}``) and are rebuilt with
    :func:`rebuild` in a child process with every symbol given the part's stated assumptions
    (positive where its range is positive, real otherwise). The child first evaluates both
    at random points of the ranges (a fast way to reject a wrong answer), then tries to reduce
    ``student - reference`` to 0 with ``cancel``, ``expand``, ``trigsimp`` and ``simplify``.
    A child that runs out of time or memory means the answer is too complex: no credit.
    Within :func:`judged_in_process` (the grader's scoring worker, which bounds the whole part)
    the verdict is reached in this process and ``timeout`` and ``memory`` do not apply.

    Parameters
    ----------
    ranges : tuple
        ``((name, low, high, signed), ...)``: the symbols, where the sample points lie, and
        whether a value may take either sign.
    timeout : float, optional (default: 20.0)
        Seconds the child may take.
    samples : int, optional (default: 5)
        Random points of the numeric pre-check.
    rtol : float, optional (default: 1e-9)
        Relative tolerance of the numeric pre-check (30-digit arithmetic).
    memory : int, optional (default: 2 GiB)
        Bytes the child may add to the address space it inherits from this process.

    Examples
    --------
    >>> import sympy as sp
    >>> from coursecheck.kernel import encode_expr
    >>> x = sp.Symbol("x")
    >>> same = Symbolic.from_ranges({"x": (0.5, 2.0)})
    >>> same(encode_expr(sp.sqrt(x**2)), encode_expr(x))
    True
    >>> same(encode_expr(x + sp.Rational(1, 10**20)), encode_expr(x))
    False
    """

    ranges: tuple
    timeout: float = 20.0
    samples: int = 5
    rtol: float = 1e-9
    memory: int = 2 * 1024**3

    @classmethod
    def from_ranges(cls, ranges: dict, **options) -> Symbolic:
        """Build from ``{name: (low, high)}`` or ``{name: (low, high, True)}`` (either sign),
        the form of :func:`coursecheck.generators.subs_cases`."""
        return cls(tuple((n, float(r[0]), float(r[1]), bool(r[2:] and r[2]))
                         for n, r in ranges.items()), **options)

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return "by symbolic equivalence (sympy reduces the difference to 0)"

    def _spec(self, expected, numeric_only: bool, seed) -> dict:
        import hashlib
        import json

        if not isinstance(seed, int) or isinstance(seed, bool):
            digest = hashlib.sha256(json.dumps(expected).encode()).digest()
            seed = int.from_bytes(digest[:8], "big")
        return {"ranges": {n: (lo, hi, s) for n, lo, hi, s in self.ranges},
                "samples": self.samples, "rtol": self.rtol, "memory": self.memory,
                "seed": seed, "numeric_only": numeric_only}

    def verdict(self, got, expected, numeric_only: bool = False, seed: int | None = None):
        """Return ``(equal, message)``: whether the tree ``got`` is equivalent to ``expected``,
        and, when it is not, why (never the expected expression).

        ``numeric_only`` stops after the numeric pre-check (to name a catalogued mistake);
        ``seed`` draws the sample points (default: from the expected tree).
        """
        spec = self._spec(expected, numeric_only, seed)
        if _IN_PROCESS.get():
            equal, message = _guarded_judge(got, expected, spec)
            if equal is None:
                return False, f"it is too complex to check ({message}); simplify it"
            return bool(equal), message
        equal, message = _run_child(got, expected, spec, self.timeout)
        if equal is None:
            return False, (f"it is too complex to check ({message}: more than "
                           f"{self.timeout:g} s or {self.memory // 1024**2} MiB); simplify it")
        return bool(equal), message

    def __call__(self, got, expected) -> bool:
        """Return True when the tree ``got`` is symbolically equivalent to ``expected``."""
        return self.verdict(got, expected)[0]
