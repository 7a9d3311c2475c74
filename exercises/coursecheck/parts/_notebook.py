"""The reference model of an assignment's notebook, and the parts graded on it.

An assignment's parts module defines the notebook's functions as the reference library computes
them, each decorated with :meth:`Notebook.function` (or, when the notebook's function is the
library's own, declared with :meth:`Notebook.library`). A function that uses another notebook
function calls it by its notebook name, as the student's notebook does. The model is evaluated
in a namespace where any of those names can be replaced, so that:

* a part's reference is its ``call`` (what the test cell passes to ``check``) evaluated in the
  namespace;
* ``Part.uses`` is every notebook function the call reaches, read from the code;
* a catalogued mistake is the substitution of its variant for the function it corrupts, so the
  wrong output of every part that uses that function follows without an adapter.
"""

from __future__ import annotations

import dis
import re
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..compare import Allclose, Symbolic
from ..mistakes import MISTAKES

__all__ = ["CREDITS", "Notebook", "Part"]

#: How a part's cases turn into credit: "cases" = the fraction of cases passed; "balanced" =
#: for yes/no answers, the true and the false cases count apart and chance is taken off
#: (``max(0, TPR + TNR - 1)``), so that any constant answer scores 0.
CREDITS = ("cases", "balanced")


@dataclass(frozen=True)
class Part:
    """One autograded part.

    Attributes
    ----------
    reference : callable or sympy expression
        Computes the expected value, with the same calling convention as the student's answer
        (called on float arrays for ``"args"`` cases, substituted for ``"subs"`` cases).
    make_cases : callable
        ``make_cases(rng) -> list of dict``: the hidden cases, JSON-serializable.
    compare : callable
        ``compare(got, expected) -> bool`` (:class:`~coursecheck.compare.Allclose` or
        :class:`~coursecheck.compare.Projective`).
    mistakes : dict
        Name in :data:`coursecheck.mistakes.MISTAKES` -> the wrong variant's output, computed
        like ``reference`` (derived: the reference with the mistake's variant substituted).
    assignment : str
        The assignment id.
    call : str
        How the answer is shown in feedback (a function name, a lambda or a variable name).
    arg_names : tuple of str
        Names of the positional arguments, for the feedback.
    uses : tuple of str
        Names of the notebook's functions the part exercises (a wrong variant of one of them
        breaks this part); the first one is the answer itself.
    kind : str
        ``"function"`` or ``"sympy"``.
    credit : str
        One of :data:`CREDITS`.
    public_make_cases : callable or None
        For a part graded by symbolic equivalence (``compare`` a
        :class:`~coursecheck.compare.Symbolic`), the public self-check cases: ``{"subs": ...}``
        cases compared as numbers (the hidden case is the expression itself); for an estimator
        graded on properties of noisy data (:mod:`coursecheck.properties`), noiseless cases,
        compared by value. None: the public cases are drawn like the hidden ones.
    book : str
        The book section that teaches the part, ``<page>.html#<anchor>`` under the book's
        chapters (:func:`coursecheck.public.book_section`): every message about the part links
        there.
    """

    reference: Callable | sp.Basic | sp.MatrixBase
    make_cases: Callable[[np.random.Generator], list]
    compare: Callable = field(default_factory=Allclose)
    mistakes: dict = field(default_factory=dict)
    assignment: str = ""
    call: str = ""
    arg_names: tuple = ()
    uses: tuple = ()
    kind: str = "function"
    credit: str = "cases"
    public_make_cases: Callable | None = None
    book: str = ""


#: A part's section: a chapter page and an anchor in it.
_SECTION = re.compile(r"[a-z0-9_]+\.html#[a-z0-9-]+")


def _symbolic_case(rng: np.random.Generator) -> list:
    """The one hidden case of a symbolic part: send the expression itself (the seed draws the
    points of the numeric pre-check)."""
    return [{"expr": {"sample_seed": int(rng.integers(2**62))}}]


def _names(code: types.CodeType) -> list:
    """Global names a code object (and the functions and lambdas inside it) loads, in order.

    Attribute names (``pc.world_to_camera``) are not global loads, so a reference that calls the
    library's function of the same name does not count as using the notebook's.
    """
    names = [i.argval for i in dis.get_instructions(code)
             if i.opname in ("LOAD_GLOBAL", "LOAD_NAME")]
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names += _names(const)
    return names


def _rebind(function: Callable, namespace: dict, name: str) -> Callable:
    """The same function, looking its global names up in ``namespace``."""
    new = types.FunctionType(function.__code__, namespace, name, function.__defaults__,
                             function.__closure__)
    new.__kwdefaults__ = function.__kwdefaults__
    new.__doc__ = function.__doc__
    return new


