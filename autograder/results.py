"""Reading the kernel's result lines strictly and scoring them in the trusted process.

The kernel is hostile, so its result lines are data to validate, never to trust:

* a line must be a JSON object ``{"part": str, "results": [...]}`` whose results are each
  ``{"value": finite number or regular nesting of them}`` or ``{"error": str}``; anything
  else in a line makes the line malformed, and malformed lines are ignored;
* a part's result counts only if it appeared while that part's own test cell was running
  (student code that writes results from its own cells gets nothing for the part);
* a part with more than one result line gets 0 (we cannot know which one to believe).

Scores come from ``coursecheck.scoring.score`` on the seeded cases: the expected answers are
computed here, outside the kernel, from the reference library.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

MAX_LINE = 2 * 1024**2
MAX_NUMBERS = 200_000
MAX_DEPTH = 8


class Malformed(ValueError):
    """A result line that is not exactly what the emit shim writes."""


def _reject_constant(name):
    raise Malformed(f"non-finite constant {name}")


def _check_value(value, depth=0, count=None):
    """Validate a nested list of finite numbers; return how many numbers it holds."""
    if depth > MAX_DEPTH:
        raise Malformed("value nested too deeply")
    if type(value) in (int, float):
        if not math.isfinite(value):
            raise Malformed("non-finite number")
        return 1
    if type(value) is list:
        total = sum(_check_value(v, depth + 1) for v in value)
        if total > MAX_NUMBERS:
            raise Malformed("too many numbers")
        return total
    raise Malformed(f"not a number: {type(value).__name__}")


def parse_line(line: str):
    """Parse one result line.

    Returns
    -------
    part : str
    results : list of dict

    Raises
    ------
    Malformed
        For anything but the exact shape the emit shim writes.

    """
    if len(line) > MAX_LINE:
        raise Malformed("line too long")
    try:
        doc = json.loads(line, parse_constant=_reject_constant)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise Malformed(f"not JSON: {exc}") from None
    if type(doc) is not dict or set(doc) != {"part", "results"}:
        raise Malformed("not a {part, results} object")
    part, results = doc["part"], doc["results"]
    if type(part) is not str or type(results) is not list:
        raise Malformed("bad part or results")
    clean = []
    for item in results:
        if type(item) is not dict or len(item) != 1:
            raise Malformed("bad result entry")
        if "value" in item:
            _check_value(item["value"])
            clean.append({"value": item["value"]})
        elif "error" in item and type(item["error"]) is str:
            clean.append({"error": item["error"][:500]})
        else:
            raise Malformed("bad result entry")
    return part, clean


@dataclass
class PartOutcome:
    """The trusted verdict on one part of one submission."""

    part: str
    points: float
    score: float = 0.0
    seed: int = 0
    feedback: str = ""
    problems: list = field(default_factory=list)


def collect_results(tagged_lines, test_cells: dict):
    """Sort the kernel's result lines into one list of results per part, or a problem.

    Parameters
    ----------
    tagged_lines : list of (int, str)
        Each line the kernel appended, with the index of the cell running at the time.
    test_cells : dict
        Part id -> index of its test cell in the executed notebook.

    Returns
    -------
    results : dict
        Part id -> results list (only parts with exactly one valid line from their cell).
    problems : dict
        Part id -> list of problems (parts that get 0 because of what the kernel wrote).
    malformed : int
        Number of ignored malformed lines.

    """
    seen, problems, malformed = {}, {}, 0
    for entry in tagged_lines:
        try:
            index, line = entry
            part, results = parse_line(line)
        except (Malformed, TypeError, ValueError):
            malformed += 1
            continue
        if part not in test_cells:
            continue
        if index != test_cells[part]:
            problems.setdefault(part, []).append(
                f"results for {part} were written outside its test cell")
            continue
        seen.setdefault(part, []).append(results)
    chosen = {}
    for part, found in seen.items():
        if len(found) > 1:
            problems.setdefault(part, []).append(f"results for {part} were written {len(found)} "
                                                 "times")
        elif part not in problems:
            chosen[part] = found[0]
    return chosen, problems, malformed


def score_part(part: str, points: float, seed: int, results, problems=(), why_missing=None):
    """Score one part in the trusted process.

    Parameters
    ----------
    part : str
        The part id.
    points : float
        The test cell's points, from the trusted release.
    seed : int
        ``coursecheck.seeding.seed_for(student, assignment, part)``.
    results : list or None
        The validated results of the part (None: none were accepted).
    problems : list of str
        Reasons the part gets 0 whatever its results.
    why_missing : str, optional
        Why there are no results (the test cell did not run, the kernel died...).

    """
    from coursecheck.scoring import format_feedback, score

    outcome = PartOutcome(part=part, points=points, seed=seed, problems=list(problems))
    if outcome.problems:
        outcome.feedback = "\n".join([f"{part}: 0 points."] + outcome.problems)
        return outcome
    result = score(part, seed, results if results is not None else [])
    outcome.score = round(points * result.fraction, 6)
    text = format_feedback(result, points)
    if results is None:
        reason = why_missing or "the test cell produced no results"
        outcome.problems.append(reason)
        text = f"{part}: no answer was recorded ({reason}).\n{text}"
    outcome.feedback = text
    return outcome
