"""Manual grading as a step: which written answers wait for a person, and ``autograder status``.

The autograder grades the code; written answers (nbgrader's manually graded cells) wait for a
person in formgrader. Until someone grades them, feedback, the CSV and the class report do
not present them as 0: feedback says "not graded yet", the CSV's cell is empty and the report
leaves them out of its pass rates. ``--final`` counts them as 0 on purpose.

A cell waits when nbgrader says it needs a manual grade and nobody gave one: no manual score
and no automatic one (an unanswered written cell gets an automatic 0 and does not wait).
"""

from __future__ import annotations

from nbgrader import api
from sqlalchemy import text

from autograder.course.directory import Course
from autograder.gradebook.writer import course_id_of, latest_attempts
from autograder.tables import Column, format_rows

__all__ = ["grade_waits", "waiting", "status_rows", "format_status", "formgrader_hint",
           "FORMGRADER_MENU"]

#: The JupyterLab menu item that opens formgrader on the course the server was started in
#: ("Formgrader (local)" is for a course chosen in the file browser, off by default).
FORMGRADER_MENU = "Nbgrader > Formgrader"


def formgrader_command(course: Course) -> str:
    """Return the command that starts JupyterLab on the course (then the menu item)."""
    return f"autograder --course {course.root} formgrader"


def formgrader_hint(course: Course, count: int) -> str:
    """Return the end-of-run line about the written answers that wait (empty if none)."""
    if not count:
        return ""
    return (f"{count} submission(s) have written answers waiting: open formgrader with "
            f"`{formgrader_command(course)}`, menu {FORMGRADER_MENU} (Manual grading), then "
            "run `autograder feedback` and `autograder export` again")


def grade_waits(grade) -> bool:
    """Say whether a grade cell's answer waits for a person.

    Parameters
    ----------
    grade : nbgrader.api.Grade
        One grade cell of one submitted notebook, from the gradebook.

    Returns
    -------
    bool
        True if nbgrader says the cell needs a manual grade and it has neither a manual
        score nor an automatic one (an unanswered written cell gets an automatic 0 and does
        not wait).

    """
    return bool(grade.needs_manual_grade) and grade.manual_score is None and (
        grade.auto_score is None)


def waiting(gb, assignment: str) -> dict:
    """Student -> [grade cell names waiting for a person] (only students with some)."""
    found = {}
    for submission in gb.find_assignment(assignment).submissions:
        names = [grade.name for nb in submission.notebooks for grade in nb.grades
                 if grade_waits(grade)]
        if names:
            found[submission.student.id] = names
    return found


def status_rows(course: Course, assignment: str) -> list:
    """Return one dict per student: submitted, autograded, waiting, manual, feedback.

    ``autograded`` is the graded attempt (None: not autograded), ``waiting`` the written
    parts nobody graded yet, ``manual`` how many grades a person gave.
    """
    course.check_assignment(assignment)
    submitted = dict(course.submissions(assignment))
    rows = []
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        try:
            gb.find_assignment(assignment)
        except api.MissingEntry:
            return [{"student": s, "submitted": True, "autograded": None, "waiting": [],
                     "manual": 0, "feedback": False} for s in sorted(submitted)]
        try:
            journal = {s for (s,) in gb.db.execute(text(
                "SELECT student FROM autograder_journal WHERE assignment = :a"),
                {"a": assignment})}
        except Exception:  # noqa: BLE001 - no journal yet: nothing autograded
            gb.db.rollback()
            journal = set()
        attempts = latest_attempts(gb.db, assignment)
        students = sorted({s.id for s in gb.students} | set(submitted))
        for student in students:
            waits, manual = [], 0
            try:
                submission = gb.find_submission(assignment, student)
                for nb in submission.notebooks:
                    for grade in nb.grades:
                        waits += [grade.name] if grade_waits(grade) else []
                        manual += grade.manual_score is not None
            except api.MissingEntry:
                pass
            pages = list((course.root / "feedback" / student / assignment).glob("*.html"))
            rows.append({
                "student": student, "submitted": student in submitted,
                "autograded": (attempts.get(student, (0,))[0] if student in journal
                               else None),
                "waiting": waits, "manual": manual, "feedback": bool(pages)})
    return rows


def format_status(rows) -> str:
    """Return the status table and a last line saying what is left to do."""
    columns = [Column("student"), Column("submitted", width=9),
               Column("autograded", width=10), Column("manually graded", width=15),
               Column("feedback", width=8), Column("written parts waiting")]
    lines = [format_rows(columns, [
        (r["student"], "yes" if r["submitted"] else "no",
         "-" if r["autograded"] is None else f"attempt {r['autograded']}", r["manual"],
         "yes" if r["feedback"] else "no", ", ".join(r["waiting"]) or "-") for r in rows],
        rule=80)]
    todo = [r for r in rows if r["submitted"] and r["autograded"] is None]
    waits = [r for r in rows if r["waiting"]]
    lines.append("")
    lines.append(f"{sum(r['submitted'] for r in rows)} submitted, "
                 f"{sum(r['autograded'] is not None for r in rows)} autograded, "
                 f"{len(todo)} to autograde, {len(waits)} with written answers waiting")
    return "\n".join(lines)
