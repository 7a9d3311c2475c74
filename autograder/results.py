"""The trusted verdict on one part: the course's checker scores, the grader applies the rules.

Results come from the jail's phase 2 (the grader's own calls of the graded names on the hidden
cases, in a fresh interpreter), so nothing the student's code registered while the notebook
ran can write them. They are still data from a hostile process: :func:`validated` re-checks
them with :mod:`autograder.protocol` before the checker sees them.

The credit rule: points x the checker's fraction, but 0 when the part's test cell did not end
"ok" in phase 1 (as stock nbgrader: a failing visible assert costs the part), with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import protocol
from .checker import check_score

#: Decimal places of a part's points. The course's own grade() (stock nbgrader's path) and its
#: feedback line round to 4, so the hardened grader does too: both give one gradebook.
POINT_DECIMALS = 4

__all__ = ["PartOutcome", "validated", "why_not_ok", "score_part"]


@dataclass
class PartOutcome:
    """The trusted verdict on one part of one submission."""

    part: str
    points: float
    score: float = 0.0
    seed: int = 0
    feedback: str = ""
    problems: list = field(default_factory=list)
    mistakes: list = field(default_factory=list)  # the checker's named mistakes


def validated(raw):
    """Return ``(results, problem)``: the phase-2 results re-validated, or why they are not.

    Examples
    --------
    >>> validated([{"value": [1, 2]}])
    ([{'value': [1.0, 2.0]}], None)
    >>> validated([{"value": 10**400}])
    (None, 'the results could not be read (integer too large for a float)')
    >>> validated(None)
    (None, None)

    """
    if raw is None:
        return None, None
    try:
        return protocol.check_results(raw), None
    except protocol.Malformed as exc:
        return None, f"the results could not be read ({exc})"


def why_not_ok(status: str, events=()) -> str:
    """Say why a test cell that did not end "ok" costs its part."""
    if status == "not-run":
        tail = f" ({events[-1]})" if events else ""
        return f"its test cell did not run{tail}"
    if status == "error":
        return "its test cell raised an error (a visible test failed?)"
    if status in ("timeout", "timeout-killed"):
        return "its test cell ran out of time"
    if status == "died":
        return "the kernel died in its test cell"
    if status == "skipped":
        return "its test cell was skipped"
    return f"its test cell ended {protocol.clean_text(status, 40)!r}"


def score_part(checker, assignment: str, part: str, points: float, cases, results,
               cell_status: str = "ok", why_missing: str | None = None, problems=(),
               seed: int = 0) -> PartOutcome:
    """Score one part in the trusted process.

    Parameters
    ----------
    checker : autograder.checker.Checker
        The course's checker.
    assignment, part : str
        Ids.
    points : float
        The test cell's points, from the trusted release.
    cases : list
        The cases that were sent.
    results : list or None
        Validated phase-2 results (None: there are none).
    cell_status : str
        How the part's test cell ended in phase 1.
    why_missing : str, optional
        Why there are no results.
    problems : sequence of str
        Reasons the part gets 0 whatever its results.
    seed : int
        Recorded in the journal.

    Returns
    -------
    PartOutcome

    """
    outcome = PartOutcome(part=part, points=points, seed=seed, problems=list(problems))
    if outcome.problems:
        outcome.feedback = "\n".join([f"{part}: 0 points."] + outcome.problems)
        return outcome
    raw = checker.score(assignment, part, cases, results if results is not None else [])
    score = check_score(raw, part)
    outcome.mistakes = [protocol.clean_text(m, 200) for m in score.mistakes][:20]
    if results is None:
        reason = why_missing or "no answer was recorded"
        outcome.problems.append(reason)
        outcome.feedback = (f"{part}: 0 of {points:g} points: {reason}.\n"
                            + checker.feedback(raw, None))
    elif cell_status != "ok":
        reason = why_not_ok(cell_status)
        outcome.problems.append(reason)
        outcome.feedback = (f"{part}: 0 of {points:g} points, because {reason}.\n"
                            + checker.feedback(raw, None))
    else:
        outcome.score = round(points * score.fraction, POINT_DECIMALS)
        outcome.feedback = checker.feedback(raw, points)
    outcome.feedback = protocol.clean_text(outcome.feedback)
    return outcome
