"""The seam between the autograder and a course: the checker interface, and its loader.

The autograder knows nothing of any course's library; everything course-specific comes from
one object the course names in its ``nbgrader_config.py``::

    c.Autograder.checker = "coursecheck.grading:CHECKER"

loaded with importlib in the trusted process (never in a jail) and checked by
:func:`validate` before a run starts. The interface is :class:`Checker`.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from .course import CourseError

__all__ = ["PartSpec", "Score", "Checker", "CheckerError", "load_checker", "validate",
           "check_score"]


@dataclass(frozen=True)
class PartSpec:
    """What the grader needs to know of one part.

    Attributes
    ----------
    answer : str
        The name in the notebook's namespace that the part grades (a function, or a sympy
        expression variable).
    kind : str
        ``"function"`` or ``"sympy"``.

    """

    answer: str
    kind: str = "function"


@dataclass(frozen=True)
class Score:
    """The checker's verdict on one part.

    Attributes
    ----------
    fraction : float
        Credit in [0, 1]; points = the test cell's points x fraction.
    passed, total : int
        Cases passed, cases sent.
    messages : list of str
        Feedback lines.
    mistakes : list of str
        Names of recognised mistakes.

    """

    fraction: float
    passed: int = 0
    total: int = 0
    messages: list = field(default_factory=list)
    mistakes: list = field(default_factory=list)


@runtime_checkable
class Checker(Protocol):
    """The interface a course's checker provides (attributes and methods).

    ``parts(assignment) -> dict[part_id, PartSpec]``
        The autograded parts of an assignment (part id = the test cell's grade_id).
    ``cases(student, assignment, part, attempt=0) -> (seed, cases)``
        The hidden cases for one student: JSON-able ``{"args": [...], "kwargs": {...}}``,
        ``{"subs": {...}}`` or ``{"expr": {...}}`` (send a sympy answer itself, as a tree; see
        :func:`autograder.protocol.check_expr`); ``attempt`` 0 is the first drawing.
    ``score(assignment, part, cases, results) -> Score``
        Scored from the cases that were sent (never recomputed from a seed).
    ``feedback(score, points) -> str``
        The text shown under the test cell.
    ``kernel_files() -> dict[relative path, text]``
        Files put on the kernel's ``sys.path`` (the course's evaluator and what the test cells
        import).
    ``evaluator``
        ``"module:function"`` importable from ``kernel_files``, called as
        ``evaluate(answer, cases) -> [{"value": ...} | {"expr": tree} | {"error": str}, ...]``
        (validated by ``protocol.check_results`` on the way out of the jail).
    ``preimport``
        Modules the kernel imports before student code.
    ``trusted_modules``
        Modules that must not be importable in a jail (the reference library, the scoring
        code); the grader proves it at the start of every run.
    """

    evaluator: str
    preimport: list
    trusted_modules: list

    def parts(self, assignment: str) -> dict:
        """Part id -> :class:`PartSpec` of the assignment's autograded parts."""

    def cases(self, student: str, assignment: str, part: str, attempt: int = 0):
        """Return ``(seed, cases)`` for one student's part."""

    def score(self, assignment: str, part: str, cases: list, results: list):
        """Score the results of the cases that were sent."""

    def feedback(self, score, points: float) -> str:
        """Return the text shown under the test cell."""

    def kernel_files(self) -> dict:
        """Relative path -> text of the files on the kernel's sys.path."""


class CheckerError(CourseError):
    """The course's checker is missing, cannot be imported, or does not fit the interface."""


_METHODS = ("parts", "cases", "score", "feedback", "kernel_files")
_LISTS = ("preimport", "trusted_modules")


