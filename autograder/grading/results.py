"""The trusted verdict on one part: the course's checker scores, the grader applies the rules.

Results come from the jail's phase 2 (the grader's own calls of the graded names on the hidden
cases, in a fresh interpreter), so nothing the student's code registered while the notebook
ran can write them. They are still data from a hostile process: :func:`validated` re-checks
them with :mod:`autograder.protocol` before the checker sees them.

The credit rule: points x the checker's fraction, but 0 when the part's test cell did not end
"ok" in phase 1 (as stock nbgrader: a failing visible assert costs the part), and 0 when a cell
that defines the part's answer failed (it raised, hit a limit or killed the kernel: a notebook
must run from top to bottom), each with the reason. Each part is judged on its own: a cell
that fails costs the parts whose answers it defines, and, through the names it leaves
undefined, the parts whose answers need them; a test cell that did not run only because other
cells used up the notebook's time or restarts is run again without those cells (see
``Grader._retry_without_fatal_cells``), so the visible tests of every scored part did run.

What failed is said in the student's terms (:class:`CellFailure`): the cause (a syntax error
and its line, the time, memory or output limit, the exception) and the cell, numbered as the
notebook shows it from the top, every cell counted from 1, with its nbgrader id.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from autograder import protocol
from autograder.course.checker import check_score
from autograder.course.directory import grade_id_of

#: Decimal places of a part's points. The course's own grade() (stock nbgrader's path) and its
#: feedback line round to 4, so the hardened grader does too: both give one gradebook.
POINT_DECIMALS = 4

__all__ = ["CellFailure", "PartOutcome", "cell_failures", "defining_cells", "output_cut_cells",
           "score_part", "validated", "why_not_ok", "zero_reasons"]

#: Exceptions a cell's code raises when Python cannot compile it.
_SYNTAX_ERRORS = ("SyntaxError", "IndentationError", "TabError")
#: "(<file>, line N)" at the end of a SyntaxError's message: N counts the lines of the cell.
_SYNTAX_LINE = re.compile(r"\s*\([^()]*,\s*line\s+(\d+)\)\s*$")
#: The first line of a cell's output the executor's budget cut (autograder.jail.executor.io).
OUTPUT_CUT_MARK = "[autograder: output cut here"
_FAILED = ("error", "timeout", "timeout-killed", "died")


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


@dataclass(frozen=True)
class CellFailure:
    """Why one cell of a notebook failed, in words a student can act on.

    ``what`` is the cause ("time limit of 5 s reached"), ``where`` the cell ("cell 4 of 27
    (to_homogeneous_code)"), ``detail`` what the code said, if anything.
    """

    index: int
    where: str
    what: str
    detail: str = ""
    preposition: str = "in"

    def text(self) -> str:
        """Return the whole sentence: the cause, the cell, the detail."""
        tail = f": {self.detail}" if self.detail else ""
        return f"{self.what} {self.preposition} {self.where}{tail}"


def cell_label(cells, index: int) -> str:
    """Name a cell as a student finds it: its position from the top (from 1) and its id.

    Examples
    --------
    >>> cell_label([{"metadata": {}}, {"metadata": {"nbgrader": {"grade_id": "f_code"}}}], 1)
    'cell 2 of 2 (f_code)'

    """
    gid = grade_id_of(cells[index])
    own = f" ({protocol.clean_text(gid, 80)})" if gid else ""
    return f"cell {index + 1} of {len(cells)}{own}"


def _first_error(cell):
    for output in cell.get("outputs") or []:
        if isinstance(output, dict) and output.get("output_type") == "error":
            return (protocol.clean_text(output.get("ename", ""), 80),
                    " ".join(protocol.clean_text(output.get("evalue", ""), 300).split()))
    return "", ""


def _failure(cells, index, status, cell_timeout, memory_limit):
    where = cell_label(cells, index)
    mib = memory_limit // 2**20
    if status == "timeout":
        return CellFailure(index, where, f"time limit of {cell_timeout:g} s reached")
    if status == "timeout-killed":
        return CellFailure(index, where, f"time limit of {cell_timeout:g} s reached",
                           "the code ignored the interrupt, so the kernel was restarted")
    if status == "died":
        return CellFailure(index, where, "the kernel died",
                           f"os._exit, a fatal signal or the memory limit ({mib} MiB)")
    ename, evalue = _first_error(cells[index])
    if ename in _SYNTAX_ERRORS:
        line = _SYNTAX_LINE.search(evalue)
        message = _SYNTAX_LINE.sub("", evalue)
        what = ("syntax error" if ename == "SyntaxError" else f"syntax error ({ename})")
        if line:
            return CellFailure(index, where, f"{what} at line {line.group(1)}", message, "of")
        return CellFailure(index, where, what, message)
    if ename.endswith("MemoryError"):
        return CellFailure(index, where, f"memory limit ({mib} MiB) reached")
    return CellFailure(index, where, f"{ename or 'an error'} raised", evalue[:200])


def cell_failures(cells, statuses, cell_timeout: float, memory_limit: int) -> dict:
    """Return ``{index: CellFailure}`` for every code cell that did not end well in phase 1.

    Parameters
    ----------
    cells : list of dict
        The executed notebook's cells (their outputs hold the exceptions).
    statuses : list of str
        Phase 1's status of each cell ("ok", "error", "timeout", "timeout-killed", "died",
        "not-run", "skipped").
    cell_timeout : float
        Seconds one cell may run.
    memory_limit : int
        Bytes one kernel may use.

    Examples
    --------
    >>> cells = [{"metadata": {}, "outputs": [{"output_type": "error", "ename": "SyntaxError",
    ...           "evalue": "invalid syntax (123.py, line 5)"}]}, {"metadata": {}}]
    >>> cell_failures(cells, ["error", "timeout"], 5, 2**30)[0].text()
    'syntax error at line 5 of cell 1 of 2: invalid syntax'
    >>> cell_failures(cells, ["ok", "timeout"], 5, 2**30)[1].text()
    'time limit of 5 s reached in cell 2 of 2'

    """
    return {index: _failure(cells, index, status, cell_timeout, memory_limit)
            for index, status in enumerate(statuses[:len(cells)]) if status in _FAILED}


def output_cut_cells(cells) -> list:
    """Return the indices of the cells whose output the executor cut at the output limit."""
    cut = []
    for index, cell in enumerate(cells):
        for output in cell.get("outputs") or []:
            text = output.get("text") if isinstance(output, dict) else None
            text = "".join(text) if isinstance(text, list) else text
            if isinstance(text, str) and OUTPUT_CUT_MARK in text:
                cut.append(index)
                break
    return cut


def defining_cells(cells, name: str, skip=()) -> list:
    r"""Return the indices of the code cells (but ``skip``) whose source binds ``name``.

    Read as text, not parsed, so a cell with a syntax error still counts: ``def name(``,
    ``class name``, ``name =`` or an import of ``name`` at the start of a line.

    Examples
    --------
    >>> defining_cells([{"cell_type": "code", "source": "x = 1\ndef f(a):\n  pass"}], "f")
    [0]

    """
    word = re.escape(name)
    binds = re.compile(rf"^(\s*(async\s+)?def\s+{word}\s*\(|\s*class\s+{word}\b|{word}\s*[:=]"
                       rf"(?!=)|(from\s+\S+\s+)?import\s+.*\b{word}\b)", re.MULTILINE)
    found = []
    for index, cell in enumerate(cells):
        source = cell.get("source", "")
        source = "".join(source) if isinstance(source, list) else source
        if (index not in skip and cell.get("cell_type") == "code" and isinstance(source, str)
                and binds.search(source)):
            found.append(index)
    return found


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


def why_not_ok(status: str, events=(), failure: CellFailure | None = None) -> str:
    """Say why a test cell that did not end "ok" costs its part (``failure``: what happened)."""
    if status == "not-run":
        tail = f" ({events[-1]})" if events else ""
        return f"its test cell did not run{tail}"
    if status == "error":
        if failure is not None and failure.detail:
            return f"its test cell ({failure.where}) failed: {failure.what}: {failure.detail}"
        return "its test cell raised an error (a visible test failed?)"
    if status in ("timeout", "timeout-killed", "died") and failure is not None:
        return f"its test cell failed: {failure.text()}"
    if status in ("timeout", "timeout-killed"):
        return "its test cell ran out of time"
    if status == "died":
        return "the kernel died in its test cell"
    if status == "skipped":
        return "its test cell was skipped"
    return f"its test cell ended {protocol.clean_text(status, 40)!r}"


def zero_reasons(part: str, answer, status: str, failures: dict, cells, test_cells: dict,
                 events=(), missing=frozenset()) -> tuple:
    """Return ``(why_missing, why_zero, explained)``: why a part has no results, why it gets 0.

    The cell that defines the part's answer and failed comes first (the root cause: "function
    F is not defined because its cell, cell 4 of 27 (f_code), failed: syntax error at line 2"),
    then the part's own test cell. ``(None, None, False)``: nothing failed that concerns this
    part. ``explained`` is true when phase 2 found the answer undefined and the failed cell
    that should have defined it is named, so phase 2's own shorter line can go.

    Parameters
    ----------
    part : str
        The part's id.
    answer : str or None
        The name the part's answer is bound to.
    status : str
        How the part's test cell ended in phase 1.
    failures : dict
        :func:`cell_failures` of the notebook.
    cells : list of dict
        The notebook's cells.
    test_cells : dict
        Part id -> the index of its test cell.
    events : sequence of str
        The run's events, in order (the last one is quoted when the test cell died).
    missing : set of str
        The parts whose answer phase 2 found undefined after the notebook ran.

    """
    own = None
    if answer:
        own = next((failures[i] for i in defining_cells(cells, answer, set(test_cells.values()))
                    if i in failures), None)
    if own is not None:
        if part in missing:
            cause = own.what + (f": {own.detail}" if own.detail else "")
            reason = (f"function {answer} is not defined because its cell, {own.where}, "
                      f"failed: {cause}")
            return reason, reason, True
        reason = f"the cell that defines {answer} failed: {own.text()}"
        return reason, reason, False
    if status != "ok":
        reason = why_not_ok(status, events, failures.get(test_cells[part]))
        return reason, reason, False
    return None, None, False


def score_part(checker, assignment: str, part: str, points: float, cases, results,
               cell_status: str = "ok", why_missing: str | None = None, problems=(),
               seed: int = 0, why_zero: str | None = None) -> PartOutcome:
    """Score one part in the trusted process.

    Parameters
    ----------
    checker : autograder.course.checker.Checker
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
    why_zero : str, optional
        Why the part gets 0 though it has results (the cell defining its answer failed), with
        the checker's feedback shown; a test cell that did not end "ok" gives its own reason.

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
    elif cell_status != "ok" or why_zero:
        reason = why_zero or why_not_ok(cell_status)
        outcome.problems.append(reason)
        outcome.feedback = (f"{part}: 0 of {points:g} points, because {reason}.\n"
                            + checker.feedback(raw, None))
    else:
        outcome.score = round(points * score.fraction, POINT_DECIMALS)
        outcome.feedback = checker.feedback(raw, points)
    outcome.feedback = protocol.clean_text(outcome.feedback)
    return outcome
