"""coursecheck: the checking API of the course's assignments.

A hidden test cell is one call, ``check("ps3_world_to_camera", world_to_camera, points=2)``,
whose part id equals the cell's nbgrader ``grade_id`` and whose ``points`` equal the cell's
nbgrader points.

* Stock nbgrader and the student's own runs: ``check`` draws the hidden cases for this
  student (and attempt, ``$COURSECHECK_ATTEMPT``, default 0), evaluates the answer, scores it
  against the reference library, prints the feedback to stdout, raises ``AssertionError`` when
  the answer earns nothing, returns the partial points (as the cell's value) when it earns some
  and ``None`` when all cases pass.
* Hardened grader: the kernel never sees this module. It sees only ``kernel.py``, a
  ``coursecheck/__init__.py`` whose ``check`` says the answer was taken
  (:data:`coursecheck.grading.KERNEL_INIT`) and the grader's ``autograder/protocol.py``; the
  grader calls the answer on the hidden cases itself, through ``kernel.evaluate``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from . import kernel, seeding
from .kernel import evaluate
from .seeding import seed_for

__all__ = ["check", "evaluate", "identify", "seed_for", "kernel", "seeding"]

#: nbgrader step folders whose layout is ``<step>/<student>/<assignment>/``.
_STUDENT_STEPS = ("autograded", "submitted", "feedback")


def identify(part_id: str | None = None, cwd: str | os.PathLike | None = None) -> tuple:
    """Return ``(student_id, assignment_id)`` for the notebook being run.

    ``$COURSECHECK_STUDENT`` and ``$COURSECHECK_ASSIGNMENT`` win when set. Otherwise the working
    directory decides: nbgrader autograde runs in ``autograded/<student>/<assignment>/``; anywhere
    else (``source/``, ``release/``, a student's own folder) the student is ``"instructor"`` and
    the assignment is the folder's name, or the part's assignment when the folder is not named
    after one.

    Parameters
    ----------
    part_id : str, optional
        The part being checked, used to fall back on its assignment.
    cwd : path-like, optional
        The directory to look at (default: the current working directory).

    Returns
    -------
    student_id, assignment_id : tuple of str
    """
    from .parts import ASSIGNMENTS, PARTS

    here = Path(cwd) if cwd is not None else Path.cwd()
    student, assignment = "instructor", here.name
    if here.parent.parent.name in _STUDENT_STEPS:
        student = here.parent.name
    elif assignment not in ASSIGNMENTS and part_id in PARTS:
        assignment = PARTS[part_id].assignment
    student = os.environ.get("COURSECHECK_STUDENT") or student
    assignment = os.environ.get("COURSECHECK_ASSIGNMENT") or assignment
    return student, assignment


def _attempt() -> int:
    """The attempt being graded in stock mode: ``$COURSECHECK_ATTEMPT`` (default 0)."""
    text = os.environ.get("COURSECHECK_ATTEMPT", "").strip()
    return int(text) if text.isdigit() else 0


def check(part_id: str, answer, points: float):
    """Check an answer on hidden cases drawn for this student; the body of a hidden test cell.

    Parameters
    ----------
    part_id : str
        The part id, equal to the test cell's nbgrader ``grade_id``.
    answer : callable or sympy expression or sympy Matrix
        The student's function or expression.
    points : float
        The test cell's nbgrader points.

    Returns
    -------
    partial : float or None
        Stock mode: ``None`` when every case passes (nbgrader then gives full points), else the
        partial points ``points * fraction`` as a Python float, which nbgrader reads from
        the cell's value, so the call must be the cell's last expression. Emit mode: ``None``.

    Raises
    ------
    AssertionError
        Stock mode, when the answer earns no credit (no case passes, or a yes/no answer does no
        better than a constant); the message is the feedback.

    Notes
    -----
    Feedback goes to stdout only (nbgrader gives zero to a cell with stderr output) and
    warnings raised while scoring are silenced for the same reason.
    """
    import contextlib
    import io
    import warnings

    from .scoring import cases_for, format_feedback, score

    student, assignment = identify(part_id)
    seed = seed_for(student, assignment, part_id, attempt=_attempt())
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        cases = cases_for(part_id, seed)
        results = evaluate(answer, cases)
        result = score(part_id, seed, results)
    text = format_feedback(result, points)
    # One write, then a flush: a print's text and its newline can reach the notebook as two
    # stream outputs under load, which made two gradings of one notebook differ.
    sys.stdout.write(text + "\n")
    sys.stdout.flush()
    if result.fraction == 0:
        raise AssertionError(text)
    if result.fraction < 1:
        return float(round(float(points) * result.fraction, 4))
    return None
