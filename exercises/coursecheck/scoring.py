"""Score a part in the trusted process: draw the cases, compute the reference, compare, and
write feedback that says what was called, what came back, what was expected and, when the
answer matches a catalogued mistake, which mistake it is.

Credit is the fraction of cases passed, except for yes/no parts (``Part.credit ==
"balanced"``): their hidden cases hold as many true as false answers, and the credit
``max(0, TPR + TNR - 1)`` (the share of true cases right plus the share of false cases right,
minus one) gives 0 to any constant answer and to one that knows only the visible cases.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from .compare import Allclose, Symbolic
from .generators import portable
from .kernel import Rejected, evaluate, to_floats
from .mistakes import mistake_description
from .parts import PARTS, Part
from .properties import accepts
from .public import public_cases
from .seeding import rng_for
from .selfcheck import describe_call, differing

__all__ = ["PartResult", "book_link", "cases_for", "expected_for", "format_feedback", "score",
           "score_cases"]



def book_link(part_id: str) -> str:
    """The URL of the book section that explains a part (the course's ``book_url`` as its
    base)."""
    from .public import book_section, book_url

    return book_url() + book_section(part_id)


@dataclass(frozen=True)
class PartResult:
    """The outcome of one part.

    Attributes
    ----------
    fraction : float
        The credit in [0, 1]: ``passed / total`` (0.0 when there are no cases), or for a yes/no
        part the chance-corrected ``max(0, TPR + TNR - 1)``.
    passed : int
        Number of cases passed.
    total : int
        Number of cases.
    messages : list of str
        Feedback lines, meant to be printed in order.
    mistakes : list of str
        Names of the catalogued mistakes the answer matched (empty if none).
    """

    fraction: float
    passed: int
    total: int
    messages: list = field(default_factory=list)
    mistakes: list = field(default_factory=list)


def _part(part_id: str) -> Part:
    try:
        return PARTS[part_id]
    except KeyError:
        raise KeyError(f"unknown part id {part_id!r}; known: {', '.join(PARTS)}") from None


def cases_for(part_id: str, seed: int) -> list:
    """Return the hidden cases of a part for a seed, as plain JSON.

    Parameters
    ----------
    part_id : str
        A key of ``coursecheck.parts.PARTS``.
    seed : int
        Usually ``coursecheck.seeding.seed_for(student, assignment, part_id)``.

    Returns
    -------
    cases : list of dict
        ``{"args": [...]}`` or ``{"subs": {...}}`` cases, JSON round-tripped so that what the
        kernel receives from a file is exactly what this function returns, and rounded
        (:func:`coursecheck.generators.portable`) so that no CPU's last bits show.
    """
    part = _part(part_id)  # first: an unknown part id gets its own clear error
    rng, shown = rng_for(seed), public_cases(part_id)
    for _ in range(MAX_REDRAWS):
        cases = part.make_cases(rng)
        cases = portable(json.loads(json.dumps(cases, allow_nan=False)))
        # A hidden case equal to a public one would have its expected answer in the shipped
        # self-check data: draw again, from the same stream (still one set of cases per seed).
        if not any(case in shown for case in cases):
            return cases
    raise RuntimeError(f"{part_id}: {MAX_REDRAWS} draws for seed {seed} all held a public "
                       "case; the part's generator draws from too few values")


#: Draws :func:`cases_for` makes before it gives up on cases that avoid the public ones (a
#: collision is rare, about 1 in 4,000 for four angles of 4 decimals against the public five).
MAX_REDRAWS = 20


def expected_for(part_id: str, cases: list) -> list:
    """Compute the reference results on the cases (in the trusted process).

    Parameters
    ----------
    part_id : str
        A key of ``coursecheck.parts.PARTS``.
    cases : list of dict
        Cases from :func:`cases_for`.

    Returns
    -------
    results : list of dict
        ``{"value": ...}`` entries as :func:`coursecheck.kernel.evaluate` returns them.

    Raises
    ------
    RuntimeError
        If the reference itself fails on a case (a bug in the part, never the student's fault).
    """
    expected = evaluate(_part(part_id).reference, cases)
    for i, res in enumerate(expected):
        if "error" in res:
            raise RuntimeError(f"reference of {part_id} failed on case {i}: {res['error']}")
    return expected


#: A returned value with more entries than this is shown by its shape (the differing entries
#: are still listed by index), so that feedback stays readable.
MAX_SHOWN = 200


def _fmt(value, boolean: bool = False) -> str:
    """Every entry of a value (never cut), booleans as True/False."""
    arr = np.asarray(value, dtype=float)
    if arr.size > MAX_SHOWN:
        return f"an array of shape {arr.shape}"
    if arr.ndim == 0:
        v = float(arr)
        return ("True" if v else "False") if boolean else f"{v:.6g}"
    return "[" + ", ".join(_fmt(v, boolean) for v in arr) + "]"


def _describe_call(part: Part, case: dict) -> str:
    if "expr" in case:
        return f"your expression {part.call}"
    return describe_call(part.call, part.arg_names, case)  # the self-check's wording


def _is_boolean(part: Part) -> bool:
    return part.credit == "balanced" or part.call in ("is_at_infinity", "behind_camera")


def _where_differs(part: Part, got, expected) -> str:
    """Which entries differ (their indices, never the expected values)."""
    g, e = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if g.shape != e.shape:
        return f"the shape is {g.shape}, the expected shape {e.shape}"
    if g.ndim == 0:
        return "which is wrong"
    if isinstance(part.compare, Allclose):
        spec, how = {"type": "allclose", "rtol": part.compare.rtol,
                     "atol": part.compare.atol}, ""
    else:
        spec = {"type": "projective", "axis": part.compare.axis, "rtol": part.compare.rtol,
                "atol": part.compare.atol}
        how = " (at the scale that makes the most entries agree)"
    differ = differing(g, e, spec)
    idx = [tuple(int(i) for i in ix) for ix in np.argwhere(differ)]
    if not idx:
        return "no single entry is off by much, but the whole is not close enough"
    more = f" and {len(idx) - 50} more" if len(idx) > 50 else ""
    shown = ", ".join(str(ix[0]) if len(ix) == 1 else str(ix) for ix in idx[:50]) + more
    return f"entr{'y' if len(idx) == 1 else 'ies'} {shown} differ{'s' if len(idx) == 1 else ''}" \
        + how


def _error_text(error: str) -> str:
    if error.startswith("NotImplementedError"):
        return "not answered yet (NotImplementedError)"
    return error


def _sample_seed(case: dict):
    spec = case.get("expr")
    return spec.get("sample_seed") if isinstance(spec, dict) else None


def _matching_symbolic_mistakes(part: Part, case: dict, got) -> list:
    """The mistakes of a symbolic part that the answer agrees with at the sample points (only
    the numeric pre-check: naming needs no proof)."""
    names = []
    for name, wrong in part.mistakes.items():
        (res,) = evaluate(wrong, [case])
        if "expr" in res and part.compare.verdict(got, res["expr"], numeric_only=True,
                                                  seed=_sample_seed(case))[0]:
            names.append(name)
    return names


def _matching_mistakes(part: Part, case: dict, got, expected) -> list:
    if isinstance(part.compare, Symbolic):
        return _matching_symbolic_mistakes(part, case, got)
    names = []
    for name, wrong in part.mistakes.items():
        (res,) = evaluate(wrong, [case])
        # The answer must agree with the mistake's value, and that value must be wrong here (a
        # mistake that makes no difference on this case names nothing). Agreement first: it is
        # a cheap comparison that rules out most mistakes, where acceptance may be a search
        # (NearScene's took most of a ps7 notebook's grading).
        if "value" in res and part.compare(got, res["value"]) \
                and not accepts(part.compare, res["value"], expected, case):
            names.append(name)
    return names


def _matching_answer_patterns(part: Part, cases: list, results: list) -> list:
    """The mistakes of a yes/no part whose answers agree with the student's on every case (one
    True or False matches too many mistakes to name one from a single case)."""
    got = [_clean(results[i]) if i < len(results) else {"error": ""} for i in range(len(cases))]
    if any("value" not in g for g in got):
        return []
    names = []
    for name, wrong in part.mistakes.items():
        theirs = evaluate(wrong, cases)
        if all("value" in t and part.compare(g["value"], t["value"])
               for g, t in zip(got, theirs, strict=True)):
            names.append(name)
    return names


def _clean(res) -> dict:
    """A result entry from an untrusted kernel, reduced to finite floats or an error text."""
    if not isinstance(res, dict):
        return {"error": "malformed result"}
    if "expr" in res:
        from autograder.protocol import Malformed, check_expr

        try:
            return {"expr": check_expr(res["expr"])}
        except Malformed as exc:
            return {"error": f"malformed expression ({exc})"}
    if "value" in res:
        try:
            return {"value": to_floats(res["value"])}
        except (Rejected, TypeError, ValueError, RecursionError):
            return {"error": "malformed result (not finite numbers)"}
    error = res.get("error")
    return {"error": str(error)[:300] if error is not None else "no result"}


def _balanced_credit(expected: list, ok: list) -> tuple[float, str]:
    """Chance-corrected credit of a yes/no part, and the sentence that explains it."""
    truth = [bool(np.asarray(e["value"]).any()) for e in expected]
    n_true, n_false = truth.count(True), truth.count(False)
    if not n_true or not n_false:  # cannot tell knowledge from guessing: plain fraction
        return (sum(ok) / len(ok) if ok else 0.0), ""
    right_true = sum(o for o, v in zip(ok, truth, strict=True) if v)
    right_false = sum(o for o, v in zip(ok, truth, strict=True) if not v)
    credit = max(0.0, right_true / n_true + right_false / n_false - 1.0)
    return credit, (f"A yes/no part: {right_true} of the {n_true} cases whose answer is True "
                    f"and {right_false} of the {n_false} whose answer is False are right; the "
                    f"credit, {right_true}/{n_true} + {right_false}/{n_false} - 1 = "
                    f"{credit:.3g}, is 0 for any answer that does not tell them apart.")


def _judge_symbolic(part, case: dict, exp: dict, res: dict, found: list,
                    details: list) -> bool:
    """Judge one case of a symbolic part: the expression sent against the reference.

    Parameters
    ----------
    part : Part
        The part (its ``compare`` is a :class:`Symbolic`).
    case, exp, res : dict
        The case, its expected result and the cleaned result that came back.
    found : list of str
        The named mistakes matched so far; a failing case's are added.
    details : list of str
        Empty until the first failing case, which is described in it.

    Returns
    -------
    passed : bool
    """
    passed, why_not = False, ""
    if "expr" in res:
        passed, why_not = part.compare.verdict(res["expr"], exp["expr"],
                                               seed=_sample_seed(case))
        if not passed:
            found += [n for n in _matching_mistakes(part, case, res["expr"], None)
                      if n not in found]
    elif "value" in res:
        res = {"error": "a number came back where an expression was expected"}
    if not passed and not details:
        details.append(f"The first failing hidden case: {_describe_call(part, case)}: "
                       f"{why_not or _error_text(res.get('error', ''))}.")
    return bool(passed)


def _judge_value(part, case: dict, exp: dict, res: dict, boolean: bool, found: list,
                 details: list) -> bool:
    """Judge one case of a part whose answer is a value (a number, an array, a boolean).

    Parameters
    ----------
    part : Part
        The part.
    case, exp, res : dict
        The case, its expected result and the cleaned result that came back.
    boolean : bool
        Whether the part's answer is a boolean (its mistakes are matched on all the cases
        together, by :func:`_matching_answer_patterns`, and its message names no comparison).
    found : list of str
        The named mistakes matched so far; a failing case's are added.
    details : list of str
        Empty until the first failing case, which is described in it.

    Returns
    -------
    passed : bool
    """
    passed = False
    if "value" in res:
        try:
            passed = accepts(part.compare, res["value"], exp["value"], case)
        except (TypeError, ValueError):
            passed = False
    if passed:
        return True
    if "value" in res and not boolean:
        for name in _matching_mistakes(part, case, res["value"], exp["value"]):
            if name not in found:
                found.append(name)
    if details:
        return False  # only the first failing case is described (never its expected value)
    call = _describe_call(part, case)
    if "value" in res:
        how = "" if boolean else f" (compared {part.compare.describe})"
        sep = ", " if np.ndim(res["value"]) == 0 else "; "
        details.append(f"The first failing hidden case: {call} returned "
                       f"{_fmt(res['value'], boolean)}{sep}"
                       f"{_where_differs(part, res['value'], exp['value'])}{how}.")
    else:
        details.append(f"The first failing hidden case: {call}: "
                       f"{_error_text(res['error'])}.")
    return False


def _part_messages(part_id: str, results: list, passed: int, total: int, why: str,
                   details: list, found: list) -> list:
    """Return the feedback messages of one part, in the order the student reads them.

    Parameters
    ----------
    part_id : str
        The part.
    results : list of dict
        The results as received (all ``NotImplementedError``: not answered yet).
    passed, total : int
        Cases passed, cases sent.
    why : str
        Why the credit is not the fraction passed (balanced credit), or "".
    details : list of str
        The first failing case, described.
    found : list of str
        The named mistakes matched.

    Returns
    -------
    messages : list of str
    """
    blank = bool(results) and all("NotImplementedError" in str(_clean(r).get("error", ""))
                                  for r in results)
    if blank:
        messages = [f"{part_id}: not answered yet (NotImplementedError)."]
    else:
        messages = [f"{part_id}: {passed} of {total} hidden test cases passed."]
        messages += [why] if why and passed < total else []
        messages += details
    for name in found:
        text = mistake_description(name).rstrip(".")
        messages.append(f"This matches a classic mistake ({name}): {text}.")
    if passed < total:
        messages.append(f"Read: {book_link(part_id)}")
    return messages


def score_cases(part_id: str, cases: list, results: list) -> PartResult:
    """Score the kernel's results for one part on the cases that were sent.

    Parameters
    ----------
    part_id : str
        A key of ``coursecheck.parts.PARTS``.
    cases : list of dict
        The cases the answer was evaluated on (from :func:`cases_for`); the reference is
        recomputed on them here.
    results : list of dict
        What :func:`coursecheck.kernel.evaluate` returned on ``cases``, as the grader received
        them. Missing, extra or malformed entries count as failed cases.

    Returns
    -------
    result : PartResult
        Credit and counts of cases passed, and feedback messages naming any catalogued mistake
        the answer matches.

    Examples
    --------
    >>> from coursecheck.kernel import evaluate
    >>> cases = cases_for("ps3_is_rotation", 1234)
    >>> guess = evaluate(lambda R: bool(np.allclose(R, np.eye(3))), cases)
    >>> score_cases("ps3_is_rotation", cases, guess).fraction
    0.0
    """
    part = _part(part_id)
    if not isinstance(cases, list):
        raise TypeError(f"cases must be a list, got {type(cases).__name__}")
    expected = expected_for(part_id, cases)
    if not isinstance(results, list):
        results = []
    ok, details, found = [], [], []
    boolean = _is_boolean(part)
    for i, (case, exp) in enumerate(zip(cases, expected, strict=True)):
        res = _clean(results[i] if i < len(results) else {"error": "no result for this case"})
        if isinstance(part.compare, Symbolic):
            ok.append(_judge_symbolic(part, case, exp, res, found, details))
        else:
            ok.append(_judge_value(part, case, exp, res, boolean, found, details))
    if boolean and not all(ok):
        found = _matching_answer_patterns(part, cases, results)
    passed, total = sum(ok), len(cases)
    fraction, why = passed / total if total else 0.0, ""
    if part.credit == "balanced" and total:
        fraction, why = _balanced_credit(expected, ok)
    messages = _part_messages(part_id, results, passed, total, why, details, found)
    return PartResult(fraction=fraction, passed=passed, total=total, messages=messages,
                      mistakes=found)


def score(part_id: str, seed: int, results: list) -> PartResult:
    """Score the kernel's results on the cases drawn for a seed: ``score_cases`` on them.

    Parameters
    ----------
    part_id : str
        A key of ``coursecheck.parts.PARTS``.
    seed : int
        The seed the cases were drawn with (see :func:`cases_for`).
    results : list of dict
        What :func:`coursecheck.kernel.evaluate` returned on ``cases_for(part_id, seed)``.

    Returns
    -------
    result : PartResult

    Examples
    --------
    >>> from coursecheck.kernel import evaluate
    >>> seed = 1234
    >>> cases = cases_for("ps1_to_homogeneous", seed)
    >>> good = evaluate(lambda X: 3 * np.hstack([X, np.ones((len(X), 1))]), cases)
    >>> score("ps1_to_homogeneous", seed, good).fraction
    1.0
    """
    return score_cases(part_id, cases_for(part_id, seed), results)


def format_feedback(result: PartResult, points: float | None = None) -> str:
    """Join a result's messages into the text printed under a test cell.

    Parameters
    ----------
    result : PartResult
        From :func:`score`.
    points : float, optional
        The cell's points; when given, the points earned are appended.

    Returns
    -------
    text : str
        Feedback lines separated by newlines.
    """
    lines = list(result.messages)
    if points is not None:
        lines.append(f"Points: {round(points * result.fraction, 4):g} of {points:g}.")
    return "\n".join(lines)
