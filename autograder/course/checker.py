"""The seam between the autograder and a course: the checker interface, and its loader.

The autograder knows nothing of any course's library; everything course-specific comes from
one object the course names in its ``nbgrader_config.py``::

    c.Autograder.checker = "mycourse.grading:CHECKER"

loaded with importlib in the trusted process (never in a jail) and checked by
:func:`validate` before a run starts. The interface is :class:`Checker`.

The grader's worker threads call the checker through :class:`BudgetedChecker`: ``score`` runs
in a worker process of its own for each part, killed when it goes over the run's
:class:`ScoringBudget` (the part then scores 0 with the reason), and no lock is held meanwhile;
the checker's other calls are cheap and are serialised, since a course library need not be
thread-safe.
"""

from __future__ import annotations

import importlib
import math
import multiprocessing
import os
import resource
import signal
import threading
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from autograder.course.directory import CourseError

__all__ = ["PartSpec", "Score", "Checker", "CheckerError", "load_checker", "validate",
           "check_score", "ScoringBudget", "ScoringOverrun", "BudgetedChecker", "scoring_budget"]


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
        Scored from the cases that were sent (never recomputed from a seed). The grader calls
        it in a worker process forked for that one part (the checker and its arguments are
        pickled), which it kills when the part's :class:`ScoringBudget` runs out: the checker
        need not bound its own work, and should not (a limit of its own that cuts one verdict
        short makes the score depend on the machine's speed); :func:`scoring_budget` tells it
        that it runs under one.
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
    autograder.course.checker.CheckerError: the course names no checker: set c.Autograder.checker = "module:ATTRIBUTE" in its nbgrader_config.py
    >>> load_checker("json:nothing_here")
    Traceback (most recent call last):
    ...
    autograder.course.checker.CheckerError: checker 'json:nothing_here': module json has no attribute nothing_here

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
        raise CheckerError(f"{name} does not fit autograder.course.checker.Checker: "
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
    autograder.course.checker.CheckerError: the checker's score for p has fraction nan, not a number in [0, 1]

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


@dataclass(frozen=True)
class ScoringBudget:
    """What scoring one part of one submission may take, in all (every verdict included).

    Set by the course as ``c.Autograder.score_timeout`` and ``c.Autograder.score_memory``
    (``autograder grade --score-timeout``); see :class:`autograder.config.Autograder`.

    Attributes
    ----------
    seconds : float
        Wall time from the start of the part's worker to its verdict.
    memory : int
        Bytes of address space the worker may add to the image it was forked with.

    """

    seconds: float
    memory: int

    def __post_init__(self):
        if type(self.seconds) not in (int, float) or not math.isfinite(self.seconds) or (
                self.seconds <= 0):
            raise CheckerError(f"the scoring budget's time must be a positive number of "
                               f"seconds, got {self.seconds!r}")
        if type(self.memory) is not int or self.memory <= 0:
            raise CheckerError(f"the scoring budget's memory must be a positive number of "
                               f"bytes, got {self.memory!r}")

    def overrun(self, what: str) -> str:
        """Say why a part scores 0 when its scoring went over the budget's ``what``."""
        if what == "memory":
            return (f"scoring this answer needed more than {self.memory / 1024**2:g} MiB: too "
                    "complex to decide")
        return f"scoring this answer took more than {self.seconds:g} s: too complex to decide"


class ScoringOverrun(Exception):
    """Scoring one part went over its :class:`ScoringBudget`; the message is the reason."""


#: Seconds a scoring worker may take to start (import the checker's module), before its
#: budget starts; longer is a fault of the machine or the course, not of the answer.
WORKER_START_TIMEOUT = 120.0

#: The budget the process is scoring under; set in a scoring worker only.
_WORKER_BUDGET: ScoringBudget | None = None


def scoring_budget() -> ScoringBudget | None:
    """Return the budget this process scores under, or None outside a scoring worker.

    A checker may use it to leave out limits of its own (the worker is killed as a whole).
    """
    return _WORKER_BUDGET


def _address_space() -> int:
    """Bytes of address space this process has now (``/proc/self/statm``'s first field)."""
    with open("/proc/self/statm", encoding="ascii") as handle:
        return int(handle.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")


def _score_worker(connection, checker, budget: ScoringBudget, call: tuple) -> None:
    """Score one part in the worker process and send ``(kind, value)`` back.

    First ``("ready", None)``, once the worker is set up; then ``kind`` is ``"score"`` (the
    checker's verdict), ``"memory"`` (over the budget's memory) or ``"error"`` (what the
    checker raised, as text: the class's exception types need not unpickle in the grader).
    """
    global _WORKER_BUDGET
    # A group of its own: the grader kills whatever the scoring started with it, and a Ctrl-C
    # at the terminal reaches the grader only, which ends its workers itself.
    os.setpgid(0, 0)
    # If the grader is gone (SIGKILL), nobody kills this process: it ends itself a little
    # after the budget (SIGALRM's default action ends the process, whatever Python is doing).
    signal.alarm(math.ceil(budget.seconds) + 5)
    _WORKER_BUDGET = budget
    limit = _address_space() + budget.memory
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    connection.send(("ready", None))  # the checker's module is imported: the budget starts
    try:
        outcome = ("score", checker.score(*call))
    except MemoryError:
        outcome = ("memory", None)
    except Exception as exc:  # noqa: BLE001 - reported to the grader, which raises it
        outcome = ("error", f"{type(exc).__name__}: {exc}")
    try:
        connection.send(outcome)
    except MemoryError:
        connection.send(("memory", None))
    connection.close()


class BudgetedChecker:
    """The course's checker as the grader's worker threads call it.

    ``score`` runs in a worker process forked for that one part by a single-threaded fork
    server (so nothing another thread holds is inherited, and every part starts from the
    same state: the same answer and seed give the same score), with one :class:`ScoringBudget`
    for all its verdicts; it holds no lock, so a slow answer delays its own submission only.
    Over the budget, the worker and everything it started are killed and
    :class:`ScoringOverrun` is raised with the reason. The other calls (``cases``,
    ``feedback``, ``parts``) are cheap and serialised: a course library need not be
    thread-safe (lazy imports, sympy's global state and caches). Everything else is the
    checker's own attribute.

    Parameters
    ----------
    checker : Checker
        A validated checker; it must pickle (a module-level object does).
    budget : ScoringBudget

    """

    def __init__(self, checker, budget: ScoringBudget):
        self.checker, self.budget = checker, budget
        self._calls = threading.Lock()
        self._workers = threading.Lock()
        self._live = set()
        self._stopped = False
        self._context = multiprocessing.get_context("forkserver")
        # The fork server imports the checker's module once, so that a worker starts warm
        # (where the default sys.path finds it; else each worker imports it before its budget
        # starts). Only the first setting counts, before the server starts (once per process).
        self._context.set_forkserver_preload([__name__, type(checker).__module__])

    def __getattr__(self, name):
        if name == "checker":  # not set yet: no recursion
            raise AttributeError(name)
        return getattr(self.checker, name)

    def parts(self, assignment: str) -> dict:
        """Call the checker's ``parts``, serialised."""
        with self._calls:
            return self.checker.parts(assignment)

    def cases(self, student: str, assignment: str, part: str, attempt: int = 0):
        """Call the checker's ``cases``, serialised."""
        with self._calls:
            return self.checker.cases(student, assignment, part, attempt)

    def feedback(self, score, points):
        """Call the checker's ``feedback``, serialised."""
        with self._calls:
            return self.checker.feedback(score, points)

    def score(self, assignment: str, part: str, cases: list, results: list):
        """Score one part in a worker within the budget; return the checker's verdict.

        Raises
        ------
        ScoringOverrun
            The worker went over the budget's time or memory (it is killed and reaped).
        CheckerError
            The checker raised, the worker died, or :meth:`stop` was called.

        """
        reader, writer = self._context.Pipe(duplex=False)
        worker = self._context.Process(
            target=_score_worker, name=f"score {part}", daemon=True,
            args=(writer, self.checker, self.budget, (assignment, part, cases, results)))
        with self._workers:
            if self._stopped:
                raise CheckerError("scoring stopped: the run is ending")
            worker.start()  # multiprocessing's bookkeeping of children is not thread-safe
            self._live.add(worker)
        writer.close()
        try:
            outcome = _receive(reader, WORKER_START_TIMEOUT, ("start", None))
            if outcome[0] == "ready":
                outcome = _receive(reader, self.budget.seconds, ("time", None))
        finally:
            reader.close()
            exit_code = _end(worker)
            with self._workers:
                self._live.discard(worker)
        kind, value = outcome
        if self._stopped:
            raise CheckerError("scoring stopped: the run is ending")
        if kind == "score":
            return value
        if kind in ("time", "memory"):
            raise ScoringOverrun(self.budget.overrun(kind))
        if kind == "error":
            raise CheckerError(f"the checker's score for {part} raised {value}")
        if kind == "start":
            raise CheckerError(f"the worker scoring {part} did not start within "
                               f"{WORKER_START_TIMEOUT:g} s")
        raise CheckerError(f"the worker scoring {part} died (exit code {exit_code})")

    def stop(self):
        """Kill the workers scoring now and start no more (the run is ending); never raises."""
        with self._workers:
            self._stopped = True
            live = list(self._live)
        for worker in live:
            _kill(worker)


def _receive(reader, timeout: float, otherwise: tuple) -> tuple:
    """Return the worker's next message, ``otherwise`` after ``timeout`` s, or "died"."""
    if not reader.poll(timeout):
        return otherwise
    try:
        return reader.recv()
    except (EOFError, OSError):
        return "died", None


def _kill(worker) -> None:
    """SIGKILL a worker that has not ended, and its process group (what it started)."""
    if worker.exitcode is not None:
        return
    try:
        os.killpg(worker.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass  # not yet a group of its own, or already gone
    try:
        worker.kill()
    except (ProcessLookupError, OSError, ValueError):
        pass


def _end(worker) -> int:
    """Kill a worker still running, wait until it is reaped, free it; return its exit code."""
    _kill(worker)
    worker.join()
    exit_code = worker.exitcode
    worker.close()
    return exit_code