def load_checker(spec: str):
    """Import ``"module:attribute"`` and return the validated checker.

    Raises
    ------
    CheckerError
        Naming what is missing: the option, the module, the attribute or a member.

    Examples
    --------
    >>> load_checker("")
    Traceback (most recent call last):
    ...
    autograder.checker.CheckerError: the course names no checker: set c.Autograder.checker = "module:ATTRIBUTE" in its nbgrader_config.py
    >>> load_checker("json:nothing_here")
    Traceback (most recent call last):
    ...
    autograder.checker.CheckerError: checker 'json:nothing_here': module json has no attribute nothing_here

    """  # noqa: E501 - doctest output is one line
    if not spec or not isinstance(spec, str):
        raise CheckerError('the course names no checker: set c.Autograder.checker = '
                           '"module:ATTRIBUTE" in its nbgrader_config.py')
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise CheckerError(f"checker {spec!r} is not of the form 'module:attribute'")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - any import failure is reported the same way
        raise CheckerError(f"checker {spec!r}: cannot import {module_name}: "
                           f"{type(exc).__name__}: {exc}") from None
    obj = module
    for name in attribute.split("."):
        try:
            obj = getattr(obj, name)
        except AttributeError:
            raise CheckerError(f"checker {spec!r}: module {module_name} has no attribute "
                               f"{attribute}") from None
    return validate(obj, spec)


def validate(checker, name: str = "checker"):
    """Check that ``checker`` has every member of :class:`Checker`; return it.

    Raises
    ------
    CheckerError
        Listing every missing or ill-typed member.

    """
    problems = []
    for method in _METHODS:
        if not callable(getattr(checker, method, None)):
            problems.append(f"no method {method}()")
    evaluator = getattr(checker, "evaluator", None)
    if not isinstance(evaluator, str) or ":" not in evaluator:
        problems.append("evaluator is not a 'module:function' string")
    for attr in _LISTS:
        value = getattr(checker, attr, None)
        if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
            problems.append(f"{attr} is not a list of module names")
    if not problems:
        try:
            files = checker.kernel_files()
        except Exception as exc:  # noqa: BLE001 - reported, not raised further
            problems.append(f"kernel_files() raised {type(exc).__name__}: {exc}")
        else:
            if not isinstance(files, dict) or not all(
                    isinstance(k, str) and isinstance(v, str | bytes) for k, v in files.items()):
                problems.append("kernel_files() is not a dict of relative path -> text")
            elif any(k.startswith("/") or ".." in k.split("/") for k in files):
                problems.append("kernel_files() names a path outside the kernel's folder")
            else:
                module = evaluator.partition(":")[0]
                path = module.replace(".", "/")
                if f"{path}.py" not in files and f"{path}/__init__.py" not in files:
                    problems.append(f"the evaluator's module {module} is not in "
                                    "kernel_files()")
    if problems:
        raise CheckerError(f"{name} does not fit autograder.checker.Checker: "
                           + "; ".join(problems))
    return checker


def check_score(score, part: str) -> Score:
    """Turn what the checker's ``score`` returned into a :class:`Score`, range-checked.

    A checker is trusted code, but a bug in it must not write a NaN or 3.0 into a gradebook.

    Examples
    --------
    >>> check_score(Score(0.5, 1, 2), "p").fraction
    0.5
    >>> check_score(Score(float("nan")), "p")
    Traceback (most recent call last):
    ...
    autograder.checker.CheckerError: the checker's score for p has fraction nan, not a number in [0, 1]

    """  # noqa: E501 - doctest output is one line
    fraction = getattr(score, "fraction", None)
    if type(fraction) not in (int, float) or not math.isfinite(fraction) or not (
            0.0 <= fraction <= 1.0):
        raise CheckerError(f"the checker's score for {part} has fraction {fraction!r}, not a "
                           "number in [0, 1]")
    messages = [str(m) for m in (getattr(score, "messages", None) or [])]
    mistakes = [str(m) for m in (getattr(score, "mistakes", None) or [])]
    return Score(float(fraction), int(getattr(score, "passed", 0) or 0),
                 int(getattr(score, "total", 0) or 0), messages, mistakes)
