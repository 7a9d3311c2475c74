"""The course's implementation of the autograder's checker seam (``autograder.course.checker``).

``exercises/nbgrader_config.py`` names it: ``c.Autograder.checker =
"coursecheck.grading:CHECKER"``. It runs in the trusted grading process only, over
coursecheck's public API (parts, seeding, scoring); what the jailed kernel sees is
:meth:`CourseChecker.kernel_files`: ``coursecheck/kernel.py`` (the evaluator, numpy and sympy
only) and a ``coursecheck/__init__.py`` whose ``check`` records nothing, because the grader
calls the graded names itself in a fresh interpreter (phase 2) and scores outside the jail.
"""

from __future__ import annotations

import contextlib
import inspect
from pathlib import Path

from . import compare as _compare
from . import parts as _parts
from . import scoring as _scoring
from . import seeding as _seeding

__all__ = ["CourseChecker", "CHECKER", "KERNEL_INIT"]

#: The ``coursecheck`` package's ``__init__`` inside a jail: test cells import ``check`` from
#: it and call it; scoring is not done there, so it only says the answer was taken.
KERNEL_INIT = '''"""coursecheck inside the grader's jail: scoring happens outside it."""

from .kernel import evaluate

__all__ = ["check", "evaluate"]


def check(part_id, answer, points=None):
    """Say the answer was taken; the grader calls it on the hidden cases itself."""
    print(f"{part_id}: answer recorded for grading.")
'''


class SeededCases(list):
    """A list of cases that remembers the seed it was drawn with (for a seed-only scorer)."""

    seed: int | None = None


class CourseChecker:
    """coursecheck as an :class:`autograder.course.checker.Checker`."""

    evaluator = "coursecheck.kernel:evaluate"
    preimport = ["numpy", "sympy"]
    # everything that knows the reference or the hidden cases; the self-test proves that a
    # jail can import none of them
    trusted_modules = ["projective_camera", "coursecheck.scoring", "coursecheck.parts",
                       "coursecheck.seeding", "coursecheck.grading", "coursecheck.mistakes",
                       "coursecheck.compare", "coursecheck.generators", "coursecheck.public",
                       "coursecheck.properties"]

    def parts(self, assignment: str) -> dict:
        """Part id -> PartSpec(answer, kind) of an assignment's autograded parts."""
        from autograder.course.checker import PartSpec

        found = _parts.parts_of(assignment)
        items = found.items() if isinstance(found, dict) else found
        return {pid: PartSpec(answer=part.call, kind=part.kind) for pid, part in items}

    def cases(self, student: str, assignment: str, part: str, attempt: int = 0):
        """Return ``(seed, cases)``: the student's hidden cases of one part."""
        if attempt:
            if "attempt" not in inspect.signature(_seeding.seed_for).parameters:
                raise ValueError("this coursecheck draws one set of cases per student "
                                 "(seed_for has no attempt)")
            seed = _seeding.seed_for(student, assignment, part, attempt=attempt)
        else:
            seed = _seeding.seed_for(student, assignment, part)
        cases = SeededCases(_scoring.cases_for(part, seed))
        cases.seed = seed
        return seed, cases

    def score(self, assignment: str, part: str, cases: list, results: list):
        """Score ``results`` on the ``cases`` that were sent (a PartResult).

        In the grader's scoring worker, whose one budget bounds the whole part (every verdict,
        the named mistakes' too), symbolic verdicts are judged in that process with no limit
        of their own, so that the score does not depend on how fast each verdict was.
        """
        from autograder.course.checker import scoring_budget

        bounded = scoring_budget() is not None
        with _compare.judged_in_process() if bounded else contextlib.nullcontext():
            return self._score(part, cases, results)

    def _score(self, part: str, cases: list, results: list):
        score_cases = getattr(_scoring, "score_cases", None)
        if score_cases is not None:
            return score_cases(part, cases, results)
        # This coursecheck scores from a seed only: score the seed's cases, after checking
        # that they are exactly the cases that were sent.
        seed = getattr(cases, "seed", None)
        if seed is None or _scoring.cases_for(part, seed) != list(cases):
            raise ValueError(f"{part}: cannot score cases that were not drawn by cases_for "
                             "(this coursecheck has no score_cases)")
        return _scoring.score(part, seed, results)

    def feedback(self, score, points: float) -> str:
        """The text shown under the part's test cell."""
        return _scoring.format_feedback(score, points)

    def kernel_files(self) -> dict:
        """The files a jailed kernel gets on its sys.path."""
        folder = Path(__file__).resolve().parent
        return {
            "coursecheck/__init__.py": KERNEL_INIT,
            "coursecheck/kernel.py": (folder / "kernel.py").read_text(encoding="utf-8"),
        }


#: The checker ``exercises/nbgrader_config.py`` names.
CHECKER = CourseChecker()
