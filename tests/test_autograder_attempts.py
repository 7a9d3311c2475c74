"""Attempts end to end with the hardened grader (real jails): a resubmission draws new cases.

A student grades attempt 0 with a wrong ``from_homogeneous``, reads the hidden inputs the
feedback shows, and resubmits a notebook that returns the right values for attempt 0's hidden
inputs (all of them, worse than what the feedback shows) and garbage elsewhere. Collect makes
it attempt 1, whose cases are new: the pasted values earn nothing. A regrade of the same
attempt is identical, and the journal and the attempts table record the attempt. Every
command's stderr holds no Warning (issue 14: a quiet run).
"""

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import tiny_course as T
from coursecheck.grading import CHECKER

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
PART = "ps1_from_homogeneous"


def _cli(course, *args):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=600)
    assert proc.returncode == 0, f"{args}:\n{proc.stdout}\n{proc.stderr}"
    # A normal run is quiet: no SAWarning from recording a new submission, no other Warning.
    assert "Warning" not in proc.stderr, proc.stderr
    return proc


def _points(case):
    return case["args"][0] if case.get("args") else case["kwargs"]["points"]


def _key(points):
    return repr(np.round(np.asarray(points, dtype=float), 6).tolist())


def _pasting(cases):
    """A from_homogeneous that returns the right values for ``cases`` only."""
    table = {_key(_points(c)): (np.asarray(_points(c))[:, :-1]
                                / np.asarray(_points(c))[:, -1:]).tolist() for c in cases}
    return ("_TABLE = " + json.dumps(table) + "\n"
            "def from_homogeneous(points):\n"
            "    key = repr(np.round(np.asarray(points, dtype=float), 6).tolist())\n"
            "    if key in _TABLE:\n"
            "        return np.array(_TABLE[key])\n"
            "    return np.zeros((len(points), 2))\n")


def _feedback(course, student):
    nb = nbformat.read(course / "autograded" / student / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb",
                       4)
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == PART:
            return "".join(o.get("text", "") for o in cell.outputs)
    raise KeyError(PART)


def _rows(db, table, student):
    con = sqlite3.connect(db)
    try:
        return con.execute(f"SELECT * FROM {table} WHERE student = ?", (student,)).fetchall()
    finally:
        con.close()


def test_values_pasted_from_attempt_k_earn_nothing_on_attempt_k_plus_1(tmp_path, tiny_released):
    course = T.released_course(tmp_path / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    student = "paster"
    wrong = dict(T.CORRECT, from_homogeneous_answer=T.MISTAKE_DROP_W)
    T.write_submission(tmp_path / "k0", student, T.student_notebook(release_nb, wrong))
    _cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "k0"))
    _cli(course, "grade", T.ASSIGNMENT, "--json", str(tmp_path / "g0.json"))
    first = json.loads((tmp_path / "g0.json").read_text())[0]
    assert first["attempt"] == 0 and first["score"] == 2.0  # to_homogeneous only

    # The feedback shows a hidden input of attempt 0: it is one of attempt 0's cases.
    shown = _feedback(course, student)
    _, cases0 = CHECKER.cases(student, T.ASSIGNMENT, PART, 0)
    assert "first failing hidden case" in shown
    assert any(f"{_points(c)[0][0]:g}" in shown for c in cases0)

    # On attempt 0, the pasted table would have earned every point of the part.
    namespace = {"np": np}
    exec(_pasting(cases0), namespace)  # noqa: S102 - our own test code
    results = [{"value": namespace["from_homogeneous"](_points(c)).tolist()} for c in cases0]
    assert CHECKER.score(T.ASSIGNMENT, PART, cases0, results).fraction == 1.0

    pasted = dict(T.CORRECT, from_homogeneous_answer=_pasting(cases0))
    T.write_submission(tmp_path / "k1", student, T.student_notebook(release_nb, pasted))
    collected = _cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "k1")).stdout
    assert "attempt 1" in collected
    _cli(course, "grade", T.ASSIGNMENT, "--json", str(tmp_path / "g1.json"))
    second = json.loads((tmp_path / "g1.json").read_text())[0]
    assert second["attempt"] == 1
    assert second["score"] == 2.0, "values pasted from attempt 0 earned points on attempt 1"
    _, cases1 = CHECKER.cases(student, T.ASSIGNMENT, PART, 1)
    assert {_key(_points(c)) for c in cases0}.isdisjoint(_key(_points(c)) for c in cases1)

    # The journal and the attempts table record the attempt; a regrade of attempt 1 is
    # identical (same seeds, grades and feedback).
    db = course / "gradebook.db"
    attempts = {row[2]: row for row in _rows(db, "autograder_attempts", student)}
    assert sorted(attempts) == [0, 1]
    feedback1 = _feedback(course, student)
    _cli(course, "grade", T.ASSIGNMENT, "--force", "--json", str(tmp_path / "g2.json"))
    again = json.loads((tmp_path / "g2.json").read_text())[0]
    assert (again["score"], again["attempt"]) == (second["score"], 1)
    assert _feedback(course, student) == feedback1
    regraded = {row[2]: row for row in _rows(db, "autograder_attempts", student)}
    assert regraded[1][6] == attempts[1][6]  # the seeds
    assert json.loads(regraded[1][6])[PART] == CHECKER.cases(student, T.ASSIGNMENT, PART,
                                                             1)[0]

    # The same download collected again is not a new attempt.
    again_collected = _cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "k1")).stdout
    assert "attempt 1 kept" in again_collected
