"""``autograder export``: the grades as nbgrader's CSV, or as Canvas's or Moodle's import.

Until a person grades the written answers, they are not presented as 0: their cell is empty
(in the LMS formats, the whole grade of a student with written answers waiting is left empty,
so that the LMS keeps no partial total); ``final=True`` (``--final``) counts them as 0.

* ``nbgrader`` (default): nbgrader's own columns (``nbgrader export``'s), one per graded part.
* ``canvas``: Canvas's gradebook import, ``Student, ID, SIS User ID, SIS Login ID, Section``,
  then one column per assignment (Canvas matches a student by ``ID``, its user id, from the
  roster's ``canvas id`` column, or by ``SIS User ID``, here the nbgrader student id).
* ``moodle``: Moodle's "Import grades from CSV file": an identifier column to map to a user
  field (``Email address``; ``ID number`` holds the nbgrader student id), then the grade.

Lateness (:mod:`autograder.intake.lateness`): ``score`` is the raw score less the late
penalty of the
course's policy, and ``duedate`` the student's deadline (extension included). The nbgrader
CSV adds the columns :data:`LATENESS_COLUMNS`. In the LMS formats the grade column holds the
penalised score; when the assignment has a due date, the raw score and the penalty follow in
columns of their own (:func:`lms_late_columns`; leave them unmapped, or "ignore", on import).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import nbformat
from nbgrader import api

from autograder.course.directory import Course, CourseError, grade_id_of
from autograder.gradebook.manual import grade_waits
from autograder.gradebook.writer import course_id_of
from autograder.intake.lateness import course_rules, late_penalty, submission_lateness
from autograder.protocol import clean_text

__all__ = ["NBGRADER_COLUMNS", "LATENESS_COLUMNS", "CANVAS_COLUMNS", "MOODLE_COLUMNS",
           "FORMATS", "grade_rows", "export_csv", "lms_late_columns"]

#: nbgrader's own CSV columns (nbgrader.plugins.export.CsvExportPlugin), in its order.
NBGRADER_COLUMNS = ["assignment", "duedate", "timestamp", "student_id", "last_name",
                    "first_name", "email", "raw_score", "late_submission_penalty", "score",
                    "max_score"]
#: Canvas's gradebook CSV: these columns, then one per assignment (Canvas docs, "How do I
#: import grades in the Gradebook?").
CANVAS_COLUMNS = ["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
#: Moodle's grade import: a user identifier column (mapped to "Email address" on import),
#: then a grade column per grade item.
MOODLE_COLUMNS = ["Email address", "ID number"]
FORMATS = ("nbgrader", "canvas", "moodle")
#: After nbgrader's columns: "on time" / "late: 2 day(s) (...)", days (part-days count), seconds.
LATENESS_COLUMNS = ["lateness", "days_late", "seconds_late"]


def lms_late_columns(assignment: str) -> list:
    """Return the LMS exports' columns after the grade: the raw score and the late penalty."""
    return [f"{assignment} raw score (before late penalty)", f"{assignment} late penalty"]


def _parts(course, assignment_row):
    """(notebook, grade cell or task name, points) of an assignment, in notebook order."""
    names = []
    for notebook in sorted(assignment_row.notebooks, key=lambda n: n.name):
        path = course.step("release", None, assignment_row.name) / f"{notebook.name}.ipynb"
        order = {}
        if path.exists():
            for cell in nbformat.read(path, as_version=4).cells:
                if grade_id_of(cell):
                    order.setdefault(grade_id_of(cell), len(order))
        cells = list(notebook.grade_cells) + list(notebook.task_cells)
        cells.sort(key=lambda c: (order.get(c.name, 10**6), c.name))
        names.extend((notebook.name, c.name, float(c.max_score)) for c in cells)
    return names


