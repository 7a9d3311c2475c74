"""``autograder roster import``: the class list that maps LMS ids and names to student ids.

A roster is a CSV with the columns ``id, first name, last name, email`` (headers matched
without regard to case, spaces or underscores) and optional ``canvas id``, ``moodle id`` and
``github`` columns. Importing it fills nbgrader's students (id, names, email, and the Canvas
id as nbgrader's ``lms_user_id``) and keeps the whole list in ``.autograder/roster.json``,
which ``autograder collect`` reads to map an LMS download's ids to student ids. Nothing is
guessed: an LMS submission no roster row matches is rejected by name.

A roster with a problem (a missing column, a duplicate or bad id, a duplicate LMS id) is
refused as a whole: every problem is named and nothing is imported.
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

from nbgrader import api

from autograder.course.directory import CourseError, atomic_write, valid_student_id
from autograder.protocol import clean_text

__all__ = ["import_roster", "load_roster", "Roster", "REQUIRED", "OPTIONAL"]

REQUIRED = ("id", "first_name", "last_name", "email")
OPTIONAL = ("canvas_id", "moodle_id", "github")
MAX_ROSTER_BYTES = 16 * 1024**2


def _header(name: str) -> str:
    return re.sub(r"[\s_-]+", "_", name.strip().lower())


def parse_roster(data: bytes) -> list:
    """Return the roster's rows as dicts; raise CourseError naming every problem."""
    if len(data) > MAX_ROSTER_BYTES:
        raise CourseError(f"the roster is larger than {MAX_ROSTER_BYTES} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CourseError(f"the roster is not UTF-8 text ({exc})") from None
    # Names and e-mail addresses are what students typed into the LMS: no control character
    # of theirs reaches the gradebook, a terminal or an export.
    reader = csv.reader(io.StringIO(clean_text(text)))
    try:
        header = [_header(h) for h in next(reader)]
    except StopIteration:
        raise CourseError("the roster is empty") from None
    missing = [c.replace("_", " ") for c in REQUIRED if c not in header]
    if missing:
        raise CourseError(f"the roster has no column {', '.join(missing)} (its columns: "
                          f"{', '.join(header)}); nothing imported")
    problems, rows, seen = [], [], {}
    for line, values in enumerate(reader, start=2):
        if not any(v.strip() for v in values):
            continue
        row = {c: (values[header.index(c)].strip() if header.index(c) < len(values) else "")
               for c in REQUIRED + OPTIONAL if c in header}
        reason = valid_student_id(row["id"])
        if reason:
            problems.append(f"line {line}: bad id {row['id']!r}: {reason}")
            continue
        for column in ("id",) + OPTIONAL:
            value = row.get(column)
            if not value:
                continue
            key = (column, value.lower() if column == "github" else value)
            if key in seen:
                problems.append(f"line {line}: duplicate {column.replace('_', ' ')} "
                                f"{value!r} (also on line {seen[key]})")
            seen[key] = line
        rows.append(row)
    if problems:
        raise CourseError("the roster was not imported, nothing changed:\n  "
                          + "\n  ".join(problems))
    if not rows:
        raise CourseError("the roster has no students")
    return rows


def roster_path(course) -> Path:
    """Where the imported roster is kept (the course's state)."""
    return course.state / "roster.json"


def import_roster(course, path) -> int:
    """Import a roster CSV into nbgrader's students and the course's state; return the count.

    Either every row is imported or none (the roster is checked whole first; the students
    are written in one gradebook transaction).
    """
    try:
        rows = parse_roster(Path(path).read_bytes())
    except OSError as exc:
        raise CourseError(f"cannot read the roster {path}: {exc.strerror}") from None
    with course.lock("roster"):
        gb = api.Gradebook(course.db_url, course_id=course.course_id)
        try:
            db = gb.db
            try:
                for row in rows:
                    student = db.query(api.Student).filter(
                        api.Student.id == row["id"]).one_or_none()
                    if student is None:
                        student = api.Student(id=row["id"])
                        db.add(student)
                    student.first_name = row["first_name"] or None
                    student.last_name = row["last_name"] or None
                    student.email = row["email"] or None
                    student.lms_user_id = row.get("canvas_id") or student.lms_user_id
                db.commit()
            except Exception:
                db.rollback()
                raise
        finally:
            gb.close()
        course.state.mkdir(parents=True, exist_ok=True)
        atomic_write(roster_path(course), json.dumps(rows, indent=1).encode("utf-8"))
    return len(rows)


class Roster:
    """Lookups from LMS ids to student ids (empty when no roster was imported)."""

    def __init__(self, rows=()):
        self.rows = list(rows)
        self.by = {column: {} for column in ("id",) + OPTIONAL}
        for row in self.rows:
            for column in self.by:
                value = row.get(column)
                if value:
                    self.by[column][value.lower() if column == "github" else value] = row["id"]

    def __bool__(self):
        return bool(self.rows)

    def find(self, column: str, value: str):
        """Return the student id whose ``column`` is ``value``, or None."""
        return self.by[column].get(value.lower() if column == "github" else value)

    def name_of(self, student: str) -> str:
        """Return 'First Last' of a student id ('' if unknown)."""
        for row in self.rows:
            if row["id"] == student:
                return f"{row['first_name']} {row['last_name']}".strip()
        return ""


def load_roster(course) -> Roster:
    """Return the course's imported roster (an empty one if none was imported)."""
    try:
        rows = json.loads(roster_path(course).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return Roster()
    return Roster(r for r in rows if isinstance(r, dict) and "id" in r)
