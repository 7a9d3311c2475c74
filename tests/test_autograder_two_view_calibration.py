"""The hardened grader on ps6_two_cameras and ps7_calibration: release, collect, grade, feedback.

The class is tests/exercises_class.py's (correct, blank, every catalogued mistake that a visible
test lets through); the expected points per part come from scoring each mistake on the
student's own hidden cases, so a mistake loses exactly the parts it breaks, and its feedback
page must name it. ps7's hidden scenes are noisy, which makes this the round trip in which the
grader compares estimates within tolerances rather than exact values.
"""

import shutil
import sqlite3
import zipfile

import pytest
from exercises_class import make_class
from test_autograder_course import REPO, autograder

ASSIGNMENTS = ["ps6_two_cameras", "ps7_calibration"]


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("new_sets")
    course = root / "course"
    course.mkdir()
    shutil.copy(REPO / "exercises" / "nbgrader_config.py", course)
    inbox = root / "inbox"
    expected = {}
    for assignment in ASSIGNMENTS:
        shutil.copytree(REPO / "exercises" / "source" / assignment,
                        course / "source" / assignment)
        autograder(course, "release", assignment)
        release = (course / "release" / assignment / f"{assignment}.ipynb").read_text()
        assert "MARK SCHEME" not in release and "BEGIN SOLUTION" not in release
        expected[assignment] = make_class(course, assignment)
        shutil.copytree(course / "submitted", inbox, dirs_exist_ok=True)
        shutil.rmtree(course / "submitted")
    archive = root / "class.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for path in sorted(inbox.rglob("*.ipynb")):
            z.write(path, path.relative_to(inbox).as_posix())
    for assignment in ASSIGNMENTS:
        autograder(course, "collect", assignment, str(archive))
        autograder(course, "grade", assignment, "--jobs", "2")
        autograder(course, "feedback", assignment)
    return course, expected


def _scores(course, assignment):
    con = sqlite3.connect(course / "gradebook.db")
    try:
        rows = con.execute(
            "SELECT submitted_assignment.student_id, base_cell.name, grade.auto_score "
            "FROM grade JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id JOIN assignment ON submitted_assignment.assignment_id = "
            "assignment.id JOIN base_cell ON grade.cell_id = base_cell.id "
            "WHERE assignment.name = ?", (assignment,)).fetchall()
    finally:
        con.close()
    out: dict = {}
    for student, part, score in rows:
        out.setdefault(student, {})[part] = score
    return out


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_every_part_of_every_submission_and_the_named_mistakes(course, assignment):
    root, expected = course
    scores = _scores(root, assignment)
    assert {"correct", "blank"} <= set(expected[assignment])
    assert sum(e.mistake is not None for e in expected[assignment].values()) >= 4
    problems = []
    for student, e in expected[assignment].items():
        got = {pid: scores.get(student, {}).get(pid) for pid in e.parts}
        if any(got[pid] is None or abs(got[pid] - e.parts[pid]) > 1e-9 for pid in e.parts):
            problems.append(f"{student}: expected {e.parts}, got {got}")
        page = (root / "feedback" / student / assignment / f"{assignment}.html").read_text()
        assert "BEGIN HIDDEN TESTS" not in page
        if student == "blank":
            # the release's text: no rubric (the synthetic "correct" and mistake students
            # hand in the source's written answer, rubric included, as their own answer)
            assert "MARK SCHEME" not in page and "YOUR ANSWER HERE" in page
        if e.mistake:
            assert e.broken and e.mistake in page, (student, e.mistake)
    assert not problems, "\n".join(problems)