def grade_rows(course: Course, assignment: str, final: bool = False):
    """Return ``(rows, parts)``: one dict per student, nbgrader's columns plus one per part.

    A written part nobody graded yet is ``None`` (and listed in the row's ``waiting``), unless
    ``final``, when it counts as 0. ``lms_user_id`` is nbgrader's (the roster's Canvas id).
    ``late`` is the row's :class:`autograder.intake.lateness.Lateness`; ``score`` is ``raw_score``
    less the course's late penalty (the penalty of the ``none`` policy is nbgrader's own
    recorded one, 0 unless nbgrader's tools set it).
    """
    rules = course_rules(course)
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        try:
            assignment_row = gb.find_assignment(assignment)
        except api.MissingEntry:
            raise CourseError(f"{assignment} is not in the gradebook") from None
        parts = _parts(course, assignment_row)
        rows = []
        for student in gb.students:
            row = dict.fromkeys(NBGRADER_COLUMNS, "")
            # Names and e-mails come from the LMS (typed by the students) or from nbgrader's
            # own tools: cleaned here too, as everything student-controlled that is written.
            row.update(assignment=assignment, duedate=assignment_row.duedate or "",
                       student_id=clean_text(student.id),
                       last_name=clean_text(student.last_name or ""),
                       first_name=clean_text(student.first_name or ""),
                       email=clean_text(student.email or ""),
                       max_score=assignment_row.max_score, waiting=[],
                       lms_user_id=clean_text(student.lms_user_id or ""))
            late = submission_lateness(course, rules, assignment, student.id,
                                       assignment_row.duedate)
            if late.deadline is not None:
                row["duedate"] = late.deadline.isoformat()
            row.update(late=late, lateness=late.text(), days_late=late.days,
                       seconds_late=round(late.seconds))
            try:
                submission = gb.find_submission(assignment, student.id)
            except api.MissingEntry:
                row.update(raw_score=0.0, late_submission_penalty=0.0, score=0.0,
                           submitted=False, lateness="not submitted")
                row.update({name: 0.0 for _, name, _ in parts})
                rows.append(row)
                continue
            if rules.policy == "none":
                penalty = submission.late_submission_penalty or 0.0
            else:
                penalty = late_penalty(rules, late, submission.score, assignment_row.max_score,
                                       {nb.name: nb.score for nb in submission.notebooks},
                                       student.id)
            row.update(timestamp=submission.timestamp or "", raw_score=submission.score,
                       late_submission_penalty=round(penalty, 6),
                       score=submission.score - penalty, submitted=True)
            for notebook in submission.notebooks:
                for grade in notebook.grades:
                    if grade_waits(grade) and not final:
                        row[grade.name] = None
                        row["waiting"].append(grade.name)
                    else:
                        row[grade.name] = grade.score
            rows.append(row)
        return rows, parts


def _lms_grade(row, final, column="score"):
    """Return the LMS's cell for ``column`` of ``row``: empty until it is final."""
    if not row.get("submitted"):
        return 0.0 if final else ""
    if row["waiting"] and not final:
        return ""
    return round(float(row[column]), 6)


def _lms_late_cells(row, final, dated):
    """Return the raw score and the penalty cells (none when no deadline applies)."""
    if not dated:
        return []
    return [_lms_grade(row, final, "raw_score"), _lms_grade(row, final,
                                                             "late_submission_penalty")]


def export_csv(course: Course, assignment: str, output: Path | None = None,
               fmt: str = "nbgrader", final: bool = False):
    """Write the grades CSV in ``fmt``; return ``(path, rows)``.

    Default path ``<course>/grades-<assignment>.csv`` (``-canvas``, ``-moodle`` before the
    suffix for those formats).
    """
    if fmt not in FORMATS:
        raise CourseError(f"unknown format {fmt!r} (one of {', '.join(FORMATS)})")
    rows, parts = grade_rows(course, assignment, final)
    suffix = "" if fmt == "nbgrader" else f"-{fmt}"
    target = Path(output) if output else course.root / f"grades-{assignment}{suffix}.csv"
    buffer = io.StringIO()
    dated = any(row["late"].deadline is not None for row in rows)
    late_header = lms_late_columns(assignment) if dated else []
    if fmt == "nbgrader":
        columns = NBGRADER_COLUMNS + LATENESS_COLUMNS + [name for _, name, _ in parts]
        writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    elif fmt == "canvas":
        writer = csv.writer(buffer)
        writer.writerow(CANVAS_COLUMNS + [assignment] + late_header)
        for row in rows:
            name = ", ".join(x for x in (row["last_name"], row["first_name"]) if x)
            writer.writerow([name or row["student_id"], row["lms_user_id"], row["student_id"],
                             row["email"], "", _lms_grade(row, final)]
                            + _lms_late_cells(row, final, dated))
    else:
        writer = csv.writer(buffer)
        writer.writerow(MOODLE_COLUMNS + [assignment] + late_header)
        for row in rows:
            writer.writerow([row["email"], row["student_id"], _lms_grade(row, final)]
                            + _lms_late_cells(row, final, dated))
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(buffer.getvalue(), encoding="utf-8")
    return target, rows
