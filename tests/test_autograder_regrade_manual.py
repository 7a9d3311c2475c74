"""A regrade keeps a person's work on a written answer until the answer's text changes.

A teaching assistant grades a written answer in formgrader (a manual score and a comment);
``grade --force --student S`` then leaves the score, the comment and the "graded" state as
they were. A resubmission whose written answer reads differently waits for a person again, the
old score no longer counts, and the work set aside is kept in ``autograder_answers``.
"""

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import tiny_course as T
from nbgrader import api

from autograder.gradebook.manual import waiting

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
FIRST = "A point at infinity has $w = 0$: it is the direction $(x, y, 0)$."
SECOND = "Points at infinity are directions; their last coordinate is zero."


def cli(course, *args):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)
    assert proc.returncode == 0, f"{args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


def submit(course, inbox, written):
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    T.write_submission(inbox, "writer", T.student_notebook(
        release_nb, dict(T.CORRECT, written_answer=written)))
    cli(course, "collect", T.ASSIGNMENT, str(inbox))


def written_state(course):
    """(manual score, manual comment, needs manual grade, score counted, waiting)."""
    with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="testcourse") as gb:
        grade = gb.find_grade("written_answer", T.NOTEBOOK, T.ASSIGNMENT, "writer")
        comment = gb.find_comment("written_answer", T.NOTEBOOK, T.ASSIGNMENT, "writer")
        return (grade.manual_score, comment.manual_comment, grade.needs_manual_grade,
                grade.score, waiting(gb, T.ASSIGNMENT).get("writer", []))


def test_regrade_keeps_manual_work_until_the_written_text_changes(tmp_path, tiny_released):
    course = T.released_course(tmp_path / "course", tiny_released)
    submit(course, tmp_path / "first", FIRST)
    cli(course, "grade", T.ASSIGNMENT)
    assert written_state(course)[2:] == (True, 0.0, ["written_answer"])

    # A person grades it, as formgrader's API handlers do.
    with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="testcourse") as gb:
        grade = gb.find_grade("written_answer", T.NOTEBOOK, T.ASSIGNMENT, "writer")
        comment = gb.find_comment("written_answer", T.NOTEBOOK, T.ASSIGNMENT, "writer")
        grade.manual_score = 0.5
        grade.needs_manual_grade = False
        comment.manual_comment = "Right idea; say why w = 0 means a direction."
        gb.db.commit()

    cli(course, "grade", T.ASSIGNMENT, "--force", "--student", "writer")
    assert written_state(course) == (0.5, "Right idea; say why w = 0 means a direction.",
                                     False, 0.5, [])
    status = cli(course, "status", T.ASSIGNMENT).stdout
    assert "0 with written answers waiting" in status, status

    # The student resubmits with another written answer: it waits for a person again.
    submit(course, tmp_path / "second", SECOND)
    cli(course, "grade", T.ASSIGNMENT)
    assert written_state(course) == (None, None, True, 0.0, ["written_answer"])
    con = sqlite3.connect(course / "gradebook.db")
    try:
        (superseded,) = con.execute(
            "SELECT superseded FROM autograder_answers WHERE student = 'writer' AND "
            "cell = 'written_answer'").fetchone()
    finally:
        con.close()
    (earlier,) = json.loads(superseded)
    assert earlier["manual_score"] == 0.5
    assert earlier["manual_comment"].startswith("Right idea")
