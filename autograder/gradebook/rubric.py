"""Rubrics for written answers: read from the course's source, applied into nbgrader's gradebook.

A written (manually graded) cell of a source notebook may carry, next to its nbgrader
metadata, a rubric::

    "rubric": {"items": [{"id": "reason", "points": 1, "text": "..."}, ...],
               "comments": ["...", ...]}

The items' points add up to the cell's points; ``comments`` is the comment bank a grader
picks from. Rubrics are read from ``source/`` in the trusted process only (the release, and a
student's notebook, are never asked what a part is worth or how it is marked:
:func:`autograder.course.release.strip_private_metadata` takes them out of a release, since
the items are the mark scheme).

Marking an answer (:func:`mark`) writes what stock nbgrader reads: ``Grade.manual_score`` (the
sum of the items applied, or an explicit score within ``[0, points]``) and
``Comment.manual_comment``, which begins with the rubric block (every item, ✓ earned or ✗ not,
with its points) followed by the grader's comments. So nbgrader's feedback and formgrader
show the applied items, and the block travels wherever the manual work does: kept across a
regrade while the answer's text is unchanged, set aside with the old score in
``autograder_answers.superseded`` when it changes (:mod:`autograder.gradebook.writer`), in
backups and in ``autograder db copy``. :func:`read_comment` reads the applied items back.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import nbformat
from nbgrader import api

from autograder.course.directory import (
    Course,
    CourseError,
    grade_id_of,
    nb_meta,
)
from autograder.gradebook.writer import course_id_of
from autograder.protocol import clean_text

__all__ = ["Item", "Rubric", "RubricError", "WrittenPart", "parse_rubric", "written_parts",
           "compose_comment", "read_comment", "mark", "answer_text", "answer_state",
           "EARNED", "MISSED"]

#: The marks of an item earned and one not earned, in the comment block.
EARNED, MISSED = "\u2713", "\u2717"

_ID = re.compile(r"^[a-z0-9][a-z0-9_-]{0,39}$")
_RUBRIC_KEYS = {"items", "comments"}
_ITEM_KEYS = {"id", "points", "text"}
#: Longest item text and bank comment (a rubric is read on one screen).
MAX_TEXT = 500
#: Longest comment a grader may save (nbgrader's column is unbounded; a page is not).
MAX_COMMENT = 20_000


class RubricError(CourseError):
    """A rubric in a source notebook is missing a part, malformed, or does not add up."""


@dataclass(frozen=True)
class Item:
    """One rubric item: an id (stable across edits of the text), its points, its text."""

    id: str
    points: float
    text: str


@dataclass(frozen=True)
class Rubric:
    """The rubric of one written cell: its items (summing to the cell's points), its bank."""

    items: tuple
    comments: tuple

    def item(self, item_id: str) -> Item:
        """Return the item called ``item_id`` (KeyError if none)."""
        for item in self.items:
            if item.id == item_id:
                return item
        raise KeyError(item_id)


@dataclass(frozen=True)
class WrittenPart:
    """A manually graded cell of the source: notebook, grade_id, points, rubric (or None)."""

    notebook: str
    cell: str
    points: float
    rubric: Rubric | None


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(
        value)


def parse_rubric(meta, points: float, where: str) -> Rubric:
    """Check a cell's ``rubric`` metadata and return it as a :class:`Rubric`.

    Parameters
    ----------
    meta : object
        The value of the cell's ``rubric`` metadata, as read from the notebook's JSON.
    points : float
        The cell's nbgrader points, which the items must add up to.
    where : str
        Names the cell in messages (``"ps1/notebook.ipynb, cell ps1_written"``).

    Raises
    ------
    RubricError
        Saying what was expected and what came: not a mapping, an unknown key, no items, an
        item without ``id``/``points``/``text`` or with another key, a bad or repeated id,
        points not a positive number, an empty or over-long text, a bank comment that is not
        a non-empty string, items whose points do not add up to the cell's.

    """
    def fail(message):
        raise RubricError(f"{where}: rubric {message}")

    if not isinstance(meta, dict):
        fail(f"must be a mapping with 'items' (and optionally 'comments'), got "
             f"{type(meta).__name__}")
    unknown = sorted(set(meta) - _RUBRIC_KEYS)
    if unknown:
        fail(f"has unknown key(s) {unknown}: expected only 'items' and 'comments'")
    raw_items = meta.get("items")
    if not isinstance(raw_items, list) or not raw_items:
        fail(f"needs 'items', a non-empty list of {{id, points, text}}, got {raw_items!r:.80}")
    items, seen = [], set()
    for number, raw in enumerate(raw_items, 1):
        if not isinstance(raw, dict):
            fail(f"item {number} must be a mapping {{id, points, text}}, got "
                 f"{type(raw).__name__}")
        keys = set(raw)
        if keys != _ITEM_KEYS:
            fail(f"item {number} must have exactly the keys ['id', 'points', 'text'], got "
                 f"{sorted(keys)}")
        item_id, item_points, text = raw["id"], raw["points"], raw["text"]
        if not isinstance(item_id, str) or not _ID.match(item_id):
            fail(f"item {number}: id must be 1-40 lowercase letters, digits, '_' or '-' "
                 f"(starting with a letter or digit), got {item_id!r:.60}")
        if item_id in seen:
            fail(f"item {number}: id {item_id!r} is used twice")
        seen.add(item_id)
        if not _number(item_points) or item_points <= 0:
            fail(f"item {item_id!r}: points must be a positive number, got {item_points!r:.40}")
        if not isinstance(text, str) or not text.strip() or len(text) > MAX_TEXT:
            fail(f"item {item_id!r}: text must be a non-empty string of at most {MAX_TEXT} "
                 f"characters, got {text!r:.60}")
        items.append(Item(item_id, float(item_points), " ".join(text.split())))
    bank = meta.get("comments", [])
    if not isinstance(bank, list) or not all(
            isinstance(c, str) and c.strip() and len(c) <= MAX_TEXT for c in bank):
        fail(f"'comments' must be a list of non-empty strings of at most {MAX_TEXT} "
             f"characters, got {bank!r:.80}")
    if len(set(bank)) != len(bank):
        fail("'comments' holds the same comment twice")
    total = sum(item.points for item in items)
    if not math.isclose(total, float(points), rel_tol=0, abs_tol=1e-9):
        fail(f"items add up to {total:g} points, but the cell is worth {float(points):g}: "
             "the items must add up to the cell's points")
    return Rubric(tuple(items), tuple(" ".join(c.split()) for c in bank))


def _is_written(cell) -> bool:
    meta = nb_meta(cell)
    return bool(meta.get("grade")) and bool(meta.get("solution"))


def _cells_of(nb, name: str, assignment: str):
    for cell in nb.cells:
        rubric = cell.get("metadata", {}).get("rubric")
        gid = grade_id_of(cell)
        where = f"{assignment}/{name}.ipynb, cell {gid or '(no grade_id)'}"
        if not _is_written(cell):
            if rubric is not None:
                raise RubricError(f"{where}: a rubric belongs to a manually graded cell "
                                  "(nbgrader grade and solution true), this one is not")
            continue
        points = nb_meta(cell).get("points", 0)
        if not _number(points):
            raise RubricError(f"{where}: nbgrader points must be a number, got {points!r}")
        yield WrittenPart(name, gid, float(points),
                          None if rubric is None else parse_rubric(rubric, points, where))


def written_parts(course: Course, assignment: str) -> list:
    """Return the written parts of ``assignment`` from ``source/``, rubrics checked.

    Raises
    ------
    RubricError
        A rubric is malformed, does not add up, or sits on a cell that is not graded by hand.

    """
    course.check_assignment(assignment)
    parts = []
    for path in sorted(course.step("source", None, assignment).glob("*.ipynb")):
        parts += _cells_of(nbformat.read(path, as_version=4), path.stem, assignment)
    return parts


# -- the comment block ------------------------------------------------------------------------

_HEADER = re.compile(r"^\*\*Rubric\*\*: ([0-9.]+) of ([0-9.]+) points?$")
_LINE = re.compile(r"^- (" + EARNED + "|" + MISSED + r") \[([a-z0-9_-]+)\] ")
_OVERRIDE = re.compile(r"^Score given by the grader: ([0-9.]+) of ([0-9.]+) points?\.$")


def _fmt(value: float) -> str:
    return f"{value:g}"


def compose_comment(rubric: Rubric, applied, comment: str = "",
                    score: float | None = None, points: float | None = None) -> str:
    """Return the manual comment: the rubric block, then the grader's comment.

    Every item is listed, ``✓ [id] earned / points: text`` or ``✗ [id] 0 / points: text``
    (the item's text is the course's, on one line, math kept for MathJax); an explicit
    ``score`` other than the items' sum is said below them.
    """
    applied = set(applied)
    earned = sum(item.points for item in rubric.items if item.id in applied)
    total = sum(item.points for item in rubric.items) if points is None else points
    lines = [f"**Rubric**: {_fmt(earned)} of {_fmt(total)} points", ""]
    for item in rubric.items:
        got = item.id in applied
        lines.append(f"- {EARNED if got else MISSED} [{item.id}] "
                     f"{_fmt(item.points if got else 0)} / {_fmt(item.points)}: "
                     f"{item.text}")
    if score is not None and not math.isclose(score, earned, abs_tol=1e-9):
        lines += ["", f"Score given by the grader: {_fmt(score)} of {_fmt(total)} points."]
    comment = comment.strip()
    if comment:
        lines += ["", comment]
    return "\n".join(lines)


def read_comment(text: str | None) -> tuple:
    """Return ``(applied item ids or None, the grader's comment)`` from a manual comment.

    ``None`` for the items means the comment has no rubric block (written in formgrader, or
    before a rubric existed): the whole text is the grader's comment.
    """
    if not text:
        return None, ""
    lines = text.split("\n")
    if not _HEADER.match(lines[0]):
        return None, text
    applied, rest = [], 1
    while rest < len(lines) and not lines[rest].strip():
        rest += 1
    while rest < len(lines) and _LINE.match(lines[rest]):
        match = _LINE.match(lines[rest])
        if match.group(1) == EARNED:
            applied.append(match.group(2))
        rest += 1
    body = lines[rest:]
    while body and not body[0].strip():
        body.pop(0)
    if body and _OVERRIDE.match(body[0]):
        body.pop(0)
    return applied, "\n".join(body).strip()


# -- the gradebook ----------------------------------------------------------------------------

def _part(parts, cell: str) -> WrittenPart:
    for part in parts:
        if part.cell == cell:
            return part
    known = ", ".join(p.cell for p in parts) or "none"
    raise CourseError(f"no written part {cell!r} (written parts: {known})")


def mark(course: Course, assignment: str, student: str, cell: str, applied=(),
         comment: str = "", score: float | None = None) -> dict:
    """Grade one written answer: the manual score and comment into nbgrader's gradebook.

    Parameters
    ----------
    course, assignment, student
        Whose answer.
    cell : str
        The written part's grade_id.
    applied : sequence of str
        Rubric item ids earned (each must be one of the part's items).
    comment : str
        The grader's comment (bank comments and free text), shown after the rubric block.
    score : float, optional
        An explicit score within ``[0, points]``; by default the applied items' sum. A part
        without a rubric needs it (it is graded as in formgrader: a score and a comment).

    Returns
    -------
    dict
        ``score``, ``points``, ``applied``, ``comment`` (the manual comment saved).

    Raises
    ------
    CourseError
        An unknown part, item or student, no graded submission, a score out of range, a
        comment too long.

    """
    part = _part(written_parts(course, assignment), cell)
    applied = list(dict.fromkeys(applied))
    if part.rubric is None:
        if applied:
            raise CourseError(f"{cell} has no rubric, so no items can be applied "
                              f"(got {applied}): give --score and --comment")
        if score is None:
            raise CourseError(f"{cell} has no rubric: give the score with --score "
                              f"(0 to {_fmt(part.points)})")
    else:
        known = [item.id for item in part.rubric.items]
        unknown = [a for a in applied if a not in known]
        if unknown:
            raise CourseError(f"{cell}: unknown rubric item(s) {unknown}; the items are "
                              f"{known}")
    if score is None:
        score = sum(part.rubric.item(a).points for a in applied)
    if not _number(score) or not 0 <= score <= part.points:
        raise CourseError(f"{cell}: the score must be a number from 0 to "
                          f"{_fmt(part.points)}, got {score!r}")
    comment = (comment or "").replace("\r\n", "\n").strip()
    if len(comment) > MAX_COMMENT:
        raise CourseError(f"the comment has {len(comment)} characters; at most "
                          f"{MAX_COMMENT}")
    comment = clean_text(comment)
    text = (comment if part.rubric is None else
            compose_comment(part.rubric, applied, comment, score, part.points))
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        try:
            grade = gb.find_grade(cell, part.notebook, assignment, student)
            note = gb.find_comment(cell, part.notebook, assignment, student)
        except api.MissingEntry:
            raise CourseError(f"no graded submission of {assignment} by {student!r}: "
                              "collect and grade it first") from None
        # As formgrader's grade handler: a person's score means no manual grade is waiting.
        grade.manual_score = float(score)
        grade.needs_manual_grade = False
        note.manual_comment = text or None
        gb.db.commit()
    return {"score": float(score), "points": part.points, "applied": applied,
            "comment": text}


def answer_text(course: Course, assignment: str, student: str, part: WrittenPart) -> str:
    """Return the student's answer to ``part`` from their autograded (sanitized) notebook.

    The autograded notebook holds the student's cell sources after the grading run's
    cleaning; it is still student text, to be escaped wherever it is shown.
    """
    path = course.step("autograded", student, assignment) / f"{part.notebook}.ipynb"
    if not path.is_file():
        return ""
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if grade_id_of(cell) == part.cell:
            return cell.source if isinstance(cell.source, str) else ""
    return ""


def answer_state(course: Course, assignment: str, parts=None) -> list:
    """Return every graded submission's written answers with their manual state.

    One dict per (student, part), students in order: ``student``, ``part``
    (:class:`WrittenPart`), ``score`` (manual, or None), ``auto`` (nbgrader's automatic
    score: 0 for an unanswered cell), ``waiting`` (a person must grade it), ``applied``
    (item ids, None without a rubric block) and ``comment`` (the grader's, after the block).
    """
    parts = written_parts(course, assignment) if parts is None else parts
    rows = []
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        try:
            submissions = gb.find_assignment(assignment).submissions
        except api.MissingEntry:
            return []
        for submission in sorted(submissions, key=lambda s: s.student.id):
            for part in parts:
                try:
                    grade = gb.find_grade(part.cell, part.notebook, assignment,
                                          submission.student.id)
                    note = gb.find_comment(part.cell, part.notebook, assignment,
                                           submission.student.id)
                except api.MissingEntry:
                    continue
                applied, comment = read_comment(note.manual_comment)
                rows.append({
                    "student": submission.student.id, "part": part,
                    "score": grade.manual_score, "auto": grade.auto_score,
                    "waiting": bool(grade.needs_manual_grade) and grade.manual_score is None
                    and grade.auto_score is None,
                    "applied": applied, "comment": comment})
    return rows