class Notebook:
    """The notebook of one assignment: its reference functions and its parts, in order.

    Parameters
    ----------
    module_name : str
        ``__name__`` of the parts module; its last component is the assignment id.
    """

    def __init__(self, module_name: str):
        self._globals = vars(sys.modules[module_name])
        self._library: set = set()
        self.assignment = module_name.rsplit(".", 1)[-1]
        self.prefix = self.assignment.split("_", 1)[0] + "_"
        self.functions: dict[str, Callable] = {}
        self.parts: dict[str, Part] = {}

    def function(self, function: Callable) -> Callable:
        """Declare a notebook function (decorator); its name is the notebook's name."""
        self.functions[function.__name__] = function
        return function

    def library(self, *functions: Callable) -> None:
        """Declare notebook functions that are the library's own, with the same name and
        parameters (they call no other notebook function)."""
        for function in functions:
            self.functions[function.__name__] = function
            self._library.add(function.__name__)

    def namespace(self, substitute: dict | None = None) -> dict:
        """Return the notebook's namespace, with some functions replaced by wrong variants."""
        namespace = dict(self._globals)
        for name, function in self.functions.items():
            if name in self._library:
                namespace[name] = function
            else:
                namespace[name] = _rebind(function, namespace, name)
        for name, wrong in (substitute or {}).items():
            namespace[name] = _rebind(wrong, {**wrong.__globals__, **namespace}, name)
        return namespace

    def uses(self, call: str) -> tuple:
        """Return the notebook functions ``call`` reaches, the answer first."""
        code = compile(call, f"<{call}>", "eval")
        direct = [n for n in _names(code) if n in self.functions]
        reached, todo = set(), list(direct)
        while todo:
            name = todo.pop()
            if name not in reached:
                reached.add(name)
                if name not in self._library:
                    code = self.functions[name].__code__
                    todo += [n for n in _names(code) if n in self.functions]
        return (direct[0], *(n for n in self.functions if n in reached and n != direct[0]))

    def part(self, part_id: str, call: str, make_cases: Callable, compare=None,
             credit: str = "cases", public_make_cases: Callable | None = None, *,
             book: str) -> None:
        """Register a part whose answer is ``call`` (a notebook function name or a lambda).

        ``book`` is the section that teaches it (``<page>.html#<anchor>``).
        ``public_make_cases`` draws the public self-check cases when they must differ from the
        hidden ones in kind (noiseless scenes for an estimator graded on properties of noisy
        ones: the self-check can only compare values); default: ``make_cases``.
        """
        import inspect

        reference = eval(call, self.namespace())  # our own call expression, never a student's
        uses = self.uses(call)
        mistakes = {}
        for mistake in MISTAKES.values():
            substitute = {f: v for f, v in mistake.variants.items() if f in uses}
            if substitute:
                mistakes[mistake.name] = eval(call, self.namespace(substitute))
        arg_names = tuple(inspect.signature(reference).parameters)
        self._add(part_id, Part(reference, make_cases, compare or Allclose(), mistakes,
                                self.assignment, call, arg_names, uses, "function", credit,
                                public_make_cases, book))

    def sympy_part(self, part_id: str, variable: str, expression, make_cases: Callable,
                   compare=None, symbolic: dict | None = None, *, book: str) -> None:
        """Register a part whose answer is the sympy expression the notebook names ``variable``.

        ``book`` is the section that teaches it, as for :meth:`part`.

        With ``symbolic`` (``{symbol name: (low, high)}`` or ``(low, high, True)`` for either
        sign; a positive range states that the symbol is positive) the answer is graded by
        symbolic equivalence (:class:`~coursecheck.compare.Symbolic`), and ``make_cases``
        gives only the public self-check cases; otherwise by its values on ``make_cases``.
        """
        mistakes = {m.name: m.variants[variable]() for m in MISTAKES.values()
                     if variable in m.variants}
        public = None
        if symbolic is not None:
            compare, public, make_cases = Symbolic.from_ranges(symbolic), make_cases, _symbolic_case
        self._add(part_id, Part(expression, make_cases, compare or Allclose(rtol=1e-7), mistakes,
                                self.assignment, variable, (), (variable,), "sympy",
                                public_make_cases=public, book=book))

    def _add(self, part_id: str, part: Part) -> None:
        if not part_id.startswith(self.prefix):
            raise ValueError(f"part {part_id} of {self.assignment} must start with {self.prefix}")
        if part_id in self.parts:
            raise ValueError(f"duplicate part id {part_id}")
        if part.credit not in CREDITS:
            raise ValueError(f"{part_id}: credit must be one of {CREDITS}")
        if not _SECTION.fullmatch(part.book):
            raise ValueError(f"{part_id}: book must be the section that teaches the part, "
                             f"'<page>.html#<anchor>' (e.g. 'intrinsics.html#sec-k'); got "
                             f"{part.book!r}")
        self.parts[part_id] = part
